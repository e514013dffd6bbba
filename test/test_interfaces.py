"""spacebot_msgs (msg_defs/): generated types, live DDS transport, and rosbags compatibility.

Spec section 6: the internal states are .msg types, published live where the install can build
them and written to bags with the .msg text as schema. These tests check that the built types
keep every value through CDR, travel between two processes over real DDS, and that rosbags,
given only the .msg text, reads the very bytes rclpy and DDS produce (and the reverse).

Without a built spacebot_msgs the ROS-side tests skip, unless SPACEBOT_REQUIRE_MSGS is set.
"""

from __future__ import annotations

import array
import dataclasses
import importlib
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from spacebot_ros import msg_schemas

MSG_NAMES = ("IdentifierState", "ControllerTerms", "PsoState", "Momentum", "PayloadEstimate",
             "RecordBatch")
# The interface contract other modules code against (field names, in declaration order).
FIELDS = {
    "IdentifierState": [
        "header",
        "kind",
        "reading",
        "theta_hat",
        "rows",
        "cols",
        "eps1",
        "eps2",
        "trace_pn",
        "n_samples",
    ],
    "ControllerTerms": [
        "header",
        "e",
        "r",
        "tau_pd",
        "tau_a",
        "tau_r",
        "tau_cmd",
        "beta_norm",
        "saturated",
        "saturation_count",
    ],
    "PsoState": ["header", "best_fitness", "fitness_in_use", "adopted_count", "iteration"],
    "Momentum": ["header", "p_x", "p_y", "l_com", "l_origin", "com_x", "com_y", "t"],
    "PayloadEstimate": ["header", "mass", "first_moment", "inertia", "valid", "trace_pn",
                        "parameters", "com", "inertia_cm"],
    "RecordBatch": ["producer", "sequence", "topics", "keys", "stamps_ns", "ends", "data"],
}
U64_MAX = 2**64 - 1


def _import_msgs(package: str = "spacebot_msgs") -> ModuleType:
    """``package``.msg (ours: spacebot_msgs, tf2_msgs), or skip / fail (SPACEBOT_REQUIRE_MSGS)
    when it is not built."""
    try:
        importlib.import_module("rclpy.serialization")
        return importlib.import_module(f"{package}.msg")
    except ImportError as exc:
        why = f"{package} not importable in {sys.executable} ({exc}): run build_interfaces.sh"
        if os.environ.get("SPACEBOT_REQUIRE_MSGS"):
            pytest.fail(f"SPACEBOT_REQUIRE_MSGS is set but {why}")
        pytest.skip(why)


@pytest.fixture(scope="module")
def msgs() -> ModuleType:
    return _import_msgs()


@pytest.fixture(scope="module")
def typestore() -> Any:
    """A Jazzy rosbags typestore with our types registered from the .msg text alone."""
    store = get_typestore(Stores.ROS2_JAZZY)
    msg_schemas.register_types(store)
    return store


def _stamp(msg: Any, sec: int, nanosec: int, frame: str) -> Any:
    msg.header.stamp.sec = sec
    msg.header.stamp.nanosec = nanosec
    msg.header.frame_id = frame
    return msg


