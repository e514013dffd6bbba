"""Scheme S5, "identified-model PSO-ELM": the per-joint law on the identified joint dynamics.

The free-floating joint dynamics (base unactuated, Eq. 1 with its base rows eliminated by
momentum conservation) are ``M*(q) thetaddot + c*(q, v) + d = tau`` with

    M* = M_tt - M_tb M_bb^-1 M_bt,    c* = c_t - M_tb M_bb^-1 c_b

(the Schur complement of the joint block of Eq. 1's M; c = C(q, v) v). S5 computes both on the
robot model rebuilt from the planner's payload estimate (the nominal model until the first
valid estimate arrives) and applies

    tau = M*_hat(q) [qdd_d - (K + Lambda) ed - K Lambda e + u_A + u_R] + c*_hat(q, v)

where the bracket is Eq. (20)'s with M_ii replaced by the full M*_hat: ``tau_PD = qdd_r - K r``
with r = ed + Lambda e (Eq. 8) is exactly ``qdd_d - (K + Lambda) ed - K Lambda e``, and
u_A = -h(x) beta_hat (Eq. 25), u_R = -E_max sat(r / phi) (Eq. 30) are the unchanged per-joint
PSO-ELM and robust terms in rad/s^2 (:class:`JointController` evaluated with unit inertias).
With a correct model the joints decouple: ``rdot = -K r + (D - h beta_hat) + u_R`` per joint,
where D is now only the model error and the disturbance (M*^-1 d): the Lyapunov argument of
joint_control.py holds with M_ii = 1 per joint, and the networks fit a residual ~20x smaller
than the decentralized law leaves them.

Saturation keeps the direction: ``tau = s tau_cmd`` with ``s = min(1, min_i limit_i/|tau_cmd_i|)``
(clipping each joint alone would turn the commanded acceleration), and while saturated the
adaptation is frozen (beta_dot = 0): the tracking error then says nothing about the network's
fit (anti-windup).

The payload enters the model in place: link n's Pinocchio inertia is its nominal inertia plus
the payload's, built from the linear parameters pi = (m, m c_x, m c_y, J) by
``pin.Inertia.FromDynamicParameters`` (linear in pi, so any estimate, even m = 0, is a valid
input); no model is rebuilt per step. ``test_model_based`` checks M*, c* against a full
``RobotModel`` rebuild to 1e-10.

A URDF robot with a free-flyer base (``robot.urdf`` set) runs the same law on
``dynamics.spatial_joint.SpatialJointDynamics``: the six base rows eliminated by the same Schur
complement, the payload the planner's ten parameters pi = (m, m c, I_O) on the tip link
(``SpatialArnsPlanner.payload_estimate()['pi10']``; in the node graph the tail of
loop_reference or PayloadEstimate's ``parameters``, docs/method.md §7 "S5 on the spatial
model").
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin

from spacebot_ros.control.adaptive import LawWrapper, scheme_from_params
from spacebot_ros.control.joint_control import JointController, LawEval
from spacebot_ros.control.law_kernels import direction_saturate_flags
from spacebot_ros.control.s5_kernels import s5_torque
from spacebot_ros.control.s5_kernels import warm_up as warm_up_s5
from spacebot_ros.dynamics.model import N_BASE, RobotModel, RobotParams
from spacebot_ros.dynamics.plant import Measurement
from spacebot_ros.dynamics.schur_kernels import joint_space, joint_space_diagonal
from spacebot_ros.dynamics.schur_kernels import warm_up as warm_up_schur
from spacebot_ros.dynamics.spatial_joint import SpatialJointDynamics
from spacebot_ros.dynamics.urdf_robot import load_robot
from spacebot_ros.interfaces import ControlOutput, LazyTerms, Reference

INNER_KINDS = {"pso_elm": "pso_elm", "robust_elm": "robust_elm", "none": "pd"}
"""``model.networks`` -> the per-joint kind that supplies u_A, u_R (none: no u_A, no u_R)."""


def payload_dynamic_parameters(pi: np.ndarray) -> np.ndarray:
    """Pinocchio's 10 dynamic parameters (about link n's joint frame) of a planar payload.

    pi = (m, h_x, h_y, J): mass, first moment and z-inertia about joint n. Izz = J is what acts
    in the plane; Ixx, Iyy, Ixy are those of ``model._planar_inertia`` (I_cm on all three axes at
    the CoM, shifted to the joint) so a physical estimate gives the very same body as
    ``build_pinocchio_model``; they never act in planar motion.
    """
    m, hx, hy, J = np.asarray(pi, float).tolist()
    if m > 0.0:
        i_cm = J - (hx * hx + hy * hy) / m
        ixx, iyy, ixy = i_cm + hy * hy / m, i_cm + hx * hx / m, -hx * hy / m
    else:  # no CoM to shift from: any value, it does not act in the plane
        ixx, iyy, ixy = J, J, 0.0
    # Pinocchio's order: m, m c (3), then Ixx, Ixy, Iyy, Ixz, Iyz, Izz about the frame origin
    return np.array([m, hx, hy, 0.0, ixx, ixy, iyy, 0.0, 0.0, J])


class JointSpaceDynamics:
    """M*(q), c*(q, v) of the robot plus a payload of linear parameters pi on link n.

    One Pinocchio model; :meth:`set_payload` writes link n's inertia in place.
    """

    def __init__(self, robot: RobotParams) -> None:
        self.robot_model = RobotModel(robot)
        self.model = self.robot_model.model
        self.data = self.robot_model.data
        self.link = self.model.njoints - 1  # the last joint carries link n (and the payload)
        self.nominal_link = pin.Inertia(self.model.inertias[self.link])
        self.pi = np.zeros(4)
        self.nt = self.model.nv - N_BASE
        warm_up_schur()  # before any loop's first step (once per process)

    def set_payload(self, pi: np.ndarray | None) -> None:
        """Payload (m, h_x, h_y, J) about joint n; None or zeros = the nominal robot."""
        self.pi = np.zeros(4) if pi is None else np.asarray(pi, float).copy()
        if self.pi[0] == 0.0:  # no mass, no CoM: only a rotational inertia can be added
            j = float(self.pi[3])
            extra = pin.Inertia(0.0, np.zeros(3), np.diag([j, j, j]))
        else:
            extra = pin.Inertia.FromDynamicParameters(payload_dynamic_parameters(self.pi))
        self.model.inertias[self.link] = self.nominal_link + extra

    def m_star(self, q: np.ndarray) -> np.ndarray:
        """M*(q) alone (no c*: one crba)."""
        return self(q, np.zeros(self.model.nv))[0]

    def m_star_diagonal(self, q: np.ndarray) -> np.ndarray:
        """diag(M*(q)) (one crba, for ``robust_scale``)."""
        out = np.empty(self.nt)
        joint_space_diagonal(pin.crba(self.model, self.data, q), N_BASE, out)
        return out

    def __call__(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M*, c*) at (q, v): Schur complement of the joint block (module docstring), in one
        compiled call on crba's upper triangle and nonLinearEffects
        (``dynamics.schur_kernels``)."""
        m = pin.crba(self.model, self.data, q)
        c = pin.nonLinearEffects(self.model, self.data, q, v)
        m_star, c_star = np.empty((self.nt, self.nt)), np.empty(self.nt)
        joint_space(m, c, N_BASE, m_star, c_star)
        return m_star, c_star


