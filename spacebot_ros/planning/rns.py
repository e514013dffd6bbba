"""Reactionless null-space (RNS) planning, Eq. (13), open loop, and the pieces ARNS shares.

Eq. (13): ``qdot_d = H_omega_phi^+ (L0 - r_g x P0) + (I - H_omega_phi^+ H_omega_phi) xi_dot``.
With the true H this keeps omega0 = 0: H_omega 0 + H_omega_phi qdot_d = L0 - r_g x P0 is Eq. (12),
and the null-space term changes no momentum. "Open loop": L0 and P0 are taken once, from the
first measurement through the planner's model, and omega0 is never fed back.

Also here, because the feedback planner (``arns``) uses them too:

* ``damped_pinv_row`` (re-exported from ``momentum_map``): the pseudo-inverse of the 1 x n row
  H_omega_phi, exact away from the singular case |H_omega_phi| -> 0, damped near it;
* ``feedback_rates``: the Eq. (19) feedback form adopted here (docs/method.md §3.3);
* ``ReferenceIntegrator``: integrates q_d, supplies a filtered qddot_d (the pitfall of spec
  section 4), with its state explicit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from spacebot_ros.dynamics.model import PayloadParams, RobotParams
from spacebot_ros.dynamics.momentum_map import (
    MomentumMap,
    MomentumRows,
    PayloadInertia,
    damped_pinv_row,
)
from spacebot_ros.dynamics.plant import Measurement
from spacebot_ros.interfaces import Reference
from spacebot_ros.planning import eq19_kernels

__all__ = [
    "PinvSettings",
    "ReferenceIntegrator",
    "RnsPlanner",
    "damped_pinv_row",
    "feedback_rates",
    "measured_q",
    "measured_v",
    "rns_rates",
]

QDD_MODES = ("filtered", "omit", "raw")


def measured_q(meas: Measurement) -> np.ndarray:
    """Generalized coordinates [x0, y0, alpha, theta] from a measurement (shared, read-only:
    ``Measurement.planar_q``)."""
    return meas.planar_q


def measured_v(meas: Measurement) -> np.ndarray:
    """Generalized velocities [v0x, v0y, omega0, thetadot] from a measurement (shared,
    read-only: ``Measurement.planar_v``)."""
    return meas.planar_v


@dataclass(frozen=True)
class PinvSettings:
    """Damping of the row pseudo-inverse, in absolute units of the row it is applied to.

    ``threshold``: below this norm the damping starts; ``max_damping``: rho at norm 0.
    """

    threshold: float
    max_damping: float

    def with_floor(self, norm: float) -> PinvSettings:
        """Settings whose threshold and maximum damping are at least ``norm``."""
        return PinvSettings(max(self.threshold, norm), max(self.max_damping, norm))

    def pinv(self, h: np.ndarray) -> np.ndarray:
        return damped_pinv_row(h, self.threshold, self.max_damping)

    @classmethod
    def relative(cls, params: Mapping[str, Any], reference_norm: float) -> PinvSettings:
        """From the planner's ``pinv.*`` parameters, relative to a reference row norm."""
        return cls(
            params["pinv.threshold"] * reference_norm, params["pinv.max_damping"] * reference_norm
        )