def _samples(m: ModuleType) -> dict[str, Any]:
    """One realistic message per type (4 joints), with values that expose lossy handling:
    non-round and extreme floats, -0.0, uint64 max, mixed bools, a negative stamp second."""
    e = [0.1, -2.5e-7, 1.0e300, -0.0]
    ident = m.IdentifierState(
        kind="sw_rls",
        reading="theta",
        theta_hat=[0.1 * k - 0.35 for k in range(12)],
        rows=4,
        cols=3,
        eps1=[1.25e-3],
        eps2=[-7.5e-4],
        trace_pn=4.8,
        n_samples=U64_MAX,
    )
    terms = m.ControllerTerms(
        e=e,
        r=[3.0, -1.0 / 3.0, 5e-324, 2.0],
        tau_pd=[-12.5, 0.0, 1.1, 9.9],
        tau_a=[0.3, 0.7, -0.2, 1e-9],
        tau_r=[-2.0, 2.0, 0.5, -0.5],
        tau_cmd=[150.0, -150.0, 42.0, -1.5],
        beta_norm=[0.0, 3.14159, 2.71828, 1e6],
        saturated=[True, False, False, True],
        saturation_count=123456789012,
    )
    pso = m.PsoState(
        best_fitness=[1e-6, 2.5e-3, 0.125, 7.0],
        fitness_in_use=[2e-6, 2.5e-3, 0.25, 8.0],
        adopted_count=[0, 1, 17, U64_MAX],
        iteration=400,
    )
    mom = m.Momentum(
        p_x=259.0, p_y=103.6, l_com=-12.34, l_origin=56.78, com_x=0.0123, com_y=-0.0456, t=5.001
    )
    est = m.PayloadEstimate(
        mass=19.999999999, first_moment=[24.99, -1e-300], inertia=36.25, valid=True, trace_pn=7e-5,
        parameters=[70.5, 7.05, -3.525, 21.15, 11.3, 0.3525, 12.5, -2.115, 1.0575, 4.0],
        com=[0.1, -0.05, 0.3], inertia_cm=[4.7, 0, 0, 0, 5.88, 0, 0, 0, 3.06],
    )
    return {
        "PayloadEstimate": _stamp(est, 10, 1000000, ""),
        "IdentifierState": _stamp(ident, 12, 345000000, "spacebot"),
        "ControllerTerms": _stamp(terms, -1, 999999999, "j1..j4"),
        "PsoState": _stamp(pso, 40, 0, ""),
        "Momentum": _stamp(mom, 5, 1000000, "world"),
    }


def _plain(obj: Any) -> Any:
    """Nested plain-Python form of an rclpy or rosbags message, for exact comparison."""
    if hasattr(obj, "get_fields_and_field_types"):
        return {k: _plain(getattr(obj, k)) for k in obj.get_fields_and_field_types()}
    if dataclasses.is_dataclass(obj):
        return {k: _plain(getattr(obj, k)) for k in _field_names(obj)}
    if isinstance(obj, (np.ndarray, array.array)):
        return obj.tolist()
    if isinstance(obj, (list, tuple)):
        return [_plain(x) for x in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _field_names(cls: Any) -> list[str]:
    """Declared fields of a rosbags message class (without its __msgtype__ marker)."""
    return [f.name for f in dataclasses.fields(cls) if not f.name.startswith("__")]


def _assert_same(a: Any, b: Any) -> None:
    """Exact equality, including the sign of zero: CDR must be bit-exact."""
    pa, pb = _plain(a), _plain(b)
    assert pa == pb
    assert repr(pa) == repr(pb)  # -0.0 == 0.0, but their reprs differ


# ---------------------------------------------------------------- (a) rclpy types, CDR round trip


def test_all_four_types_import_and_round_trip_through_rclpy_cdr_bit_exactly(msgs: ModuleType):
    from rclpy.serialization import deserialize_message, serialize_message

    for name, msg in _samples(msgs).items():
        assert list(msg.get_fields_and_field_types()) == FIELDS[name], name
        data = serialize_message(msg)
        back = deserialize_message(data, getattr(msgs, name))
        _assert_same(back, msg)
        assert back == msg, name


def test_installed_definitions_are_the_source_definitions(msgs: ModuleType):
    """A stale build (msg_defs edited, not rebuilt) would publish a schema the bags don't match."""
    installed = msg_schemas.msg_dir()
    assert installed != msg_schemas.SOURCE_MSG_DIR, "spacebot_msgs imports but share/ has no .msg"
    for name in MSG_NAMES:
        src = (msg_schemas.SOURCE_MSG_DIR / f"{name}.msg").read_text(encoding="utf-8")
        assert (installed / f"{name}.msg").read_text(encoding="utf-8") == src, name


# ------------------------------------------------------------- (b) two processes over real DDS

PUBLISHER = textwrap.dedent(
    """
    import sys, time
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from spacebot_msgs.msg import Momentum

    topic, deadline = sys.argv[1], time.monotonic() + float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("spacebot_test_publisher")
    pub = node.create_publisher(Momentum, topic, 10)
    msg = Momentum(p_x=259.0, p_y=-103.625, l_com=1e-12, l_origin=-7.0, com_x=0.5, com_y=-0.25)
    msg.header.frame_id = f"pid-{__import__('os').getpid()}"
    k = 0
    try:
        while rclpy.ok() and time.monotonic() < deadline:
            msg.t = 0.001 * k
            msg.header.stamp.nanosec = k
            pub.publish(msg)
            k += 1
            time.sleep(0.02)
    except (ExternalShutdownException, KeyboardInterrupt):
        pass
    except Exception:  # SIGTERM shuts the context down mid-publish: that is a normal stop
        if rclpy.ok():
            raise
    """
)


@pytest.fixture
def ros_localhost_env(monkeypatch: pytest.MonkeyPatch) -> dict[str, str]:
    """Localhost-only discovery on a domain chosen per test run, so parallel runs don't mix."""
    monkeypatch.setenv("ROS_DOMAIN_ID", str(100 + os.getpid() % 101))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.delenv("ROS_LOCALHOST_ONLY", raising=False)
    monkeypatch.delenv("ROS_STATIC_PEERS", raising=False)
    return dict(os.environ)


def test_momentum_published_by_another_process_arrives_over_dds_with_its_values(
    msgs: ModuleType, typestore: Any, ros_localhost_env: dict[str, str], tmp_path: Path
):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.serialization import deserialize_message

    topic = f"/spacebot_test/momentum_{os.getpid()}"
    log = tmp_path / "publisher.log"
    with log.open("w") as out:
        proc = subprocess.Popen(
            [sys.executable, "-c", PUBLISHER, topic, "30"],
            env=ros_localhost_env,
            stdout=out,
            stderr=subprocess.STDOUT,
        )
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    received: list[bytes] = []
    try:
        node = rclpy.create_node("spacebot_test_subscriber", context=ctx)
        node.create_subscription(msgs.Momentum, topic, received.append, 10, raw=True)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        deadline = time.monotonic() + 20.0
        while len(received) < 3 and time.monotonic() < deadline and proc.poll() is None:
            executor.spin_once(timeout_sec=0.1)
        executor.shutdown()
        node.destroy_node()
    finally:
        ctx.try_shutdown()
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)
    assert len(received) >= 3, f"nothing received in 20 s; publisher said:\n{log.read_text()}"

    raw = received[-1]
    msg = deserialize_message(raw, msgs.Momentum)
    assert msg.header.frame_id == f"pid-{proc.pid}" != f"pid-{os.getpid()}"
    expected = (259.0, -103.625, 1e-12, -7.0, 0.5, -0.25)
    got = (msg.p_x, msg.p_y, msg.l_com, msg.l_origin, msg.com_x, msg.com_y)
    assert got == expected
    assert msg.t == pytest.approx(0.001 * msg.header.stamp.nanosec, abs=1e-15)
    # The bytes the recorder would store read back identically with rosbags (docs/analysis.md).
    _assert_same(typestore.deserialize_cdr(raw, "spacebot_msgs/msg/Momentum"), msg)


