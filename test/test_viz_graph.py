"""The viewer node in a real graph: markers in the bag, and never a step of the loop changed."""

import importlib
import os
import sys

import pytest
from graph_helpers import CONFIG, bag_counts, bag_raw, graph_env, run_bringup

from spacebot_ros.bag import encode
from spacebot_ros.bag.topics import GRAPH_TOPICS

DURATION = 0.5
STEPS = 500
DT_NS = 1_000_000
EVERY = 20  # viewer.rate 50 Hz at run.dt 1 ms
MARKERS = GRAPH_TOPICS["robot_markers"].name
# Everything the loop produces; run_info (creation time) and /diagnostics (wall-clock figures)
# differ between any two runs.
LOOP_TOPICS = ("joint_states", "base_twist", "base_pose", "reference", "torque_cmd", "momentum",
               "controller_terms", "clock")


@pytest.fixture(scope="module")
def env():
    try:
        importlib.import_module("rclpy.experimental")
        importlib.import_module("visualization_msgs.msg")
    except ImportError as exc:
        why = f"rclpy / visualization_msgs not importable in {sys.executable} ({exc})"
        if os.environ.get("SPACEBOT_REQUIRE_MSGS"):
            pytest.fail(why)
        pytest.skip(why)
    return graph_env()


@pytest.fixture(scope="module")
def with_viewer(env, tmp_path_factory):
    return run_bringup(tmp_path_factory.mktemp("viewer"), "--duration", str(DURATION), env=env)


@pytest.fixture(scope="module")
def without_viewer(env, tmp_path_factory):
    return run_bringup(tmp_path_factory.mktemp("noviewer"), "--duration", str(DURATION),
                       "--no-viewer", env=env)


def test_graph_bag_holds_the_markers_of_every_due_state(with_viewer, tmp_path):
    run = with_viewer
    assert run.returncode == 0, run.explain()
    msgtype, count = bag_counts(run.bag)[MARKERS]
    assert msgtype == "visualization_msgs/msg/MarkerArray"
    assert count == STEPS // EVERY
    markers = bag_raw(run.bag, MARKERS)
    assert [t for t, _ in markers] == [k * EVERY * DT_NS for k in range(STEPS // EVERY)]
    for t, raw in markers:
        msg = encode.TYPESTORE.deserialize_cdr(raw, "visualization_msgs/msg/MarkerArray")
        assert len(msg.markers) == 12  # base, 4 links, 4 joints, payload, CoM, text
        stamp = msg.markers[0].header.stamp
        assert stamp.sec * 1_000_000_000 + stamp.nanosec == t
    # the simulator draws the same states into its bag: the same bytes, up to the padding
    # DDS adds to reach a multiple of 4 bytes
    from spacebot_ros.params import load_params
    from spacebot_ros.sim.simulator import Simulator

    sim = Simulator(load_params([CONFIG], {"/**": {"run.duration": DURATION}})).run(tmp_path)
    simulated = bag_raw(sim.bag, MARKERS)
    assert [t for t, _ in simulated] == [t for t, _ in markers]
    for (_, a), (_, b) in zip(markers, simulated, strict=True):
        assert a[: len(b)] == b and len(a) - len(b) < 4 and not any(a[len(b):])
    assert run.result["reports"]["viewer"]["markers"] == STEPS // EVERY


def test_the_viewer_never_changes_the_loop(with_viewer, without_viewer):
    assert without_viewer.returncode == 0, without_viewer.explain()
    assert MARKERS not in bag_counts(without_viewer.bag)
    for key in LOOP_TOPICS:
        topic = GRAPH_TOPICS[key].name
        a, b = bag_raw(with_viewer.bag, topic), bag_raw(without_viewer.bag, topic)
        assert len(a) == len(b) == STEPS, key
        assert a == b, key