def rns_rates(
    h_omega_phi: np.ndarray, l_cm: float, xi_dot: np.ndarray, pinv: PinvSettings
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (13): joint rates that keep omega0 = 0 for angular momentum L_cm = L0 - r_g x P0.

    Returns (qdot_d, null-space term (I - H^+ H) xi_dot).
    """
    h_pinv = pinv.pinv(h_omega_phi)
    null = xi_dot - h_pinv * float(h_omega_phi @ xi_dot)
    return h_pinv * l_cm + null, null


def feedback_rates(
    a_hat: np.ndarray,
    theta_dot: np.ndarray,
    omega0: float,
    xi_dot: np.ndarray,
    k_omega: float,
    pinv: PinvSettings,
) -> np.ndarray:
    """Eq. (19) in the feedback form adopted here (docs/method.md §3.3).

    ``qdot_d = thetadot + k_omega a^+ omega0 + (I - a^+ a^T)(xi_dot - thetadot)`` with
    a = H_omega_phi^T / H_omega from ``omega0 = c - a^T thetadot``. For k_omega = 1 and the
    true a this is Eq. (13) with the measured L_cm (a^+ omega0 = H^+ H_omega omega0 is the
    paper's K2 omega0 of Eq. 16), so it needs no L0, P0 and no model of c.

    Evaluated as ``xi_dot + a^+ (k_omega omega0 - a^T (xi_dot - thetadot))``: the same
    expression with thetadot + (xi_dot - thetadot) = xi_dot collected (four small-array
    operations instead of seven; only the round-off differs).
    """
    a_pinv = pinv.pinv(a_hat)
    w = xi_dot - theta_dot
    return xi_dot + a_pinv * (k_omega * omega0 - float(a_hat @ w))


class ReferenceIntegrator:
    """q_d(k+1) = q_d(k) + dt qdot_d(k); qddot_d from the difference of qdot_d, per ``mode``.

    Under Eq. (19) qdot_d contains the measured thetadot, so its difference contains the
    measured thetaddot: fed forward raw it is positive acceleration feedback (docs/method.md §3.3).
    ``filtered`` (default) passes the difference through a first-order low-pass of time
    constant ``tau``; ``omit`` feeds zero; ``raw`` is the unfiltered difference (ablation only).
    The step is one compiled call (``eq19_kernels.integrate``) on the integrator's own arrays;
    ``qd_prev`` is None until the first step and after ``qd_prev = None`` (a jump not to be
    differentiated).
    """

    def __init__(self, dt: float, mode: str = "filtered", tau: float = 0.05) -> None:
        if mode not in QDD_MODES:
            raise ValueError(f"qdd mode {mode!r}; allowed: {', '.join(QDD_MODES)}")
        self.dt = float(dt)
        self.mode = mode
        self.mode_code = QDD_MODES.index(mode)  # eq19_kernels.FILTERED, OMIT, RAW
        self.tau = float(tau)
        self._alpha = self.dt / (self.tau + self.dt) if self.tau > 0.0 else 1.0
        self.q_d: np.ndarray | None = None
        self._prev = np.zeros(0)
        self.has_prev = False
        self.qdd: np.ndarray | None = None
        eq19_kernels.warm_up()  # before any loop's first step (once per process)

    @property
    def started(self) -> bool:
        return self.q_d is not None

    @property
    def qd_prev(self) -> np.ndarray | None:
        """The previous step's qdot_d (read-only view), None if there is none."""
        return self._prev if self.has_prev else None

    @qd_prev.setter
    def qd_prev(self, value: np.ndarray | None) -> None:
        self.has_prev = value is not None
        if value is not None:
            self._prev = np.array(value, float)

    def start(self, q0: np.ndarray) -> None:
        self.q_d = np.array(q0, float)
        self._prev = np.zeros_like(self.q_d)
        self.has_prev = False
        self.qdd = np.zeros_like(self.q_d)

    def step(self, t: float, qd_d: np.ndarray) -> Reference:
        """The reference for this step; advances q_d for the next one."""
        assert self.q_d is not None, "start() first"
        n = self.q_d.shape[0]
        ref = Reference(t, np.empty(n), np.empty(n), np.empty(n))
        eq19_kernels.integrate(self.q_d, self._prev, self.qdd, self.has_prev,
                               np.asarray(qd_d, float), self.dt, self.mode_code, self._alpha,
                               ref.q_d, ref.qd_d, ref.qdd_d)
        self.has_prev = True
        return ref

    def step_eq19(self, t: float, a: np.ndarray, theta_dot: np.ndarray, omega0: float,
                  xi_dot: np.ndarray, k_omega: float, pinv: PinvSettings, floor: float,
                  s: float) -> Reference:
        """``feedback_rates`` (damping at least ``floor``: ``PinvSettings.with_floor``), the
        ramp by s, and ``step``, in one compiled call (``eq19_kernels.eq19_reference``)."""
        assert self.q_d is not None, "start() first"
        n = self.q_d.shape[0]
        ref = Reference(t, np.empty(n), np.empty(n), np.empty(n))
        eq19_kernels.eq19_reference(
            a, theta_dot, omega0, xi_dot, k_omega, max(pinv.threshold, floor),
            max(pinv.max_damping, floor), s, self.q_d, self._prev, self.qdd, self.has_prev,
            self.dt, self.mode_code, self._alpha, ref.q_d, ref.qd_d, ref.qdd_d)
        self.has_prev = True
        return ref

    def state(self) -> dict[str, Any]:
        cp = lambda x: None if x is None else x.copy()
        return {"q_d": cp(self.q_d), "qd_prev": cp(self.qd_prev), "qdd": cp(self.qdd)}

    def load_state(self, state: Mapping[str, Any]) -> None:
        cp = lambda x: None if x is None else np.array(x, float)
        self.q_d, self.qdd = cp(state["q_d"]), cp(state["qdd"])
        prev = cp(state["qd_prev"])
        self.has_prev = prev is not None
        self._prev = prev if prev is not None else (
            np.zeros(0) if self.q_d is None else np.zeros_like(self.q_d))


class RnsPlanner:
    """Open-loop RNS (Eq. 13) on the nominal model, or - given ``payload`` - the oracle.

    ``payload`` is the true payload, handed in code by a comparison: the one place a planner
    may see the truth (method.md §3.4); the planner's ``label`` says which it is. L0 and P0 come
    from the first measurement through the planner's model; r_g is its CoM at the measured q.
    For a capture scenario the oracle is also told ``capture_time``: it plans on the payload-free
    model before it and, from the first post-capture measurement on, on the model with the
    payload, re-taking L0 and P0 there (the merge conserves them, so these are the true ones).
    """

    def __init__(
        self,
        params: Mapping[str, Any],
        payload: PayloadParams | None = None,
        capture_time: float | None = None,
    ) -> None:
        self.robot = RobotParams.from_params(params)
        self.mmap = MomentumMap(self.robot)
        self.true_payload = (
            None if payload is None else PayloadInertia.from_payload_params(self.robot, payload)
        )
        self.capture_time = capture_time
        self.dt = float(params["run.dt"])
        self.label = "rns_open_loop[ORACLE: true payload]" if payload else "rns_open_loop[nominal]"
        self.xi_dot = np.asarray(params["xi_dot"], float)
        q0 = np.r_[
            params["initial.base_position"], params["initial.alpha"], params["initial.theta"]
        ].astype(float)
        self.pinv = PinvSettings.relative(
            params, float(np.linalg.norm(self.mmap.rows(q0, self.true_payload).h_omega_phi))
        )
        self.integrator = ReferenceIntegrator(self.dt, params["qdd.mode"], params["qdd.tau"])
        self.p0: np.ndarray | None = None
        self.l0 = math.nan
        self.switched = capture_time is None
        self._last_rows: MomentumRows | None = None
        self._last_meas: Measurement | None = None

    @property
    def payload(self) -> PayloadInertia | None:
        """The payload the planner's model holds now (None: the nominal model)."""
        return self.true_payload if self.switched else None

    def step(self, meas: Measurement) -> Reference:
        """Eq. (13) at the measured configuration with the held L0, P0."""
        q = measured_q(meas)
        if not self.switched and meas.t > self.capture_time + 0.5 * self.dt:
            self.switched = True
            self.p0 = None  # re-take L0, P0 through the post-capture model
        rows = self.mmap.rows(q, self.payload)
        if self.p0 is None:
            v = measured_v(meas)
            self.p0 = rows.linear @ v
            self.l0 = float(rows.angular_origin @ v)
        if not self.integrator.started:
            self.integrator.start(meas.theta)
        qd_d, _ = rns_rates(
            rows.h_omega_phi, rows.l_cm_from_momentum(self.p0, self.l0), self.xi_dot, self.pinv
        )
        self._last_rows, self._last_meas = rows, meas
        return self.integrator.step(meas.t, qd_d)

    def state(self) -> dict[str, Any]:
        """Everything the planner carries from step to step (copies)."""
        return {
            "p0": None if self.p0 is None else self.p0.copy(),
            "l0": self.l0,
            "switched": self.switched,
            "integrator": self.integrator.state(),
        }

    def load_state(self, state: Mapping[str, Any]) -> None:
        """Restore a state produced by ``state``."""
        self.p0 = None if state["p0"] is None else np.array(state["p0"], float)
        self.l0 = float(state["l0"])
        self.switched = bool(state["switched"])
        self.integrator.load_state(state["integrator"])

    def diagnostics(self) -> dict[str, Any]:
        """IdentifierState fields: theta_hat = (c, a) of the planner's model, nothing identified."""
        return _model_diagnostics(
            "none",
            "nominal" if self.true_payload is None else "oracle",
            self._last_rows,
            self._last_meas,
        )


def _model_diagnostics(
    kind: str, reading: str, rows: MomentumRows | None, meas: Measurement | None
) -> dict[str, Any]:
    """(c, a) of a model at the last measurement, in the IdentifierState layout."""
    if rows is None or meas is None:
        theta = np.zeros(0)
    else:
        a = rows.a
        theta = np.r_[meas.omega0 + float(a @ meas.theta_dot), a]
    return {
        "kind": kind,
        "reading": reading,
        "theta_hat": theta.reshape(-1, 1),
        "rows": len(theta),
        "cols": 1,
        "eps1": np.zeros(0),
        "eps2": np.zeros(0),
        "trace_pn": 0.0,
        "n_samples": 0,
    }
