"""The in-process simulator writes a rosbag2/MCAP run that reads back with rosbags."""

import json

import numpy as np
from rosbags.highlevel import AnyReader

from spacebot_ros.bag import encode
from spacebot_ros.bag.topics import RUN_INFO_KEY, TOPICS
from spacebot_ros.sim.simulator import Simulator


def test_template_encoders_match_rosbags_byte_for_byte():
    names = ["j1", "j2", "j3", "j4"]
    fast = encode.StepEncoders(names)
    rng = np.random.default_rng(3)
    for k in (0, 1, 999, 123_456_789_012):
        p, v, e = rng.normal(size=(3, 4))
        assert fast.joint_state(k, p, v, e) == encode.joint_state(k, names, p, v, e)
        assert fast.reference(k, p, v, e) == encode.reference(k, names, p, v, e)
        tw = rng.normal(size=3)
        assert fast.base_twist(k, tw) == encode.base_twist(k, tw)
        pose = rng.normal(size=3)
        assert fast.base_pose(k, pose) == encode.base_pose(k, pose)
        assert fast.torque(e) == encode.float64_array(e)


def test_simulator_bag_has_every_topic_with_one_message_per_step(default_params, tmp_path):
    params = default_params.with_overrides({"/**": {"run.duration": 0.25}})
    result = Simulator(params).run(tmp_path)
    steps = 250
    assert result.steps == steps
    assert (result.bag / "metadata.yaml").is_file()
    assert len(list(result.bag.glob("*.mcap"))) == 1
    with AnyReader([result.bag]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
        types = {c.topic: c.msgtype for c in reader.connections}
        markers = 13  # steps 0, 20, ..., 240 at viewer.rate 50 Hz (test_viz checks the content)
        for key, spec in TOPICS.items():
            assert types[spec.name] == spec.msgtype
            want = markers if key == "robot_markers" else steps if spec.per_step else 1
            assert counts[spec.name] == want, spec.name
        joints = [c for c in reader.connections if c.topic == TOPICS["joint_states"].name]
        stamps, first = [], None
        for conn, t_ns, raw in reader.messages(connections=joints):
            msg = reader.deserialize(raw, conn.msgtype)
            stamps.append(t_ns)
            assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == t_ns
            if first is None:
                first = msg
    assert stamps == [k * 1_000_000 for k in range(steps)]
    assert list(first.name) == ["j1", "j2", "j3", "j4"]
    assert np.allclose(first.position, params.shared["initial.theta"])


def test_bag_records_the_run_configuration(default_params, tmp_path):
    params = default_params.with_overrides({"/**": {"run.duration": 0.01}})
    result = Simulator(params).run(tmp_path)
    with AnyReader([result.bag]) as reader:
        conn = [c for c in reader.connections if c.topic == TOPICS["run_info"].name]
        (_, _, raw), = list(reader.messages(connections=conn))
        info = json.loads(reader.deserialize(raw, conn[0].msgtype).data)
    assert info["kind"] == "sim" and info["seeds"]["disturbance"] == 1
    assert info["parameters"]["plant"]["payload.mass"] == 20.0
    assert any("default.yaml" in name for name in info["parameter_files"])
    import yaml

    meta = yaml.safe_load((result.bag / "metadata.yaml").read_text())
    summary = json.loads(meta["rosbag2_bagfile_information"]["custom_data"][RUN_INFO_KEY])
    assert summary["kind"] == "sim" and summary["seeds"] == info["seeds"]
    assert set(summary["parameter_files_sha256"]) == set(info["parameter_files"])


def test_runs_never_overwrite_each_other(default_params, tmp_path):
    params = default_params.with_overrides({"/**": {"run.duration": 0.01}})
    a = Simulator(params).run(tmp_path).bag
    b = Simulator(params).run(tmp_path).bag
    assert a != b and a.exists() and b.exists()


def test_simulator_metrics_match_the_recorded_signals(default_params, tmp_path):
    params = default_params.with_overrides({"/**": {"run.duration": 0.5,
                                                    "run.metrics_window": [0.1, 0.4]}})
    result = Simulator(params).run(tmp_path)
    omega = []
    with AnyReader([result.bag]) as reader:
        conn = [c for c in reader.connections if c.topic == TOPICS["base_twist"].name]
        for c, t_ns, raw in reader.messages(connections=conn):
            if 0.1 - 1e-12 <= t_ns * 1e-9 <= 0.4 + 1e-12:
                omega.append(reader.deserialize(raw, c.msgtype).twist.angular.z)
    rms = np.degrees(np.sqrt(np.mean(np.square(omega))))
    assert abs(result.metrics["omega0_deg_s"]["rms"][0] - rms) < 1e-9


def test_fast_bag_write_is_byte_identical_to_rosbags(tmp_path):
    from spacebot_ros.bag.topics import TopicSpec
    from spacebot_ros.bag.writer import RunBag

    specs = [TopicSpec("/a", "std_msgs/msg/String"), TopicSpec("/b", "std_msgs/msg/String")]
    files = []
    for fast in (True, False):
        bag = RunBag(tmp_path / f"fast{int(fast)}" / "bag", encode.TYPESTORE)
        assert bag._fast  # the pinned rosbags takes the fast path
        bag._fast = fast
        for spec in specs:
            bag.add_topic(spec)
        for k in range(3000):  # > 1 MiB: several chunks
            bag.write(specs[k % 2].name, k * 1000, encode.string("x" * (k % 700)))
        bag.close()
        files.append((tmp_path / f"fast{int(fast)}" / "bag" / "bag.mcap").read_bytes())
    assert files[0] == files[1]


def test_simulator_bag_momentum_is_the_plants_at_each_step(default_params, tmp_path):
    params = default_params.with_overrides({"/**": {"run.duration": 0.05,
                                                    "run.coupling": "continuous"},
                                            "controller": {"scheme": "s3_robust_elm"}})
    sim = Simulator(params)
    m0 = sim.plant.momentum()
    result = sim.run(tmp_path)
    with AnyReader([result.bag]) as reader:
        conn = [c for c in reader.connections if c.topic == TOPICS["momentum"].name]
        msgs = [(t, reader.deserialize(raw, c.msgtype)) for c, t, raw in
                reader.messages(connections=conn)]
    assert len(msgs) == 50
    first = msgs[0][1]
    assert (first.p_x, first.p_y, first.l_origin) == (m0.linear[0], m0.linear[1],
                                                      m0.angular_origin)
    assert msgs[-1][1].t == 0.049
