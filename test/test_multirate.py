"""Multi-rate (run.planner_every = M): the planner runs on every M-th state and its answer is
carried forward to the steps it serves, in the simulator and in the node graph alike
(lockstep = in-process bit for bit); the torque's loop stays at 1 kHz."""

from __future__ import annotations

import numpy as np
import pytest
from graph_helpers import CONFIG, ROOT, bag_decoded, bag_raw, graph_env, run_bringup

from spacebot_ros.bag.topics import GRAPH_TOPICS
from spacebot_ros.interfaces import first_step_serving, serving_answer
from spacebot_ros.nodes.wiring import expected_subscribers, wiring_problems
from spacebot_ros.params import load_params
from spacebot_ros.sim.simulator import Simulator

FILES = [ROOT / "config" / "planner_arns_payload.yaml",
         ROOT / "config" / "schemes" / "s4_pso_elm_1khz.yaml"]
DURATION, STEPS, EVERY = 1.0, 1000, 4


@pytest.mark.parametrize("pipelined", [False, True])
def test_each_step_is_served_by_the_newest_answer_made_in_time(pipelined: bool) -> None:
    for k in range(40):
        j = serving_answer(k, EVERY, pipelined)
        assert j % EVERY == 0 and j <= k
        assert k - j < EVERY + int(pipelined)  # never older than one planner period
        if pipelined and k > 0:
            assert j < k  # an answer serves from the step after its state
        s = first_step_serving(k, EVERY, pipelined)
        assert s <= k and (s == 0 or s == j + int(pipelined))


def test_every_one_is_the_one_rate_run() -> None:
    assert [serving_answer(k, 1, True) for k in range(1, 6)] == [0, 1, 2, 3, 4]
    assert [first_step_serving(k, 1, True) for k in range(6)] == [0, 1, 2, 3, 4, 5]
    assert [first_step_serving(k, 1, False) for k in range(6)] == list(range(6))


class CountingPlanner:
    """Wraps a planner: which states it was asked about."""

    def __init__(self, inner) -> None:
        self.inner, self.seen = inner, []

    def step(self, meas):
        self.seen.append(meas.step)
        return self.inner.step(meas)

    def payload_estimate(self):
        return self.inner.payload_estimate()


def test_the_simulator_plans_every_mth_state_and_carries_the_answer_forward() -> None:
    from spacebot_ros.factory import make_planner
    from spacebot_ros.interfaces import planner_view

    params = load_params([CONFIG, *FILES], {"/**": {"run.duration": 0.2,
                                                     "run.planner_every": EVERY,
                                                     "run.metrics_window": [0.0, 0.2]}})
    planner = CountingPlanner(make_planner(planner_view(params.node("planner"))))
    refs = []

    class Recording:
        def __init__(self, inner) -> None:
            self.inner = inner

        def step(self, meas, ref):
            refs.append(ref)
            return self.inner.step(meas, ref)

    from spacebot_ros.factory import make_controller

    sim = Simulator(params, planner=planner,
                    controller=Recording(make_controller(params.node("controller"))))
    sim.run(None)
    assert planner.seen == list(range(0, 200, EVERY))
    dt = params.shared["run.dt"]
    for k in range(2, 200):  # pipelined: state j's answer serves j+1 .. j+M
        s = first_step_serving(k, EVERY, True)
        if s == k:
            continue
        first = refs[s]
        assert np.array_equal(refs[k].qd_d, first.qd_d)
        assert np.allclose(refs[k].q_d, first.q_d + (k - s) * dt * first.qd_d, rtol=0,
                           atol=1e-15)


def test_the_planner_steps_m_dt_at_a_time() -> None:
    from spacebot_ros.interfaces import planner_view

    p = load_params([CONFIG, *FILES], {"/**": {"run.planner_every": EVERY}}).node("planner")
    assert planner_view(p)["run.dt"] == EVERY * p["run.dt"]
    assert planner_view({**p, "run.planner_every": 1}) == {**p, "run.planner_every": 1}


def test_multirate_wiring_sends_the_planner_only_its_states() -> None:
    assert expected_subscribers("plan_state", True, True, True, True, EVERY) == 1
    assert expected_subscribers("loop_state", True, True, True, True, EVERY) == 1  # controller
    assert expected_subscribers("plan_state", True, True, True, True, 1) == 0
    assert wiring_problems({"run.planner_every": EVERY, "graph.batch_steps": 0})
    assert not wiring_problems({"run.planner_every": EVERY, "graph.batch_steps": 20})


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    from test_graph import _require_ros

    _require_ros()
    args = [a for f in FILES for a in ("-p", str(f))]
    return run_bringup(tmp_path_factory.mktemp("multirate"), *args, "--duration", str(DURATION),
                       "--mode", "lockstep", "--set", f"/**:run.planner_every={EVERY}",
                       env=graph_env())


def test_multirate_lockstep_graph_is_the_simulators_bit_for_bit(graph, tmp_path) -> None:
    assert graph.returncode == 0, graph.explain()
    params = load_params([CONFIG, *FILES], {"/**": {"run.duration": DURATION,
                                                     "run.planner_every": EVERY}})
    sim = Simulator(params).run(tmp_path)
    for key in ("joint_states", "base_twist", "base_pose", "reference"):  # as test_graph
        topic = GRAPH_TOPICS[key].name
        a, b = bag_raw(graph.bag, topic), bag_raw(sim.bag, topic)
        assert len(a) == len(b) == STEPS and a == b, key
    topic = GRAPH_TOPICS["torque_cmd"].name  # the graph's label names the state answered
    tau = [np.array([m.data for _, m in bag_decoded(bag, topic)]) for bag in (graph.bag, sim.bag)]
    assert tau[0].shape == (STEPS, 4) and np.array_equal(tau[0], tau[1])
    reports = graph.result["reports"]
    assert reports["planner"]["steps"] == STEPS // EVERY  # it saw every 4th state only
    assert reports["controller"]["steps"] == STEPS