# ------------------------------------------------------------------ (c) rosbags from .msg text


def test_msg_text_registers_in_rosbags_with_the_declared_fields(typestore: Any):
    """Needs no ROS: only the .msg text that msg_schemas finds."""
    defs = msg_schemas.msg_definitions()
    assert sorted(defs) == sorted(f"spacebot_msgs/msg/{n}" for n in MSG_NAMES)
    fresh = get_typestore(Stores.ROS2_JAZZY)
    for name, text in defs.items():
        types = get_types_from_msg(text, name)
        assert name in types
        fresh.register(types)
    for short, want in FIELDS.items():
        assert _field_names(fresh.types[f"spacebot_msgs/msg/{short}"]) == want, short
        assert _field_names(typestore.types[f"spacebot_msgs/msg/{short}"]) == want, short


def test_rclpy_cdr_bytes_read_identically_in_rosbags_and_back(msgs: ModuleType, typestore: Any):
    """rclpy -> rosbags -> rclpy keeps every value: bags written either way read either way."""
    from rclpy.serialization import deserialize_message, serialize_message

    for name, msg in _samples(msgs).items():
        typename = f"spacebot_msgs/msg/{name}"
        from_rclpy = typestore.deserialize_cdr(serialize_message(msg), typename)
        _assert_same(from_rclpy, msg)
        again = deserialize_message(bytes(typestore.serialize_cdr(from_rclpy, typename)), type(msg))
        _assert_same(again, msg)


