"""A joint-level tracking controller for the planner comparison: computed torque, nominal model.

A stand-in for the paper's controllers (next issue): strong and simple enough that the planner,
not the tracker, decides how still the base stays. The free-floating joint dynamics, with the
base free (zero external force on it), are ``M*(q) thetaddot + c*(q, v) + d = tau`` with

    M* = M_tt - M_tb M_bb^-1 M_bt,    c* = c_t - M_tb M_bb^-1 c_b

(the Schur complement of the joint block of Eq. 1's M). The law is

    tau = M*_nom (qddot_d - k_d (thetadot - qdot_d) - k_p (theta - q_d)) + c*_nom

on the nominal model (it does not know the payload). Why it is safe despite the payload: the
true M* exceeds the nominal one (adding a body adds a PSD term to M, and M* is the minimum over
base velocities of the kinetic energy, so it grows too), hence the closed-loop stiffness seen by
each mode is M*_true^-1 M*_nom in (0, 1] times the nominal: never larger than designed, so the
1 kHz zero-order-hold loop stays stable for any payload if it is for none.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from spacebot_ros.dynamics.model import N_BASE, RobotModel, RobotParams
from spacebot_ros.dynamics.plant import Measurement
from spacebot_ros.interfaces import ControlOutput, Reference, saturate


class ComputedTorqueController:
    """Computed torque on the nominal model with PD gains k_p = omega_n^2, k_d = 2 zeta omega_n.

    ``params``: the controller node's view (shared ``robot.*`` and ``torque_limit``). Gains are
    constructor arguments: this controller has no parameter section of its own yet.
    ``use_qdd_d`` feeds the planner's qddot_d forward (see the planner's ``qdd.mode``).
    """

    def __init__(
        self,
        params: Mapping[str, Any],
        omega_n: float = 30.0,
        zeta: float = 1.0,
        use_qdd_d: bool = True,
        kp: float | None = None,
        kd: float | None = None,
    ) -> None:
        # the planar model (built-in robot) or a free-flyer URDF robot's joint-space dynamics
        # (its six base rows eliminated, no payload: dynamics/spatial_joint.py)
        self.spatial = bool(params.get("robot.urdf"))
        if self.spatial:
            from spacebot_ros.dynamics.spatial_joint import SpatialJointDynamics
            from spacebot_ros.dynamics.urdf_robot import load_robot

            self.spatial_dyn = SpatialJointDynamics(
                load_robot(params["robot.urdf"], params["robot.base"]))
        else:
            self.model = RobotModel(RobotParams.from_params(params))
        self.kp = float(omega_n) ** 2 if kp is None else float(kp)
        self.kd = 2.0 * float(zeta) * float(omega_n) if kd is None else float(kd)
        self.use_qdd_d = bool(use_qdd_d)
        self.limit = np.asarray(params["torque_limit"], float)

    def joint_dynamics(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M*, c*) of the nominal model at (q, v) (module docstring)."""
        m = self.model.mass_matrix(q)
        c = self.model.bias_forces(q, v)
        b = slice(0, N_BASE)
        j = slice(N_BASE, None)
        x = np.linalg.solve(m[b, b], np.column_stack((m[b, j], c[b])))
        m_star = m[j, j] - m[j, b] @ x[:, :-1]
        c_star = c[j] - m[j, b] @ x[:, -1]
        return m_star, c_star

    def step(self, meas: Measurement, ref: Reference) -> ControlOutput:
        e = meas.theta - ref.q_d
        ed = meas.theta_dot - ref.qd_d
        acc = -self.kp * e - self.kd * ed
        if self.use_qdd_d:
            acc = acc + ref.qdd_d
        if self.spatial:
            m_star, c_star = self.spatial_dyn(*self.spatial_dyn.robot.measured_state(meas))
        else:
            m_star, c_star = self.joint_dynamics(np.concatenate((meas.base_pose, meas.theta)),
                                                 np.concatenate((meas.base_twist,
                                                                 meas.theta_dot)))
        tau, sat = saturate(m_star @ acc + c_star, self.limit)
        return ControlOutput(tau, sat, {"e": e})
