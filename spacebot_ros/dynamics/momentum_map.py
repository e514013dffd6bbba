"""Momentum map of the planar free-floating robot for any model the planner holds (Eqs. 10-12).

The reactionless planner needs, at the measured configuration q, the angular row of the
centroidal momentum map, ``L_cm = H_omega omega0 + H_omega_phi thetadot`` (Eq. 11/12; the base
translation columns of that row are zero), the linear rows ``P = A_P v`` and the CoM r_g, so that
``L0 - r_g x P0 = L_cm`` (Eq. 12) can be formed.

"Any model" means the nominal robot (Table 1, what every node knows) plus, optionally, a payload
held by the last link described by its *linear* inertial parameters (Atkeson-style)

    pi = (m, h_x, h_y, J),   h = m c,   J = I_cm + m |c|^2,

with c the payload CoM in the last link's joint frame (measured from joint n) and J its inertia
about joint n's axis. The total momentum is linear in pi (``payload_regressor``), which is what
the payload identifier of ``payload_id`` exploits; and the momentum map of "nominal robot +
payload pi" is assembled here in closed form from one Pinocchio pass over the nominal model, so a
planner can "rebuild the model" from a new estimate every control step at no extra cost. It
equals ``RobotModel(robot, payload).centroidal_map`` to round-off (``test_rns``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from spacebot_ros.dynamics import momentum_kernels as kernels
from spacebot_ros.dynamics.model import N_BASE, PayloadParams, RobotModel, RobotParams


@dataclass(frozen=True)
class PayloadInertia:
    """Linear inertial parameters pi = (m, m c_x, m c_y, J) of a payload on the last link.

    ``first_moment`` and ``inertia_joint`` are about joint n, in link n's frame: these are the
    parameters the momentum is linear in. ``com`` and ``inertia_cm`` give the usual ones back.
    """

    mass: float
    first_moment: tuple[float, float]
    inertia_joint: float

    @classmethod
    def from_vector(cls, pi: np.ndarray) -> PayloadInertia:
        """From (m, h_x, h_y, J)."""
        return cls(float(pi[0]), (float(pi[1]), float(pi[2])), float(pi[3]))

    @classmethod
    def from_payload_params(cls, robot: RobotParams, payload: PayloadParams) -> PayloadInertia:
        """From the plant-style description (offset beyond the tip of link n, inertia at CoM)."""
        cx = robot.link_a[-1] + robot.link_b[-1] + payload.offset
        cy = payload.lateral_offset
        m = payload.mass
        return cls(m, (m * cx, m * cy), payload.inertia + m * (cx * cx + cy * cy))

    def as_vector(self) -> np.ndarray:
        """(m, h_x, h_y, J)."""
        return np.array([self.mass, *self.first_moment, self.inertia_joint])

    @property
    def com(self) -> np.ndarray:
        """CoM in link n's joint frame (m); NaN for a massless payload."""
        if self.mass == 0.0:
            return np.full(2, np.nan)
        return np.asarray(self.first_moment) / self.mass

    @property
    def inertia_cm(self) -> float:
        """Inertia about the payload's own CoM, J - |h|^2 / m (kg m^2)."""
        if self.mass == 0.0:
            return self.inertia_joint
        hx, hy = self.first_moment
        return self.inertia_joint - (hx * hx + hy * hy) / self.mass

    def to_payload_params(self, robot: RobotParams) -> PayloadParams:
        """Back to the plant-style description (for building a ``RobotModel``)."""
        c = self.com
        return PayloadParams(
            self.mass,
            self.inertia_cm,
            float(c[0]) - robot.link_a[-1] - robot.link_b[-1],
            float(c[1]),
        )


@dataclass
class MomentumRows:
    """The momentum map at one configuration: momentum = rows @ v (v = [v0, omega0, thetadot])."""

    linear: np.ndarray  # (2, nv): P = linear @ v
    angular_origin: np.ndarray  # (nv,): L about the inertial origin
    angular_cm: np.ndarray  # (nv,): L about the system CoM; entries 0, 1 are zero
    com: np.ndarray  # (2,): system CoM r_g
    mass: float  # total mass

    @property
    def h_omega(self) -> float:
        """H_omega of Eq. (11): the base-rotation entry of the angular row (kg m^2)."""
        return float(self.angular_cm[2])

    @property
    def h_omega_phi(self) -> np.ndarray:
        """H_omega_phi of Eq. (11): the joint entries of the angular row (1 x n, as (n,))."""
        return self.angular_cm[N_BASE:]

    @property
    def a(self) -> np.ndarray:
        """a = H_omega_phi^T / H_omega: omega0 = c - a^T thetadot with c = L_cm / H_omega."""
        return self.angular_cm[N_BASE:] / self.angular_cm[2]

    def l_cm_from_momentum(self, p0: np.ndarray, l0: float) -> float:
        """L0 - r_g x P0 (Eq. 12's right side) for origin-referred initial momenta P0, L0."""
        return float(l0 - (self.com[0] * p0[1] - self.com[1] * p0[0]))


