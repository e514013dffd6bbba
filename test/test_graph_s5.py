"""S5 over ROS: the planner's PayloadEstimate reaches the controller node, and the lockstep graph
stays bit-for-bit equal to the in-process simulator with scheme S5 (issue 11).

One lockstep run of 2 s (ARNS payload planner + S5 1 kHz preset), the simulator on the same
parameters. The estimate topic carries one message per step, stamped with the step it serves
(the preset runs the planner one step ahead: state k-1's estimate serves step k), and its
values are the planner's (valid from the warm-up on, mass near the truth by the end).
"""

from __future__ import annotations

import numpy as np
import pytest
from graph_helpers import CONFIG, ROOT, bag_decoded, bag_raw, graph_env, run_bringup

from spacebot_ros.bag.topics import GRAPH_TOPICS

DURATION = 2.0
STEPS = 2000
DT_NS = 1_000_000
BIT_EXACT = ("joint_states", "base_twist", "base_pose", "reference")
FILES = [ROOT / "config" / "planner_arns_payload.yaml",
         ROOT / "config" / "schemes" / "s5_model_pso_elm_1khz.yaml"]


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    from test_graph import _require_ros

    _require_ros()
    args = []
    for f in FILES:
        args += ["-p", str(f)]
    return run_bringup(tmp_path_factory.mktemp("s5"), *args, "--duration", str(DURATION),
                       "--mode", "lockstep", env=graph_env())


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    from spacebot_ros.params import load_params
    from spacebot_ros.sim.simulator import Simulator

    params = load_params([CONFIG, *FILES], {"/**": {"run.duration": DURATION}})
    sim = Simulator(params)
    estimates = []  # the planner's estimate after each state (what the graph's planner sends)
    own = sim.planner.payload_estimate

    def recording():  # noqa: ANN202
        est = own()
        estimates.append(est)
        return est

    sim.planner.payload_estimate = recording
    res = sim.run(tmp_path_factory.mktemp("sim_s5"))
    sim.estimates = estimates
    return sim, res


def test_lockstep_s5_is_the_simulators_bit_for_bit(graph, simulated) -> None:
    assert graph.returncode == 0, graph.explain()
    sim, res = simulated
    assert sim.controller.estimate_used
    for key in BIT_EXACT:
        topic = GRAPH_TOPICS[key].name
        a, b = bag_raw(graph.bag, topic), bag_raw(res.bag, topic)
        assert len(a) == len(b) == STEPS, key
        first = next((k for k, (x, y) in enumerate(zip(a, b, strict=True)) if x != y), None)
        assert first is None, f"{key}: first differing step {first}"
    topic = GRAPH_TOPICS["torque_cmd"].name  # its label names the state (graph only): values
    graph_tau = np.array([m.data for _, m in bag_decoded(graph.bag, topic)])
    sim_tau = np.array([m.data for _, m in bag_decoded(res.bag, topic)])
    assert graph_tau.shape == (STEPS, 4) and np.array_equal(graph_tau, sim_tau)
    plant = graph.result["reports"]["plant"]
    assert plant["clipped_torques"] == 0 if "clipped_torques" in plant else True
    assert plant["final_q"] == res.final_q.tolist()
    assert plant["final_v"] == res.final_v.tolist()


def test_payload_estimate_is_published_every_step_and_recorded(graph, simulated) -> None:
    assert graph.returncode == 0, graph.explain()
    msgs = bag_decoded(graph.bag, GRAPH_TOPICS["payload_estimate"].name)
    assert [t for t, _ in msgs] == [k * DT_NS for k in range(STEPS)]
    assert all(t == m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for t, m in msgs)
    valid = np.array([m.valid for _, m in msgs])
    assert not valid[0] and valid[-1]  # the warm-up, then valid
    sim, _ = simulated
    # run.pipeline_planner (the preset): the estimate serving step k is the one of state k-1
    # (state 0's serves steps 0 and 1), as the reference is
    assert sim.params.shared["run.pipeline_planner"]
    for k in (0, 1, STEPS // 2, STEPS - 1):
        est, m = sim.estimates[max(k - 1, 0)], msgs[k][1]
        assert m.mass == est["mass"] and m.inertia == est["inertia"], k
        assert list(m.first_moment) == list(est["first_moment"]), k
    assert abs(msgs[-1][1].mass - 20.0) < 1.0


def test_analyze_draws_the_estimate_against_the_truth(graph, tmp_path) -> None:
    from spacebot_ros.analysis.bagread import read_run
    from spacebot_ros.analysis.payload_figure import read_estimates, truth, write_payload_figure

    assert graph.returncode == 0, graph.explain()
    run = read_run(graph.bag, (0.0, DURATION), 2000, None)
    pi, t_cap = truth(run.info)
    assert t_cap == 0.0 and pi[0] == 20.0 and pi[1] == pytest.approx(20.0 * 1.0)  # 0.25+0.25+0.5
    est = read_estimates(graph.bag)
    assert est.shape[1] == 6 and abs(est[-1, 1] - pi[0]) < 1.0  # the mass, near the truth
    path, notes = write_payload_figure([run], tmp_path)
    assert path is not None and path.stat().st_size > 10_000, notes
