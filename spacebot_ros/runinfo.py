"""Run metadata stored in every bag: which configuration, revision, seeds and mode made it."""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import subprocess
from typing import Any

from spacebot_ros import __version__
from spacebot_ros.params import Params
from spacebot_ros.params.schema import SHARED


def _git(*args: str) -> str | None:
    from spacebot_ros.paths import source_root

    root = source_root()
    if root is None:
        return None
    try:
        out = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                             timeout=5, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def git_revision() -> str | None:
    """``git describe --always --dirty`` of the checkout the code runs from, if it is one."""
    return _git("describe", "--always", "--dirty")


def git_commit() -> str | None:
    """The full commit hash of that checkout (provenance that survives a rebase of tags)."""
    return _git("rev-parse", "HEAD")


def run_info(params: Params, kind: str, extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """JSON-ready description of a run (kind: 'sim' or 'graph')."""
    plant = params.values["plant"]
    info: dict[str, Any] = {
        "spacebot_ros": __version__,
        "git_revision": git_revision(),
        "git_commit": git_commit(),
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "kind": kind,
        "name": params.shared["run.name"],
        "mode": params.shared["run.mode"],
        "seeds": {"disturbance": plant["disturbance.seed"], "noise": plant["noise.seed"]},
        "parameter_files": params.files,
        "parameters": {sec: vals for sec, vals in params.values.items()},
    }
    info["parameters"][SHARED] = params.shared
    if extra:
        info.update(extra)
    return info


def run_info_json(params: Params, kind: str, extra: dict[str, Any] | None = None) -> str:
    """The full metadata (file texts included), for the /spacebot/run_info message."""
    return json.dumps(run_info(params, kind, extra), sort_keys=True)


def run_summary_json(info_json: str) -> str:
    """A compact, single-line subset for metadata.yaml's custom_data.

    The file texts stay out: rosbags' YAML emitter folds long strings holding escaped newlines
    into something that no longer parses back, and ``ros2 bag info`` should stay readable. The
    files are named with their SHA-256 so the full record in the bag can be matched to them.
    """
    info = json.loads(info_json)
    files = {name: hashlib.sha256(text.encode()).hexdigest()
             for name, text in info.pop("parameter_files", {}).items()}
    info.pop("parameters", None)
    info["parameter_files_sha256"] = files
    return json.dumps(info, sort_keys=True)