def robust_scale(m_nom: np.ndarray, m_hat: np.ndarray) -> np.ndarray:
    """Per-joint factor diag(M*_nom) / diag(M*_hat) on the robust term (Eq. 30) of S5
    (``m_nom`` may be the diagonal itself, a vector).

    The Section 6 disturbance d is a joint torque; in S5's acceleration-level bracket it is
    D = M*^-1 d, so a bound on it scales as 1 / M*_ii with the load. S5 reads ``robust.E_max``
    as the bound for the robot without payload and applies E_max M*_nom,ii / M*_hat,ii: the
    same bound in torque for every payload (docs/method.md, S5 over the payload range). A
    physical payload only adds a positive semi-definite term to M*, so the factor is <= 1.
    """
    nominal = m_nom if np.ndim(m_nom) == 1 else np.diagonal(m_nom)
    return nominal / np.diagonal(m_hat)


def direction_saturate(tau: np.ndarray, limit: np.ndarray) -> tuple[np.ndarray, float]:
    """Scale tau uniformly so every |tau_i| <= limit_i; return (tau, scale in (0, 1]).

    ``law_kernels.direction_saturate_flags`` without its over-limit flags (S5's ``_torque``
    calls it for both): a NaN command passes through, the plant refuses it.
    """
    out, _over, s = direction_saturate_flags(np.asarray(tau, float), np.asarray(limit, float))
    return out, s


