"""The spatial joint-space dynamics (dynamics/spatial_joint.py) against Pinocchio's forward
dynamics of robot + payload merged, and S5 on a URDF robot (control/model_based.py)."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from spacebot_ros.dynamics.spatial_joint import SpatialJointDynamics
from spacebot_ros.dynamics.spatial_map import SpatialMomentumMap, pi_from_body
from spacebot_ros.dynamics.spatial_plant import merged_model
from spacebot_ros.dynamics.urdf_robot import load_robot
from spacebot_ros.params import load_params
from spacebot_ros.params.loader import ConfigError

ROBOTS = Path(__file__).resolve().parents[1] / "config" / "robots"
BODY = (70.5, np.array([0.1, -0.05, 0.3]), np.diag([4.70, 5.88, 3.06]))


@pytest.fixture(scope="module", params=["spatial7", "ets7"])
def robot(request):
    return load_robot(ROBOTS / f"{request.param}.urdf")


def _random_state(robot, rng):
    model = robot.model
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    q[:3] = rng.normal(size=3)
    v = rng.normal(size=model.nv)
    return q, v


@pytest.mark.parametrize("with_payload", [False, True])
def test_joint_accelerations_equal_aba_of_the_merged_model(robot, with_payload):
    """thetaddot = M*^-1 (tau - c*) equals ABA's joint accelerations of robot + payload."""
    rng = np.random.default_rng(3)
    dyn = SpatialJointDynamics(robot)
    model = robot.model
    if with_payload:
        rot = pin.rpy.rpyToMatrix(0.3, -0.2, 0.5)
        i_cm = rot @ BODY[2] @ rot.T
        dyn.set_payload(pi_from_body(BODY[0], BODY[1], i_cm))
        model = merged_model(model, model.getFrameId(robot.tip_link),
                             pin.Inertia(BODY[0], BODY[1], i_cm))
    data = model.createData()
    for _ in range(5):
        q, v = _random_state(robot, rng)
        tau = rng.normal(scale=50.0, size=robot.n)
        m_star, c_star = dyn(q, v)
        qdd = np.linalg.solve(m_star, tau - c_star)
        a = pin.aba(model, data, q, v, np.concatenate((np.zeros(6), tau)))
        assert np.allclose(qdd, a[6:], rtol=0.0, atol=1e-9 * max(1.0, np.abs(a[6:]).max()))
        assert np.allclose(dyn.m_star(q), m_star, rtol=0, atol=1e-9)


def test_m_star_matches_the_momentum_maps_exact_payload(robot):
    """The in-place tip inertia equals M + J_f^T I_p J_f (SpatialMomentumMap.joint_inertia)."""
    rng = np.random.default_rng(4)
    pi = pi_from_body(*BODY)
    dyn = SpatialJointDynamics(robot)
    mmap = SpatialMomentumMap(robot)
    q, _ = _random_state(robot, rng)
    assert np.allclose(dyn.m_star(q), mmap.joint_inertia(q), atol=1e-9)
    dyn.set_payload(pi)
    assert np.allclose(dyn.m_star(q), mmap.joint_inertia(q, pi), atol=1e-9)
    dyn.set_payload(None)  # back to the nominal body exactly
    assert np.array_equal(dyn.m_star(q), SpatialJointDynamics(robot).m_star(q))


def test_an_unphysical_payload_is_refused(robot):
    dyn = SpatialJointDynamics(robot)
    with pytest.raises(ValueError, match="rigid body"):
        dyn.set_payload(np.r_[-1.0, np.zeros(9)])
    with pytest.raises(ValueError, match="10 entries"):
        dyn.set_payload(np.zeros(4))


# ---- S5 on a URDF robot: parameters, the estimate link, the graph's refusal, a short run ----
CONFIG = ROBOTS.parent
SPATIAL_S5 = [CONFIG / "default.yaml", ROBOTS / "spatial7.yaml",
              CONFIG / "planner_arns_spatial.yaml", CONFIG / "schemes" / "s5_spatial_1khz.yaml"]
