"""Opening a run's bag: which path is a run, what a reader error means, its metadata.

Split from bagread.py (the streaming pass): the path checks that turn a wrong input into a
named error (not finalized: run the repair command; truncated; foreign), the custom_data
entries of metadata.yaml, and the run_info record. rosbags only.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from rosbags.highlevel import AnyReader

from spacebot_ros.bag.coverage import MISSING_KEY
from spacebot_ros.bag.topics import RUN_INFO_KEY, TOPICS

REPAIR_COMMAND = "spacebot bag repair"


class BagContentError(LookupError):
    """The bag reads, but is not (or not entirely) a spacebot run; the message says why."""


class AnalysisError(Exception):
    """A bag that cannot be analysed: names the file and says what is wrong with it."""

    def __init__(self, path: str | Path, what: str) -> None:
        self.path = Path(path)
        self.what = what
        super().__init__(f"{self.path}: {what}")


def resolve_bag(path: str | Path) -> Path:
    """The rosbag2 directory for a path given on the command line, or AnalysisError.

    Accepts the run directory or the .mcap inside it. A directory holding an .mcap but no
    metadata.yaml is a recording that was never finalized (the recorder was killed): say so and
    name the repair command rather than letting the reader fail.
    """
    p = Path(path)
    if not p.exists():
        raise AnalysisError(p, "no such file or directory")
    if p.is_file():
        if p.suffix == ".mcap" and (p.parent / "metadata.yaml").is_file():
            return p.parent
        if p.suffix == ".mcap":
            raise AnalysisError(p.parent, _unfinalized(p.parent))
        raise AnalysisError(
            p,
            "not a rosbag2 run directory (expected a directory holding "
            "metadata.yaml and an .mcap file)",
        )
    if not (p / "metadata.yaml").is_file():
        if any(p.glob("*.mcap")):
            raise AnalysisError(p, _unfinalized(p))
        raise AnalysisError(p, "not a rosbag2 run directory: no metadata.yaml and no .mcap file")
    return p


def _unfinalized(d: Path) -> str:
    return (
        f"has an .mcap file but no metadata.yaml: the recording was not finalized (the "
        f"recorder was probably killed). Its written chunks may be recoverable: run "
        f"`{REPAIR_COMMAND} {d}`, then analyse the repaired bag"
    )


def _explain(err: BaseException, bag: Path | None = None) -> str:
    """A reader exception as one line, with what it most likely means."""
    text = " ".join(str(a) for a in err.args) if err.args else type(err).__name__
    text = text.strip().splitlines()[0].rstrip(":") if text.strip() else type(err).__name__
    low = text.lower()
    if "end magic" in low or "truncated" in low or isinstance(err, EOFError):
        return (
            f"the MCAP file is truncated or damaged ({text}); if the recording was cut "
            f"short, try `{REPAIR_COMMAND} {bag or 'DIR'}`"
        )
    if "yaml" in low or "metadata" in low:
        return f"metadata.yaml is unreadable or incomplete ({text})"
    if "no type definitions" in low:
        return "the bag stores no message definitions, so its messages cannot be decoded"
    return f"{text} [{type(err).__name__}]"


def _custom_json(reader: AnyReader, key: str) -> dict[str, Any] | None:
    """A JSON object stored in metadata.yaml's custom_data under ``key`` (None if absent)."""
    for sub in reader.readers:
        custom = (
            getattr(getattr(getattr(sub, "storage", None), "metadata", None), "custom", None) or {}
        )
        if key in custom:
            try:
                value = json.loads(custom[key])
            except ValueError:
                continue
            if isinstance(value, dict):
                return value
    return None


def _missing_steps(reader: AnyReader) -> dict[str, Any]:
    """metadata.yaml's ``spacebot.missing``: {"steps": N, "topics": {topic: missing}}."""
    return _custom_json(reader, MISSING_KEY) or {}


def read_run_info(reader: AnyReader) -> tuple[dict[str, Any] | None, str]:
    """The run's metadata: the full /spacebot/run_info JSON, else metadata.yaml's summary."""
    conns = [
        c
        for c in reader.connections
        if c.topic == TOPICS["run_info"].name and c.msgtype == TOPICS["run_info"].msgtype
    ]
    if not conns:
        conns = [
            c
            for c in reader.connections
            if c.topic.endswith("run_info") and c.msgtype == "std_msgs/msg/String"
        ]
    for conn, _, raw in reader.messages(connections=conns) if conns else ():
        try:
            info = json.loads(reader.deserialize(raw, conn.msgtype).data)
        except ValueError:
            continue
        if isinstance(info, dict):
            return info, "topic"
    info = _custom_json(reader, RUN_INFO_KEY)
    return (info, "metadata") if info is not None else (None, "none")
