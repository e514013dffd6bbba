"""The planar free-floating robot as a Pinocchio model (Table 1; docs/method.md §1).

Generalized coordinates ``q = [x0, y0, alpha, theta_1..theta_n]`` with (x0, y0) the base CoM in
the inertial frame, velocities ``v = [v0x, v0y, omega0, thetadot_1..n]``. The base is a chain of
prismatic-x, prismatic-y and revolute-z joints, so q and v are plain inertial coordinates (no
quaternions, no local-frame twists) and the base generalized forces are inertial too. Zero gravity.

Following Pinocchio's split, ``pin.Model`` is built once and never mutated; ``RobotModel`` owns
one ``pin.Data`` workspace and exposes free-floating-robot quantities as numpy arrays.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

N_BASE = 3  # x0, y0, alpha


@dataclass(frozen=True)
class RobotParams:
    """Nominal robot (Table 1): what every node knows."""

    base_mass: float
    base_inertia: float
    joint1_offset: float
    link_mass: tuple[float, ...]
    link_inertia: tuple[float, ...]
    link_a: tuple[float, ...]
    link_b: tuple[float, ...]

    @property
    def n_joints(self) -> int:
        return len(self.link_mass)

    @classmethod
    def from_params(cls, p: Mapping[str, Any]) -> RobotParams:
        """From the validated shared parameters (``Params.shared``)."""
        return cls(
            base_mass=p["robot.base.mass"],
            base_inertia=p["robot.base.inertia"],
            joint1_offset=p["robot.base.joint1_offset"],
            link_mass=tuple(p["robot.links.mass"]),
            link_inertia=tuple(p["robot.links.inertia"]),
            link_a=tuple(p["robot.links.a"]),
            link_b=tuple(p["robot.links.b"]),
        )


@dataclass(frozen=True)
class PayloadParams:
    """A rigid payload held by the last link: the plant's secret (docs/method.md §1)."""

    mass: float
    inertia: float
    offset: float  # CoM beyond the tip of link n, along link n (m)
    lateral_offset: float = 0.0  # CoM perpendicular to link n (m)

    @classmethod
    def from_params(cls, p: Mapping[str, Any]) -> PayloadParams:
        """From the validated plant parameters."""
        return cls(p["payload.mass"], p["payload.inertia"], p["payload.offset"],
                   p["payload.lateral_offset"])


@dataclass(frozen=True)
class Momentum:
    """Total momentum of the system (Eq. 10), planar components, inertial frame."""

    linear: np.ndarray  # P = (Px, Py), kg m/s
    angular_cm: float  # L about the system CoM, kg m^2/s
    angular_origin: float  # L about the inertial origin, kg m^2/s
    com: np.ndarray  # system CoM (x, y), m


def _planar_inertia(mass: float, lever: np.ndarray, izz: float) -> pin.Inertia:
    # Only Izz acts in planar motion; Ixx = Iyy = Izz keeps the 3-D tensor well conditioned.
    return pin.Inertia(mass, lever, np.diag([izz, izz, izz]))


def build_pinocchio_model(robot: RobotParams, payload: PayloadParams | None = None) -> pin.Model:
    """Pinocchio model of the robot, with the payload's inertia merged into link n if given."""
    model = pin.Model()
    model.name = "spacebot"
    model.gravity = pin.Motion.Zero()
    eye = pin.SE3.Identity()
    jid = model.addJoint(0, pin.JointModelPX(), eye, "base_x")
    jid = model.addJoint(jid, pin.JointModelPY(), eye, "base_y")
    jid = model.addJoint(jid, pin.JointModelRZ(), eye, "base_alpha")
    model.appendBodyToJoint(jid, _planar_inertia(robot.base_mass, np.zeros(3),
                                                 robot.base_inertia), eye)
    model.addFrame(pin.Frame("base", jid, eye, pin.FrameType.OP_FRAME))
    offset = robot.joint1_offset
    for i in range(robot.n_joints):
        placement = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        jid = model.addJoint(jid, pin.JointModelRZ(), placement, f"j{i + 1}")
        com = np.array([robot.link_a[i], 0.0, 0.0])
        model.appendBodyToJoint(jid, _planar_inertia(robot.link_mass[i], com,
                                                     robot.link_inertia[i]), eye)
        model.addFrame(pin.Frame(f"link{i + 1}", jid, eye, pin.FrameType.OP_FRAME))
        offset = robot.link_a[i] + robot.link_b[i]
    tip = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
    model.addFrame(pin.Frame("tip", jid, tip, pin.FrameType.OP_FRAME))
    grasp = pin.SE3(np.eye(3), np.array([offset + (payload.offset if payload else 0.0),
                                         payload.lateral_offset if payload else 0.0, 0.0]))
    model.addFrame(pin.Frame("payload_com", jid, grasp, pin.FrameType.OP_FRAME))
    if payload is not None:
        model.inertias[jid] = model.inertias[jid] + _planar_inertia(
            payload.mass, grasp.translation.copy(), payload.inertia)
    return model


