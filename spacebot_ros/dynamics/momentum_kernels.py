"""Compiled arithmetic of the planar momentum map (``momentum_map``) around Pinocchio's calls.

Why compiled: a step of the payload planner reads the momentum map three times at the measured
q - the six basis rows from Pinocchio's centroidal map and joint-n Jacobian, the payload
regression [P_nom; L_nom] = [-Y | I] [pi; P0; L0] (Eq. 17's rows for Eq. 18) and the pair
(nominal a, a of "nominal + pi-hat") for Eq. (19) - and each was ~20 numpy operations or
Python-float expressions on 2-7 element vectors: ~20 µs a step of call overhead around almost
no arithmetic, the same order as the two identifiers it feeds. Pinocchio stays the dynamics
(``computeCentroidalMap``, ``computeJointJacobian``, ``oMi``); these loops only combine its
outputs. The expressions are ``momentum_map``'s (its docstrings derive them), summed in the
order written there; products of the basis with v and with the coefficient row are summed in
index order, so the last bits may differ from numpy's BLAS products they replace.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from spacebot_ros.dynamics.model import N_BASE  # x0, y0, alpha (a compile-time constant here)


@njit(cache=True)
def fill_basis(ag: np.ndarray, jac: np.ndarray, pose: np.ndarray, com: np.ndarray,
               basis: np.ndarray, floats: np.ndarray) -> None:
    """``basis`` (6 x nv) = [Px, Py, L_cm] of the nominal centroidal map ``ag`` (rows 0, 1, 5)
    and [v_n (2), omega_n] of joint n: R @ J_local[0:2] and J_local[5] (``jac`` is Pinocchio's
    LOCAL joint Jacobian, ``pose`` joint n's homogeneous placement). ``floats`` = (nominal CoM
    x, y, joint n's p_x, p_y, R11, R12, R21, R22)."""
    r11, r12, r21, r22 = pose[0, 0], pose[0, 1], pose[1, 0], pose[1, 1]
    for j in range(basis.shape[1]):
        basis[0, j] = ag[0, j]
        basis[1, j] = ag[1, j]
        basis[2, j] = ag[5, j]
        basis[3, j] = r11 * jac[0, j] + r12 * jac[1, j]
        basis[4, j] = r21 * jac[0, j] + r22 * jac[1, j]
        basis[5, j] = jac[5, j]
    floats[0], floats[1] = com[0], com[1]
    floats[2], floats[3] = pose[0, 3], pose[1, 3]
    floats[4], floats[5], floats[6], floats[7] = r11, r12, r21, r22


@njit(cache=True)
def regression_rows(basis: np.ndarray, floats: np.ndarray, v: np.ndarray, psi: np.ndarray,
                    phi: np.ndarray) -> None:
    """The payload regression at (q, v): ``psi`` (3 x 7) = [-Y | I_3], ``phi`` = (P_nom x, y,
    L_nom about the origin), with [P_payload; L_payload] = Y pi (``MomentumMap.payload_rows``).

    P = m v_n + omega (-(Rh)_y, (Rh)_x) with Rh = h_x e1 + h_y e2 (R's columns), and
    L_origin = p_n x P + (Rh) x v_n + J omega (a x b = a_x b_y - a_y b_x).
    """
    w = np.empty(6)  # the six basis momenta at v: P_nom x, y, L_cm nom, v_n x, y, omega_n
    for i in range(6):
        t = 0.0
        for j in range(v.shape[0]):
            t += basis[i, j] * v[j]
        w[i] = t
    pxn, pyn, lcm, vx, vy, om = w[0], w[1], w[2], w[3], w[4], w[5]
    cx, cy, px, py = floats[0], floats[1], floats[2], floats[3]
    r11, r12, r21, r22 = floats[4], floats[5], floats[6], floats[7]
    y10, y11 = om * -r21, om * r11
    y20, y21 = om * -r22, om * r12
    psi[:, :] = 0.0
    psi[0, 0], psi[0, 1], psi[0, 2] = -vx, -y10, -y20
    psi[1, 0], psi[1, 1], psi[1, 2] = -vy, -y11, -y21
    psi[2, 0] = -(px * vy - py * vx)
    psi[2, 1] = -((px * y11 - py * y10) + (r11 * vy - r21 * vx))
    psi[2, 2] = -((px * y21 - py * y20) + (r12 * vy - r22 * vx))
    psi[2, 3] = -om
    psi[0, 4] = psi[1, 5] = psi[2, 6] = 1.0
    phi[0], phi[1] = pxn, pyn
    phi[2] = lcm + (cx * pyn - cy * pxn)


@njit(cache=True)
def a_pair(basis: np.ndarray, floats: np.ndarray, nominal_mass: float, pi: np.ndarray,
           a_nom: np.ndarray, a_id: np.ndarray) -> float:
    """``a_nom`` = the nominal a, ``a_id`` = a of "nominal + payload pi" at the basis's q;
    returns that model's H_omega (``MomentumMap.a_pair`` derives the coefficient row). A total
    mass that is not positive gives NaN (a_id NaN too); so does H_omega <= 0 for a_id."""
    m, hx, hy, inertia = pi[0], pi[1], pi[2], pi[3]
    nv = basis.shape[1]
    h_nom = basis[2, 2]
    for j in range(N_BASE, nv):
        a_nom[j - N_BASE] = basis[2, j] / h_nom
    mass = nominal_mass + m
    if not mass > 0.0:
        a_id[:] = math.nan
        return math.nan
    cnx, cny, px, py = floats[0], floats[1], floats[2], floats[3]
    r11, r12, r21, r22 = floats[4], floats[5], floats[6], floats[7]
    rx, ry = r11 * hx + r12 * hy, r21 * hx + r22 * hy
    cx, cy = (nominal_mass * cnx + m * px + rx) / mass, (nominal_mass * cny + m * py + ry) / mass
    coef = (cy - cny, cnx - cx, 1.0, m * (cy - py) - ry, m * (px - cx) + rx,
            (px - cx) * rx + (py - cy) * ry + inertia)
    h_omega = 0.0
    for i in range(6):
        h_omega += coef[i] * basis[i, 2]
    for j in range(N_BASE, nv):
        t = 0.0
        for i in range(6):
            t += coef[i] * basis[i, j]
        a_id[j - N_BASE] = t / h_omega if h_omega > 0.0 else math.nan
    return h_omega


@functools.cache
def warm_up() -> None:
    """Load the kernels now, not at a loop's first step (``normal_kernels.warm_up``)."""
    nv = N_BASE + 1
    basis, floats = np.zeros((6, nv)), np.zeros(8)
    fill_basis(np.zeros((6, nv)), np.zeros((6, nv)), np.eye(4), np.zeros(3), basis, floats)
    basis[2, 2] = 1.0
    regression_rows(basis, floats, np.zeros(nv), np.empty((3, 7)), np.empty(3))
    a_pair(basis, floats, 1.0, np.zeros(4), np.empty(nv - N_BASE), np.empty(nv - N_BASE))
