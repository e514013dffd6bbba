"""RNS (Eq. 13), the momentum map it needs, the damped pseudo-inverse and the Eq. (19) form."""

import numpy as np
import pytest

from spacebot_ros.dynamics.model import PayloadParams, RobotModel, RobotParams
from spacebot_ros.dynamics.momentum_map import MomentumMap, PayloadInertia, damped_pinv_row
from spacebot_ros.dynamics.plant import Plant
from spacebot_ros.planning.arns import ramp_correction
from spacebot_ros.planning.rns import (
    PinvSettings,
    ReferenceIntegrator,
    RnsPlanner,
    feedback_rates,
    measured_q,
    measured_v,
    rns_rates,
)

EXACT = PinvSettings(0.0, 0.0)
PAYLOAD = PayloadParams(20.0, 5.0, 0.5, 0.13)  # with a lateral offset, to test both h components


@pytest.fixture
def robot(default_params):
    return RobotParams.from_params(default_params.shared)


def _states(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = np.r_[rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi, 5)]
        yield q, rng.normal(0.0, 1.0, 7)


def test_momentum_map_with_payload_equals_pinocchio_model_built_with_it(robot):
    truth = RobotModel(robot, PAYLOAD)
    mmap = MomentumMap(robot)
    pi = PayloadInertia.from_payload_params(robot, PAYLOAD)
    for q, v in _states(20):
        rows = mmap.rows(q, pi)
        ag = truth.centroidal_map(q)
        scale = np.abs(ag).max()
        assert np.abs(rows.linear - ag[:2]).max() <= 1e-12 * scale
        assert np.abs(rows.angular_cm - ag[2]).max() <= 1e-12 * scale
        assert np.abs(rows.com - truth.com(q)).max() <= 1e-12
        mom = truth.momentum(q, v)
        assert rows.angular_origin @ v == pytest.approx(mom.angular_origin, rel=1e-12, abs=1e-12)
        assert rows.mass == pytest.approx(truth.total_mass, rel=1e-14)


def test_fast_paths_equal_the_momentum_rows(robot):
    """``a_pair`` (the planner's a with and without the payload) and ``payload_rows`` (the
    payload regression) against ``rows_both`` and ``payload_regressor``, to round-off; pi are
    physical and unphysical estimates (negative mass, tiny inertia)."""
    mmap = MomentumMap(robot)
    rng = np.random.default_rng(3)
    for q, v in _states(20, seed=2):
        pi = rng.normal(0.0, 10.0, 4)
        nominal, rows = mmap.rows_both(q, PayloadInertia.from_vector(pi))
        a_nom, a_id, h_omega = mmap.a_pair(q, pi)
        scale = np.abs(rows.angular_cm).max()
        assert h_omega == pytest.approx(rows.h_omega, rel=0, abs=1e-12 * scale)
        if h_omega > 0.0:
            np.testing.assert_allclose(a_id, rows.a, rtol=1e-10, atol=1e-12)
        np.testing.assert_array_equal(a_nom, nominal.a)
        np.testing.assert_array_equal(mmap.a_nominal(q), nominal.a)
        psi, phi = mmap.payload_rows(q, v)
        y, p_nom, l_nom = mmap.payload_regressor(q, v)
        np.testing.assert_array_equal(psi[:, :4], -y)
        np.testing.assert_array_equal(psi[:, 4:], np.eye(3))
        np.testing.assert_array_equal(phi, np.r_[p_nom, l_nom])
    with pytest.raises(ValueError, match="total mass"):
        mmap.a_pair(q, np.array([-1e6, 0.0, 0.0, 1.0]))


def test_payload_inertia_round_trips_the_plant_description(robot):
    pi = PayloadInertia.from_payload_params(robot, PAYLOAD)
    back = pi.to_payload_params(robot)
    assert back.mass == pytest.approx(PAYLOAD.mass, rel=1e-14)
    assert back.inertia == pytest.approx(PAYLOAD.inertia, rel=1e-12)
    assert back.offset == pytest.approx(PAYLOAD.offset, rel=1e-12)
    assert back.lateral_offset == pytest.approx(PAYLOAD.lateral_offset, rel=1e-12)


