"""The robot's markers put every part where the model's kinematics does (docs/visualization.md)."""

import math

import numpy as np
import pinocchio as pin
import pytest
from rosbags.highlevel import AnyReader

from spacebot_ros.bag import encode
from spacebot_ros.bag.topics import TOPICS
from spacebot_ros.dynamics.model import RobotModel
from spacebot_ros.sim.simulator import Simulator
from spacebot_ros.viz.geometry import Geometry, forward_kinematics, system_com
from spacebot_ros.viz.markers import (
    CUBE,
    CYLINDER,
    SPHERE,
    TEXT_VIEW_FACING,
    marker_count,
    robot_markers,
)

MARKER_TYPE = "visualization_msgs/msg/MarkerArray"


def _geometry(params, **plant):
    return Geometry.from_params(params.shared, {**params.values["plant"], **plant})


def _states(n, count=6, seed=4):
    rng = np.random.default_rng(seed)
    return [np.r_[rng.normal(0, 2, 2), rng.uniform(-math.pi, math.pi, 1 + n)]
            for _ in range(count)]


def _by_ns(markers):
    out = {}
    for m in markers:
        out.setdefault(m.ns, []).append(m)
    return out


def test_joints_tip_payload_and_com_are_where_pinocchio_puts_them(default_params):
    geom = _geometry(default_params, **{"payload.lateral_offset": 0.07})
    model = RobotModel(geom.robot, geom.payload)
    arm = RobotModel(geom.robot)
    for q in _states(geom.n):
        pin.framesForwardKinematics(model.model, model.data, q)
        pose = forward_kinematics(geom, q)
        for i in range(geom.n):
            want = model.data.oMi[model.model.getJointId(f"j{i + 1}")].translation[:2]
            np.testing.assert_allclose(pose.joints[i], want, atol=1e-9, rtol=0)
        np.testing.assert_allclose(pose.tip, model.frame_position(q, "tip"), atol=1e-9, rtol=0)
        np.testing.assert_allclose(pose.payload, model.frame_position(q, "payload_com"),
                                   atol=1e-9, rtol=0)
        np.testing.assert_allclose(system_com(geom, pose, True), model.com(q), atol=1e-9, rtol=0)
        np.testing.assert_allclose(system_com(geom, pose, False), arm.com(q), atol=1e-9, rtol=0)


def test_markers_of_a_known_state_sit_on_the_forward_kinematics(default_params):
    geom = _geometry(default_params)
    model = RobotModel(geom.robot, geom.payload)
    q = _states(geom.n, 1, seed=9)[0]
    raw = encode.marker_array(123_000_000, robot_markers(geom, q, 0.123, 0.02))
    msg = encode.TYPESTORE.deserialize_cdr(raw, MARKER_TYPE)
    assert len(msg.markers) == marker_count(geom) == 2 * geom.n + 4
    assert all(m.header.frame_id == "world" for m in msg.markers)
    assert all((m.header.stamp.sec, m.header.stamp.nanosec) == (0, 123_000_000)
               for m in msg.markers)
    ns = _by_ns(msg.markers)
    pin.framesForwardKinematics(model.model, model.data, q)
    joints = [model.data.oMi[model.model.getJointId(f"j{i + 1}")].translation[:2]
              for i in range(geom.n)]
    ends = [*joints[1:], model.frame_position(q, "tip")]
    for i, m in enumerate(ns["joints"]):
        assert m.type == SPHERE and m.id == i
        np.testing.assert_allclose([m.pose.position.x, m.pose.position.y], joints[i], atol=1e-9)
    for i, m in enumerate(ns["links"]):
        assert m.type == CYLINDER
        np.testing.assert_allclose([m.pose.position.x, m.pose.position.y],
                                   0.5 * (joints[i] + ends[i]), atol=1e-9)
        assert m.scale.z == pytest.approx(np.linalg.norm(ends[i] - joints[i]), abs=1e-9)
        # the cylinder's axis (its local z) points from joint i to joint i+1
        o = m.pose.orientation
        rot = pin.Quaternion(o.w, o.x, o.y, o.z).toRotationMatrix()
        axis = (ends[i] - joints[i]) / np.linalg.norm(ends[i] - joints[i])
        np.testing.assert_allclose(rot[:2, 2], axis, atol=1e-9)
    (base,) = ns["base"]
    assert base.type == CUBE
    np.testing.assert_allclose([base.pose.position.x, base.pose.position.y], q[:2], atol=1e-12)
    assert 2 * math.atan2(base.pose.orientation.z, base.pose.orientation.w) == \
        pytest.approx(math.remainder(q[2], 2 * math.pi), abs=1e-9)
    (payload,) = ns["payload"]
    np.testing.assert_allclose([payload.pose.position.x, payload.pose.position.y],
                               model.frame_position(q, "payload_com"), atol=1e-9)
    assert payload.color.a == 1.0  # attached: held from t = 0
    (com,) = ns["com"]
    np.testing.assert_allclose([com.pose.position.x, com.pose.position.y], model.com(q),
                               atol=1e-9)
    (text,) = ns["text"]
    assert text.type == TEXT_VIEW_FACING
    assert "t =     0.123 s" in text.text and "+1.14592 deg/s" in text.text


