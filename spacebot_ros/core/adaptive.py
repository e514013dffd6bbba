"""The paper's joint controllers (S0-S4) behind the Controller interface.

Wraps :class:`JointController` (the per-joint law, Eq. 20) with what it needs from the loop:
the nominal axis inertias M_ii, computed each step from the nominal (payload-free) model at the
measured configuration, either

* ``effective``: M_ii = 1 / (M_nom^-1)_ii, the inertia joint i shows when every other
  coordinate, the free base included, is free to react (default), or
* ``diagonal``: M_ii = (M_nom)_ii of the free-floating generalized joint inertia
  H* = M_qq - M_qb M_bb^-1 M_bq (the base eliminated by momentum conservation).

Two couplings use it: ``step`` is one zero-order-hold 1 kHz step (what the node graph runs);
``begin_step`` / ``stage`` / ``end_step`` let the simulator evaluate the law and integrate the
adaptive state at every RK4 stage (the paper's continuous-time setting).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from spacebot_ros.core.interfaces import ControlOutput, Reference
from spacebot_ros.core.joint_control import JointController, LawEval, PSOSettings, Scheme
from spacebot_ros.core.model import N_BASE, RobotModel, RobotParams
from spacebot_ros.core.plant import Measurement


def axis_inertias(model: RobotModel, q: np.ndarray, mode: str) -> np.ndarray:
    """Nominal M_ii of each joint at configuration q (see module docstring)."""
    m = model.mass_matrix(q)
    if mode == "effective":
        return 1.0 / np.diag(np.linalg.inv(m))[N_BASE:]
    m_bb, m_bq, m_qq = m[:N_BASE, :N_BASE], m[:N_BASE, N_BASE:], m[N_BASE:, N_BASE:]
    return np.diag(m_qq - m_bq.T @ np.linalg.solve(m_bb, m_bq)).copy()


SCHEME_KINDS = {"s0_pd": "pd", "s1_rbf": "rbf", "s2_elm": "elm", "s3_robust_elm": "robust_elm",
                "s4_pso_elm": "pso_elm"}
"""Parameter value -> JointController kind (Section 6's Schemes; S0 is our PD baseline)."""


def scheme_from_params(p: Mapping[str, Any]) -> Scheme:
    """The JointController configuration from the controller node's parameters."""
    pso = PSOSettings(
        preset=p["pso.preset"], n_particles=p["pso.particles"], period=p["pso.period"],
        window=p["pso.window"], ridge=p["pso.ridge"], margin=p["pso.margin"],
        refresh_pbest=p["pso.refresh_pbest"], dhat_filter_tau=p["pso.dhat_filter_tau"],
        s_max=p["pso.s_max"])
    return Scheme(
        kind=SCHEME_KINDS[p["scheme"]], K=tuple(p["gains.K"]), Lambda=tuple(p["gains.Lambda"]),
        gamma=p["adaptive.gamma"], E_max=tuple(p["robust.E_max"]), phi=p["robust.phi"],
        robust=p["robust.kind"], input_scaling=p["adaptive.input_scaling"],
        l=p["adaptive.hidden_nodes"], seed=p["seed"], torque_limit=None,
        use_qdd_d=p["use_qdd_d"], pso=pso)


@dataclass
class StepContext:
    """What the continuous coupling holds over one control step."""

    meas: Measurement
    ref: Reference
    m_ii: np.ndarray
    start: LawEval | None = None


class AdaptiveController:
    """Schemes S0 (pd) to S4 (pso_elm) of Section 6, per joint, with torque saturation."""

    def __init__(self, params: Mapping[str, Any]) -> None:
        self.scheme = scheme_from_params(params)
        self.n = len(params["robot.links.mass"])
        self.law = JointController(self.scheme, self.n)
        self.nominal = RobotModel(RobotParams.from_params(params))
        self.mii_mode = params["mii"]
        self.limit = np.asarray(params["torque_limit"], float)
        self.dt = float(params["run.dt"])
        self.saturation_count = 0

    @property
    def beta(self) -> np.ndarray:
        """The adaptive output weights (n, l): the state the continuous coupling integrates."""
        return self.law.beta

    def _q(self, meas: Measurement) -> np.ndarray:
        return np.r_[meas.base_pose, meas.theta]

    def _output(self, ev_tau: np.ndarray, parts: dict[str, np.ndarray]) -> ControlOutput:
        tau = np.clip(ev_tau, -self.limit, self.limit)
        sat = tau != ev_tau
        self.saturation_count += int(np.count_nonzero(sat))
        return ControlOutput(tau, sat, parts)

    @staticmethod
    def _parts(e, r, tau_pd, tau_a, tau_r, beta: np.ndarray) -> dict[str, np.ndarray]:
        norm = np.linalg.norm(beta, axis=1) if beta.size else np.zeros(len(e))
        return {"e": e, "r": r, "tau_pd": tau_pd, "tau_a": tau_a, "tau_r": tau_r,
                "beta_norm": norm}

    # ---- zero-order hold: one evaluation per control step ------------------------------
    def step(self, meas: Measurement, ref: Reference) -> ControlOutput:
        m_ii = axis_inertias(self.nominal, self._q(meas), self.mii_mode)
        info = self.law.step(self.dt, meas.theta, meas.theta_dot, ref.q_d, ref.qd_d, ref.qdd_d,
                             m_ii)
        self.last_pso = info.pso
        tau_cmd = info.tau_pd + info.tau_a + info.tau_r
        return self._output(tau_cmd, self._parts(info.e, info.r, info.tau_pd, info.tau_a,
                                                 info.tau_r, self.law.beta))

    # ---- continuous coupling: the law inside every integrator stage ---------------------
    def begin_step(self, meas: Measurement, ref: Reference) -> StepContext:
        return StepContext(meas, ref, axis_inertias(self.nominal, self._q(meas), self.mii_mode))

    def stage(self, ctx: StepContext, s: float, theta: np.ndarray, theta_dot: np.ndarray,
              beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Torque and d(beta)/dt at time meas.t + s; the reference advances with its rate."""
        ref = ctx.ref
        ev = self.law.evaluate(beta, theta, theta_dot, ref.q_d + s * ref.qd_d, ref.qd_d,
                               ref.qdd_d, ctx.m_ii)
        if ctx.start is None:
            ctx.start = ev
        return np.clip(ev.tau_cmd, -self.limit, self.limit), ev.beta_dot

    def end_step(self, ctx: StepContext, beta: np.ndarray) -> ControlOutput:
        """Adopt the integrated adaptive state; report the step's initial evaluation."""
        ev = ctx.start
        assert ev is not None, "stage() was never called"
        self.law.beta = beta
        self.last_pso = self.law.observe(self.dt, ev, ctx.meas.theta_dot, ctx.m_ii)
        return self._output(ev.tau_cmd, self._parts(ev.e, ev.r, ev.tau_pd, ev.tau_a, ev.tau_r,
                                                    beta))
