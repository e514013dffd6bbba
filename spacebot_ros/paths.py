"""Where the package's shared files are, installed (ROS prefix) or in a source checkout."""

from __future__ import annotations

import os
import sys
from pathlib import Path

PACKAGE = "spacebot_ros"


def share_dir() -> Path:
    """``<prefix>/share/spacebot_ros`` of an install, else the source checkout's root."""
    candidates = []
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            candidates.append(Path(prefix) / "share" / PACKAGE)
    candidates.append(Path(sys.prefix) / "share" / PACKAGE)
    candidates.append(Path(__file__).resolve().parents[1])
    for cand in candidates:
        if (cand / "config" / "default.yaml").is_file():
            return cand
    return candidates[-1]


def config_dir() -> Path:
    return share_dir() / "config"


def default_params_file() -> Path:
    return config_dir() / "default.yaml"


def source_root() -> Path | None:
    """The git checkout this package was installed from or runs in, if known."""
    here = Path(__file__).resolve().parents[1]
    if (here / ".git").exists():
        return here
    marker = share_dir() / "source_root.txt"
    if marker.is_file():
        return Path(marker.read_text().strip())
    return None
