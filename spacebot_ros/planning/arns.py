"""Adaptive reactionless planner (ARNS, paper section 3.1) in the Eq. (19) feedback form.

``qdot_d = thetadot + k_omega a^+ omega0 + (I - a^+ a^T)(xi_dot - thetadot)`` (docs/method.md §3.3;
``rns.feedback_rates``), with a = H_omega_phi^T / H_omega from ``omega0 = c - a^T thetadot``
(angular momentum about the system CoM is conserved in the plane, c = L_cm / H_omega). The
source of the estimate a-hat is the parameter ``reading``:

* ``nominal`` - the nominal model's a at the measured q; no identification (ablation);
* ``theta`` - the paper's reading: an identifier (RLS / forgetting / SW-RLS Eq. 18) on the
  measured regression ``omega0 = [1, -thetadot] . [c; a]`` (Eq. 17 with Psi = [1, -thetadot],
  Phi = omega0, Theta = [c; a]), regularized toward the nominal (c, a) by the identifier's
  prior PN(0) = delta I; Theta-hat, eps1, eps2 are reported for Fig. 7;
* ``payload`` - the physically grounded reading: identify the payload's inertial parameters
  with P0, L0 from momentum conservation (``payload_id``), rebuild the momentum map from them
  (``momentum_map``) and take a from it.

The planner integrates q_d and supplies a filtered qddot_d (``rns.ReferenceIntegrator``). Its
whole state is explicit (``state``/``load_state``) so that the planner node and the in-process
simulator step it alike; ``diagnostics`` returns the fields of spacebot_msgs/IdentifierState.
Only the nominal model is known here: the true payload never reaches this class.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from spacebot_ros.dynamics.model import RobotParams
from spacebot_ros.dynamics.momentum_map import MomentumMap
from spacebot_ros.dynamics.plant import Measurement
from spacebot_ros.identification.payload import PayloadIdentifier
from spacebot_ros.identification.theta import ThetaIdentifier, identifier_options
from spacebot_ros.interfaces import Reference
from spacebot_ros.planning.eq19_kernels import residual_exceeds
from spacebot_ros.planning.nullspace import SingularityAvoidance, payload_weight
from spacebot_ros.planning.rns import (
    PinvSettings,
    ReferenceIntegrator,
    measured_q,
    measured_v,
)

READINGS = ("nominal", "theta", "payload")
RESIDUAL_ALPHA = 0.2  # per-step low-pass of the change detector (~5 steps)


def capture_detected(residual: np.ndarray, eps1: np.ndarray, threshold: float) -> bool:
    """The payload readings' change detector (planar and 3-D): low-pass ``residual`` in place
    towards this step's a priori linear-momentum residuals (the first ``len(residual)`` rows of
    ``eps1``) and say whether it exceeds ``threshold`` (0 = off): the momentum no longer fits
    the estimate, as after a capture. Low-passed over ~5 steps so white sensor noise averages
    out while a capture's residual persists."""
    # one compiled call (as numpy and Python floats it was ~3 µs a step)
    return residual_exceeds(residual, eps1, RESIDUAL_ALPHA, threshold)


MSG_KIND = {"rls": "rls", "forgetting": "rls_forgetting", "sw_rls": "sw_rls"}  # IdentifierState


def ramp_correction(qd_d: np.ndarray, theta_dot: np.ndarray, s: float) -> np.ndarray:
    """Eq. (19) with its correction phased in: thetadot + s (qdot_d - thetadot), s in [0, 1].

    Under Eq. (19) qdot_d = thetadot + delta, delta = k_omega a^+ omega0 +
    (I - a^+ a^T)(xi_dot - thetadot): the velocity change the planner asks for. The tracking
    loop answers a velocity error delta with an acceleration (K + Lambda) delta; at the start
    (qdot_d(0) != thetadot(0)) and after a capture (omega0 and thetadot jump) delta is of order
    1 rad/s, i.e. ~10^4 N m on the payload joint. Scaling by a ramp s = (t - t_event) / T keeps
    delta's direction - a^T (qdot_d - thetadot) = s k_omega omega0, the reactionless objective
    with a smaller gain, and the null-space part stays in the null space - and the peak
    acceleration falls to ~0.6 delta sqrt((K + Lambda) / T) (delta decays as
    exp(-(K + Lambda) t^2 / 2T) while s grows); s = 1 after T: Eq. (19) unchanged.
    The planner's step applies it compiled (``eq19_kernels.feedback_rates``); these numpy
    lines are the reference its test compares against.
    """
    if s >= 1.0:
        return qd_d
    return theta_dot + max(s, 0.0) * (qd_d - theta_dot)


