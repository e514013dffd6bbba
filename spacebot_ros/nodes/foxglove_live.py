"""The live view: the graph's topics served over the Foxglove SDK's WebSocket server.

``bringup --foxglove [PORT]`` has the viewer node start it (docs/visualization.md). Each topic
becomes one channel with ``cdr`` message encoding and its ``ros2msg`` schema (the definition
text rosbags writes into our bags), so the Foxglove app decodes the very bytes DDS delivered:
nothing is converted. The server (Rust, its own threads) speaks the subprotocol
``foxglove.sdk.v1`` and streams a channel only to clients that subscribed to it; with no
subscriber ``Channel.has_sinks()`` is false and ``log`` is never called, so an idle server costs
the viewer nothing per message and the loop nothing at all.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from spacebot_ros.bag import encode

SUBPROTOCOL = "foxglove.sdk.v1"


class LiveServer:
    """A Foxglove WebSocket server with one CDR channel per topic (``topics``: key -> (name,
    msgtype)). Bound to ``host`` (127.0.0.1 unless told otherwise); port 0 takes a free one."""

    def __init__(self, host: str, port: int, topics: Mapping[str, tuple[str, str]],
                 name: str = "spacebot") -> None:
        import foxglove

        self.context = foxglove.Context()
        self.channels: dict[str, Any] = {}
        for key, (topic, msgtype) in topics.items():
            msgdef, _ = encode.TYPESTORE.generate_msgdef(msgtype, ros_version=2)
            schema = foxglove.Schema(name=msgtype, encoding="ros2msg", data=msgdef.encode())
            self.channels[key] = foxglove.Channel(topic, schema=schema, message_encoding="cdr",
                                                  context=self.context)
        self.server = foxglove.start_server(name=name, host=host, port=port,
                                            context=self.context)
        self.host = host
        self.sent = dict.fromkeys(self.channels, 0)

    @property
    def port(self) -> int:
        return int(self.server.port)

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    def wanted(self, key: str) -> bool:
        """Some client is subscribed to this channel (else logging would be wasted work)."""
        ch = self.channels.get(key)
        return ch is not None and ch.has_sinks()

    def any_wanted(self) -> bool:
        return any(ch.has_sinks() for ch in self.channels.values())

    def log(self, key: str, t_ns: int, raw: bytes) -> None:
        """Send one message (CDR bytes) stamped with its step time, if anyone listens."""
        ch = self.channels[key]
        if ch.has_sinks():
            ch.log(bytes(raw), log_time=int(t_ns))
            self.sent[key] += 1

    def stop(self) -> None:
        self.server.stop()
