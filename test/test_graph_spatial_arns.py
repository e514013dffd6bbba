"""The node graph with the spatial ARNS planner and S5 on the spatial model (docs/method.md §7,
docs/robots.md).

spatial7 (config/robots/spatial7.yaml) with config/planner_arns_spatial.yaml - the 3-D Eq. (19)
with the 10-parameter payload reading - and the paper robot's S5 preset
(config/schemes/s5_model_pso_elm_1khz.yaml, its 4-joint gains fitted to the robot's by the
loader and handed to the nodes by bringup, docs/robots.md "Presets on a robot of your own"),
lockstep, 1.2 s: the graph's bag is the in-process simulator's bit for bit
(graph_helpers.assert_bag_is_the_simulators), so the controller node's S5 ran on the ten
parameters the planner node identified, as in process; and what the planner node publishes for
a URDF robot is the in-process planner's, step by step: IdentifierState with theta_hat = (pi
(10, Pinocchio's order), P0 (3), L0 (3)) as a 16 x 1 column, and PayloadEstimate with the
planar fields (m, m c_x, m c_y, I_zz about the tip frame's origin), all ten parameters and the
CoM and I_cm they give. The simulator does not record either topic, so the in-process side is
the simulator's own planner, observed per step. Nothing here asserts speed.
"""

from __future__ import annotations

import numpy as np
import pytest
from graph_helpers import (
    CONFIG,
    ROOT,
    assert_bag_is_the_simulators,
    bag_decoded,
    graph_env,
    run_bringup,
)
from test_graph import _require_ros

from spacebot_ros.bag.topics import GRAPH_TOPICS

ROBOT = ROOT / "config" / "robots" / "spatial7.yaml"
ARNS = ROOT / "config" / "planner_arns_spatial.yaml"
DURATION = 1.2
STEPS = 1200
DT_NS = 1_000_000
S5 = ROOT / "config" / "schemes" / "s5_model_pso_elm_1khz.yaml"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    _require_ros()
    env = graph_env()
    graph = run_bringup(tmp_path_factory.mktemp("spatial_arns"), "-p", str(ROBOT), "-p",
                        str(ARNS), "-p", str(S5), "--duration", str(DURATION), "--mode",
                        "lockstep", env=env)
    from spacebot_ros.params import load_params
    from spacebot_ros.planning.spatial_arns import SpatialArnsPlanner
    from spacebot_ros.sim.simulator import Simulator

    over = {"/**": {"run.duration": DURATION}}
    params = load_params([CONFIG, ROBOT, ARNS, S5], over)
    assert params.values["controller"]["gains.Lambda"] == [80.0] * 7  # spatial7's for_scheme
    sim = Simulator(params)
    assert sim.controller.spatial
    planner = sim.planner
    assert isinstance(planner, SpatialArnsPlanner)
    seen: list[tuple[dict, dict]] = []
    step = planner.step

    def observed(meas):  # noqa: ANN001, ANN202 - the Planner protocol
        ref = step(meas)
        seen.append((planner.diagnostics(), planner.payload_estimate()))
        return ref

    planner.step = observed
    result = sim.run(tmp_path_factory.mktemp("spatial_arns_sim"))
    return graph, result, seen, planner, sim.controller


def test_lockstep_graph_runs_the_spatial_arns_planner_as_the_simulator_bit_for_bit(runs):
    graph, sim, _seen, planner, controller = runs
    assert_bag_is_the_simulators(graph, sim, STEPS, 7)
    # S5 ran on the identified payload (the graph's torques equal these bit for bit)
    assert controller.estimate_used and controller.estimate_updates > 0.5 * STEPS
    # the run did what the planner is for: the identified J_r in use, the arm moving
    assert planner.identified_steps > 0.5 * STEPS
    assert abs(sim.final_v[6:]).max() > 0.005


def test_the_identifier_state_carries_the_ten_parameters_p0_and_l0(runs):
    """One IdentifierState per step, stamped with its state: reading payload, RLS, a 16 x 1
    theta_hat equal to the in-process planner's bit for bit; the mass is the payload's (100 kg,
    noise-free RLS) by the end."""
    graph, _sim, seen, _planner, _controller = runs
    assert graph.returncode == 0, graph.explain()
    msgs = bag_decoded(graph.bag, GRAPH_TOPICS["identifier_state"].name)
    assert [t for t, _ in msgs] == [k * DT_NS for k in range(STEPS)]
    for (_, msg), (diag, _est) in zip(msgs, seen, strict=True):
        assert (msg.reading, msg.kind, msg.rows, msg.cols) == ("payload", diag["kind"], 16, 1)
        assert np.array_equal(msg.theta_hat, diag["theta_hat"].ravel())
        assert np.array_equal(msg.eps1, diag["eps1"]) and msg.n_samples == diag["n_samples"]
    assert abs(msgs[-1][1].theta_hat[0] - 100.0) < 1.0


def test_the_payload_estimate_publishes_all_ten_parameters_and_the_body_they_give(runs):
    """PayloadEstimate per step: m, (m c_x, m c_y), I_zz about the tip frame's origin and
    validity, all ten parameters, the in-process planner's values, and the CoM and I_cm they
    give; spatial7's payload has its CoM on the tip's z axis (first moments ~0) and 5 kg m^2
    about it."""
    from spacebot_ros.dynamics.spatial_map import body_from_pi

    graph, _sim, seen, _planner, _controller = runs
    assert graph.returncode == 0, graph.explain()
    msgs = bag_decoded(graph.bag, GRAPH_TOPICS["payload_estimate"].name)
    assert [t for t, _ in msgs] == [k * DT_NS for k in range(STEPS)]
    # the S5 preset pipelines the planner (run.pipeline_planner): the answer to state k
    # serves step k + 1 and is stamped so; state 0's also serves step 0
    served = [seen[0], *seen[:-1]]
    for (_, msg), (diag, est) in zip(msgs, served, strict=True):
        assert msg.mass == est["mass"] == diag["theta_hat"][0, 0]
        assert np.array_equal(msg.first_moment, est["first_moment"])
        assert msg.inertia == est["inertia"] == diag["theta_hat"][9, 0]
        assert msg.valid == est["valid"]
        assert np.array_equal(msg.parameters, est["pi10"])
        if est["pi10"][0] > 0.0:
            _m, com, i_cm = body_from_pi(est["pi10"])
            assert np.array_equal(msg.com, com)
            assert np.array_equal(msg.inertia_cm, i_cm.ravel())
    last = msgs[-1][1]
    assert last.valid and abs(last.mass - 100.0) < 1.0 and abs(last.inertia - 5.0) < 0.25
    assert np.abs(last.first_moment).max() < 1.0