def physical(pi: np.ndarray) -> bool:
    """m > 0 and the inertia about the payload's own CoM, J - |h|^2 / m, > 0."""
    m, hx, hy, J = map(float, pi)
    return m > 0.0 and J - (hx * hx + hy * hy) / m > 0.0


class ArnsPlanner:
    """Eq. (19) feedback planner; ``reading`` and ``identifier.kind`` select where a-hat comes from.

    ``params`` is the planner node's view (shared keys, for the nominal robot and the initial
    state, plus the planner section).
    """

    def __init__(self, params: Mapping[str, Any]) -> None:
        self.reading = params["reading"]
        if self.reading not in READINGS:
            raise ValueError(f"reading {self.reading!r}; allowed: {', '.join(READINGS)}")
        self.identifier_kind = params["identifier.kind"]
        self.robot = RobotParams.from_params(params)
        self.n = self.robot.n_joints
        self.dt = float(params["run.dt"])
        self.mmap = MomentumMap(self.robot)
        self.xi_dot = np.asarray(params["xi_dot"], float)
        self.k_omega = float(params["k_omega"])
        self.theta_prior = params["theta.prior"]
        self.theta_form = params["theta.form"]
        self.nominal_ratio = float(params["pinv.nominal_ratio"])
        self.warmup_steps = int(round(float(params["identifier.warmup"]) / self.dt))
        self.ramp_time = float(params["reference.ramp_time"])
        self._event_t = 0.0  # the start (runs begin at t = 0), then each identifier restart
        self.opts = identifier_options(params)
        q0 = np.r_[
            params["initial.base_position"], params["initial.alpha"], params["initial.theta"]
        ].astype(float)
        a_ref = float(np.linalg.norm(self.mmap.rows(q0).a))
        self.pinv = PinvSettings.relative(params, a_ref)
        self.avoid = SingularityAvoidance(
            self.mmap, a_ref, float(params["nullspace.on_ratio"]),
            float(params["nullspace.full_ratio"]), float(params["nullspace.gain"]),
            float(params["nullspace.tau"]), self.dt, float(params["nullspace.max_accel"]))
        self.avoid_mass = (float(params["nullspace.mass_full"]),
                           float(params["nullspace.mass_off"]))
        self.integrator = ReferenceIntegrator(self.dt, params["qdd.mode"], params["qdd.tau"])
        ident = "none" if self.reading == "nominal" else self.identifier_kind
        self.label = f"arns[{self.reading}{'' if ident == 'none' else ', ' + ident}]"
        self.theta_id: ThetaIdentifier | None = None
        self.payload_id: PayloadIdentifier | None = None
        if self.reading == "payload":
            opts = {**self.opts, "delta": float(params["payload.delta"]),
                    "form": params["identifier.form"]}
            self.payload_id = PayloadIdentifier(self.mmap, self.identifier_kind, **opts)
        # S5's estimate: the planner's identifier, or a second, longer-window SW-RLS
        self.estimate_kind = params["estimate.identifier"]
        self.estimate_min_steps = int(params["estimate.min_steps"])
        self.estimate_id: PayloadIdentifier | None = None
        if self.reading == "payload" and self.estimate_kind != "planner":
            opts = {**self.opts, "delta": float(params["payload.delta"]),
                    "window": int(params["estimate.window"]), "form": params["identifier.form"]}
            self.estimate_id = PayloadIdentifier(self.mmap, self.estimate_kind, **opts)
        self._idents = [p for p in (self.payload_id, self.estimate_id) if p is not None]
        self.a_hat = np.zeros(self.n)
        self._last_omega0, self._last_theta_dot = 0.0, np.zeros(self.n)
        self.steps = 0
        self.fallbacks = 0  # payload reading: steps where the rebuilt model was unphysical
        self._last_t = 0.0
        self._estimate_valid = False
        self.reset_residual = float(params["estimate.reset_residual"])
        self.resets = 0  # identifier restarts on a momentum residual above reset_residual
        self._residual = np.zeros(2)  # low-passed a priori residual of P (change detection)
        self._since_reset = 0
        self._read_estimates()

    # ------------------------------------------------------------------ the step
    def step(self, meas: Measurement) -> Reference:
        """Identify from this measurement, then plan qdot_d by Eq. (19) and integrate q_d."""
        if not self.integrator.started:
            self.integrator.start(meas.theta)
        self._last_t = meas.t
        q = measured_q(meas)
        self.a_hat, a_nom, identified = self._a_hat(meas, q)
        self._last_omega0, self._last_theta_dot = meas.omega0, meas.theta_dot
        # trust bound: an identified row much smaller than the nominal one is damped as if it
        # were the nominal's ``nominal_ratio`` (PinvSettings.with_floor)
        floor = self.nominal_ratio * math.sqrt(float(a_nom @ a_nom)) if identified else 0.0
        xi_dot = self.xi_dot
        if self.avoid.enabled:  # near a singular a: steer the null-space drift away from it
            xi_dot = self.avoid.xi_dot(xi_dot, q, self.a_hat,
                                       self._a_of(identified), self._light_weight())
        s = 1.0
        if self.ramp_time > 0.0:  # Eq. (19)'s correction phased in (ramp_correction)
            s = min(max((meas.t - self._event_t) / self.ramp_time, 0.0), 1.0)
        self.steps += 1
        # Eq. (19), the ramp (on qdot_d and on qdd_d, which holds the measured thetaddot) and
        # the integration in one compiled call (feedback_rates, ramp_correction, integrator.step)
        return self.integrator.step_eq19(meas.t, self.a_hat, meas.theta_dot, meas.omega0,
                                         xi_dot, self.k_omega, self.pinv, floor, s)

    def _light_weight(self) -> float:
        """``payload_weight`` of the estimated mass (S5's estimate: the smoother one; 0 kg
        until it is valid, i.e. the nominal model's "no payload")."""
        mass = self._est_pi[0] if self._estimate_valid else 0.0  # [0.0] * 4 without a reading
        return payload_weight(mass, *self.avoid_mass)

    def _read_estimates(self) -> None:
        """Read the identifiers' payload parts once a step (each read is a copy): the planner
        identifier's pi for Eq. (19)'s model, S5's estimate's for its validity, the avoidance's
        mass gate and ``payload_estimate`` (Python floats)."""
        self._pid_pi = np.zeros(4) if self.payload_id is None else self.payload_id.pi
        # S5's estimate: its own identifier if it has one (only beside a payload_id), else the
        # planner's; zeros without a reading
        est_pi = self._pid_pi if self.estimate_id is None else self.estimate_id.pi
        self._est_pi = est_pi.tolist()

    def _a_of(self, identified: bool):  # noqa: ANN202
        """a(q) of the model Eq. (19) uses this step: nominal + pi-hat (payload), else nominal.

        (The theta reading has no model of a's configuration dependence: its gradient is the
        nominal one.)
        """
        if identified and self.reading == "payload":
            assert self.payload_id is not None
            pi = self._pid_pi
            return lambda mm, q: mm.a_pair(q, pi)[1]
        return lambda mm, q: mm.a_nominal(q)

    def _a_hat(self, meas: Measurement, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
        """(a-hat for Eq. 19, the nominal a at the measured q, whether a-hat is identified)."""
        use_id = self.steps >= self.warmup_steps
        if self.reading == "payload":
            assert self.payload_id is not None
            v = measured_v(meas)
            idents = self._idents
            rows = self.mmap.payload_rows(q, v)  # the same rows for both identifiers
            for ident in idents:
                ident.absorb(*rows)
            self._since_reset += 1
            # change detection on the linear momentum's rows only (capture_detected), not the
            # L row: L about the origin carries |r| x the velocity noise, and the base drifts
            # metres from the origin over a run
            if capture_detected(self._residual, idents[-1].eps1, self.reset_residual):
                # the momentum no longer fits (a capture): forget the old rows, restart here
                self.resets += 1
                self._since_reset = 1
                self._residual = np.zeros(2)
                self._event_t = meas.t  # and phase Eq. (19)'s correction in again
                if self.ramp_time > 0.0:
                    # the merge made thetadot jump: do not differentiate the jump into qdd_d
                    self.integrator.qd_prev = None
                for ident in idents:
                    ident.restart()
                    ident.absorb(*rows)
            self._read_estimates()
            # valid once it rests on min_steps of data (not identifier.warmup: the controller
            # should leave the nominal model as soon as the estimate is physical)
            self._estimate_valid = (self._since_reset >= max(self.estimate_min_steps, 1)
                                    and physical(self._est_pi))
            if not use_id:
                return (a := self.mmap.a_nominal(q)), a, False
            try:  # a of the model rebuilt from the estimate (MomentumMap.a_pair: rows_both's a)
                a_nom, a_id, h_omega = self.mmap.a_pair(q, self._pid_pi)
            except ValueError:  # identified total mass not positive
                a_nom, h_omega = self.mmap.a_nominal(q), math.nan
            if not h_omega > 0.0:
                self.fallbacks += 1
                return a_nom, a_nom, False
            return a_id, a_nom, True
        a_nom = self.mmap.a_nominal(q)
        if self.reading == "nominal":
            return a_nom, a_nom, False
        correction = self.theta_form == "correction"
        if self.theta_id is None:
            self.theta_id = ThetaIdentifier(
                self.identifier_kind,
                self.n,
                self._theta_prior(meas, a_nom, correction),
                **self.opts,
            )
        if correction:  # omega0 + a_nom(q)^T thetadot = c - (a - a_nom(q))^T thetadot
            y = meas.omega0 + float(a_nom @ meas.theta_dot)
            a_id = a_nom + self.theta_id.update(meas.theta_dot, y)[1:]
        else:  # absolute, the paper's: omega0 = c - a^T thetadot
            a_id = self.theta_id.update(meas.theta_dot, meas.omega0)[1:]
        return (a_id, a_nom, True) if use_id else (a_nom, a_nom, False)

    def _theta_prior(self, meas: Measurement, a_nom: np.ndarray, correction: bool) -> np.ndarray:
        """Prior mean of [c; a] (absolute) or [c; a - a_nom] (correction), from the nominal."""
        if self.theta_prior == "zero":
            return np.zeros(self.n + 1)
        c = meas.omega0 + float(a_nom @ meas.theta_dot)
        return np.r_[c, np.zeros(self.n)] if correction else np.r_[c, a_nom]

    # ------------------------------------------------------------------ explicit state
    def state(self) -> dict[str, Any]:
        """Everything carried from step to step (copies): integrator, identifier, counters."""
        return {
            "integrator": self.integrator.state(),
            "theta_id": None if self.theta_id is None else self.theta_id.ident.state(),
            "theta_prior": None if self.theta_id is None else self.theta_id.ident.theta0,
            "payload_id": None if self.payload_id is None else self.payload_id.state(),
            "estimate_id": None if self.estimate_id is None else self.estimate_id.state(),
            "a_hat": self.a_hat.copy(),
            "steps": self.steps,
            "fallbacks": self.fallbacks,
            "avoid": (self.avoid.active_steps, self.avoid.b.copy()),
            "estimate": (self._last_t, self._estimate_valid, self.resets, self._since_reset,
                         self._event_t, self._residual.copy()),
        }

    def load_state(self, state: Mapping[str, Any]) -> None:
        """Restore a state produced by ``state`` of a planner built from the same params."""
        self.integrator.load_state(state["integrator"])
        if state["theta_id"] is None:
            self.theta_id = None
        else:
            prior = np.asarray(state["theta_prior"])[:, 0]
            self.theta_id = ThetaIdentifier(self.identifier_kind, self.n, prior, **self.opts)
            self.theta_id.ident.load_state(state["theta_id"])
        if self.payload_id is not None and state["payload_id"] is not None:
            self.payload_id.load_state(state["payload_id"])
        if self.estimate_id is not None and state.get("estimate_id") is not None:
            self.estimate_id.load_state(state["estimate_id"])
        self.a_hat = np.array(state["a_hat"], float)
        self.steps = int(state["steps"])
        self.fallbacks = int(state["fallbacks"])
        steps, b = state.get("avoid", (0, np.zeros(self.n)))
        self.avoid.active_steps, self.avoid.b = int(steps), np.array(b, float)
        self.avoid.last_active = bool(self.avoid.b.any())
        (self._last_t, self._estimate_valid, self.resets, self._since_reset, self._event_t,
         self._residual) = state.get("estimate", (0.0, False, 0, 0, 0.0, np.zeros(2)))
        self._read_estimates()

    # ------------------------------------------------------------------ the estimate, for S5
    def payload_estimate(self) -> dict[str, Any] | None:
        """The payload estimate of the latest step (PayloadEstimate fields), None if no reading.

        ``mass`` (kg), ``first_moment`` (m c_x, m c_y about joint n in link n's frame, kg m),
        ``inertia`` (J about joint n's axis, kg m^2; the linear parameters the momentum is
        linear in), ``valid`` (past the warm-up and physical: m > 0 and inertia about the CoM
        > 0; the controller ignores an invalid one), ``trace_pn``, ``t`` (the state's time).
        """
        ident = self.estimate_id or self.payload_id
        if ident is None:
            return None
        m, hx, hy, inertia = self._est_pi  # this step's (``_read_estimates``)
        return {
            "t": self._last_t,
            "mass": m,
            "first_moment": np.array((hx, hy)),
            "inertia": inertia,
            "valid": bool(self._estimate_valid),
            "trace_pn": float(ident.trace_pn),
        }

    # ------------------------------------------------------------------ what to record
    def diagnostics(self) -> dict[str, Any]:
        """The fields of spacebot_msgs/IdentifierState for the latest step.

        ``theta_hat`` is a (rows, cols) array (the message carries it flattened row-major).

        ``theta``: theta_hat = [c, a_1..a_n] (rows n+1, cols 1), residuals in rad/s; with
        ``theta.form: correction`` the a-part is the correction a - a_nom(q).
        ``payload``: theta_hat = (m, m c_x, m c_y, J, P0x, P0y, L0) with J the inertia about
        joint n's axis (rows 7, cols 1); eps1/eps2 hold one residual per momentum row
        (Px, Py, L). ``nominal``: theta_hat = [c, a] of the nominal model, no residuals.
        Extra key ``a_hat``: the a used by Eq. (19) this step.
        """
        base: dict[str, Any] = {"reading": self.reading, "a_hat": self.a_hat.copy()}
        if self.theta_id is not None:
            ident = self.theta_id.ident
            theta = self.theta_id.estimate
            base.update(
                kind=MSG_KIND[self.identifier_kind],
                eps1=ident.eps1,
                eps2=ident.eps2,
                trace_pn=ident.trace_pn,
                n_samples=ident.n_samples,
            )
        elif self.payload_id is not None:
            theta = self.payload_id.estimate
            base.update(
                kind=MSG_KIND[self.identifier_kind],
                eps1=self.payload_id.eps1.copy(),
                eps2=self.payload_id.eps2.copy(),
                trace_pn=self.payload_id.trace_pn,
                n_samples=self.payload_id.n_steps,
            )
        else:
            c = self._last_omega0 + float(self.a_hat @ self._last_theta_dot)
            theta = np.r_[c, self.a_hat] if self.steps else np.zeros(0)
            base.update(kind="none", eps1=np.zeros(0), eps2=np.zeros(0), trace_pn=0.0, n_samples=0)
        theta = np.asarray(theta, float).reshape(-1, 1)  # a column: rows x cols = (p, 1)
        base.update(theta_hat=theta, rows=theta.shape[0], cols=1)
        return base