def test_capture_payload_is_free_then_held_and_none_draws_none(default_params):
    geom = _geometry(default_params, **{"payload.mode": "capture", "payload.capture_time": 1.0})
    q = _states(geom.n, 1)[0]
    before = _by_ns(encode.TYPESTORE.deserialize_cdr(
        encode.marker_array(0, robot_markers(geom, q, 0.5, 0.0)), MARKER_TYPE).markers)
    after = _by_ns(encode.TYPESTORE.deserialize_cdr(
        encode.marker_array(0, robot_markers(geom, q, 1.0, 0.0)), MARKER_TYPE).markers)
    assert before["payload"][0].color.a < 1.0 and after["payload"][0].color.a == 1.0
    arm = RobotModel(geom.robot)
    with_payload = RobotModel(geom.robot, geom.payload)
    for m, model in ((before["com"][0], arm), (after["com"][0], with_payload)):
        np.testing.assert_allclose([m.pose.position.x, m.pose.position.y], model.com(q),
                                   atol=1e-9)
    none = _geometry(default_params, **{"payload.mode": "none"})
    markers = robot_markers(none, q, 0.0, 0.0)
    assert len(markers) == marker_count(none) == 2 * none.n + 3
    assert "payload" not in {m["ns"] for m in markers}


def test_fast_marker_encoder_matches_rosbags_byte_for_byte(default_params):
    geom = _geometry(default_params, **{"payload.mode": "capture", "payload.capture_time": 0.5})
    fast = encode.MarkerArrayEncoder()
    for k, q in enumerate(_states(geom.n, 8)):
        t_ns = k * 123_456_789
        markers = robot_markers(geom, q, t_ns * 1e-9, (-1) ** k * 0.3 * k)
        assert fast(t_ns, markers) == bytes(encode.marker_array(t_ns, markers))
    assert len(fast._templates) == 2  # free, then held: one layout each


def test_simulator_bag_markers_draw_the_recorded_states(default_params, tmp_path):
    params = default_params.with_overrides({"/**": {"run.duration": 0.1},
                                            "viewer": {"rate": 100.0}})
    result = Simulator(params).run(tmp_path)
    geom = _geometry(params)
    model = RobotModel(geom.robot, geom.payload)
    poses, markers = {}, {}
    with AnyReader([result.bag]) as reader:
        conns = [c for c in reader.connections
                 if c.topic in (TOPICS["robot_markers"].name, TOPICS["base_pose"].name,
                                TOPICS["joint_states"].name)]
        for conn, t_ns, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.msgtype == MARKER_TYPE:
                markers[t_ns] = msg
            elif conn.topic == TOPICS["base_pose"].name:
                o = msg.pose.orientation
                poses.setdefault(t_ns, {})["base"] = [msg.pose.position.x, msg.pose.position.y,
                                                      2 * math.atan2(o.z, o.w)]
            else:
                poses.setdefault(t_ns, {})["theta"] = list(msg.position)
    assert sorted(markers) == [k * 10_000_000 for k in range(10)]  # every 10th 1 ms step
    for t_ns, msg in markers.items():
        assert len(msg.markers) == marker_count(geom)
        q = np.r_[poses[t_ns]["base"], poses[t_ns]["theta"]]
        pin.framesForwardKinematics(model.model, model.data, q)
        for i, m in enumerate(_by_ns(msg.markers)["joints"]):
            want = model.data.oMi[model.model.getJointId(f"j{i + 1}")].translation[:2]
            np.testing.assert_allclose([m.pose.position.x, m.pose.position.y], want, atol=1e-9)


def test_shipped_foxglove_layout_is_the_sdks_build_and_names_our_topics():
    import json

    from spacebot_ros.bag.topics import GRAPH_TOPICS
    from spacebot_ros.viz.foxglove_layout import ERROR_TOPIC, LAYOUT_FILE, build_layout

    text = LAYOUT_FILE.read_text(encoding="utf-8")
    assert text == build_layout(), "regenerate: python -m spacebot_ros.viz.foxglove_layout"
    layout = json.loads(text)
    names = {s.name for s in GRAPH_TOPICS.values()}

    def panels(node):
        if node.get("type") == "panel":
            yield node
        for item in node.get("items", []):
            yield from panels(item["content"])

    found = {p["panelType"]: p for p in panels(layout["content"])}
    assert set(found) == {"ThreeDee", "Plot"}
    assert set(found["ThreeDee"]["config"]["topics"]) == {GRAPH_TOPICS["robot_markers"].name}
    plotted = [s["value"].split(".")[0] for p in panels(layout["content"])
               if p["panelType"] == "Plot" for s in p["config"]["paths"]]
    assert GRAPH_TOPICS["base_twist"].name in plotted and ERROR_TOPIC in plotted
    assert set(plotted) <= names | {ERROR_TOPIC}
    script = layout["userScripts"]["tracking_error"]["sourceCode"]
    for key in ("joint_states", "reference"):
        assert f'"{GRAPH_TOPICS[key].name}"' in script
