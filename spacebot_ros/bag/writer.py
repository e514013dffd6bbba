"""A run directory ``<root>/<run-id>/`` in rosbag2 layout (metadata.yaml + MCAP), via rosbags.

Messages arrive already serialized (CDR bytes): the simulator encodes them with
``spacebot_ros.bag.encode``, the recorder node passes on what DDS delivered, unchanged.
"""

from __future__ import annotations

import datetime as _dt
import re
import struct
from importlib.metadata import version
from pathlib import Path

from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys.store import Typestore

from spacebot_ros.bag.topics import RUN_INFO_KEY, TopicSpec, bag_qos

_ROSBAGS_VERSION = version("rosbags")
# MCAP Message record: opcode, record length, channel id, sequence, log time, publish time.
_MSG_HEAD = struct.Struct("<BQHIQQ")


def new_run_dir(root: str | Path, name: str, kind: str) -> Path:
    """A fresh, not yet existing ``root/<UTC time>-<name>-<kind>[-N]``: never an old run's."""
    root = Path(root)
    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%d-%H%M%S")
    safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", f"{name}-{kind}")
    base = root / f"{stamp}-{safe}"
    path, n = base, 1
    while path.exists():
        n += 1
        path = Path(f"{base}-{n}")
    return path


class RunBag:
    """Open a new bag at ``path`` (which must not exist) and add CDR messages to it."""

    def __init__(self, path: str | Path, typestore: Typestore) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.typestore = typestore
        self.writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.connections: dict[str, object] = {}
        self.counts: dict[str, int] = {}
        self._storage = self.writer.storage
        self._fast = (_ROSBAGS_VERSION == "0.11.9" and type(self._storage).__name__ == "McapWriter"
                      and self.writer.compression_mode.name == "NONE")

    def add_topic(self, spec: TopicSpec, msgdef: str | None = None,
                  rihs01: str | None = None) -> None:
        """Register a topic; its schema comes from the typestore (or an explicit .msg text)."""
        self.connections[spec.name] = self.writer.add_connection(
            spec.name, spec.msgtype, typestore=self.typestore, msgdef=msgdef, rihs01=rihs01,
            offered_qos_profiles=[bag_qos(spec)])
        self.counts[spec.name] = 0

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        conn = self.connections[topic]
        if self._fast:
            self._fast_write(conn, t_ns, data)
        else:
            self.writer.write(conn, t_ns, data)
        self.counts[topic] += 1

    def _fast_write(self, conn, t_ns: int, data: bytes) -> None:
        """rosbags 0.11.9's McapWriter.write and Writer.write, without their per-call BytesIO
        building and the linear connection search: ~2 us instead of ~15 us per message, which
        is most of the simulator's cost at 1 kHz. The bytes written are the same
        (``test_fast_bag_write_is_byte_identical``); any other rosbags version takes the
        public path."""
        storage = self._storage
        if t_ns < storage.message_start_time:
            storage.message_start_time = t_ns
        if t_ns > storage.message_end_time:
            storage.message_end_time = t_ns
        storage.channel_stats[conn.id] += 1
        chunk = storage.chunk
        if t_ns < chunk.message_start_time:
            chunk.message_start_time = t_ns
        if t_ns > chunk.message_end_time:
            chunk.message_end_time = t_ns
        bio = chunk.bio
        chunk.msgs[conn.id].append((t_ns, bio.tell()))
        bio.write(_MSG_HEAD.pack(0x05, 22 + len(data), conn.id, 0, t_ns, t_ns))
        bio.write(data)
        writer = self.writer
        writer.counts[conn.id] += 1
        if t_ns < writer.min_timestamp:
            writer.min_timestamp = t_ns
        if t_ns > writer.max_timestamp:
            writer.max_timestamp = t_ns
        if bio.tell() > 2**20:
            storage.close_chunk()

    def set_run_info(self, json_text: str) -> None:
        """Run metadata (configuration, revision, seed, mode) for metadata.yaml's custom_data."""
        self.writer.set_custom_data(RUN_INFO_KEY, json_text)

    def set_custom(self, key: str, text: str) -> None:
        """Another custom_data entry of metadata.yaml (e.g. coverage.MISSING_KEY)."""
        self.writer.set_custom_data(key, text)

    def close(self) -> None:
        """Finish the MCAP summary and write metadata.yaml; safe to call twice."""
        if self.writer is not None:
            self.writer.close()
            self.writer = None

    def __enter__(self) -> RunBag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
