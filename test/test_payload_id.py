"""Payload identification from linear and angular momentum conservation (docs/method.md §3.4)."""

from pathlib import Path

import numpy as np
import pytest

from spacebot_ros.control.tracking import ComputedTorqueController
from spacebot_ros.dynamics.model import PayloadParams, RobotModel, RobotParams
from spacebot_ros.dynamics.momentum_map import MomentumMap, PayloadInertia
from spacebot_ros.dynamics.plant import Plant
from spacebot_ros.factory import make_planner
from spacebot_ros.identification.payload import PayloadIdentifier
from spacebot_ros.params import load_params
from spacebot_ros.planning.rns import measured_q, measured_v

DEFAULT_YAML = Path(__file__).resolve().parents[1] / "config" / "default.yaml"


def _loop(params, steps, identifiers, snapshot=None):
    """Close the loop (ARNS nominal + computed torque) and feed every identifier each step."""
    plant = Plant(params.node("plant"))
    planner = make_planner(params.node("planner"))
    controller = ComputedTorqueController(params.node("controller"))
    meas = plant.measure()
    for k in range(steps):
        for ident in identifiers:
            ident.update(measured_q(meas), measured_v(meas))
        if snapshot is not None:
            snapshot(k, plant)
        ref = planner.step(meas)
        meas = plant.step(controller.step(meas, ref).tau)
    return plant


def _params(**plant):
    return load_params(
        [DEFAULT_YAML],
        {
            "planner": {"kind": "arns", "reading": "nominal"},
            "controller": {"torque_limit": [1000.0] * 4},
            "plant": plant,
        },
    )


def _rel_errors(est: PayloadInertia, truth: PayloadInertia) -> dict[str, float]:
    return {
        "m": abs(est.mass - truth.mass) / truth.mass,
        "mc": float(
            np.linalg.norm(np.subtract(est.first_moment, truth.first_moment))
            / np.linalg.norm(truth.first_moment)
        ),
        "I": abs(est.inertia_cm - truth.inertia_cm) / truth.inertia_cm,
    }


def test_payload_momentum_is_linear_in_its_inertial_parameters(default_params):
    robot = RobotParams.from_params(default_params.shared)
    payload = PayloadParams(20.0, 5.0, 0.5, 0.13)
    truth = RobotModel(robot, payload)
    pi = PayloadInertia.from_payload_params(robot, payload).as_vector()
    mmap = MomentumMap(robot)
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = np.r_[rng.uniform(-5, 5, 2), rng.uniform(-np.pi, np.pi, 5)]
        v = rng.normal(0, 1, 7)
        y, p_nom, l_nom = mmap.payload_regressor(q, v)
        mom = truth.momentum(q, v)
        total = np.r_[p_nom, l_nom] + y @ pi
        want = np.r_[mom.linear, mom.angular_origin]
        assert np.abs(total - want).max() <= 1e-12 * (1 + np.abs(want).max())


def test_noise_free_run_recovers_mass_first_moment_and_inertia_to_1e_6():
    """Plain RLS with a weak prior (delta = 1e8) on 1 s of a noise-free closed-loop run."""
    params = _params()
    robot = RobotParams.from_params(params.shared)
    truth = PayloadInertia.from_payload_params(
        robot, PayloadParams.from_params(params.node("plant"))
    )
    ident = PayloadIdentifier(MomentumMap(robot), "rls", delta=1e8)
    plant = _loop(params, 1000, [ident])
    errors = _rel_errors(ident.payload, truth)
    assert max(errors.values()) <= 1e-6, errors
    mom = plant.momentum()  # conserved: the identified P0, L0 are the run's momenta
    assert np.linalg.norm(ident.p0 - mom.linear) <= 1e-6 * np.linalg.norm(mom.linear)
    assert ident.l0 == pytest.approx(mom.angular_origin, rel=1e-6)


def test_after_a_capture_sw_rls_finds_the_new_payload_and_rls_lags():
    """Capture at 1 s; at 2.5 s SW-RLS (u = 500 steps) holds only post-capture data."""
    params = _params(**{"payload.mode": "capture", "payload.capture_time": 1.0})
    params = params.with_overrides({"/**": {"run.duration": 3.0}})
    robot = RobotParams.from_params(params.shared)
    truth = PayloadInertia.from_payload_params(
        robot, PayloadParams.from_params(params.node("plant"))
    )
    mmap = MomentumMap(robot)
    sw = PayloadIdentifier(mmap, "sw_rls", window=500, delta=1e6)
    rls = PayloadIdentifier(mmap, "rls", delta=1e6)
    _loop(params, 2500, [sw, rls])
    e_sw, e_rls = (_rel_errors(i.payload, truth) for i in (sw, rls))
    assert max(e_sw.values()) <= 1e-4, e_sw
    assert e_rls["m"] >= 0.05, e_rls  # a mixture of 1 s with no payload and 1.5 s with it


def test_payload_identifier_state_round_trip_continues_identically():
    params = _params()
    robot = RobotParams.from_params(params.shared)
    mmap = MomentumMap(robot)
    a = PayloadIdentifier(mmap, "sw_rls", window=50, delta=1e6)
    samples = []
    _loop(
        params,
        200,
        [a],
        snapshot=lambda k, plant: samples.append((plant.state.q.copy(), plant.state.v.copy())),
    )
    # Replay: a fresh identifier fed the first 120 samples, its state copied into a third one.
    b = PayloadIdentifier(mmap, "sw_rls", window=50, delta=1e6)
    for q, v in samples[:120]:
        b.update(q, v)
    c = PayloadIdentifier(mmap, "sw_rls", window=50, delta=1e6)
    c.load_state(b.state())
    for q, v in samples[120:]:
        b.update(q, v)
        c.update(q, v)
    assert np.array_equal(b.estimate, c.estimate)
    assert np.allclose(b.estimate, a.estimate, rtol=1e-12, atol=0)


def test_the_compiled_steps_load_when_the_reading_is_built_not_at_its_first_absorb(
        default_params, monkeypatch):
    """The identifier is built at the first ``absorb`` (its prior is that sample's momenta):
    loading the compiled steps there stalled a loop's first step by ~0.1 s. They load when
    the reading is built, before any loop starts."""
    from spacebot_ros.identification import momentum_reading

    calls = []
    monkeypatch.setattr(momentum_reading.normal_kernels, "warm_up", lambda: calls.append(1))
    mmap = MomentumMap(RobotParams.from_params(default_params.shared))
    PayloadIdentifier(mmap, "sw_rls", window=10)
    assert calls == [1]
    PayloadIdentifier(mmap, "forgetting", lam=0.99, pn_max=10.0)  # recursive: nothing compiled
    assert calls == [1]
