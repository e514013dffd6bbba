"""Scheme S5 (control/model_based.py): the identified joint-space dynamics, the saturation, and a
closed loop that stays stable with the planner's estimate.

* M*, c* of the in-place payload update equal the Schur complement of a full ``RobotModel``
  rebuild with that payload (Pinocchio crba / nonLinearEffects) to 1e-10, at random states
  and payloads, also after switching payloads back and forth and back to none;
* the saturation keeps the command's direction and freezes the adaptation;
* the controller uses the nominal model until a valid estimate, and ignores invalid ones;
* 10 s of the paper scenario with the payload planner and S5: loose bounds (a wrong sign or
  a model that ignores the estimate breaks them; the tight numbers are in docs/method.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from spacebot_ros.control.model_based import (
    JointSpaceDynamics,
    ModelBasedController,
    direction_saturate,
)
from spacebot_ros.dynamics.model import N_BASE, PayloadParams, RobotModel, RobotParams
from spacebot_ros.dynamics.momentum_map import PayloadInertia
from spacebot_ros.dynamics.plant import Measurement
from spacebot_ros.dynamics.schur_kernels import joint_space, joint_space_diagonal
from spacebot_ros.interfaces import Reference
from spacebot_ros.params import load_params
from spacebot_ros.sim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]
S5_1KHZ = ROOT / "config" / "schemes" / "s5_model_pso_elm_1khz.yaml"


def reduced(model: RobotModel, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reference M*, c*: full symmetric M and C v of a rebuilt model, Schur complement."""
    m, c = model.mass_matrix(q), model.bias_forces(q, v)
    b, j = slice(0, N_BASE), slice(N_BASE, None)
    m_star = m[j, j] - m[j, b] @ np.linalg.solve(m[b, b], m[b, j])
    c_star = c[j] - m[j, b] @ np.linalg.solve(m[b, b], c[b])
    return m_star, c_star


@pytest.fixture
def robot(default_params) -> RobotParams:  # noqa: ANN001
    return RobotParams.from_params(default_params.shared)