def _cross_rows(r: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """z-component of r x (rows @ v) as a row: r_x rows[1] - r_y rows[0]."""
    return r[0] * rows[1] - r[1] * rows[0]


class MomentumMap:
    """Momentum rows of "nominal robot + optional payload pi" at a configuration q (Eq. 10).

    One Pinocchio pass (centroidal map and last-joint Jacobian of the nominal model) per
    configuration, kept for the next call at the same q; the payload enters in closed form,
    linear in pi. Owns its own ``pin.Data`` workspace.
    """

    def __init__(self, robot: RobotParams) -> None:
        self.robot = robot
        self.nominal = RobotModel(robot)
        self.model = self.nominal.model
        self.data = self.model.createData()
        self.nv = self.model.nv
        self.n = robot.n_joints
        self.nominal_mass = self.nominal.total_mass
        self._jid = self.model.getJointId(f"j{self.n}")
        self._cache_q: bytes | None = None
        self._fl = np.zeros(8)  # com_nom (2), joint-n position (2), R (4), row major
        self._basis = np.empty((6, self.nv))
        kernels.warm_up()  # before any loop's first step (once per process)

    def _kinematics(self, q: np.ndarray) -> None:
        """One Pinocchio pass at q into ``_basis`` and ``_fl`` (kept for that q).

        ``_basis`` holds six rows: the nominal [Px, Py, L_cm] (centroidal map) and [v_n (2),
        omega_n] (the world-aligned velocity of joint n's origin, link n's rate); every momentum
        of "nominal + payload pi" is a combination of them (``payload_rows``, ``a_pair``,
        ``rows_both``); the nominal a is row 2's joint part over its base-rotation entry.
        ``_fl``: the nominal CoM, joint n's position and rotation R (row major). The last
        configuration's result is kept (read-only use): a planner step asks for the regression
        and a at the same q. Pinocchio computes; ``momentum_kernels.fill_basis`` only copies
        and rotates its outputs (as numpy slices that was ~6 µs of call overhead a step).
        """
        key = q.tobytes()
        if key == self._cache_q:
            return
        model, data = self.model, self.data
        ag = pin.computeCentroidalMap(model, data, q)
        pose = data.oMi[self._jid].homogeneous  # R and p of joint n, one binding access
        com = data.com[0]
        jac = pin.computeJointJacobian(model, data, q, self._jid)  # LOCAL frame
        kernels.fill_basis(ag, jac, pose, com, self._basis, self._fl)
        self._cache_q = key

    def rows(self, q: np.ndarray, payload: PayloadInertia | None = None) -> MomentumRows:
        """The momentum map at q for the nominal robot, plus ``payload`` if given."""
        return self.rows_both(q, payload)[1]

    def rows_both(
        self, q: np.ndarray, payload: PayloadInertia | None
    ) -> tuple[MomentumRows, MomentumRows]:
        """(nominal rows, rows with ``payload``) at q from one kinematics pass."""
        self._kinematics(np.asarray(q, float))
        ag, jw = self._basis[:3], self._basis[3:]
        cx, cy, px, py, r11, r12, r21, r22 = self._fl.tolist()
        com_nom, pos = np.array((cx, cy)), np.array((px, py))
        rot = np.array(((r11, r12), (r21, r22)))
        lin = ag[:2].copy()
        l_cm_nom = ag[2].copy()
        l_origin = l_cm_nom + _cross_rows(com_nom, lin)
        nominal = MomentumRows(lin, l_origin, l_cm_nom, com_nom.copy(), self.nominal_mass)
        if payload is None:
            return nominal, nominal
        m = payload.mass
        r = rot @ np.asarray(payload.first_moment, float)  # R h, world axes
        jv, jom = jw[:2], jw[2]
        # m v_n + omega x (R h); np.outer(a, b) is a[:, None] * b, written without its wrapper
        p_pay = m * jv + np.array(((-r[1],), (r[0],))) * jom
        l_pay = _cross_rows(pos, p_pay) + _cross_rows(r, jv) + payload.inertia_joint * jom
        mass = self.nominal_mass + m
        if not mass > 0.0:
            raise ValueError(f"total mass must be positive, got {mass!r} (payload mass {m!r})")
        com = (self.nominal_mass * com_nom + m * pos + r) / mass
        lin = lin + p_pay
        l_origin = l_origin + l_pay
        l_cm = l_origin - _cross_rows(com, lin)
        return nominal, MomentumRows(lin, l_origin, l_cm, com, mass)

    def payload_regressor(
        self, q: np.ndarray, v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Y (3 x 4) with [P_payload; L_payload,origin] = Y pi, plus the nominal P and L_origin.

        Returns ``(Y, P_nominal (2,), L_nominal_origin)`` at (q, v); the payload momentum is
        linear in pi = (m, h_x, h_y, J) (module docstring).
        """
        psi, phi = self.payload_rows(q, v)
        return -psi[:, :4], phi[:2], float(phi[2])

    def payload_rows(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The regression [P_nom; L_nom] = [-Y | I_3] [pi; P0; L0] at (q, v) in one go:
        rows psi (3 x 7) and observations phi = (P_nom x, y, L_nom origin) (``payload_id``;
        ``momentum_kernels.regression_rows`` writes the expressions)."""
        self._kinematics(np.asarray(q, float))
        psi, phi = np.empty((3, 7)), np.empty(3)
        kernels.regression_rows(self._basis, self._fl, np.asarray(v, float), psi, phi)
        return psi, phi

    def a_pair(self, q: np.ndarray, pi: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """(nominal a, a of "nominal + payload pi", that model's H_omega) at q: ``rows_both``'s
        ``.a`` and ``.h_omega``, without the rows the planner does not use.

        L_cm of the model with the payload is a fixed combination of the six cached rows
        (``_kinematics``): expanding ``rows_both``, with c the new CoM, r = R h,
        L_cm = L_cm,nom + (c_y - c_nom,y) P_x,nom + (c_nom,x - c_x) P_y,nom
        + (m (c_y - p_y) - r_y) v_n,x + (m (p_x - c_x) + r_x) v_n,y
        + ((p_x - c_x) r_x + (p_y - c_y) r_y + J) omega_n. That coefficient row times the
        basis (``momentum_kernels.a_pair``) replaces ~20 small-array operations. ValueError if
        the total mass is not positive (as ``rows_both``).
        """
        self._kinematics(np.asarray(q, float))
        a_nom, a_id = np.empty(self.n), np.empty(self.n)
        pi = np.asarray(pi, float)
        h_omega = kernels.a_pair(self._basis, self._fl, self.nominal_mass, pi, a_nom, a_id)
        if math.isnan(h_omega):
            m = float(pi[0])
            mass = self.nominal_mass + m
            if not mass > 0.0:
                raise ValueError(f"total mass must be positive, got {mass!r} (payload mass {m!r})")
        return a_nom, a_id, h_omega

    def a_nominal(self, q: np.ndarray) -> np.ndarray:
        """The nominal model's a at q (``rows(q).a``)."""
        self._kinematics(np.asarray(q, float))
        return self._basis[2, N_BASE:] / self._basis[2, 2]


def damped_pinv_row(h: np.ndarray, threshold: float, max_damping: float) -> np.ndarray:
    """Pseudo-inverse h^+ (n,) of a row vector h (1 x n), damped near |h| -> 0.

    h^+ = h^T / (|h|^2 + rho^2) with the variable damping of Nakamura & Hanafusa:
    rho^2 = max_damping^2 (1 - (|h| / threshold)^2) for |h| < threshold, else 0. So it is the
    exact Moore-Penrose inverse (rho = 0) away from the singularity, and bounded by
    1 / (2 max_damping) when H_omega_phi nearly vanishes (Eq. 13's singular case).
    """
    s2 = float(h @ h)
    rho2 = 0.0
    if threshold > 0.0 and s2 < threshold * threshold:
        rho2 = max_damping * max_damping * (1.0 - s2 / (threshold * threshold))
    if s2 + rho2 == 0.0:
        return np.zeros_like(h)
    return h / (s2 + rho2)
