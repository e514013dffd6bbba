"""Adaptive reactionless planner for a free-flying URDF robot: Eq. (19) in 3-D with the
10-parameter payload reading (docs/method.md, "The method on spatial robots").

``planner.kind: arns`` with ``robot.urdf`` set selects this class (``factory.make_planner``; the
built-in robot and a planar URDF of the paper's form keep ``arns.ArnsPlanner``). Each step:

1. ``reading: payload`` - absorb the step's six momentum rows (``SpatialPayloadIdentifier``,
   Eq. 17's form with SW-RLS Eq. 18 by default); ``nominal`` - no identification;
2. J_r from the nominal model, or from nominal + the estimate pi-hat once the estimate rests on
   ``identifier.warmup`` of data and is a rigid body (``physically_consistent``): an absent or
   light object, or an estimate still far off, must not spoil the reference, so until then the
   nominal J_r is used;
3. qdot_d by the 3-D Eq. (19) (``spatial_rns.feedback_rates``) with the damped inverse and
   the exact null-space projector (``damped_pinv_null``), its
   correction phased in over ``reference.ramp_time`` (``arns.ramp_correction``), integrated to
   q_d by the planar ``ReferenceIntegrator``.

As in the planar planner, a capture is detected on the a priori linear-momentum residual
(``estimate.reset_residual``, kg m/s, 0 = off): the identifier then restarts and Eq. (19)'s
correction is phased in again. ``bound.velocity`` / ``bound.effort`` bound the command
(``spatial_rns.bound_rates``, ``limit_change``; docs/method.md §7.5): Eq. (19) asks for
unbounded rates when the base tumbles or J_r is near singular. Not ported from the planar
planner: the ``theta`` reading (the loader refuses it for a URDF robot), the null-space
singularity avoidance (``nullspace.*``). S5 reads all ten parameters (``payload_estimate``'s
``pi10``): in the node graph PayloadEstimate's ``parameters`` and loop_reference's tail.

Only the nominal robot (the URDF) is known here: the true payload never reaches this class.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from spacebot_ros.dynamics.plant import Measurement
from spacebot_ros.dynamics.spatial_map import (
    SpatialMomentumMap,
    body_from_pi,
    physically_consistent,
)
from spacebot_ros.dynamics.urdf_plant import initial_state
from spacebot_ros.dynamics.urdf_robot import UrdfRobot
from spacebot_ros.identification.spatial_payload import SpatialPayloadIdentifier
from spacebot_ros.identification.theta import identifier_options
from spacebot_ros.interfaces import Reference
from spacebot_ros.planning.arns import MSG_KIND, capture_detected, ramp_correction
from spacebot_ros.planning.rns import ReferenceIntegrator
from spacebot_ros.planning.spatial_rns import (
    bound_rates,
    damped_pinv_null,
    feedback_rates,
    limit_change,
)

READINGS = ("nominal", "payload")


class SpatialArnsPlanner:
    """The 3-D Eq. (19) planner of the module docstring. ``params``: the planner node's view
    (shared keys - the URDF, the initial state - plus the planner section)."""

    def __init__(self, params: Mapping[str, Any]) -> None:
        self.reading = params["reading"]
        if self.reading not in READINGS:
            raise ValueError(f"reading {self.reading!r} for a URDF robot; allowed: "
                             f"{', '.join(READINGS)}")
        self.robot = UrdfRobot.from_params(params)
        self.n = self.robot.n
        self.dt = float(params["run.dt"])
        self.mmap = SpatialMomentumMap(self.robot)
        self.xi_dot = np.asarray(params["xi_dot"], float)
        self.k_omega = float(params["k_omega"])
        self.nominal_ratio = float(params["pinv.nominal_ratio"])
        self.warmup_steps = int(round(float(params["identifier.warmup"]) / self.dt))
        self.min_steps = max(int(params["estimate.min_steps"]), 1)
        self.ramp_time = float(params["reference.ramp_time"])
        self.reset_residual = float(params["estimate.reset_residual"])
        # bound.*: per joint, from the URDF's velocity and effort limits (method.md §7.5)
        limits = self.robot.limits
        self.rate_bound = float(params["bound.velocity"]) * np.array([x.velocity
                                                                      for x in limits])
        self.effort_step = float(params["bound.effort"]) * self.dt * np.array([x.effort
                                                                                for x in limits])
        self.bounded_steps = 0  # steps on which bound.* changed qdot_d
        self.identifier_kind = params["identifier.kind"]
        q0, _ = initial_state(self.robot, params)
        # damping relative to the nominal |J_r(q0)|_2, as the planar pinv.* are to |a(theta0)|
        s_ref = float(np.linalg.norm(self.mmap.reaction(q0), 2))
        self.threshold = float(params["pinv.threshold"]) * s_ref
        self.max_damping = float(params["pinv.max_damping"]) * s_ref
        self.integrator = ReferenceIntegrator(self.dt, params["qdd.mode"], params["qdd.tau"])
        self.payload_id: SpatialPayloadIdentifier | None = None
        if self.reading == "payload":
            opts = {**identifier_options(params), "delta": float(params["payload.delta"])}
            self.payload_id = SpatialPayloadIdentifier(self.mmap, self.identifier_kind, **opts)
        ident = "" if self.payload_id is None else f", {self.identifier_kind}"
        self.label = f"arns3d[{self.reading}{ident}]"
        self.j_r = np.zeros((3, self.n))
        self.steps = 0
        self.identified_steps = 0  # steps whose J_r came from nominal + pi-hat
        self.resets = 0
        self._since_reset = 0
        self._event_t = 0.0
        self._residual = np.zeros(3)
        self._valid = False
        self._last_t = 0.0

    # ------------------------------------------------------------------ the step
    def step(self, meas: Measurement) -> Reference:
        """Identify from this measurement, then plan qdot_d by the 3-D Eq. (19), integrate q_d."""
        if not self.integrator.started:
            self.integrator.start(meas.theta)
        self._last_t = meas.t
        q, v = self.robot.measured_state(meas)
        pi = self._identify(meas.t, q, v)
        j_nom = self.mmap.reaction(q)
        threshold, damping = self.threshold, self.max_damping
        if pi is not None:
            self.j_r = self.mmap.reaction(q, pi)
            # trust bound (planar pinv.nominal_ratio): damp an identified J_r whose smallest
            # singular value collapses far below the nominal one's
            floor = self.nominal_ratio * float(np.linalg.svd(j_nom, compute_uv=False)[-1])
            threshold, damping = max(threshold, floor), max(damping, floor)
            self.identified_steps += 1
        else:
            self.j_r = j_nom
        j_pinv, null = damped_pinv_null(self.j_r, threshold, damping)
        qd_d = feedback_rates(self.j_r, meas.theta_dot, meas.angular_velocity, self.xi_dot,
                              self.k_omega, j_pinv, null)
        bounded = False
        if np.all(self.rate_bound > 0.0):  # §7.5: before the ramp, which keeps its direction
            raw, qd_d = qd_d, bound_rates(qd_d, null @ self.xi_dot, self.rate_bound,
                                           self.j_r, self.threshold)
            bounded = qd_d is not raw
        s = 1.0
        if self.ramp_time > 0.0:
            s = min(max((meas.t - self._event_t) / self.ramp_time, 0.0), 1.0)
            qd_d = ramp_correction(qd_d, meas.theta_dot, s)
        if np.all(self.effort_step > 0.0):
            prev = self.integrator.qd_prev
            raw, qd_d = qd_d, limit_change(qd_d, meas.theta_dot if prev is None else prev,
                                           self.mmap.joint_inertia(q, pi), self.effort_step)
            bounded = bounded or qd_d is not raw
        self.bounded_steps += bounded
        self.steps += 1
        ref = self.integrator.step(meas.t, qd_d)
        if s < 1.0:
            ref.qdd_d *= s
        return ref

    def _identify(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray | None:
        """Absorb this step's rows; pi-hat if the planner may use it this step, else None."""
        ident = self.payload_id
        if ident is None:
            return None
        rows = self.mmap.payload_rows(q, v)
        ident.absorb(*rows)
        self._since_reset += 1
        if capture_detected(self._residual, ident.eps1, self.reset_residual):
            self.resets += 1  # the momentum no longer fits (a capture): restart here
            self._since_reset = 1
            self._residual = np.zeros(3)
            self._event_t = t
            if self.ramp_time > 0.0:
                self.integrator.qd_prev = None
            ident.restart()
            ident.absorb(*rows)
        pi = ident.pi
        self._valid = (self._since_reset >= self.min_steps and physically_consistent(pi))
        if self.steps < self.warmup_steps or not self._valid:
            return None
        return pi

    # ------------------------------------------------------------------ explicit state
    def state(self) -> dict[str, Any]:
        """Everything carried from step to step (copies)."""
        return {
            "integrator": self.integrator.state(),
            "payload_id": None if self.payload_id is None else self.payload_id.state(),
            "j_r": self.j_r.copy(),
            "counters": (self.steps, self.identified_steps, self.resets, self._since_reset,
                         self._event_t, self._valid, self.bounded_steps, self._last_t),
            "residual": self._residual.copy(),
        }

    def load_state(self, state: Mapping[str, Any]) -> None:
        """Restore a state produced by ``state`` of a planner built from the same params."""
        self.integrator.load_state(state["integrator"])
        if self.payload_id is not None and state["payload_id"] is not None:
            self.payload_id.load_state(state["payload_id"])
        self.j_r = np.array(state["j_r"], float)
        (self.steps, self.identified_steps, self.resets, self._since_reset, self._event_t,
         self._valid, self.bounded_steps, self._last_t) = state["counters"]
        self._residual = np.array(state["residual"], float)

    # ------------------------------------------------------------------ what to record
    @property
    def estimate_valid(self) -> bool:
        """Whether the latest step's pi-hat was a rigid body resting on enough data."""
        return self._valid

    def payload_estimate(self) -> dict[str, Any] | None:
        """What of pi-hat fits spacebot_msgs/PayloadEstimate (the planar message: m, two first
        moments, one inertia), None without the payload reading. The planar fields are the
        parameters about the last joint's axis; here their analogue in the tip frame:
        ``mass`` m, ``first_moment`` (m c_x, m c_y), ``inertia`` I_zz about the tip frame's
        origin (on spatial7 the tip frame's z axis is j7's; on ETS-VII it is parallel to j6's,
        0.266 m off). ``valid`` is ``estimate_valid``. ``pi10``: all ten (a copy), the
        message's ``parameters`` (with the CoM and I_cm they give) and what S5 on the spatial
        model reads (control/model_based.py); with P0 and L0 they are also IdentifierState's
        theta_hat (``diagnostics``)."""
        ident = self.payload_id
        if ident is None:
            return None
        pi = ident.pi
        return {"t": self._last_t, "mass": float(pi[0]), "first_moment": pi[1:3].copy(),
                "inertia": float(pi[9]), "valid": bool(self._valid),
                "trace_pn": float(ident.trace_pn), "pi10": np.array(pi, float)}

    @staticmethod
    def payload_body(est: Mapping[str, Any] | None) -> dict[str, Any]:
        """PayloadEstimate's ``com`` and ``inertia_cm`` (3 x 3, row-major) from an estimate's
        ten parameters (``body_from_pi``); empty where m <= 0 or there is no estimate. The
        planner node adds them to what it records; the loop does not need them, so the
        in-process step does not pay for them."""
        pi = None if est is None else est.get("pi10")
        if pi is None or not pi[0] > 0.0 or not np.all(np.isfinite(pi)):
            return {"com": None, "inertia_cm": None}
        _m, com, i_cm = body_from_pi(pi)
        return {"com": com, "inertia_cm": i_cm.ravel()}

    def diagnostics(self) -> dict[str, Any]:
        """The fields of spacebot_msgs/IdentifierState for the latest step.

        ``payload``: theta_hat = (pi (10, Pinocchio's order: m, m c, I about the tip frame's
        origin), P0 (3), L0 (3)) (rows 16, cols 1); eps1/eps2 one residual per momentum row
        (P, L). ``nominal``: theta_hat = J_r row-major (rows 3, cols n), no residuals.
        """
        if self.payload_id is not None:
            ident = self.payload_id
            theta = ident.estimate.reshape(-1, 1)
            base = {"kind": MSG_KIND[self.identifier_kind], "eps1": ident.eps1.copy(),
                    "eps2": ident.eps2.copy(), "trace_pn": ident.trace_pn,
                    "n_samples": ident.n_steps}
        else:
            theta = self.j_r.copy()
            base = {"kind": "none", "eps1": np.zeros(0), "eps2": np.zeros(0), "trace_pn": 0.0,
                    "n_samples": 0}
        base.update(reading=self.reading, theta_hat=theta, rows=theta.shape[0],
                    cols=theta.shape[1])
        return base
