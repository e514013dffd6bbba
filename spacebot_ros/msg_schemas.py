"""The spacebot_msgs .msg definitions as text, found without importing ROS.

The in-process simulator writes the same bags as the node graph (docs/graph.md), with our
own types registered in rosbags from their .msg text; it must work where spacebot_msgs was never
built. So the definitions come from the installed share dir when there is one (the text that
was actually compiled, so bag schemas match what the live nodes publish) and otherwise from the
source tree's msg_defs/msg.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

PACKAGE = "spacebot_msgs"
SOURCE_MSG_DIR = Path(__file__).resolve().parent.parent / "msg_defs" / "msg"


def candidate_dirs() -> list[Path]:
    """Directories searched, in order: each AMENT_PREFIX_PATH prefix and sys.prefix (the built
    spacebot_msgs, then spacebot_ros's own copy), then the source tree."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(sys.prefix)
    dirs = [Path(p) / "share" / PACKAGE / "msg" for p in prefixes]
    # spacebot_ros installs a copy of msg_defs/msg as data: found even where spacebot_msgs
    # was never built (a plain pip install, an analysis-only venv).
    dirs += [Path(p) / "share" / "spacebot_ros" / "msg_defs" / "msg" for p in prefixes]
    dirs.append(SOURCE_MSG_DIR)
    return list(dict.fromkeys(dirs))


def msg_dir() -> Path:
    """The first candidate directory holding .msg files (FileNotFoundError if none does)."""
    for d in candidate_dirs():
        if d.is_dir() and any(d.glob("*.msg")):
            return d
    searched = ", ".join(str(d) for d in candidate_dirs())
    raise FileNotFoundError(f"no {PACKAGE} .msg files in any of: {searched}")


def msg_definitions() -> dict[str, str]:
    """Map 'spacebot_msgs/msg/Name' to the text of Name.msg, sorted by name."""
    d = msg_dir()
    return {
        f"{PACKAGE}/msg/{path.stem}": path.read_text(encoding="utf-8")
        for path in sorted(d.glob("*.msg"))
    }


def register_types(typestore: Any) -> None:
    """Register our types in a rosbags typestore (rosbags is imported only here)."""
    from rosbags.typesys import get_types_from_msg

    types: dict[str, Any] = {}
    for name, text in msg_definitions().items():
        types.update(get_types_from_msg(text, name))
    typestore.register(types)
