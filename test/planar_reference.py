"""An independent planar derivation of the robot's dynamics, written for the tests.

No Pinocchio: every body is a point mass at its CoM plus a rotational inertia about z. A point
is ``p = r0 + sum_k L_k e(phi_k)`` with absolute angles ``phi_k = alpha + theta_1 + ... + theta_k``
(linear in q) and ``e(phi) = (cos phi, sin phi)``. Then, by Lagrange's equations for such a
system, ``M = sum m J^T J + I s s^T`` and ``C qdot = sum m J^T (Jdot qdot)`` with
``Jdot qdot = -sum_k L_k e(phi_k) (s_k . qdot)^2`` (rotational terms have constant Jacobians s).
"""

from __future__ import annotations

import numpy as np


def _e(phi: float) -> np.ndarray:
    return np.array([np.cos(phi), np.sin(phi)])


def _eperp(phi: float) -> np.ndarray:
    return np.array([-np.sin(phi), np.cos(phi)])


class PlanarReference:
    """Bodies of the chain as (mass, inertia, [(L_k, angle index k, perpendicular?)...])."""

    def __init__(self, m0, i0, b0, masses, inertias, a, b, payload=None):
        n = len(masses)
        self.n = n
        self.nv = 3 + n
        self.bodies = []  # (mass, inertia, angle index of the body, terms)
        self.bodies.append((m0, i0, 0, []))
        joint_terms = [(b0, 0, False)]  # joint 1 position relative to r0
        for i in range(n):
            com_terms = joint_terms + [(a[i], i + 1, False)]
            self.bodies.append((masses[i], inertias[i], i + 1, com_terms))
            joint_terms = joint_terms + [(a[i] + b[i], i + 1, False)]
        if payload is not None:
            pm, pi, off, lat = payload
            terms = joint_terms + [(off, n, False), (lat, n, True)]
            self.bodies.append((pm, pi, n, terms))

    def _s(self, k: int) -> np.ndarray:
        """d phi_k / d qdot: alpha and theta_1..theta_k."""
        s = np.zeros(self.nv)
        s[2] = 1.0
        s[3:3 + k] = 1.0
        return s

    def _phi(self, q: np.ndarray, k: int) -> float:
        return float(q[2] + q[3:3 + k].sum())

    def point(self, q, terms):
        p = q[:2].copy()
        for length, k, perp in terms:
            phi = self._phi(q, k)
            p += length * (_eperp(phi) if perp else _e(phi))
        return p

    def jac(self, q, terms):
        jac = np.zeros((2, self.nv))
        jac[0, 0] = jac[1, 1] = 1.0
        for length, k, perp in terms:
            phi = self._phi(q, k)
            d = -_e(phi) if perp else _eperp(phi)  # d/dphi of e or eperp
            jac += length * np.outer(d, self._s(k))
        return jac

    def jdot_qdot(self, q, v, terms):
        acc = np.zeros(2)
        for length, k, perp in terms:
            phi = self._phi(q, k)
            w = self._s(k) @ v
            acc += length * (-_eperp(phi) if perp else -_e(phi)) * w * w
        return acc

    def mass_matrix(self, q):
        m = np.zeros((self.nv, self.nv))
        for mass, inertia, k, terms in self.bodies:
            j = self.jac(q, terms)
            s = self._s(k)
            m += mass * j.T @ j + inertia * np.outer(s, s)
        return m

    def bias_forces(self, q, v):
        c = np.zeros(self.nv)
        for mass, _, _, terms in self.bodies:
            c += mass * self.jac(q, terms).T @ self.jdot_qdot(q, v, terms)
        return c

    def forward_dynamics(self, q, v, tau):
        return np.linalg.solve(self.mass_matrix(q), tau - self.bias_forces(q, v))

    def momentum(self, q, v):
        """(P, L about the origin, CoM)."""
        p = np.zeros(2)
        lo = 0.0
        mc = np.zeros(2)
        mt = 0.0
        for mass, inertia, k, terms in self.bodies:
            r = self.point(q, terms)
            rd = self.jac(q, terms) @ v
            p += mass * rd
            lo += mass * (r[0] * rd[1] - r[1] * rd[0]) + inertia * (self._s(k) @ v)
            mc += mass * r
            mt += mass
        return p, lo, mc / mt
