"""Compiled Schur complements of the free-floating mass matrix: the joint-space dynamics
M* = M_tt - M_tb M_bb^-1 M_bt and c* = c_t - M_tb M_bb^-1 c_b (Umetani & Yoshida 1989; S5's
model, ``control.model_based``), from Pinocchio's crba M and nonLinearEffects c.

Why compiled: on a 3 + 4 planar model the arithmetic is ~200 flops, while the numpy form
(slices, a 3 x 3 inverse, two products, a triangle mirror) costs ~25 µs of call overhead a
step, and S5 needs it twice a step (the identified model's M*, c* and the nominal M*'s diagonal
for its robust bound). Loops over the arrays (numba, ``cache=True``) do it in ~1 µs. Only
the upper triangle of M is read (crba fills it; whether the binding mirrors it does not
matter). M_bb is inverted by Cholesky: the base block of a mass matrix is symmetric positive
definite.
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

from spacebot_ros.dynamics.linalg_kernels import cholesky, cholesky_solve_vector


@njit(cache=True)
def _base_solve(m: np.ndarray, nb: int) -> np.ndarray:
    """x = M_bb^-1 M_bt (nb x nt): Cholesky of M_bb (upper triangle of m read)."""
    nt = m.shape[0] - nb
    low = np.zeros((nb, nb))
    cholesky(m, nb, True, low)  # M_bb: a mass matrix's base block, positive definite
    x = np.empty((nb, nt))
    y, col_x = np.empty(nb), np.empty(nb)
    for col in range(nt):
        cholesky_solve_vector(low, np.ascontiguousarray(m[:nb, nb + col]), y, col_x)
        x[:, col] = col_x
    return x


@njit(cache=True)
def joint_space(m: np.ndarray, c: np.ndarray, nb: int, m_star: np.ndarray,
                c_star: np.ndarray) -> None:
    """M* (nt x nt, symmetric) and c* (nt) of the module docstring into the outputs."""
    nv = m.shape[0]
    nt = nv - nb
    x = _base_solve(m, nb)
    for i in range(nt):
        for j in range(i, nt):
            t = m[nb + i, nb + j]
            for k in range(nb):
                t -= m[k, nb + i] * x[k, j]
            m_star[i, j] = t
            m_star[j, i] = t
        t = c[nb + i]
        for k in range(nb):
            t -= x[k, i] * c[k]
        c_star[i] = t


@njit(cache=True)
def joint_space_diagonal(m: np.ndarray, nb: int, out: np.ndarray) -> None:
    """diag(M*) into ``out`` (nt)."""
    nt = m.shape[0] - nb
    x = _base_solve(m, nb)
    for i in range(nt):
        t = m[nb + i, nb + i]
        for k in range(nb):
            t -= m[k, nb + i] * x[k, i]
        out[i] = t


@functools.cache
def warm_up() -> None:
    """Load both kernels now, not at a loop's first step (``normal_kernels.warm_up``)."""
    m, c = np.eye(4), np.zeros(4)
    joint_space(m, c, 1, np.empty((3, 3)), np.empty(3))
    joint_space_diagonal(m, 1, np.empty(3))
