"""Where every part of the robot is, from the model's parameters (Table 1) and a state.

The planar chain of spacebot_ros.dynamics.model in closed form: the base CoM at (x0, y0) with
attitude alpha; joint 1 at b0 along the base x-axis; joint i+1 at a_i + b_i along link i, whose
absolute angle is phi_i = alpha + theta_1 + ... + theta_i (the kinematics behind Eq. 1 and 10);
the tip at a_n + b_n along link n; the payload CoM ``payload.offset`` beyond the tip along link n
(``payload.lateral_offset`` across it). The same frames the Pinocchio model builds
(``test_viz`` checks them against ``pin.framesForwardKinematics`` to 1e-9), but vectorized over
many states and without Pinocchio, so the animation of a 40 s run costs milliseconds here.

Drawing sizes come from the model too, so a robot with other parameters is drawn to its own
scale: the base is a square of half-side b0 (joint 1 sits on its face), the payload a square
of half-side min(radius of gyration sqrt(I/m), its offset from the tip) (so it touches the
gripper), links are as thick as a tenth of the shortest link.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from spacebot_ros.dynamics.model import N_BASE, PayloadParams, RobotParams

SHARED = "/**"  # the shared parameter section (params.schema.SHARED)


@dataclass(frozen=True)
class Geometry:
    """What the drawings need of a robot: lengths and masses (Table 1), payload, sizes."""

    robot: RobotParams
    payload: PayloadParams | None  # None: the run has no payload (payload.mode none)
    payload_mode: str = "attached"  # attached | capture | none
    capture_time: float = math.inf  # s; the payload is held from then on (mode capture)
    payload_velocity: tuple[float, float] = (0.0, 0.0)  # free payload, before the capture
    payload_spin: float = 0.0

    @property
    def n(self) -> int:
        return self.robot.n_joints

    @property
    def base_half(self) -> float:
        """Half-side of the base square: joint 1 on its face, else from Iz0 = m s^2 / 6."""
        if self.robot.joint1_offset > 0.0:
            return self.robot.joint1_offset
        m, i = self.robot.base_mass, self.robot.base_inertia
        return 0.5 * math.sqrt(6.0 * i / m) if m > 0 else 0.5

    @property
    def link_width(self) -> float:
        lengths = [a + b for a, b in zip(self.robot.link_a, self.robot.link_b, strict=True)]
        positive = [x for x in lengths if x > 0] or [1.0]
        return 0.1 * min(positive)

    @property
    def payload_half(self) -> float:
        p = self.payload
        if p is None:
            return 0.0
        gyration = math.sqrt(p.inertia / p.mass) if p.mass > 0 else 0.1
        reach = math.hypot(p.offset, p.lateral_offset)
        return max(min(gyration, reach) if reach > 0 else gyration, 1e-3)

    @property
    def reach(self) -> float:
        """Farthest any point of the robot gets from the base CoM (for the picture's scale)."""
        arm = sum(self.robot.link_a) + sum(self.robot.link_b) + self.robot.joint1_offset
        extra = 0.0
        if self.payload is not None:
            extra = math.hypot(self.payload.offset, self.payload.lateral_offset) + \
                self.payload_half * math.sqrt(2.0)
        return arm + extra + self.base_half * math.sqrt(2.0)

    def held(self, t: float) -> bool:
        """The payload rides on link n at time t (the plant captures at the first step whose
        start time reaches payload.capture_time)."""
        if self.payload is None:
            return False
        return self.payload_mode == "attached" or t >= self.capture_time - 1e-12

    @classmethod
    def from_params(cls, shared: Mapping[str, Any], plant: Mapping[str, Any] | None) -> Geometry:
        """From the shared section and (when known) the plant's section of a run's parameters.

        Without the plant's section (a viewer that was not told the payload) nothing is drawn
        for the payload.
        """
        robot = RobotParams.from_params(shared)
        if not plant or plant.get("payload.mode", "none") == "none" or \
                "payload.mass" not in plant:
            return cls(robot, None, "none")
        mode = str(plant["payload.mode"])
        return cls(robot, PayloadParams.from_params({"payload.lateral_offset": 0.0, **plant}),
                   mode, float(plant.get("payload.capture_time", math.inf))
                   if mode == "capture" else math.inf,
                   tuple(float(x) for x in plant.get("payload.velocity", (0.0, 0.0))),
                   float(plant.get("payload.spin", 0.0)))

    @classmethod
    def from_run_info(cls, info: Mapping[str, Any]) -> Geometry:
        """From a bag's run_info JSON (its ``parameters`` hold every section)."""
        params = info.get("parameters") or {}
        shared = params.get(SHARED)
        if not isinstance(shared, Mapping) or "robot.links.mass" not in shared:
            raise KeyError("run_info has no robot parameters (parameters['/**']['robot.*'])")
        plant = params.get("plant")
        return cls.from_params(shared, plant if isinstance(plant, Mapping) else None)


@dataclass
class Pose:
    """Positions of one state (or of many: leading axis T), inertial frame, metres/radians."""

    base: np.ndarray  # (..., 2) base CoM
    alpha: np.ndarray  # (...) base attitude
    joints: np.ndarray  # (..., n, 2) joints 1..n
    tip: np.ndarray  # (..., 2) tip of link n (the end effector)
    link_angles: np.ndarray  # (..., n) absolute angle phi_i of link i
    payload: np.ndarray  # (..., 2) payload CoM on link n (where it is when held)
    payload_angle: np.ndarray  # (...) its orientation when held (= phi_n)


def forward_kinematics(geom: Geometry, q: np.ndarray) -> Pose:
    """Positions of the chain for q = [x0, y0, alpha, theta_1..n] (shape (nq,) or (T, nq))."""
    q = np.asarray(q, float)
    r = geom.robot
    n = r.n_joints
    base = q[..., 0:2]
    alpha = q[..., 2]
    phi = alpha[..., None] + np.cumsum(q[..., N_BASE:N_BASE + n], axis=-1)
    lengths = np.asarray(r.link_a, float) + np.asarray(r.link_b, float)
    j1 = base + r.joint1_offset * np.stack((np.cos(alpha), np.sin(alpha)), axis=-1)
    steps = lengths[:, None] * np.stack((np.cos(phi), np.sin(phi)), axis=-1)  # (..., n, 2)
    ends = j1[..., None, :] + np.cumsum(steps, axis=-2)  # joints 2..n+1 (the last: the tip)
    joints = np.concatenate((j1[..., None, :], ends[..., :-1, :]), axis=-2)
    tip = ends[..., -1, :]
    last = phi[..., -1]
    c, s = np.cos(last), np.sin(last)
    p = geom.payload
    off, lat = (p.offset, p.lateral_offset) if p is not None else (0.0, 0.0)
    payload = tip + np.stack((off * c - lat * s, off * s + lat * c), axis=-1)
    return Pose(base, alpha, joints, tip, phi, payload, last.copy())


def system_com(geom: Geometry, pose: Pose, with_payload: bool) -> np.ndarray:
    """System CoM (x, y) from the link CoMs (a_i along link i), the base and, when held, the
    payload: what ``RobotModel.com`` computes with Pinocchio (Eq. 10's r_g)."""
    r = geom.robot
    a = np.asarray(r.link_a, float)
    dirs = np.stack((np.cos(pose.link_angles), np.sin(pose.link_angles)), axis=-1)
    link_com = pose.joints + a[:, None] * dirs
    masses = np.asarray(r.link_mass, float)
    total = r.base_mass * pose.base + np.einsum("i,...ij->...j", masses, link_com)
    m = r.base_mass + masses.sum()
    if with_payload and geom.payload is not None:
        total = total + geom.payload.mass * pose.payload
        m += geom.payload.mass
    return total / m


def free_payload(geom: Geometry, t: float, grasp: np.ndarray | None,
                 grasp_angle: float) -> tuple[np.ndarray, float]:
    """Where the free payload is at t < capture_time, given where the grasp point is at the
    capture (``grasp``) and link n's angle then: it drifts at payload.velocity and spins at
    payload.spin (the plant does not simulate it before the capture; these are the values the
    capture conserves, plant.Plant.capture). A live viewer cannot know ``grasp`` before the
    capture; it draws the free payload at the grasp point instead (markers.robot_markers)."""
    if grasp is None:
        raise ValueError("grasp point at the capture unknown")
    dt = t - geom.capture_time
    v = np.asarray(geom.payload_velocity, float)
    return np.asarray(grasp, float) + v * dt, grasp_angle + geom.payload_spin * dt
