"""The plant: the true robot (with the captured object), integrated at the control step.

This is the only place the payload's parameters live (docs/method.md §1). Each control step holds
the commanded joint torque and the joint disturbance constant (zero-order hold, as a 1 kHz
digital loop does) and integrates with classic RK4 over ``substeps`` substeps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from spacebot_ros.dynamics.model import N_BASE, Momentum, PayloadParams, RobotModel, RobotParams
from spacebot_ros.dynamics.rk4_kernels import combine as rk4_combine
from spacebot_ros.dynamics.rk4_kernels import joint_disturbance
from spacebot_ros.dynamics.rk4_kernels import stage as rk4_stage
from spacebot_ros.dynamics.rk4_kernels import warm_up as warm_up_rk4

DISTURBANCE_BLOCK = 1024  # steps of uniform draws per rng call (JointDisturbance)


class JointDisturbance:
    """d_i = c sign(thetadot_i) + A sin(w t) + R rand(0,1) (Section 6), from a seeded generator.

    It enters as ``M qdd + C qd + d = tau`` (Eq. 1): the Coulomb part opposes the motion. One
    draw per joint per control step; the whole term is held over the step.
    """

    def __init__(self, n_joints: int, enabled: bool, coulomb: float, sine_amplitude: float,
                 sine_frequency: float, random_amplitude: float, seed: int) -> None:
        self.n = n_joints
        self.enabled = enabled
        self.coulomb = coulomb
        self.sine_amplitude = sine_amplitude
        self.sine_frequency = sine_frequency
        self.random_amplitude = random_amplitude
        self.rng = np.random.default_rng(seed)
        # the uniform draws, BLOCK steps at a time: the same stream as one rng.random(n) a
        # step (a Generator fills an array in draw order), without ~1 µs of call a step
        self._block = np.empty((0, n_joints))
        self._next = 0

    @classmethod
    def from_params(cls, n_joints: int, p: Mapping[str, Any]) -> JointDisturbance:
        return cls(n_joints, p["disturbance.enabled"], p["disturbance.coulomb"],
                   p["disturbance.sine_amplitude"], p["disturbance.sine_frequency"],
                   p["disturbance.random_amplitude"], p["disturbance.seed"])

    def __call__(self, t: float, theta_dot: np.ndarray) -> np.ndarray:
        if not self.enabled:
            return np.zeros(self.n)
        if self._next == len(self._block):
            self._block, self._next = self.rng.random((DISTURBANCE_BLOCK, self.n)), 0
        rand = self._block[self._next]
        self._next += 1
        d = np.empty(self.n)
        # the sine is one scalar: math.sin, not a 0-d numpy call (~1 us a step)
        joint_disturbance(np.asarray(theta_dot, float), rand, self.coulomb,
                          self.sine_amplitude * math.sin(self.sine_frequency * t),
                          self.random_amplitude, d)
        return d


class _computed_once:  # noqa: N801 (a decorator, named like one)
    """A read-only attribute computed on first read and stored on the instance:
    ``functools.cached_property`` without its lock, whose first read costs ~2 µs in Python
    3.11 (a reading is read by one thread)."""

    def __init__(self, func: Callable[[Any], Any]) -> None:
        self.func, self.name, self.__doc__ = func, func.__name__, func.__doc__

    def __get__(self, obj: Any, owner: type | None = None) -> Any:
        if obj is None:
            return self
        value = obj.__dict__[self.name] = self.func(obj)
        return value


@dataclass
class Measurement:
    """What the sensors report at one instant (README, Recordings).

    The base has one of two shapes. The built-in planar robot: ``base_pose`` = (x0, y0,
    alpha) of the base CoM, ``base_twist`` = (v0x, v0y, omega0). A URDF robot (robot.urdf,
    docs/robots.md): ``base_pose`` = (x, y, z, qx, qy, qz, qw) of its root frame in the inertial
    frame, ``base_twist`` = (vx, vy, vz, wx, wy, wz), the root frame origin's velocity and the
    base angular velocity, both in world-aligned axes (a planar URDF base fills z = 0, a
    rotation about z, vz = wx = wy = 0). The accessors below read both alike, the planar robot
    as the spatial case with no out-of-plane motion; ``omega0`` is the z component of the
    angular velocity either way (the paper's omega0 for the planar robot).
    """

    t: float
    step: int
    theta: np.ndarray
    theta_dot: np.ndarray
    base_pose: np.ndarray  # x0, y0, alpha | x, y, z, qx, qy, qz, qw
    base_twist: np.ndarray  # v0x, v0y, omega0 | vx, vy, vz, wx, wy, wz (world axes)
    effort: np.ndarray  # joint torque applied over the step that ended here

    @property
    def spatial(self) -> bool:
        """True for a 3-D base reading (pose with a quaternion, 6-D twist)."""
        return len(self.base_pose) == 7

    @_computed_once
    def omega0(self) -> float:
        """Base angular velocity about the inertial z axis (rad/s)."""
        return float(self.base_twist[5] if len(self.base_twist) == 6 else self.base_twist[2])

    @_computed_once
    def planar_q(self) -> np.ndarray:
        """[x0, y0, alpha, theta] of the built-in planar robot (read-only use: the planner and
        the controller of one step share it; cached, as ``planar_v`` and ``omega0``, since a
        step reads them several times and a reading's fields are never changed)."""
        return np.concatenate((self.base_pose, self.theta))

    @_computed_once
    def planar_v(self) -> np.ndarray:
        """[v0x, v0y, omega0, thetadot] of the built-in planar robot (read-only use)."""
        return np.concatenate((self.base_twist, self.theta_dot))

    @property
    def angular_velocity(self) -> np.ndarray:
        """Base angular velocity (wx, wy, wz), world axes (rad/s)."""
        if len(self.base_twist) == 6:
            return np.asarray(self.base_twist[3:6], float)
        return np.array([0.0, 0.0, float(self.base_twist[2])])

    @property
    def attitude(self) -> np.ndarray:
        """Base attitude as a unit quaternion (qx, qy, qz, qw)."""
        if self.spatial:
            return np.asarray(self.base_pose[3:7], float)
        half = 0.5 * float(self.base_pose[2])
        return np.array([0.0, 0.0, math.sin(half), math.cos(half)])

    @property
    def position(self) -> np.ndarray:
        """Base position (x, y, z) in the inertial frame (m)."""
        if self.spatial:
            return np.asarray(self.base_pose[:3], float)
        return np.array([float(self.base_pose[0]), float(self.base_pose[1]), 0.0])


@dataclass
class PlantState:
    """Everything the plant integrates, explicit so nodes and the simulator step it alike."""

    step: int
    q: np.ndarray
    v: np.ndarray
    captured: bool
    last_tau: np.ndarray
    last_disturbance: np.ndarray = field(default_factory=lambda: np.zeros(0))


class Plant:
    """True free-floating robot: ``step(tau)`` advances one control step of ``dt`` seconds."""

    def __init__(self, params: Mapping[str, Any]) -> None:
        """``params``: the plant node's view (shared keys plus the plant section)."""
        self.robot = RobotParams.from_params(params)
        self.n = self.robot.n_joints
        self.dt = float(params["run.dt"])
        self.substeps = int(params["integrator.substeps"])
        self.payload = PayloadParams.from_params(params)
        self.payload_mode = params["payload.mode"]
        self.capture_step: int | None = None
        self.capture_point: np.ndarray | None = None  # grasp point (x, y) at the capture
        self.arm_only = RobotModel(self.robot)
        if self.payload_mode == "none":
            self.with_payload = self.arm_only
        else:
            self.with_payload = RobotModel(self.robot, self.payload)
        if self.payload_mode == "capture":
            # The first step whose start time reaches capture_time.
            self.capture_step = int(np.ceil(params["payload.capture_time"] / self.dt - 1e-9))
        self.payload_velocity = np.asarray(params["payload.velocity"], float)
        self.payload_spin = float(params["payload.spin"])
        self.disturbance = JointDisturbance.from_params(self.n, params)
        self.noise_enabled = bool(params["noise.enabled"])
        self.noise_std = (float(params["noise.position_std"]), float(params["noise.velocity_std"]))
        self.noise_rng = np.random.default_rng(params["noise.seed"])
        q0 = np.r_[params["initial.base_position"], params["initial.alpha"],
                   params["initial.theta"]].astype(float)
        v0 = np.r_[params["initial.base_velocity"], params["initial.omega0"],
                   params["initial.theta_dot"]].astype(float)
        self.state = PlantState(0, q0, v0, self.payload_mode == "attached", np.zeros(self.n),
                                np.zeros(self.n))
        self._tau_full = np.zeros(N_BASE + self.n)
        self._rk4_work = tuple(np.empty((9, N_BASE + self.n)))  # rk4's stage scratch
        warm_up_rk4()  # before any loop's first step (once per process)

    @property
    def model(self) -> RobotModel:
        """The model currently integrated (arm only before a capture, with payload after)."""
        return self.with_payload if self.state.captured else self.arm_only

    @property
    def t(self) -> float:
        return self.state.step * self.dt

    def momentum(self) -> Momentum:
        """Total momentum of robot + object (Eq. 10): what the capture conserves.

        Before a capture the free object is a separate body with its own momentum (m v_p,
        and I w_p plus m r x v_p about the origin); leaving it out would make the reported
        totals jump at the capture. Live, the object is taken at the grasp point, where the
        merge puts it (its true position is known only once it is grasped): P and L about the
        origin are then continuous through the capture and, for an object at rest (the
        capture scenario's v_p = 0), exactly conserved over the whole run; L about the CoM is
        continuous at the capture but moves with the grasp point before it. ``total_momentum``
        recomputes a pre-capture total with the object where it really was.
        """
        if self.state.captured or self.payload_mode != "capture":
            return self.robot_momentum()
        return self.total_momentum(self.robot_momentum(), self.grasp_point())

    def robot_momentum(self) -> Momentum:
        """Momentum of the robot alone (with the payload once it is held)."""
        return self.model.momentum(self.state.q, self.state.v)

    def grasp_point(self) -> np.ndarray:
        """Where the payload's CoM sits when held: (x, y) of the payload frame now."""
        return self.with_payload.frame_position(self.state.q, "payload_com")

    def object_position(self, t: float) -> np.ndarray | None:
        """The free object's CoM at time t once the capture fixed its line, else None.

        It moves at v_p and is at the grasp point at the capture: r(t) = r_c + v_p (t - t_c).
        """
        if self.capture_point is None or self.capture_step is None:
            return None
        return self.capture_point + self.payload_velocity * (t - self.capture_step * self.dt)

    def total_momentum(self, robot: Momentum, at: np.ndarray) -> Momentum:
        """A pre-capture robot momentum plus the free object's with its CoM ``at`` (x, y)."""
        m = self.payload.mass
        p_pay = m * self.payload_velocity
        lin = robot.linear + p_pay
        m_robot = self.arm_only.total_mass
        com = (robot.com * m_robot + m * np.asarray(at, float)) / (m_robot + m)
        l_origin = (robot.angular_origin + self.payload.inertia * self.payload_spin
                    + float(at[0] * p_pay[1] - at[1] * p_pay[0]))
        l_cm = l_origin - float(com[0] * lin[1] - com[1] * lin[0])
        return Momentum(lin, l_cm, l_origin, com)

    def momentum_with_free_payload(self) -> Momentum:
        """Robot plus a free payload at the grasp point with its own velocity and spin."""
        return self.momentum()

    def capture(self) -> None:
        """Perfectly inelastic, momentum-conserving merge of the free payload at the grasp point.

        Generalized momentum is additive: M_c(q) v+ = M_arm(q) v- + J_p^T [m v_p; I w_p], with
        J_p the payload-CoM Jacobian. The base rows of this are total P and L about the origin,
        so both are conserved exactly (up to the linear solve's round-off).
        """
        st = self.state
        self.capture_point = self.grasp_point()
        jac = self.with_payload.frame_jacobian(st.q, "payload_com")
        h_pay = np.r_[self.payload.mass * self.payload_velocity,
                      self.payload.inertia * self.payload_spin]
        gen_momentum = self.arm_only.mass_matrix(st.q) @ st.v + jac.T @ h_pay
        st.v = np.linalg.solve(self.with_payload.mass_matrix(st.q), gen_momentum)
        st.captured = True

    def measure(self) -> Measurement:
        """Sensor outputs for the current state, with seeded noise if enabled."""
        st = self.state
        q, v = st.q, st.v
        if self.noise_enabled:
            q = q + self.noise_rng.normal(0.0, self.noise_std[0], q.shape)
            v = v + self.noise_rng.normal(0.0, self.noise_std[1], v.shape)
        return Measurement(self.t, st.step, q[N_BASE:].copy(), v[N_BASE:].copy(),
                           q[:N_BASE].copy(), v[:N_BASE].copy(), st.last_tau.copy())

    def _begin_step(self) -> np.ndarray:
        """Capture if due; the joint disturbance held over this step."""
        st = self.state
        if self.capture_step is not None and not st.captured and st.step >= self.capture_step:
            self.capture()
        return self.disturbance(self.t, st.v[N_BASE:])

    def step_coupled(self, law: Callable[[float, np.ndarray, np.ndarray, np.ndarray],
                                         tuple[np.ndarray, np.ndarray]],
                     aux: np.ndarray) -> tuple[Measurement, np.ndarray]:
        """Advance one step with the torque evaluated at every RK4 stage (continuous coupling).

        ``law(s, theta, theta_dot, aux) -> (tau, aux_dot)``: s is the time into the step, aux
        a controller state integrated alongside (the adaptive weights). Returns the new reading
        (its effort is the torque at the step's start) and the integrated aux.
        """
        st = self.state
        d = self._begin_step()
        first: list[np.ndarray] = []

        def joint_law(s, q, v, x):
            tau, x_dot = law(s, q[N_BASE:], v[N_BASE:], x)
            if not first:
                first.append(np.array(tau, float))
            return tau, x_dot

        st.q, st.v, aux = rk4_coupled(self.model, st.q, st.v, aux, joint_law, d, self.dt,
                                      self.substeps)
        st.step += 1
        st.last_tau = first[0]
        st.last_disturbance = d
        return self.measure(), aux

    def step(self, tau: np.ndarray) -> Measurement:
        """Advance one control step holding joint torque ``tau`` (N m); return the new reading."""
        st = self.state
        d = self._begin_step()
        tau = np.asarray(tau, float)
        self._tau_full[N_BASE:] = tau - d
        st.q, st.v = rk4(self.model, st.q, st.v, self._tau_full, self.dt, self.substeps,
                         self._rk4_work)
        st.step += 1
        st.last_tau = tau.copy()
        st.last_disturbance = d
        return self.measure()


def rk4_coupled(model: RobotModel, q: np.ndarray, v: np.ndarray, aux: np.ndarray,
                law: Callable[[float, np.ndarray, np.ndarray, np.ndarray],
                              tuple[np.ndarray, np.ndarray]],
                d: np.ndarray, dt: float, substeps: int = 1
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RK4 of (q, v, aux) with the joint torque from ``law(s, q, v, aux) -> (tau, aux_dot)``
    evaluated at every stage (s = time into the step); ``d`` is the held joint disturbance."""
    h = dt / substeps
    fd = model.forward_dynamics
    gen = np.zeros(N_BASE + len(d))

    def f(s: float, q_: np.ndarray, v_: np.ndarray, x_: np.ndarray):
        tau, x_dot = law(s, q_, v_, x_)
        gen[N_BASE:] = tau - d
        return fd(q_, v_, gen), x_dot

    for i in range(substeps):
        s0 = i * h
        a1, x1 = f(s0, q, v, aux)
        q2, v2, w2 = q + 0.5 * h * v, v + 0.5 * h * a1, aux + 0.5 * h * x1
        a2, x2 = f(s0 + 0.5 * h, q2, v2, w2)
        q3, v3, w3 = q + 0.5 * h * v2, v + 0.5 * h * a2, aux + 0.5 * h * x2
        a3, x3 = f(s0 + 0.5 * h, q3, v3, w3)
        q4, v4, w4 = q + h * v3, v + h * a3, aux + h * x3
        a4, x4 = f(s0 + h, q4, v4, w4)
        q = q + (h / 6.0) * (v + 2.0 * v2 + 2.0 * v3 + v4)
        v = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        aux = aux + (h / 6.0) * (x1 + 2.0 * x2 + 2.0 * x3 + x4)
    return q, v, aux


def rk4(model: RobotModel, q: np.ndarray, v: np.ndarray, tau: np.ndarray, dt: float,
        substeps: int = 1, work: tuple[np.ndarray, ...] | None = None
        ) -> tuple[np.ndarray, np.ndarray]:
    """Classic RK4 of (q, v)' = (v, ABA(q, v, tau)) over dt in ``substeps`` equal substeps.

    q is a plain vector (prismatic and revolute-z joints), so the update is additive. ABA is
    called on Pinocchio directly (``RobotModel.forward_dynamics`` without its ``np.asarray``
    wrapping: q, v, tau are float arrays here). The stage arguments and the weighted sum
    v + 2 (v2 + v3) + v4 are compiled loops (``rk4_kernels``: the same operations as numpy's,
    bit for bit, without ~27 small-array calls); ABA's result lives in Pinocchio's workspace,
    so each stage kernel copies it before the next call, and the last one is summed from there.
    ``work``: nine scratch vectors for the stages (a plant keeps its own: only this call reads
    them; the returned q, v are new arrays).
    """
    h = dt / substeps
    half = 0.5 * h
    sixth = h / 6.0
    pm, pd = model.model, model.data
    aba = pin.aba
    tau = np.asarray(tau, float)
    q2, v2, q3, v3, q4, v4, a1, a2, a3 = np.empty((9, len(q))) if work is None else work
    for _ in range(substeps):
        rk4_stage(q, v, v, aba(pm, pd, q, v, tau), half, q2, v2, a1)
        rk4_stage(q, v, v2, aba(pm, pd, q2, v2, tau), half, q3, v3, a2)
        rk4_stage(q, v, v3, aba(pm, pd, q3, v3, tau), h, q4, v4, a3)
        q_new, v_new = np.empty(len(q)), np.empty(len(q))
        rk4_combine(q, v, v2, v3, v4, a1, a2, a3, aba(pm, pd, q4, v4, tau), sixth, q_new, v_new)
        q, v = q_new, v_new
    return q, v