def test_rns_rates_on_the_true_model_keep_omega0_zero(robot):
    """Eq. (13) with the true H: H_omega * 0 + H_omega_phi qdot_d = L0 - r_g x P0 (Eq. 12)."""
    truth = RobotModel(robot, PAYLOAD)
    mmap = MomentumMap(robot)
    pi = PayloadInertia.from_payload_params(robot, PAYLOAD)
    xi_dot = np.ones(4)
    for q, v in _states(20, seed=1):
        mom = truth.momentum(q, v)
        rows = mmap.rows(q, pi)
        l_cm = rows.l_cm_from_momentum(mom.linear, mom.angular_origin)
        assert l_cm == pytest.approx(mom.angular_cm, rel=1e-12, abs=1e-10)
        qd_d, _ = rns_rates(rows.h_omega_phi, l_cm, xi_dot, EXACT)
        # The state with omega0 = 0 and the planned joint rates has the same angular momentum.
        v_planned = np.r_[v[:2], 0.0, qd_d]
        residual = truth.momentum(q, v_planned).angular_cm - mom.angular_cm
        assert abs(residual) <= 1e-9


def test_null_space_term_changes_no_angular_momentum(robot):
    mmap = MomentumMap(robot)
    pi = PayloadInertia.from_payload_params(robot, PAYLOAD)
    xi_dot = np.array([1.0, 1.0, 1.0, 1.0])
    for q, _ in _states(20, seed=2):
        h = mmap.rows(q, pi).h_omega_phi
        _, null = rns_rates(h, 0.0, xi_dot, EXACT)
        assert np.linalg.norm(null) > 0.1  # a real motion, not a vanishing one
        assert abs(h @ null) <= 1e-12 * np.linalg.norm(h) * np.linalg.norm(xi_dot)


def test_rns_oracle_planner_step_keeps_the_plant_reactionless(default_params):
    """The oracle's first q_dot_d, applied with omega0 = 0, leaves L_cm of the true plant as is."""
    node = default_params.node("planner")
    plant = Plant(default_params.node("plant"))
    planner = RnsPlanner(node, PayloadParams.from_params(default_params.node("plant")))
    assert "ORACLE" in planner.label
    meas = plant.measure()
    ref = planner.step(meas)
    q, v = measured_q(meas), measured_v(meas)
    l0 = plant.model.momentum(q, v).angular_cm
    l_planned = plant.model.momentum(q, np.r_[v[:2], 0.0, ref.qd_d]).angular_cm
    assert abs(l_planned - l0) <= 1e-9


def test_damped_pinv_is_exact_above_threshold_and_bounded_below_it():
    h = np.array([3.0, -1.0, 2.0, 0.5])
    exact = np.linalg.pinv(h[None, :])[:, 0]
    assert np.allclose(damped_pinv_row(h, 1.0, 1.0), exact, rtol=1e-14, atol=0)
    for scale in (1e-2, 1e-4, 1e-8, 0.0):
        hp = damped_pinv_row(scale * h / np.linalg.norm(h), 1.0, 0.5)
        assert np.linalg.norm(hp) <= 1.0 / (2 * 0.5) + 1e-12  # |h^+| <= 1 / (2 rho_max)


def test_feedback_form_with_true_a_and_unit_gain_is_eq13_with_measured_momentum(robot):
    """Eq. (19) form with a = H_omega_phi^T / H_omega, k = 1: exactly Eq. (13) (method.md §3.3)."""
    mmap = MomentumMap(robot)
    pi = PayloadInertia.from_payload_params(robot, PAYLOAD)
    xi_dot = np.ones(4)
    for q, v in _states(10, seed=3):
        rows = mmap.rows(q, pi)
        l_cm = float(rows.angular_cm @ v)
        eq13, _ = rns_rates(rows.h_omega_phi, l_cm, xi_dot, EXACT)
        eq19 = feedback_rates(rows.a, v[3:], v[2], xi_dot, 1.0, EXACT)
        assert np.allclose(eq19, eq13, rtol=0, atol=1e-11 * (1 + np.abs(eq13).max()))


