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
import math

import numpy as np
from numba import njit


@njit(cache=True)
def _base_solve(m: np.ndarray, nb: int) -> np.ndarray:
    """x = M_bb^-1 [M_bt | 0] (nb x nt): Cholesky of M_bb (upper triangle of m read)."""
    nv = m.shape[0]
    nt = nv - nb
    low = np.zeros((nb, nb))
    for j in range(nb):
        s = m[j, j]
        for k in range(j):
            s -= low[j, k] * low[j, k]
        d = math.sqrt(s)
        low[j, j] = d
        for i in range(j + 1, nb):
            t = m[j, i]  # upper triangle: m[j, i] = m[i, j]
            for k in range(j):
                t -= low[i, k] * low[j, k]
            low[i, j] = t / d
    x = np.empty((nb, nt))
    y = np.empty(nb)
    for col in range(nt):
        for i in range(nb):
            t = m[i, nb + col]
            for k in range(i):
                t -= low[i, k] * y[k]
            y[i] = t / low[i, i]
        for i in range(nb - 1, -1, -1):
            t = y[i]
            for k in range(i + 1, nb):
                t -= low[k, i] * x[k, col]
            x[i, col] = t / low[i, i]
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