def test_msg_definitions_fall_back_to_the_source_tree(monkeypatch: pytest.MonkeyPatch):
    """Where nothing is installed the bag writer still gets our schemas (from msg_defs/msg)."""
    monkeypatch.setenv("AMENT_PREFIX_PATH", "/nonexistent-prefix")
    monkeypatch.setattr(msg_schemas.sys, "prefix", "/nonexistent-prefix")
    assert msg_schemas.msg_dir() == msg_schemas.SOURCE_MSG_DIR
    defs = msg_schemas.msg_definitions()
    assert len(defs) == len(MSG_NAMES)
    assert "float64 l_origin" in defs["spacebot_msgs/msg/Momentum"]


def test_a_record_batch_gives_back_every_part_byte_for_byte(msgs: ModuleType):
    """nodes/batch.py: parts in, the same parts (topic, stamp, bytes) out, through rclpy's
    serialization, as the recorder takes them."""
    import array

    from rclpy.serialization import deserialize_message, serialize_message

    from spacebot_ros.nodes.batch import unbatch

    parts = [("/a", 5, b"\x00\x01\x00\x00abc"), ("/b", 5, b""), ("/a", 6, bytes(range(256)))]
    msg = msgs.RecordBatch(producer="plant", sequence=3, topics=["/a", "/b"])
    msg.keys = array.array("B", [0, 1, 0])
    msg.stamps_ns = array.array("q", [t for _, t, _ in parts])
    msg.ends = array.array("I", [7, 7, 263])
    msg.data = array.array("B", b"".join(p for _, _, p in parts))
    back = deserialize_message(serialize_message(msg), msgs.RecordBatch)
    assert list(unbatch(back)) == parts and back.sequence == 3


def test_recorder_only_messages_encode_to_what_rosbags_reads_back(typestore: Any):
    """bag.encode's ControllerTerms, IdentifierState, PsoState, PayloadEstimate: exact CDR
    (rclpy's serialize_message pads past the end, which rosbags refuses)."""
    import numpy as np

    from spacebot_ros.bag import encode

    terms = typestore.deserialize_cdr(encode.controller_terms(
        7_000_000, {"e": [1.0, -2.0], "tau_a": [0.5, 0.25]}, np.array([3.0, 4.0]),
        np.array([True, False]), 9), "spacebot_msgs/msg/ControllerTerms")
    assert terms.e.tolist() == [1.0, -2.0] and terms.r.size == 0
    assert terms.tau_cmd.tolist() == [3.0, 4.0] and terms.saturated.tolist() == [True, False]
    assert (terms.header.stamp.nanosec, terms.saturation_count) == (7_000_000, 9)
    ident = typestore.deserialize_cdr(encode.identifier_state(
        1, {"kind": "sw_rls", "reading": "payload", "theta_hat": [[1.0, 2.0], [3.0, 4.0]],
            "eps1": [0.5], "trace_pn": 2.0, "n_samples": 12}),
        "spacebot_msgs/msg/IdentifierState")
    assert (ident.kind, ident.rows, ident.cols, ident.n_samples) == ("sw_rls", 2, 2, 12)
    assert ident.theta_hat.tolist() == [1.0, 2.0, 3.0, 4.0] and ident.eps2.size == 0
    diag = {"kind": "sw_rls", "reading": "payload", "theta_hat": np.ones((7, 1)),
            "eps1": [0.5, 0.25, -1.0], "eps2": [2.0, 3.0, 4.0], "trace_pn": 2.0, "n_samples": 9}
    fast = encode.IdentifierStates()  # the planner node's: template patching, same bytes
    assert fast(11, diag) == encode.identifier_state(11, diag)
    assert fast(12, {**diag, "trace_pn": 3.0}) == encode.identifier_state(12, {**diag,
                                                                                  "trace_pn": 3.0})
    pso = typestore.deserialize_cdr(encode.pso_state(
        2, {"best_fitness": [0.1], "adopted_count": [U64_MAX], "iteration": 4}),
        "spacebot_msgs/msg/PsoState")
    assert pso.adopted_count.tolist() == [U64_MAX] and pso.iteration == 4
    est = typestore.deserialize_cdr(encode.payload_estimate(3, None),
                                    "spacebot_msgs/msg/PayloadEstimate")
    assert not est.valid and est.mass == 0.0 and est.parameters.size == 0
    # a URDF robot's estimate: all ten parameters, and the CoM and I_cm they give
    from spacebot_ros.dynamics.spatial_map import pi_from_body

    com, i_cm = np.array([0.1, -0.05, 0.3]), np.array([[4.7, 0.1, 0.0], [0.1, 5.88, -0.2],
                                                      [0.0, -0.2, 3.06]])
    from spacebot_ros.planning.spatial_arns import SpatialArnsPlanner

    pi = pi_from_body(70.5, com, i_cm)
    full = {"mass": pi[0], "first_moment": pi[1:3], "inertia": pi[9], "valid": True,
            "trace_pn": 1.0, "pi10": pi}
    est = typestore.deserialize_cdr(encode.payload_estimate(
        4, {**full, **SpatialArnsPlanner.payload_body(full)}),
        "spacebot_msgs/msg/PayloadEstimate")
    assert est.parameters.tolist() == pi.tolist() and est.inertia == pi[9]
    assert np.allclose(est.com, com, atol=1e-14)
    assert np.allclose(est.inertia_cm.reshape(3, 3), i_cm, atol=1e-12)
    bad = {**full, "mass": -1.0, "valid": False, "pi10": np.r_[-1.0, pi[1:]]}
    unphysical = typestore.deserialize_cdr(encode.payload_estimate(
        5, {**bad, **SpatialArnsPlanner.payload_body(bad)}), "spacebot_msgs/msg/PayloadEstimate")
    assert unphysical.parameters.size == 10 and unphysical.com.size == 0