def test_reference_integrator_integrates_and_filters_the_rate_difference():
    dt = 1e-3
    qd = [np.array([1.0, 0.0]), np.array([2.0, 0.0]), np.array([2.0, 0.0])]
    refs = {}
    for mode in ("raw", "omit", "filtered"):
        integ = ReferenceIntegrator(dt, mode, tau=0.01)
        integ.start(np.zeros(2))
        refs[mode] = [integ.step(k * dt, x) for k, x in enumerate(qd)]
        assert np.allclose(integ.q_d, dt * np.sum(qd, axis=0), rtol=0, atol=1e-15)
    assert refs["raw"][1].qdd_d[0] == pytest.approx(1000.0)
    assert all(np.all(r.qdd_d == 0) for r in refs["omit"])
    # First-order low-pass of a 1000 rad/s^2 step: dt / (tau + dt) of it on the first sample.
    assert refs["filtered"][1].qdd_d[0] == pytest.approx(1000.0 * dt / (0.01 + dt))
    assert refs["filtered"][0].q_d == pytest.approx(np.zeros(2))


def _numpy_eq19_step(state, a, theta_dot, omega0, xi_dot, k, pinv, floor, s, dt, mode, alpha):
    """The numpy lines the compiled Eq. (19) step replaces (feedback_rates, the ramp, the
    integrator's step and the ramp on qdd_d), as the reference: returns (q_d, qd_d, qdd_d)."""
    q_d, prev, qdd = state
    settings = pinv.with_floor(floor) if floor > 0.0 else pinv
    qd = feedback_rates(a, theta_dot, omega0, xi_dot, k, settings)
    qd = ramp_correction(qd, theta_dot, s)
    if prev is None or mode == "omit":
        qdd = np.zeros_like(qd)
    else:
        raw = (qd - prev) / dt
        qdd = raw if mode == "raw" else qdd + alpha * (raw - qdd)
    ref = (q_d.copy(), qd.copy(), qdd.copy() * (s if s < 1.0 else 1.0))
    state[:] = [q_d + dt * qd, qd.copy(), qdd]
    return ref


@pytest.mark.parametrize("mode", ["filtered", "omit", "raw"])
def test_compiled_eq19_step_equals_the_numpy_lines(mode):
    """``ReferenceIntegrator.step_eq19`` (one compiled call) against numpy's feedback_rates,
    ramp and integration over 200 random steps: damped and undamped a, a floor, the ramp
    (s < 0, in (0, 1), 1), a rate the integrator was told to forget, a = 0."""
    rng = np.random.default_rng(7)
    dt, tau = 1e-3, 0.02
    integ = ReferenceIntegrator(dt, mode, tau)
    integ.start(rng.normal(size=4))
    state = [integ.q_d.copy(), None, np.zeros(4)]
    pinv = PinvSettings(0.05, 0.02)
    for k in range(200):
        a = rng.normal(0.0, 0.05 if k % 3 else 0.005, 4) * (k != 50)
        args = (a, rng.normal(size=4), float(rng.normal()), rng.normal(size=4), 1.3, pinv,
                float(rng.choice([0.0, 0.03, 0.2])), float(rng.choice([-0.5, 0.4, 1.0])))
        if k == 120:  # a capture: the jump is not differentiated
            integ.qd_prev = None
            state[1] = None
        want = _numpy_eq19_step(state, *args, dt, mode, dt / (tau + dt))
        ref = integ.step_eq19(k * dt, *args)
        for got, exp in zip((ref.q_d, ref.qd_d, ref.qdd_d), want, strict=True):
            np.testing.assert_allclose(got, exp, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(integ.q_d, state[0], rtol=1e-13, atol=1e-13)
    assert integ.state()["qd_prev"] is not None
