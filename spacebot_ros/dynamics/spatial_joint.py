"""Joint-space dynamics of a free-flying URDF robot holding a payload of ten inertial parameters:
what S5 needs on the spatial model (docs/method.md §7, "S5 on the spatial model").

In zero gravity with the base unactuated, Eq. (1) of the paper, ``M(q) vdot + c(q, v) = [0; tau]``
(v = [v_b, w_b, thetadot], Pinocchio's free flyer, base rows first), has its six base rows
eliminated by the Schur complement of the joint block:

    M* = M_mm - M_mb M_bb^-1 M_bm,    c* = c_m - M_mb M_bb^-1 c_b,

so that ``M* thetaddot + c* = tau`` (the generalized inertia of Umetani & Yoshida, 1989; the planar
``control.model_based.JointSpaceDynamics`` is its 3-row special case). The payload
pi = (m, m c (3), I_O (6)) - Pinocchio's ``toDynamicParameters`` order, about the tip frame's
origin in its axes, as ``SpatialArnsPlanner`` identifies it (dynamics/spatial_map.py) - is
written in place into the inertia of the joint body that carries the tip frame (moved there by
the frame's placement; spatial inertias of bodies fixed together add, RBDA Sec. 2.13): the very
model ``spatial_plant.merged_model`` integrates after a capture, with no model rebuilt per step.
``crba`` and ``nonLinearEffects`` then give M and c of robot + payload in one pass each.

A pi that is no rigid body (m <= 0) has no CoM to write: ``set_payload`` refuses it; the
planner's estimate is only "valid" when ``spatial_map.physically_consistent`` holds.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from spacebot_ros.dynamics.spatial_map import N_PI
from spacebot_ros.dynamics.urdf_robot import UrdfRobot


class SpatialJointDynamics:
    """M*(q, pi), c*(q, v, pi) of a free-flyer URDF robot plus a tip payload pi (module doc).

    One Pinocchio model (a copy of the robot's: its tip body is rewritten by ``set_payload``).
    """

    def __init__(self, robot: UrdfRobot, frame: str | None = None) -> None:
        if robot.base != "free_flyer":
            raise ValueError(f"the spatial joint-space dynamics need a free-flyer base, got "
                             f"{robot.base!r}")
        self.robot = robot
        self.model = pin.Model(robot.model)
        self.data = self.model.createData()
        self.nb = robot.n_base_v  # 6
        self.n = robot.n
        self.frame = robot.tip_link if frame is None else frame
        fid = self.model.getFrameId(self.frame)
        if fid >= self.model.nframes:
            raise ValueError(f"no frame {self.frame!r} in the model")
        self.link = self.model.frames[fid].parentJoint  # the body that carries the payload
        self.placement = pin.SE3(self.model.frames[fid].placement)  # tip frame in that body
        self.nominal_link = pin.Inertia(self.model.inertias[self.link])
        self.pi = np.zeros(N_PI)

    def set_payload(self, pi: np.ndarray | None) -> None:
        """Payload pi (10, tip frame) on the tip body; None or m = 0 exactly: the nominal robot."""
        pi = np.zeros(N_PI) if pi is None else np.asarray(pi, float).copy()
        if pi.shape != (N_PI,):
            raise ValueError(f"pi must have {N_PI} entries, got shape {pi.shape}")
        if not np.any(pi):
            self.model.inertias[self.link] = self.nominal_link
        elif not pi[0] > 0.0 or not np.all(np.isfinite(pi)):
            raise ValueError(f"pi = {pi.tolist()}: not a rigid body (m must be > 0)")
        else:
            body = pin.Inertia.FromDynamicParameters(pi)
            self.model.inertias[self.link] = self.nominal_link + self.placement.act(body)
        self.pi = pi

    def _mass(self, q: np.ndarray) -> np.ndarray:
        m = pin.crba(self.model, self.data, q)
        return np.triu(m) + np.triu(m, 1).T  # CRBA fills the upper triangle

    def m_star(self, q: np.ndarray) -> np.ndarray:
        """M*(q) alone (one crba: ``control.model_based.robust_scale``'s nominal M*)."""
        m, nb = self._mass(q), self.nb
        return m[nb:, nb:] - m[nb:, :nb] @ np.linalg.solve(m[:nb, :nb], m[:nb, nb:])

    def m_star_diagonal(self, q: np.ndarray) -> np.ndarray:
        """diag(M*(q)) (``control.model_based.robust_scale``)."""
        return np.diagonal(self.m_star(q)).copy()

    def __call__(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M*, c*) at (q, v): with x = M_bb^-1 M_bm, M* = M_mm - M_bm^T x, c* = c_m - x^T c_b."""
        m, nb = self._mass(q), self.nb
        c = pin.nonLinearEffects(self.model, self.data, q, v)
        m_bm = m[:nb, nb:]
        x = np.linalg.solve(m[:nb, :nb], m_bm)
        return m[nb:, nb:] - m_bm.T @ x, c[nb:] - x.T @ c[:nb]
