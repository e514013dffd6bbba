"""Recover a run directory whose writer died (SIGKILL, power loss): ``spacebot bag repair DIR``.

A rosbag2 writer finishes an MCAP file (summary, footer) and writes ``metadata.yaml`` only when
it closes; killed hard it leaves an MCAP with its complete chunks on disk and no metadata. The
chunks hold the schemas, channels and messages, so everything in them can be read back in
order and written again into a complete bag. The damaged file is kept under ``damaged/`` in
the run directory: a repair never deletes data.
"""

from __future__ import annotations

import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from spacebot_ros.bag.topics import RUN_INFO_KEY


class RepairError(RuntimeError):
    """The directory cannot be repaired; the message says why and what was kept."""


class RepairInputError(RepairError):
    """The path given is not a run directory repair can work on (bad input: exit 2)."""


@dataclass
class RepairReport:
    path: Path
    needed: bool
    messages: int = 0
    per_topic: dict[str, int] = field(default_factory=dict)
    stopped_because: str = ""
    damaged_copy: Path | None = None

    def describe(self) -> str:
        if not self.needed:
            return f"{self.path}: metadata.yaml present and readable; nothing to repair"
        topics = ", ".join(f"{t} {n}" for t, n in sorted(self.per_topic.items()))
        return (f"{self.path}: recovered {self.messages} messages ({topics}); "
                f"read stopped at: {self.stopped_because}; damaged file kept at "
                f"{self.damaged_copy}")


def _is_readable(run_dir: Path) -> bool:
    from rosbags.highlevel import AnyReader

    try:
        with AnyReader([run_dir]):
            return True
    except Exception:  # noqa: BLE001 - any failure means "needs repair"
        return False


def _rihs01(msgtype: str, msgdef: str) -> str:
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(msgdef, msgtype))
    return store.hash_rihs01(msgtype)


def _qos(metadata: dict[str, str]):
    text = metadata.get("offered_qos_profiles", "")
    try:
        return parse_qos(text) if text else []
    except Exception:  # noqa: BLE001 - QoS is descriptive; an unreadable one is dropped
        return []


def repair(run_dir: str | Path, force: bool = False) -> RepairReport:
    """Rebuild ``run_dir``'s MCAP summary and metadata.yaml from the records on disk."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RepairInputError(f"{run_dir}: not a directory")
    mcaps = sorted(run_dir.glob("*.mcap"))
    if not mcaps:
        raise RepairInputError(f"{run_dir}: no .mcap file to repair")
    if len(mcaps) > 1:
        raise RepairInputError(f"{run_dir}: {len(mcaps)} .mcap files; repair handles one per run")
    if (run_dir / "metadata.yaml").exists() and _is_readable(run_dir) and not force:
        return RepairReport(run_dir, needed=False)
    source = mcaps[0]
    report = RepairReport(run_dir, needed=True)
    with tempfile.TemporaryDirectory(dir=run_dir.parent, prefix=f".{run_dir.name}.repair-") as tmp:
        out_dir = Path(tmp) / run_dir.name
        writer = Writer(out_dir, version=9, storage_plugin=StoragePlugin.MCAP)
        writer.open()
        schemas: dict[int, Schema] = {}
        conns: dict[int, object] = {}
        topics: dict[int, str] = {}
        run_info: str | None = None
        try:
            with source.open("rb") as stream:
                reader = StreamReader(stream, skip_magic=False, record_size_limit=2**31)
                for record in reader.records:
                    if isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel) and record.id not in conns:
                        schema = schemas[record.schema_id]
                        msgdef = schema.data.decode()
                        conns[record.id] = writer.add_connection(
                            record.topic, schema.name, msgdef=msgdef,
                            rihs01=_rihs01(schema.name, msgdef),
                            serialization_format=record.message_encoding,
                            offered_qos_profiles=_qos(record.metadata))
                        topics[record.id] = record.topic
                    elif isinstance(record, Message) and record.channel_id in conns:
                        writer.write(conns[record.channel_id], record.log_time, record.data)
                        topic = topics[record.channel_id]
                        report.per_topic[topic] = report.per_topic.get(topic, 0) + 1
                        report.messages += 1
                        if topic.endswith("/run_info") and run_info is None:
                            run_info = _run_info_text(record.data)
                report.stopped_because = "end of file (complete)"
        except (McapError, EOFError, ValueError, KeyError, OSError) as exc:
            report.stopped_because = f"{type(exc).__name__}: {exc}" if str(exc) else (
                f"{type(exc).__name__} (truncated file)")
        if run_info is not None:
            writer.set_custom_data(RUN_INFO_KEY, run_info)
        writer.set_custom_data("spacebot.repaired", f"{report.messages} messages from "
                                                    f"{source.name}")
        writer.close()
        damaged = run_dir / "damaged"
        damaged.mkdir(exist_ok=True)
        kept = damaged / source.name
        n = 1
        while kept.exists():
            n += 1
            kept = damaged / f"{source.stem}-{n}.mcap"
        shutil.move(str(source), kept)
        old_meta = run_dir / "metadata.yaml"
        if old_meta.exists():
            shutil.move(str(old_meta), damaged / "metadata.yaml")
        for item in out_dir.iterdir():
            shutil.move(str(item), run_dir / item.name)
        report.damaged_copy = kept
    return report


def _run_info_text(cdr: bytes) -> str | None:
    """The compact summary of a /spacebot/run_info message, for custom_data."""
    from spacebot_ros.bag.encode import TYPESTORE
    from spacebot_ros.runinfo import run_summary_json

    try:
        text = TYPESTORE.deserialize_cdr(cdr, "std_msgs/msg/String").data
        return run_summary_json(text)
    except Exception:  # noqa: BLE001 - metadata is a courtesy; the messages are what matter
        return None
