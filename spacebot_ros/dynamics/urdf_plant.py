"""The plant of a URDF robot (robot.urdf set): ``SpatialPlant`` behind the loop's plant seam.

``Plant`` (dynamics/plant.py) is the built-in planar robot; this class shows the simulator and
the plant node the same surface - ``measure``, ``step(tau)``, ``momentum``, ``state`` - for a
robot read from its URDF, so the loop, the recording and the metrics need no second path:

- the joint disturbance is the same ``JointDisturbance`` (Section 6), one draw per joint;
- the payload (``payload.mode``): ``attached`` fixes ``payload.mass`` at ``payload.com`` in
  the tip link's frame with principal moments ``payload.inertia_xyz`` along its principal axes,
  turned by ``payload.rpy`` from the tip link's (``SpatialPlant.attach``); ``capture`` merges
  the same body, moving with ``payload.twist6``, at ``payload.capture_time`` in a
  momentum-conserving plastic impact (``SpatialPlant.capture``); ``none``: no payload;
- readings (``Measurement``): joint angles and rates, the root frame's pose (position +
  quaternion) and its twist in world-aligned axes (``UrdfRobot.base_twist``). Sensor noise
  (``noise.*``) perturbs the joint readings, the base position and the base twist; the
  attitude quaternion is reported exact;
- momentum: P and L (about the CoM and the inertial origin) of robot, payload and - before a
  capture - the free object, world-aligned 3-vectors (``SpatialMomentum``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from spacebot_ros.description import rpy_matrix
from spacebot_ros.dynamics.plant import JointDisturbance, Measurement, PlantState
from spacebot_ros.dynamics.spatial_plant import (
    FreeObject,
    SpatialMomentum,
    SpatialPlant,
    cross3,
    joint_noise,
)
from spacebot_ros.dynamics.urdf_robot import UrdfRobot, load_robot


def initial_state(robot: UrdfRobot, p: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """(q0, v0) from initial.base_pose6, initial.base_twist6, initial.theta, theta_dot."""
    pose = UrdfRobot.pose_from_xyz_rpy(p["initial.base_pose6"])
    base_q = robot.base_configuration(pose)
    q0 = robot.configuration(base_q, np.asarray(p["initial.theta"], float))
    v_base = robot.base_velocity(q0, p["initial.base_twist6"])
    return q0, np.concatenate((v_base, np.asarray(p["initial.theta_dot"], float)))


def rotation_angle(quat_a: np.ndarray, quat_b: np.ndarray) -> float:
    """Angle (rad, in [0, pi]) of the rotation taking attitude a to attitude b (quaternions
    (x, y, z, w)): 2 atan2(|vec(a* b)|, |w(a* b)|), accurate at small angles too."""
    rel = pin.Quaternion(np.asarray(quat_a, float)).conjugate() * pin.Quaternion(
        np.asarray(quat_b, float))
    c = rel.coeffs()
    return 2.0 * float(np.arctan2(np.linalg.norm(c[:3]), abs(c[3])))



def payload_inertia_cm(params: Mapping[str, Any]) -> np.ndarray:
    """The payload's inertia about its CoM in the tip link's frame: R diag(inertia_xyz) R^T,
    R the URDF roll-pitch-yaw ``payload.rpy`` of its principal axes (zeros: along the link's)."""
    rot = rpy_matrix(params.get("payload.rpy", (0.0, 0.0, 0.0)))
    return rot @ np.diag(np.asarray(params["payload.inertia_xyz"], float)) @ rot.T


class UrdfPlant:
    """True free-floating URDF robot: ``step(tau)`` advances one control step (module doc)."""

    def __init__(self, params: Mapping[str, Any]) -> None:
        """``params``: the plant node's view (shared keys plus the plant section)."""
        self.robot = load_robot(params["robot.urdf"], params["robot.base"])
        robot = self.robot
        self.n = robot.n
        self.joint_names = list(robot.joint_names)
        self.dt = float(params["run.dt"])
        q0, v0 = initial_state(robot, params)
        self.sim = SpatialPlant(robot, self.dt, int(params["integrator.substeps"]), q0, v0)
        self.payload_mode = params["payload.mode"]
        self.payload_mass = float(params["payload.mass"])
        self.payload_com = np.asarray(params["payload.com"], float)
        self.payload_inertia = payload_inertia_cm(params)
        self.payload_twist = np.asarray(params["payload.twist6"], float)
        self.capture_step: int | None = None
        self.capture_point: np.ndarray | None = None
        if self.payload_mode == "attached":
            self.sim.attach(pin.Inertia(self.payload_mass, self.payload_com,
                                        self.payload_inertia))
        elif self.payload_mode == "capture":
            self.capture_step = int(np.ceil(params["payload.capture_time"] / self.dt - 1e-9))
        self.disturbance = JointDisturbance.from_params(self.n, params)
        self.noise_enabled = bool(params["noise.enabled"])
        self.noise_std = (float(params["noise.position_std"]), float(params["noise.velocity_std"]))
        self.noise_rng = np.random.default_rng(params["noise.seed"])
        self.state = PlantState(0, self.sim.q, self.sim.v, self.payload_mode == "attached",
                                np.zeros(self.n), np.zeros(self.n))

    @property
    def t(self) -> float:
        return self.state.step * self.dt

    # -- momentum ------------------------------------------------------------------------
    def robot_momentum(self) -> SpatialMomentum:
        """Momentum of the robot (with the payload once it is held)."""
        return self.sim.momentum()

    def grasp_point(self) -> np.ndarray:
        """Where the payload's CoM sits when held: payload.com on the tip link, world frame."""
        placement = self.sim.frame_placement(self.robot.tip_link)
        return placement.rotation @ self.payload_com + placement.translation

    def _object(self, at: np.ndarray) -> FreeObject:
        rot = self.sim.frame_placement(self.robot.tip_link).rotation
        return FreeObject(self.payload_mass, np.asarray(at, float),
                          rot @ self.payload_inertia @ rot.T, self.payload_twist[:3],
                          self.payload_twist[3:6])

    def total_momentum(self, robot: SpatialMomentum, at: np.ndarray) -> SpatialMomentum:
        """A pre-capture robot momentum plus the free object's, its CoM ``at`` (world)."""
        p_obj, l_obj = self._object(at).momentum()
        lin = robot.linear + p_obj
        m_robot = self.robot.total_mass
        m = self.payload_mass
        com = (robot.com * m_robot + m * np.asarray(at, float)) / (m_robot + m)
        l_origin = robot.angular_origin + l_obj
        return SpatialMomentum(lin, l_origin - cross3(com, lin), l_origin, com)

    def momentum(self) -> SpatialMomentum:
        """Total momentum of robot + object: before a capture the free object is counted at
        the grasp point (as ``Plant.momentum`` does; its line is known only once grasped)."""
        if self.state.captured or self.payload_mode != "capture":
            return self.robot_momentum()
        return self.total_momentum(self.robot_momentum(), self.grasp_point())

    def object_position(self, t: float) -> np.ndarray | None:
        """The free object's CoM at time t once the capture fixed its line, else None."""
        if self.capture_point is None or self.capture_step is None:
            return None
        return self.capture_point + self.payload_twist[:3] * (t - self.capture_step * self.dt)

    def capture(self) -> None:
        """Merge the free payload at the grasp point now (``SpatialPlant.capture``)."""
        self.capture_point = self.grasp_point()
        self.sim.capture(self._object(self.capture_point))
        self.state.captured = True
        self.state.v = self.sim.v

    # -- the loop ------------------------------------------------------------------------
    def measure(self) -> Measurement:
        """Sensor outputs for the current state (module docstring), noise if enabled."""
        sim, robot = self.sim, self.robot
        q, v = sim.q, sim.v
        theta, theta_dot = sim.joint_state()
        pose = robot.base_pose(q)
        twist = robot.base_twist(q, v)
        if self.noise_enabled:
            pos_std, vel_std = self.noise_std
            theta, theta_dot = joint_noise(self.noise_rng, theta, theta_dot, pos_std, vel_std)
            pose[:3] += pos_std * self.noise_rng.standard_normal(3)
            twist += vel_std * self.noise_rng.standard_normal(6)
        return Measurement(self.t, self.state.step, theta, theta_dot, pose, twist,
                           self.state.last_tau.copy())

    def step(self, tau: np.ndarray) -> Measurement:
        """Advance one control step holding joint torque ``tau`` (N m); the new reading."""
        st = self.state
        if self.capture_step is not None and not st.captured and st.step >= self.capture_step:
            self.capture()
        d = self.disturbance(self.t, self.sim.v[self.robot.n_base_v:])
        tau = np.asarray(tau, float)
        self.sim.step(tau, d)
        st.step += 1
        st.q, st.v = self.sim.q, self.sim.v
        st.last_tau = tau.copy()
        st.last_disturbance = d
        return self.measure()

    def attitude(self) -> np.ndarray:
        """The base attitude now, (qx, qy, qz, qw)."""
        return self.robot.base_pose(self.sim.q)[3:7]


def momentum_drift3(mom0: SpatialMomentum, mom1: SpatialMomentum) -> dict[str, float]:
    """Relative change of a URDF robot's momentum 3-vectors over a run: |x1 - x0| / |x0| (the
    simulator's and the plant node's figure)."""
    def rel(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.linalg.norm(b - a) / max(float(np.linalg.norm(a)), 1e-300))

    return {"linear": rel(mom0.linear, mom1.linear),
            "angular_cm": rel(mom0.angular_com, mom1.angular_com),
            "angular_origin": rel(mom0.angular_origin, mom1.angular_origin)}


def make_plant(params: Mapping[str, Any]):
    """The plant the parameters describe: ``UrdfPlant`` when robot.urdf is set, else the
    built-in planar ``Plant``."""
    if params.get("robot.urdf"):
        return UrdfPlant(params)
    from spacebot_ros.dynamics.plant import Plant

    return Plant(params)
