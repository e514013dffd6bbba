"""Pinocchio's model agrees with an independent planar derivation (test/planar_reference.py)."""

import numpy as np
import pytest
from planar_reference import PlanarReference

from spacebot_ros.dynamics.model import PayloadParams, RobotModel, RobotParams

ROBOT = RobotParams(500.0, 500.0, 0.4, (10.0, 11.0, 9.0, 10.5), (0.5, 0.6, 0.4, 0.55),
                    (0.25, 0.2, 0.3, 0.25), (0.25, 0.3, 0.2, 0.25))
PAYLOAD = PayloadParams(20.0, 5.0, 0.5, 0.07)


def _pair(with_payload: bool):
    payload = PAYLOAD if with_payload else None
    model = RobotModel(ROBOT, payload)
    ref = PlanarReference(ROBOT.base_mass, ROBOT.base_inertia, ROBOT.joint1_offset,
                          ROBOT.link_mass, ROBOT.link_inertia, ROBOT.link_a, ROBOT.link_b,
                          (PAYLOAD.mass, PAYLOAD.inertia, PAYLOAD.offset,
                           PAYLOAD.lateral_offset) if with_payload else None)
    return model, ref


@pytest.mark.parametrize("with_payload", [False, True])
def test_mass_matrix_bias_and_forward_dynamics_match_planar_derivation(with_payload):
    model, ref = _pair(with_payload)
    rng = np.random.default_rng(7)
    worst = {"M": 0.0, "C": 0.0, "a": 0.0, "P": 0.0, "L": 0.0, "com": 0.0}
    for _ in range(50):
        q = rng.uniform(-np.pi, np.pi, 7)
        q[:2] = rng.uniform(-3, 3, 2)
        v = rng.uniform(-1.5, 1.5, 7)
        tau = rng.uniform(-50, 50, 7)
        m_ref = ref.mass_matrix(q)
        worst["M"] = max(worst["M"], np.abs(model.mass_matrix(q) - m_ref).max()
                         / np.abs(m_ref).max())
        c_ref = ref.bias_forces(q, v)
        worst["C"] = max(worst["C"], np.abs(model.bias_forces(q, v) - c_ref).max()
                         / max(np.abs(c_ref).max(), 1.0))
        a_ref = ref.forward_dynamics(q, v, tau)
        worst["a"] = max(worst["a"], np.abs(model.forward_dynamics(q, v, tau) - a_ref).max()
                         / max(np.abs(a_ref).max(), 1.0))
        p_ref, lo_ref, com_ref = ref.momentum(q, v)
        mom = model.momentum(q, v)
        worst["P"] = max(worst["P"], np.abs(mom.linear - p_ref).max() / np.abs(p_ref).max())
        worst["L"] = max(worst["L"], abs(mom.angular_origin - lo_ref) / max(abs(lo_ref), 1.0))
        worst["com"] = max(worst["com"], np.abs(model.com(q) - com_ref).max())
    assert max(worst.values()) < 1e-10, worst


def test_angular_momentum_about_com_is_origin_minus_com_cross_p():
    model, ref = _pair(True)
    q = np.array([1.0, -2.0, 0.3, 0.1, 1.2, -0.4, -1.0])
    v = np.array([0.5, 0.2, 0.1, 0.3, -0.2, 0.1, 0.4])
    p_ref, lo_ref, com_ref = ref.momentum(q, v)
    mom = model.momentum(q, v)
    l_cm_ref = lo_ref - (com_ref[0] * p_ref[1] - com_ref[1] * p_ref[0])
    assert abs(mom.angular_cm - l_cm_ref) < 1e-10 * max(1.0, abs(l_cm_ref))
    # And the centroidal map's angular row gives the same L_cm.
    assert abs(model.centroidal_map(q)[2] @ v - mom.angular_cm) < 1e-10