def test_the_compiled_schur_complement_reads_the_upper_triangle_only() -> None:
    """``schur_kernels``: M*, c* and diag(M*) of a random SPD M equal numpy's Schur complement
    to round-off, whatever the lower triangle holds (crba fills the upper one)."""
    rng = np.random.default_rng(3)
    for nb, nt in ((3, 4), (6, 7)):
        a = rng.normal(size=(nb + nt, nb + nt))
        m = a @ a.T + (nb + nt) * np.eye(nb + nt)
        c = rng.normal(size=nb + nt)
        ref_m = m[nb:, nb:] - m[nb:, :nb] @ np.linalg.solve(m[:nb, :nb], m[:nb, nb:])
        ref_c = c[nb:] - m[nb:, :nb] @ np.linalg.solve(m[:nb, :nb], c[:nb])
        garbage = np.triu(m) + np.tril(rng.normal(size=m.shape), -1)
        m_star, c_star, diag = np.empty((nt, nt)), np.empty(nt), np.empty(nt)
        joint_space(garbage, c, nb, m_star, c_star)
        joint_space_diagonal(garbage, nb, diag)
        np.testing.assert_allclose(m_star, ref_m, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(c_star, ref_c, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(diag, np.diagonal(ref_m), rtol=1e-12, atol=1e-12)
        assert np.array_equal(m_star, m_star.T)


def test_in_place_payload_equals_full_rebuild(robot: RobotParams) -> None:
    rng = np.random.default_rng(7)
    dyn = JointSpaceDynamics(robot)
    payloads = [PayloadParams(20.0, 5.0, 0.5), PayloadParams(3.0, 0.2, 0.1, 0.3),
                PayloadParams(55.0, 12.0, -0.2, -0.1), None, PayloadParams(20.0, 5.0, 0.5)]
    worst_m = worst_c = 0.0
    for payload in payloads:
        ref_model = RobotModel(robot, payload)
        pi = None if payload is None else PayloadInertia.from_payload_params(robot, payload)
        dyn.set_payload(None if pi is None else pi.as_vector())
        for _ in range(10):
            q = np.r_[rng.normal(size=2), rng.uniform(-np.pi, np.pi, 5)]
            v = rng.normal(size=7)
            m_ref, c_ref = reduced(ref_model, q, v)
            m_star, c_star = dyn(q, v)
            worst_m = max(worst_m, np.abs(m_star - m_ref).max() / np.abs(m_ref).max())
            worst_c = max(worst_c, np.abs(c_star - c_ref).max() / max(np.abs(c_ref).max(), 1.0))
            assert np.allclose(m_star, m_star.T, rtol=0, atol=1e-12)
    assert worst_m < 1e-10 and worst_c < 1e-10, (worst_m, worst_c)


def test_payload_changes_the_dynamics(robot: RobotParams) -> None:
    """The in-place write acts (a no-op model would pass the test above for payload None)."""
    dyn = JointSpaceDynamics(robot)
    q = np.r_[0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0, -np.pi / 2]
    m0, _ = dyn(q, np.zeros(7))
    dyn.set_payload(PayloadInertia.from_payload_params(robot, PayloadParams(20, 5, 0.5))
                    .as_vector())
    m1, _ = dyn(q, np.zeros(7))
    assert m1[3, 3] > 5 * m0[3, 3]  # the payload dominates joint 4's inertia
    assert np.all(np.linalg.eigvalsh(m1 - m0) > -1e-9)  # adding a body adds a PSD term


def test_direction_saturation_scales_uniformly() -> None:
    tau = np.array([1000.0, -250.0, 100.0, 0.0])
    limit = np.full(4, 500.0)
    out, s = direction_saturate(tau, limit)
    assert s == pytest.approx(0.5)
    assert np.allclose(out, tau * 0.5) and np.abs(out).max() == pytest.approx(500.0)
    same, s1 = direction_saturate(tau * 0.1, limit)
    assert s1 == 1.0 and np.array_equal(same, tau * 0.1)


def _numpy_direction_saturate(tau: np.ndarray, limit: np.ndarray) -> tuple[np.ndarray, float]:
    """The saturation as numpy lines (the reference of the compiled one)."""
    ratio = np.maximum.reduce(np.abs(tau) / limit)  # NaN stays NaN
    if not ratio > 1.0:
        return tau, 1.0
    s = 1.0 / ratio
    return np.clip(tau * s, -limit, limit), s


def test_the_compiled_saturation_is_the_numpy_one_with_its_flags() -> None:
    from spacebot_ros.control.law_kernels import direction_saturate_flags

    rng = np.random.default_rng(5)
    limit = np.array([500.0, 300.0, 200.0, 100.0])
    cases = [rng.normal(0.0, 400.0, 4) for _ in range(200)]
    cases += [np.array([np.nan, 1e4, 0.0, 0.0]), np.array([1e4, np.nan, 0.0, 0.0]), np.zeros(4)]
    scaled = 0
    for tau in cases:
        ref, s_ref = _numpy_direction_saturate(tau, limit)
        out, over, s = direction_saturate_flags(tau, limit)
        assert s == s_ref or (math.isnan(s) and math.isnan(s_ref))
        assert np.array_equal(out, ref, equal_nan=True)
        assert np.array_equal(over, np.abs(tau) > limit)
        scaled += s < 1.0
    assert 0 < scaled < len(cases)  # both branches ran


def measurement(theta: np.ndarray, theta_dot: np.ndarray) -> Measurement:
    return Measurement(0.0, 0, theta, theta_dot, np.zeros(3), np.zeros(3), np.zeros(4))


def test_estimate_gating_and_frozen_adaptation(default_params) -> None:  # noqa: ANN001
    params = load_params(
        [ROOT / "config" / "default.yaml", ROOT / "config" / "planner_arns_payload.yaml", S5_1KHZ]
    )
    ctrl = ModelBasedController(params.node("controller"))
    theta = np.array([0.0, np.pi / 2, 0.0, -np.pi / 2])
    est = {"mass": 20.0, "first_moment": [25.0, 0.0], "inertia": 36.25, "valid": False}
    ctrl.set_payload_estimate(est)
    assert not ctrl.estimate_used and np.all(ctrl.dyn.pi == 0)  # invalid: nominal kept
    ctrl.set_payload_estimate({**est, "valid": True})
    assert ctrl.estimate_used and ctrl.dyn.pi[0] == 20.0
    ctrl.set_payload_estimate({**est, "mass": -3.0, "valid": False})
    assert ctrl.dyn.pi[0] == 20.0  # the last valid estimate stays
    # a small error: unsaturated, beta moves; a huge one: saturated, beta frozen
    ref = Reference(0.0, theta + 1e-5, np.zeros(4), np.zeros(4))
    out = ctrl.step(measurement(theta, np.zeros(4)), ref)
    assert not out.saturated.any() and np.abs(ctrl.beta).max() > 0
    beta = ctrl.beta.copy()
    out = ctrl.step(measurement(theta, np.zeros(4)), Reference(0.0, theta + 1.0, np.ones(4),
                                                                np.zeros(4)))
    assert out.saturated.any() and np.abs(out.tau).max() == pytest.approx(500.0)
    assert np.array_equal(ctrl.beta, beta) and ctrl.frozen_steps == 1


def test_s5_terms_read_later_are_those_of_their_step() -> None:
    """ControlOutput.terms is computed on first access (interfaces.LazyTerms); read after beta
    changed in place (what a PSO adoption does once the torque is out) it still holds the
    step's own terms, and M* (u_PD + u_A + u_R) + c* is the applied (unsaturated) torque."""
    params = load_params(
        [ROOT / "config" / "default.yaml", ROOT / "config" / "planner_arns_payload.yaml", S5_1KHZ]
    )
    ctrl = ModelBasedController(params.node("controller"))
    theta = np.array([0.0, np.pi / 2, 0.0, -np.pi / 2])
    ctrl.law.beta = np.random.default_rng(5).normal(size=ctrl.law.beta.shape) * 1e-3
    out = ctrl.step(measurement(theta, np.full(4, 1e-4)),
                    Reference(0.0, theta + 1e-5, np.zeros(4), np.zeros(4)))
    assert not out.saturated.any()
    norm = np.linalg.norm(ctrl.law.beta, axis=1)
    ctrl.law.beta[...] += 1.0
    terms = dict(out.terms)
    assert set(terms) == {"e", "r", "tau_pd", "tau_a", "tau_r", "tau_model", "beta_norm"}
    np.testing.assert_allclose(terms["beta_norm"], norm, rtol=1e-14)
    total = terms["tau_pd"] + terms["tau_a"] + terms["tau_r"] + terms["tau_model"]
    np.testing.assert_allclose(total, out.tau, rtol=1e-9, atol=1e-9)
    np.testing.assert_array_equal(terms["e"], theta - (theta + 1e-5))


def test_lambda_follows_the_estimated_payload_mass() -> None:
    """S5's preset: Lambda 40 with no valid estimate (no payload) and up to 3 kg, gains.Lambda
    (20) from 8 kg on, linear between; and the law uses it (r = ed + Lambda e)."""
    params = load_params(
        [ROOT / "config" / "default.yaml", ROOT / "config" / "planner_arns_payload.yaml", S5_1KHZ]
    )
    ctrl = ModelBasedController(params.node("controller"))
    assert np.all(ctrl.law.Lambda == 40.0)  # nothing identified yet: treated as no payload
    est = {"first_moment": [1.0, 0.0], "inertia": 2.0, "valid": True}
    for mass, want in ((2.0, 40.0), (5.5, 30.0), (8.0, 20.0), (20.0, 20.0), (1.0, 40.0)):
        ctrl.set_payload_estimate({**est, "mass": mass})
        assert np.allclose(ctrl.law.Lambda, want), mass
    e = np.full(4, 1e-3)
    _, _, r, _, _ = ctrl.law._common(e, np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4))
    assert np.allclose(r, 40.0 * e)
    off = load_params([ROOT / "config" / "default.yaml", ROOT / "config" /
                       "planner_arns_payload.yaml", S5_1KHZ],
                      {"controller": {"model.light_lambda": 0.0}})
    plain = ModelBasedController(off.node("controller"))
    plain.set_payload_estimate({**est, "mass": 1.0})
    assert np.all(plain.law.Lambda == 20.0)  # 0: gains.Lambda always


def test_s5_closed_loop_stable_over_10_s_with_the_estimate() -> None:
    params = load_params(
        [ROOT / "config" / "default.yaml", ROOT / "config" / "planner_arns_payload.yaml", S5_1KHZ],
        {"/**": {"run.duration": 10.0, "run.metrics_window": [5.0, 10.0]}},
    )
    sim = Simulator(params)
    res = sim.run(bag_root=None)
    assert np.all(np.isfinite(res.final_q)) and np.all(np.isfinite(res.final_v))
    assert sim.controller.estimate_used and sim.controller.estimate_updates > 1000
    rms = np.asarray(res.metrics["tracking_error_deg"]["rms"])
    assert np.all(rms < 0.05), rms  # measured <= 0.004 deg over 5-40 s
    assert res.metrics["omega0_deg_s"]["mean_abs"][0] < 0.05  # measured 0.003 deg/s
    m_est = sim.planner.payload_estimate()["mass"]
    assert abs(m_est - 20.0) < 1.0, m_est


def test_s5_without_the_arns_planner_is_refused() -> None:
    """The controller node waits for the planner's PayloadEstimate: a planner that sends none
    is bad input, named before anything starts."""
    from spacebot_ros.params import ConfigError

    with pytest.raises(ConfigError, match="s5_model_pso_elm.*planner.kind = 'hold'"):
        load_params([ROOT / "config" / "default.yaml", S5_1KHZ])


def test_the_fused_s5_torque_equals_the_numpy_path() -> None:
    """``s5_kernels.s5_torque`` (one compiled call) against the Python lines it replaces -
    ``dyn(q, v)``, ``_robust_scale``, ``_scaled``, ``_torque`` - over random states, on the
    nominal model and on an estimate (robust bound scaled), saturated and not: torque, flags,
    beta and the terms to round-off."""
    params = load_params(
        [ROOT / "config" / "default.yaml", ROOT / "config" / "planner_arns_payload.yaml", S5_1KHZ]
    )
    fused, plain = (ModelBasedController(params.node("controller")) for _ in range(2))
    assert fused._fused
    plain._fused = False
    rng = np.random.default_rng(11)
    est = {"mass": 12.0, "first_moment": [14.0, 1.0], "inertia": 20.0, "valid": True}
    saturated = 0
    for k in range(60):
        if k == 20:  # from here on the identified model, with the robust bound scaled
            for ctrl in (fused, plain):
                ctrl.set_payload_estimate(est)
        theta, dtheta = rng.uniform(-np.pi, np.pi, 4), rng.normal(0.0, 0.3, 4)
        ref = Reference(0.0, theta + rng.normal(0.0, 0.02 if k % 4 else 0.5, 4),
                        rng.normal(0.0, 0.3, 4), rng.normal(0.0, 1.0, 4))
        meas = Measurement(0.0, k, theta, dtheta, rng.uniform(-1, 1, 3), rng.normal(0, .1, 3),
                           np.zeros(4))
        a, b = fused.step(meas, ref), plain.step(meas, ref)
        np.testing.assert_allclose(a.tau, b.tau, rtol=1e-12, atol=1e-9)
        np.testing.assert_array_equal(a.saturated, b.saturated)
        for name in ("tau_r", "tau_model", "tau_pd", "tau_a"):
            np.testing.assert_allclose(a.terms[name], b.terms[name], rtol=1e-11, atol=1e-9)
        np.testing.assert_allclose(fused.law.beta, plain.law.beta, rtol=1e-12, atol=1e-15)
        saturated += bool(a.saturated.any())
    assert fused.estimate_used and 0 < saturated < 60
    assert fused.frozen_steps == plain.frozen_steps