@dataclass
class S5Context:
    """What the continuous coupling holds over one control step."""

    meas: Measurement
    ref: Reference
    m_star: np.ndarray
    c_star: np.ndarray
    r_scale: np.ndarray | None = None  # robust_scale for this step (None: 1)
    start: LawEval | None = None
    start_tau: np.ndarray | None = None
    start_sat: np.ndarray | None = None


class ModelBasedController(LawWrapper):
    """Scheme S5 (module docstring), behind the Controller interface (both couplings)."""

    def __init__(self, params: Mapping[str, Any]) -> None:
        base = scheme_from_params({**params, "scheme": "s4_pso_elm"})
        inner = INNER_KINDS[params["model.networks"]]
        self.scheme = replace(base, kind=inner, torque_limit=None)
        # the planar model (built-in robot) or a free-flyer URDF robot's (module docstring)
        self.spatial = bool(params.get("robot.urdf"))
        self.dyn: JointSpaceDynamics | SpatialJointDynamics
        if self.spatial:
            urdf = load_robot(params["robot.urdf"], params["robot.base"])
            self.dyn = SpatialJointDynamics(urdf)
            self.dyn_nominal = SpatialJointDynamics(urdf)  # M*_nom of robust_scale
            self.n = urdf.n
        else:
            robot = RobotParams.from_params(params)
            self.dyn = JointSpaceDynamics(robot)
            self.dyn_nominal = JointSpaceDynamics(robot)  # never loaded
            self.n = len(params["robot.links.mass"])
        self.law = JointController(self.scheme, self.n)
        # the planar model with the compiled law: the torque in one compiled call
        self._fused = not self.spatial and self.law._compiled
        if self._fused:
            warm_up_s5()
        self._est_key: tuple[float, ...] = ()
        self.limit = np.asarray(params["torque_limit"], float)
        self.freeze = bool(params["model.freeze_when_saturated"])
        self.dt = float(params["run.dt"])
        self.ones = np.ones(self.n)
        self.last_pso = None
        self.estimate_used = False  # a valid payload estimate has reached the model
        self.estimate_updates = 0
        self.frozen_steps = 0
        # Lambda scheduled on the estimated payload mass (docs/method.md §6): a light or absent
        # object (no valid estimate counts as none) tracks with model.light_lambda, which
        # stiffens the error dynamics against the Section 6 disturbance a light arm feels as a
        # large acceleration; from model.light_mass_off kg on, gains.Lambda, which a heavy
        # arm near a singular configuration needs (Lambda 40 there drives it to saturation).
        self.lambda_heavy = np.array(self.law.Lambda, float)
        self.lambda_light = float(params["model.light_lambda"])
        self.light_mass = (float(params["model.light_mass_full"]),
                           float(params["model.light_mass_off"]))
        self._lambda_weight = math.nan  # the schedule's weight in force (none yet)
        self._schedule_lambda(0.0)

    # ---- the payload estimate -----------------------------------------------------------
    def set_payload_estimate(self, est: Mapping[str, Any] | None) -> None:
        """Adopt the planner's payload estimate if it is valid; keep the last valid one else.

        ``est``: ``mass`` (kg), ``first_moment`` (m c_x, m c_y about joint n, kg m),
        ``inertia`` (J about joint n, kg m^2), ``valid`` (bool) - the PayloadEstimate fields;
        a URDF robot reads ``pi10`` instead (the ten parameters about the tip frame's origin,
        ``SpatialArnsPlanner.payload_estimate``), and keeps the last estimate if it has none
        or it is no rigid body (m <= 0).
        """
        if est is None or not est["valid"]:
            return
        if self.spatial:
            if est.get("pi10") is None:
                return
            key = tuple(np.ravel(est["pi10"]).tolist())
            if len(key) != 10 or not key[0] > 0.0:
                return
        else:
            hx, hy = np.ravel(est["first_moment"])[:2].tolist()
            key = (float(est["mass"]), hx, hy, float(est["inertia"]))  # floats: no arrays
        if not all(map(math.isfinite, key)):
            return
        if self.estimate_used and key == self._est_key:
            return
        self.dyn.set_payload(np.array(key))
        self._est_key = key
        self.estimate_used = True
        self.estimate_updates += 1
        self._schedule_lambda(key[0])

    def _schedule_lambda(self, mass: float) -> None:
        """Lambda of r = ed + Lambda e (Eq. 8) for an estimated payload of ``mass`` kg:
        model.light_lambda up to light_mass_full, gains.Lambda from light_mass_off, linear
        between; gains.Lambda throughout when light_lambda is 0."""
        if self.lambda_light <= 0.0:
            return
        full, off = self.light_mass
        w = 1.0 if mass <= full else 0.0 if mass >= off else (off - mass) / (off - full)
        if w == self._lambda_weight:  # the same Lambda (the estimate moves a little each step)
            return
        self._lambda_weight = w
        self.law.Lambda = self.lambda_heavy + w * (self.lambda_light - self.lambda_heavy)

    def _state(self, meas: Measurement) -> tuple[np.ndarray, np.ndarray]:
        """The model's (q, v) of a measurement (a URDF robot's: Pinocchio's free flyer)."""
        if self.spatial:
            return self.dyn.robot.measured_state(meas)
        return meas.planar_q, meas.planar_v

    def joint_dynamics(self, meas: Measurement) -> tuple[np.ndarray, np.ndarray]:
        """(M*_hat, c*_hat) at the measured state."""
        return self.dyn(*self._state(meas))

    def _robust_scale(self, q: np.ndarray, m_star: np.ndarray) -> np.ndarray | None:
        """``robust_scale`` at the model's configuration q (``_state``'s, of the measurement
        M*_hat is taken at); None (factor 1) on the nominal model."""
        if not self.estimate_used or not self.law.robust:
            return None
        return robust_scale(self.dyn_nominal.m_star_diagonal(q), m_star)

    @staticmethod
    def _scaled(ev: LawEval, scale: np.ndarray | None) -> LawEval:
        """The evaluation with its robust part (u_R, rad/s^2 here) times ``scale``."""
        if scale is None:
            return ev
        tau_r = ev.tau_r * scale
        # LawEval's fields by position (namedtuple._replace is ~5 µs): tau, tau_r replaced
        return LawEval(ev.tau + (tau_r - ev.tau_r), *ev[1:4], tau_r, *ev[5:])

    # ---- the law --------------------------------------------------------------------------
    def _torque(
        self, ev_u: np.ndarray, m_star: np.ndarray, c_star: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, bool]:
        """(applied tau, per-joint over-limit flags of the command, saturated?)."""
        tau_cmd = m_star @ ev_u
        tau_cmd += c_star
        tau, over, s = direction_saturate_flags(tau_cmd, self.limit)
        return tau, over, s < 1.0

    def _output(self, ev: LawEval, tau: np.ndarray, sat: np.ndarray, m_star, c_star):  # noqa: ANN001, ANN202
        beta = self.law.beta.copy()  # PSO may adopt into it in place after the torque is out

        def terms() -> dict[str, np.ndarray]:
            norm = np.sqrt(np.einsum("nl,nl->n", beta, beta)) if beta.size else np.zeros(self.n)
            # the three parts M*_hat u in one product (rows: PD, adaptive, robust)
            tau_pd, tau_a, tau_r = np.array((ev.tau_pd, ev.tau_a, ev.tau_r)) @ m_star.T
            return {"e": ev.e, "r": ev.r, "tau_pd": tau_pd, "tau_a": tau_a, "tau_r": tau_r,
                    "tau_model": c_star, "beta_norm": norm}

        return ControlOutput(tau, sat, LazyTerms(terms))

    def _observe(self, ev: LawEval, sat: np.ndarray, qd: np.ndarray) -> None:
        """Count saturation on the law's counters, feed PSO (the bracket is its 'tau / M_ii')."""
        self.law.observe(self.dt, LawEval(*ev[:11], sat), qd, self.ones)  # saturated=sat

    def _fused_torque(self, q: np.ndarray, v: np.ndarray, ev: LawEval):  # noqa: ANN202
        """``dyn(q, v)``, ``_robust_scale``, ``_scaled`` and ``_torque`` of the planar model in
        one compiled call (``s5_kernels.s5_torque``): Pinocchio's crba and nonLinearEffects of
        the identified model (and crba of the nominal one for the robust bound) go in, the
        law's ``ev.tau`` and ``ev.tau_r`` are scaled in place. (tau, over, M*, c*, saturated)."""
        dyn = self.dyn
        m = pin.crba(dyn.model, dyn.data, q)
        c = pin.nonLinearEffects(dyn.model, dyn.data, q, v)
        scale = self.estimate_used and self.law.robust
        nominal = self.dyn_nominal
        m_nom = pin.crba(nominal.model, nominal.data, q) if scale else m
        n = self.n
        m_star, c_star, tau, over = np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n, bool)
        s = s5_torque(m, c, m_nom, scale, N_BASE, ev.tau, ev.tau_r, self.limit, m_star, c_star,
                      tau, over)
        return tau, over, m_star, c_star, s < 1.0

    def step(self, meas: Measurement, ref: Reference) -> ControlOutput:
        """One zero-order-hold step: torque from beta_k, Euler beta_{k+1} unless saturated."""
        q, v = self._state(meas)  # once: M*, c* and the nominal M* of robust_scale at q
        law = self.law
        ev = law.evaluate(
            law.beta, meas.theta, meas.theta_dot, ref.q_d, ref.qd_d, ref.qdd_d, self.ones
        )
        if self._fused:
            tau, sat, m_star, c_star, saturated = self._fused_torque(q, v, ev)
        else:
            m_star, c_star = self.dyn(q, v)
            ev = self._scaled(ev, self._robust_scale(q, m_star))
            tau, sat, saturated = self._torque(ev.tau, m_star, c_star)
        if law.adaptive and not (saturated and self.freeze):
            law.beta = law.beta + self.dt * ev.beta_dot
        elif saturated:
            self.frozen_steps += 1
        self._observe(ev, sat, meas.theta_dot)
        return self._output(ev, tau, sat, m_star, c_star)

    # ---- continuous coupling: the law inside every integrator stage ----------------------
    def begin_step(self, meas: Measurement, ref: Reference) -> S5Context:
        q, v = self._state(meas)
        m_star, c_star = self.dyn(q, v)
        return S5Context(meas, ref, m_star, c_star, self._robust_scale(q, m_star))

    def stage(
        self,
        ctx: S5Context,
        s: float,
        theta: np.ndarray,
        theta_dot: np.ndarray,
        beta: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Torque and d(beta)/dt at meas.t + s; M*, c* held over the step (at its start)."""
        ref = ctx.ref
        q_d = ref.q_d + s * ref.qd_d if s else ref.q_d
        ev = self._scaled(self.law.evaluate(beta, theta, theta_dot, q_d, ref.qd_d, ref.qdd_d,
                                            self.ones), ctx.r_scale)
        tau, sat, saturated = self._torque(ev.tau, ctx.m_star, ctx.c_star)
        if ctx.start is None:
            ctx.start, ctx.start_tau, ctx.start_sat = ev, tau, sat
        beta_dot = ev.beta_dot
        if saturated and self.freeze and beta_dot.size:
            beta_dot = np.zeros_like(beta_dot)
        return tau, beta_dot

    def end_step(self, ctx: S5Context, beta: np.ndarray) -> ControlOutput:
        """Adopt the integrated adaptive state; report the step's initial evaluation."""
        ev = ctx.start
        assert ev is not None and ctx.start_tau is not None, "stage() was never called"
        self.law.beta = beta
        if ctx.start_sat is not None and ctx.start_sat.any():
            self.frozen_steps += 1
        self._observe(ev, ctx.start_sat, ctx.meas.theta_dot)
        return self._output(ev, ctx.start_tau, ctx.start_sat, ctx.m_star, ctx.c_star)
