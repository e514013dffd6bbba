"""What keeps slow work off the torque's path, tested without ROS: PSO-ELM iterations spread
over steps (pso.spread_steps), the planner one step ahead (run.pipeline_planner), the plant's
state in one loop_state message, and the wiring the nodes wait for."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import DEFAULT_YAML

from spacebot_ros.control.joint_control import JointController, Scheme
from spacebot_ros.control.pso_elm import PSOSettings
from spacebot_ros.interfaces import ControlOutput, Reference, lead_reference
from spacebot_ros.params import load_params
from spacebot_ros.sim.simulator import Simulator

N = 4


def _signals(k: int) -> tuple[np.ndarray, ...]:
    """Exogenous joint signals (open loop: both controllers see the same inputs)."""
    t = k * 1e-3
    w = np.array([1.0, 1.7, 2.3, 3.1])
    q = 0.3 * np.sin(w * t)
    qd = 0.3 * w * np.cos(w * t)
    return q, qd, 0.9 * q, 0.9 * qd, np.zeros(N)


def _events(spread: int, steps: int) -> list[tuple[int, object]]:
    scheme = Scheme(kind="pso_elm", l=12, seed=3,
                    pso=PSOSettings(n_particles=6, period=60, window=40, spread_steps=spread))
    ctrl = JointController(scheme, N)
    M = np.array([1.0, 2.0, 0.5, 3.0])
    out = []
    for k in range(steps):
        _, event = ctrl.step_eval(1e-3, *_signals(k), M)
        if event is not None:
            out.append((k, event))
    return out


def test_a_spread_iteration_decides_spread_steps_later_with_the_same_scores() -> None:
    """Spread over 5 steps, the first iteration is scored on the same window as in one step
    (same candidates, same float64 decision) and decides 4 steps later."""
    one, five = _events(1, 200), _events(5, 200)
    assert one and five
    (k1, e1), (k5, e5) = one[0], five[0]
    assert k5 == k1 + 4
    np.testing.assert_array_equal(e5.score_in_use, e1.score_in_use)
    np.testing.assert_array_equal(e5.score_best, e1.score_best)
    np.testing.assert_array_equal(e5.adopted, e1.adopted)
    assert [k for k, _ in five][:3] == [k + 4 for k, _ in one][:3]


def test_spread_steps_beyond_the_period_is_refused() -> None:
    bad = Scheme(kind="pso_elm", l=12, pso=PSOSettings(period=10, window=40, spread_steps=11))
    with pytest.raises(ValueError, match="spread_steps"):
        bad.validate()


class _RampPlanner:
    """qdot_d changes every step, so a reference one step old is told apart."""

    def __init__(self) -> None:
        self.out: list[Reference] = []

    def step(self, meas):  # noqa: ANN001, ANN201
        k = len(self.out)
        ref = Reference(meas.t, meas.theta + 0.01 * k, np.full(N, 0.1 * k), np.full(N, -k))
        self.out.append(ref)
        return Reference(ref.t, ref.q_d.copy(), ref.qd_d.copy(), ref.qdd_d.copy())


class _Recorder:
    def __init__(self) -> None:
        self.refs: list[Reference] = []
        self.after = 0

    def step(self, meas, ref):  # noqa: ANN001, ANN201
        self.refs.append(ref)
        return ControlOutput(np.zeros(N), np.zeros(N, dtype=bool))

    def after_step(self) -> None:
        self.after += 1


@pytest.mark.parametrize("pipeline", [False, True])
def test_simulator_steps_take_the_previous_states_plan_when_pipelined(pipeline: bool) -> None:
    params = load_params([DEFAULT_YAML], {"/**": {"run.duration": 0.01,
                                                  "run.pipeline_planner": pipeline}})
    planner, ctrl = _RampPlanner(), _Recorder()
    Simulator(params, planner=planner, controller=ctrl).run(bag_root=None)
    dt = params.shared["run.dt"]
    assert len(ctrl.refs) == len(planner.out) == 10 and ctrl.after == 10
    for k, used in enumerate(ctrl.refs):
        if not pipeline or k == 0:
            want = planner.out[k]
        else:
            want = lead_reference(planner.out[k - 1], k * dt, dt)
        np.testing.assert_array_equal(used.q_d, want.q_d)
        np.testing.assert_array_equal(used.qd_d, want.qd_d)
        np.testing.assert_array_equal(used.qdd_d, want.qdd_d)
    if pipeline:  # q_d advanced by dt qdot_d, the rates one step old
        np.testing.assert_array_equal(ctrl.refs[3].q_d,
                                      planner.out[2].q_d + dt * planner.out[2].qd_d)
        assert not np.array_equal(ctrl.refs[3].qd_d, planner.out[3].qd_d)


def test_holding_planner_gives_the_same_run_pipelined_or_not() -> None:
    """hold's reference never moves: one step ahead it is the same reference."""
    runs = []
    for pipeline in (False, True):
        p = load_params([DEFAULT_YAML], {"/**": {"run.duration": 0.3,
                                                 "run.pipeline_planner": pipeline}})
        runs.append(Simulator(p).run(bag_root=None))
    np.testing.assert_array_equal(runs[0].final_q, runs[1].final_q)
    np.testing.assert_array_equal(runs[0].final_v, runs[1].final_v)