# ------------------------------------------------ tf2_msgs (msg_defs_tf2/): TFMessage for /tf

TF2_SOURCE = Path(__file__).resolve().parents[1] / "msg_defs_tf2" / "msg" / "TFMessage.msg"


def test_tf2_msgs_tfmessage_is_the_type_rviz_and_foxglove_subscribe_to(
        ros_localhost_env: dict[str, str]):
    """The built tf2_msgs/msg/TFMessage: a publisher of it advertises that type name, its
    installed definition is the source's and its type hash upstream's (rosbags' store), so
    tf clients match it; rclpy reads bag.encode.tf_message's bytes as the same message."""
    import json

    tf2 = _import_msgs("tf2_msgs")
    import rclpy
    from rclpy.serialization import deserialize_message, serialize_message

    from spacebot_ros.bag import encode

    share = Path(sys.prefix) / "share" / "tf2_msgs" / "msg"
    assert (share / "TFMessage.msg").read_text(encoding="utf-8") == TF2_SOURCE.read_text(
        encoding="utf-8")
    hashes = json.loads((share / "TFMessage.json").read_text(encoding="utf-8"))["type_hashes"]
    store = get_typestore(Stores.ROS2_JAZZY)
    assert hashes[0] == {"type_name": "tf2_msgs/msg/TFMessage",
                         "hash_string": store.hash_rihs01("tf2_msgs/msg/TFMessage")}
    assert list(tf2.TFMessage.get_fields_and_field_types()) == ["transforms"]

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("spacebot_tf2_type_check", context=context)
        node.create_publisher(tf2.TFMessage, "/spacebot_test/tf", 1)
        types = dict(node.get_publisher_names_and_types_by_node(node.get_name(), "/"))
        assert types["/spacebot_test/tf"] == ["tf2_msgs/msg/TFMessage"]
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)

    from geometry_msgs.msg import TransformStamped

    transforms = [("world", "base", (1.0, -2.0, 0.5), (0.0, 0.0, 0.6, 0.8)),
                  ("base", "link1", (0.0, 0.0, 1.25), (0.1, 0.2, 0.3, 0.927361849549570))]
    msg = tf2.TFMessage()
    for parent, child, (x, y, z), (qx, qy, qz, qw) in transforms:
        t = TransformStamped()
        t.header.stamp.sec, t.header.stamp.nanosec = 3, 250_000_000
        t.header.frame_id, t.child_frame_id = parent, child
        tr, rot = t.transform.translation, t.transform.rotation
        tr.x, tr.y, tr.z, rot.x, rot.y, rot.z, rot.w = x, y, z, qx, qy, qz, qw
        msg.transforms.append(t)
    # the viewer's bytes (bag.encode) are what rclpy reads as this message, and rclpy's bytes
    # are what rosbags reads as ours (rclpy's alignment padding is not zeroed: not compared)
    ours = encode.tf_message(3_250_000_000, transforms)
    assert deserialize_message(ours, tf2.TFMessage) == msg
    assert _plain(store.deserialize_cdr(serialize_message(msg), "tf2_msgs/msg/TFMessage")) == \
        _plain(store.deserialize_cdr(ours, "tf2_msgs/msg/TFMessage"))
