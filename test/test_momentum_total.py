"""Issue 12 item 10: the reported momentum is robot + object, conserved through a capture."""

import numpy as np
from rosbags.highlevel import AnyReader

from spacebot_ros.bag.topics import TOPICS
from spacebot_ros.dynamics.plant import Plant
from spacebot_ros.sim.simulator import Simulator

CAPTURE = {"payload.mode": "capture", "payload.capture_time": 0.3, "payload.velocity": [0.0, 0.0],
           "payload.spin": 0.25}


def test_plant_momentum_includes_the_free_object_and_is_conserved_through_the_capture(
        default_params):
    # Disturbance on: joint torques are internal, so P and L about the origin stay constant.
    plant = Plant(default_params.with_overrides({"plant": CAPTURE}).node("plant"))
    m0 = plant.momentum()
    robot0 = plant.robot_momentum()
    # The spinning object's I w is part of the total before the capture.
    assert abs(m0.angular_origin - robot0.angular_origin - 5.0 * 0.25) < 1e-12
    values = []
    for _ in range(600):
        plant.step(np.array([0.4, -0.3, 0.2, -0.1]))
        m = plant.momentum()
        values.append((m.linear[0], m.linear[1], m.angular_origin))
    assert plant.state.captured
    v = np.array(values)
    ref = np.array([m0.linear[0], m0.linear[1], m0.angular_origin])
    assert np.max(np.abs(v - ref) / np.abs(ref)) < 1e-9
    # The robot's own momentum jumps at the capture (the object's I w joins it): 2.4 %.
    assert abs(plant.robot_momentum().angular_origin - robot0.angular_origin) > 1.0


def test_simulator_bag_momentum_has_no_jump_at_the_capture(default_params, tmp_path):
    params = default_params.with_overrides({"/**": {"run.duration": 0.5,
                                                    "run.metrics_window": [0.3, 0.5]},
                                            "plant": CAPTURE})
    result = Simulator(params).run(tmp_path)
    with AnyReader([result.bag]) as reader:
        conn = [c for c in reader.connections if c.topic == TOPICS["momentum"].name]
        msgs = [reader.deserialize(raw, c.msgtype) for c, _, raw in
                reader.messages(connections=conn)]
    lo = np.array([[m.p_x, m.p_y, m.l_origin] for m in msgs])
    assert len(lo) == 500
    assert np.max(np.abs(lo - lo[0]) / np.abs(lo[0])) < 1e-9
    l_com = np.array([m.l_com for m in msgs])
    k = 300  # the capture step: its message is the state before the merge, the next after it
    assert abs(l_com[k + 1] - l_com[k]) < 1e-6 * abs(l_com[k])
    # The drift compares the end with the start total, the object where it was (at rest at the
    # grasp point of the capture): all three conserved, L about the CoM too.
    assert max(result.momentum_drift.values()) < 1e-9, result.momentum_drift


def test_a_moving_object_on_its_line_to_the_grasp_point_conserves_every_total(default_params):
    over = {**CAPTURE, "payload.velocity": [0.3, -0.6], "disturbance.enabled": False}
    plant = Plant(default_params.with_overrides({"plant": over}).node("plant"))
    robot = []
    for _ in range(500):
        robot.append((plant.t, plant.robot_momentum()))
        plant.step(np.array([0.4, -0.3, 0.2, -0.1]))
    end = plant.momentum()
    for t, r in robot[:300:25]:  # before the capture, with the object where its line puts it
        m = plant.total_momentum(r, plant.object_position(t))
        got = np.r_[m.linear, m.angular_cm, m.angular_origin]
        want = np.r_[end.linear, end.angular_cm, end.angular_origin]
        assert np.max(np.abs(got - want) / np.abs(want)) < 1e-9, (t, got, want)