class RobotModel:
    """Dynamics and momentum of the free-floating robot for given (q, v, tau).

    The public API other tools are checked against (see README): ``mass_matrix``,
    ``bias_forces``, ``forward_dynamics``, ``momentum``, ``com``, ``centroidal_map``.
    """

    def __init__(self, robot: RobotParams, payload: PayloadParams | None = None) -> None:
        self.robot = robot
        self.payload = payload
        self.model = build_pinocchio_model(robot, payload)
        self.data = self.model.createData()
        self.nq = self.model.nq
        self.nv = self.model.nv
        self.n_joints = robot.n_joints
        self.total_mass = float(sum(inertia.mass for inertia in self.model.inertias))
        self._payload_frame = self.model.getFrameId("payload_com")
        self._tip_frame = self.model.getFrameId("tip")

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia M(q) (nv x nv), symmetric."""
        m = pin.crba(self.model, self.data, np.asarray(q, float))
        return np.triu(m) + np.triu(m, 1).T

    def bias_forces(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, v) v: Coriolis and centrifugal generalized forces (zero gravity)."""
        return pin.nonLinearEffects(self.model, self.data, np.asarray(q, float),
                                    np.asarray(v, float)).copy()

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Generalized acceleration for generalized force tau (nv; base entries are forces)."""
        return pin.aba(self.model, self.data, np.asarray(q, float), np.asarray(v, float),
                       np.asarray(tau, float)).copy()

    def com(self, q: np.ndarray) -> np.ndarray:
        """System CoM (x, y) in the inertial frame."""
        return pin.centerOfMass(self.model, self.data, np.asarray(q, float))[:2].copy()

    def centroidal_map(self, q: np.ndarray) -> np.ndarray:
        """Rows [Px, Py, L_cm] of the centroidal momentum matrix A_g(q) (3 x nv).

        Row 2 gives H_omega = A[2, 2] and H_omega_phi = A[2, 3:] of Eq. (10)-(12).
        """
        ag = pin.computeCentroidalMap(self.model, self.data, np.asarray(q, float))
        return ag[[0, 1, 5], :].copy()

    def momentum(self, q: np.ndarray, v: np.ndarray) -> Momentum:
        """P, L about the system CoM, L about the inertial origin, CoM (Eq. 10)."""
        q = np.asarray(q, float)
        v = np.asarray(v, float)
        hg = pin.computeCentroidalMomentum(self.model, self.data, q, v)
        com = self.data.com[0][:2].copy()
        lin = hg.linear[:2].copy()
        l_cm = float(hg.angular[2])
        return Momentum(lin, l_cm, l_cm + float(com[0] * lin[1] - com[1] * lin[0]), com)

    def frame_jacobian(self, q: np.ndarray, frame: str = "payload_com") -> np.ndarray:
        """Planar Jacobian rows [vx, vy, omega_z] of a frame's origin (3 x nv), inertial axes."""
        fid = self.model.getFrameId(frame)
        pin.computeJointJacobians(self.model, self.data, np.asarray(q, float))
        pin.updateFramePlacements(self.model, self.data)
        jac = pin.getFrameJacobian(self.model, self.data, fid, pin.LOCAL_WORLD_ALIGNED)
        return jac[[0, 1, 5], :].copy()

    def frame_position(self, q: np.ndarray, frame: str = "payload_com") -> np.ndarray:
        """(x, y) of a frame's origin in the inertial frame."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, float))
        return self.data.oMf[self.model.getFrameId(frame)].translation[:2].copy()