SHORT = {"/**": {"run.duration": 1.0, "run.metrics_window": [0.6, 1.0]}}


def _capture(t: float) -> dict:
    plant = {"payload.mode": "capture", "payload.capture_time": t, "payload.mass": BODY[0],
             "payload.com": BODY[1].tolist(), "payload.inertia_xyz": [4.70, 5.88, 3.06],
             "payload.twist6": [0.0] * 6}
    return {**SHORT, "plant": plant, "planner": {"estimate.reset_residual": 1.0}}


def test_s5_loads_for_a_free_flyer_urdf_robot_and_the_loop_carries_its_ten_parameters():
    """The graph's loop_reference tail (and PayloadEstimate's ``parameters``) hand the
    controller node all ten parameters, as the simulator hands them in process."""
    from spacebot_ros.nodes.convert import SPATIAL_ESTIMATE_SIZE, estimate_from, estimate_values

    p = load_params(SPATIAL_S5, SHORT)
    assert p.values["controller"]["scheme"] == "s5_model_pso_elm"
    pi = pi_from_body(*BODY)
    est = {"mass": pi[0], "first_moment": pi[1:3], "inertia": pi[9], "valid": True,
           "trace_pn": 1.0, "pi10": pi}
    back = estimate_from(estimate_values(est, SPATIAL_ESTIMATE_SIZE))
    assert np.array_equal(back["pi10"], pi) and back["valid"] and back["mass"] == pi[0]
    planar = estimate_from(estimate_values(est, 5))
    assert "pi10" not in planar and planar["inertia"] == pi[9]
    assert not estimate_from(estimate_values(None, SPATIAL_ESTIMATE_SIZE))["valid"]


def test_s5_on_a_planar_base_urdf_is_refused():
    with pytest.raises(ConfigError, match="S5 on a URDF robot needs a free-flyer base"):
        load_params([CONFIG / "default.yaml", ROBOTS / "ets7.yaml"],
                    {"/**": {"robot.base": "planar", "initial.base_twist6": [0.0] * 6},
                     "controller": {"scheme": "s5_model_pso_elm"},
                     "planner": {"kind": "arns", "reading": "payload"}})


def test_the_controller_takes_the_ten_parameters_and_keeps_the_last_valid_ones():
    from spacebot_ros.control.model_based import ModelBasedController

    p = load_params(SPATIAL_S5, SHORT)
    ctrl = ModelBasedController(p.node("controller"))
    assert ctrl.spatial and ctrl.n == 7
    pi = pi_from_body(*BODY)
    est = {"mass": pi[0], "first_moment": pi[1:3], "inertia": pi[9], "valid": True,
           "pi10": pi}
    ctrl.set_payload_estimate(est)
    assert ctrl.estimate_used and np.array_equal(ctrl.dyn.pi, pi)
    ctrl.set_payload_estimate({**est, "pi10": np.r_[-1.0, pi[1:]]})  # no rigid body: kept
    ctrl.set_payload_estimate({**est, "pi10": None})
    ctrl.set_payload_estimate({**est, "valid": False, "pi10": 2 * pi})
    assert np.array_equal(ctrl.dyn.pi, pi) and ctrl.estimate_updates == 1


def test_s5_runs_the_spatial_capture_on_the_identified_model():
    """A capture at 0.4 s: the planner's pi10 reaches the controller's model in process; the
    joints track to well below S4's wrist error of the target case (0.43 deg)."""
    from spacebot_ros.sim.simulator import Simulator

    sim = Simulator(load_params(SPATIAL_S5, _capture(0.4)))
    assert sim.estimate_link
    res = sim.run(None)
    ctrl = sim.controller
    assert ctrl.estimate_used and ctrl.estimate_updates > 0
    assert abs(ctrl.dyn.pi[0] - BODY[0]) < 1e-2 * BODY[0]
    assert max(np.ravel(res.metrics["tracking_error_deg"]["rms"])) < 0.05
