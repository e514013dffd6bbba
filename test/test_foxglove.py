"""The live Foxglove view: the SDK's WebSocket server, its subprotocol, channels and messages.

A plain ``websockets`` client speaks the protocol: text frames are JSON ops (serverInfo,
advertise, subscribe), a binary frame of opcode 1 is message data: uint32 subscription id,
uint64 log time, then the message's CDR bytes.
"""

import asyncio
import importlib
import json
import os
import signal
import socket
import struct
import subprocess
import sys
import time

import pytest

from spacebot_ros.bag import encode
from spacebot_ros.bag.topics import GRAPH_TOPICS

websockets = pytest.importorskip("websockets")

MARKER_TYPE = "visualization_msgs/msg/MarkerArray"
LIVE = ("robot_markers", "joint_states", "base_twist", "reference", "torque_cmd")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _connect(url: str, alive, deadline: float):
    """Connect once the server listens (it starts with the viewer node); None if it never
    did while ``alive()``."""
    while time.monotonic() < deadline and alive():
        try:
            return await websockets.connect(url, subprotocols=["foxglove.sdk.v1"], max_size=None)
        except OSError:
            await asyncio.sleep(0.1)
    return None


async def _session(url: str, alive, want: int, deadline: float) -> dict:
    ws = await _connect(url, alive, deadline)
    assert ws is not None, "the Foxglove server never accepted a connection"
    out: dict = {"subprotocol": ws.subprotocol, "ops": [], "data": []}
    channels: dict[str, dict] = {}
    async with ws:
        while len(out["data"]) < want and time.monotonic() < deadline:
            msg = await asyncio.wait_for(ws.recv(), timeout=max(deadline - time.monotonic(), 0.1))
            if isinstance(msg, str):
                op = json.loads(msg)
                out["ops"].append(op)
                if op["op"] == "advertise":
                    for ch in op["channels"]:
                        channels[ch["topic"]] = ch
                    markers = channels.get(GRAPH_TOPICS["robot_markers"].name)
                    if markers is not None and "subscribed" not in out:
                        out["subscribed"] = markers["id"]
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                            {"id": 7, "channelId": markers["id"]}]}))
            else:
                out["data"].append(bytes(msg))
    out["channels"] = channels
    # the older subprotocol is refused outright
    try:
        await websockets.connect(url, subprotocols=["foxglove.websocket.v1"])
        out["old"] = "accepted"
    except websockets.exceptions.InvalidStatus as exc:
        out["old"] = exc.response.status_code
    return out


def _check(out: dict, want: int) -> None:
    assert out["subprotocol"] == "foxglove.sdk.v1"
    assert out["ops"][0]["op"] == "serverInfo"
    topics = {GRAPH_TOPICS[k].name: GRAPH_TOPICS[k].msgtype for k in LIVE}
    assert {t: c["schemaName"] for t, c in out["channels"].items()} == topics
    assert all(c["encoding"] == "cdr" and c["schemaEncoding"] == "ros2msg"
               for c in out["channels"].values())
    assert len(out["data"]) >= want
    stamps = []
    for frame in out["data"]:
        opcode, sub, t_ns = struct.unpack_from("<BIQ", frame)
        assert (opcode, sub) == (1, 7)
        msg = encode.TYPESTORE.deserialize_cdr(frame[13:], MARKER_TYPE)
        assert len(msg.markers) == 12
        head = msg.markers[0].header
        assert head.frame_id == "world"
        assert head.stamp.sec * 1_000_000_000 + head.stamp.nanosec == t_ns
        stamps.append(t_ns)
    assert stamps == sorted(stamps) and len(set(stamps)) == len(stamps)
    assert out["old"] == 400


def test_live_server_streams_a_channel_only_after_subscribe():
    from spacebot_ros.nodes.foxglove_live import LiveServer

    topics = {k: (GRAPH_TOPICS[k].name, GRAPH_TOPICS[k].msgtype) for k in LIVE}
    server = LiveServer("127.0.0.1", 0, topics)
    markers = encode.marker_array(20_000_000, [])  # an empty array is a valid message too
    try:
        server.log("robot_markers", 0, markers)  # no client: nothing sent, no work queued
        assert server.sent["robot_markers"] == 0 and not server.any_wanted()

        async def client():
            ws = await websockets.connect(server.url, subprotocols=["foxglove.sdk.v1"])
            async with ws:
                channels = {}
                while "/spacebot/robot_markers" not in channels:
                    op = json.loads(await ws.recv())
                    channels.update({c["topic"]: c for c in op.get("channels", [])})
                await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                    {"id": 3, "channelId": channels["/spacebot/robot_markers"]["id"]}]}))
                while not server.wanted("robot_markers"):
                    await asyncio.sleep(0.01)
                server.log("robot_markers", 20_000_000, markers)
                return await ws.recv(), set(channels)

        frame, advertised = asyncio.run(asyncio.wait_for(client(), 60))
        assert advertised == {GRAPH_TOPICS[k].name for k in LIVE}
        assert struct.unpack_from("<BIQ", frame) == (1, 3, 20_000_000)
        assert frame[13:] == bytes(markers)
        assert server.sent["robot_markers"] == 1
    finally:
        server.stop()


def test_bringup_foxglove_serves_the_graphs_markers_live(tmp_path):
    try:
        importlib.import_module("rclpy.experimental")
        importlib.import_module("visualization_msgs.msg")
    except ImportError as exc:
        if os.environ.get("SPACEBOT_REQUIRE_MSGS"):
            pytest.fail(str(exc))
        pytest.skip(str(exc))
    sys.path.insert(0, os.path.dirname(__file__))
    from graph_helpers import CONFIG, graph_env

    port = _free_port()
    cmd = [sys.executable, "-m", "spacebot_ros.bringup", "-p", str(CONFIG), "--bag-root",
           str(tmp_path / "bags"), "--quiet", "--duration", "600", "--foxglove", str(port)]
    proc = subprocess.Popen(cmd, env=graph_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    try:
        out = asyncio.run(_session(f"ws://127.0.0.1:{port}", lambda: proc.poll() is None, 5,
                                   time.monotonic() + 240))
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
        log = proc.communicate(timeout=120)[0]
    _check(out, 5)
    assert proc.returncode in (0, 130), log


def test_foxglove_without_the_viewer_is_refused_before_anything_starts():
    for args, says in ((["--no-viewer", "--foxglove"], "served by the viewer node"),
                       (["--foxglove", "70000"], "not a TCP port")):
        out = subprocess.run([sys.executable, "-m", "spacebot_ros.bringup", *args],
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 2, out.stderr
        assert says in out.stderr and "allowed" in out.stderr and "nothing" not in out.stdout