def test_loop_state_carries_the_three_state_topics_byte_for_byte() -> None:
    """The recorder writes joint_states, base_twist and base_pose from loop_state: the bytes
    must be the plant's own encodings of those topics."""
    from spacebot_ros.nodes.codec import LoopCodecs

    c = LoopCodecs(["j1", "j2", "j3", "j4"])
    rng = np.random.default_rng(5)
    js, twist = rng.normal(size=3 * N), rng.normal(size=3)
    pose = np.array([1.5, -2.25, 0.7])
    t_ns = 123_456_000_000
    raw = c.state_bytes(t_ns, js, twist, pose)
    got = c.loop_state.decode(raw)
    assert got is not None and got[0] == t_ns
    parts = c.split_state(got[1])
    assert c.joint_states.encode(t_ns, parts["js"]) == c.joint_states.encode(t_ns, js)
    assert c.base_twist.encode(t_ns, parts["twist"]) == c.base_twist.encode(t_ns, twist)
    assert c.base_pose.encode(t_ns, parts["pose"]) == c.pose_bytes(t_ns, pose)
    # what the recorder and the viewer write: the plant's own bytes of each topic
    assert c.state_topic_bytes("js", t_ns, parts["js"]) == c.joint_states.encode(t_ns, js)
    assert c.state_topic_bytes("twist", t_ns, parts["twist"]) == c.base_twist.encode(t_ns, twist)
    assert c.state_topic_bytes("pose", t_ns, parts["pose"]) == c.pose_bytes(t_ns, pose)
    assert c.loop_state.decode(raw[:-8]) is None  # another layout is not read as ours


def test_wiring_waits_for_loop_state_readers_or_the_three_topics_not_both() -> None:
    from spacebot_ros.nodes.wiring import expected_subscribers

    assert expected_subscribers("loop_state", True, True, loop_state=True) == 4
    assert expected_subscribers("loop_state", False, False, loop_state=True) == 2
    assert expected_subscribers("joint_states", True, True, loop_state=True) == 0
    assert expected_subscribers("loop_state", True, True, loop_state=False) == 0
    assert expected_subscribers("joint_states", True, True, loop_state=False) == 4
    assert expected_subscribers("torque_cmd", True, True, loop_state=True) == 2


def test_scheme_settings_carry_spread_steps_from_the_parameters() -> None:
    from spacebot_ros.control.adaptive import scheme_from_params

    p = load_params([DEFAULT_YAML, DEFAULT_YAML.parent / "schemes" / "s4_pso_elm_1khz.yaml"])
    scheme = scheme_from_params(p.node("controller"))
    assert scheme.pso.spread_steps == 50
    assert replace(scheme.pso, spread_steps=1) != scheme.pso


def test_background_nodes_start_niced_with_their_session_autogroup() -> None:
    """graph.background_nice: the child's own nice and, where Linux has autogroups, its new
    session's (each node has a session of its own, so a process nice alone does nothing)."""
    import os
    import sys
    from pathlib import Path

    from spacebot_ros.bringup.processes import popen_node

    code = ("import os\nprint(os.getpriority(os.PRIO_PROCESS, 0))\n"
            "p = '/proc/self/autogroup'\nprint(open(p).read().strip() if os.path.exists(p) "
            "else 'none')\n")
    proc = popen_node([sys.executable, "-c", code], dict(os.environ), nice=7)
    out, _ = proc.communicate(timeout=120)
    nice, group = out.splitlines()[:2]
    assert int(nice) == max(7, os.getpriority(os.PRIO_PROCESS, 0))  # only ever raised
    if Path("/proc/self/autogroup").exists():
        assert group.endswith("nice 7"), group
    plain = popen_node([sys.executable, "-c", code], dict(os.environ))
    out, _ = plain.communicate(timeout=120)
    assert int(out.splitlines()[0]) == os.getpriority(os.PRIO_PROCESS, 0)
