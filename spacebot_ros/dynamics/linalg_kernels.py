"""Compiled Cholesky factorization and solves of small symmetric positive definite matrices,
shared by the compiled steps (``schur_kernels``: the base block of the mass matrix;
``identification.normal_kernels``: the identifiers' information matrix).

numba (``cache=True``); helpers of other kernels, called from compiled code only.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def cholesky(a: np.ndarray, p: int, upper: bool, low: np.ndarray) -> bool:
    """L L^T = A[:p, :p] into ``low`` (lower triangle; the strict upper one is left as is),
    reading A's upper triangle if ``upper`` else its lower one. False if A is not positive
    definite in floating point."""
    for j in range(p):
        s = a[j, j]
        for k in range(j):
            s -= low[j, k] * low[j, k]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        low[j, j] = d
        for i in range(j + 1, p):
            t = a[j, i] if upper else a[i, j]
            for k in range(j):
                t -= low[i, k] * low[j, k]
            low[i, j] = t / d
    return True


@njit(cache=True)
def cholesky_solve_vector(low: np.ndarray, b: np.ndarray, y: np.ndarray,
                          x: np.ndarray) -> None:
    """x = (L L^T)^-1 b: L y = b, then L^T x = y (``y`` scratch, length p)."""
    p = low.shape[0]
    for i in range(p):
        t = b[i]
        for k in range(i):
            t -= low[i, k] * y[k]
        y[i] = t / low[i, i]
    for i in range(p - 1, -1, -1):
        t = y[i]
        for k in range(i + 1, p):
            t -= low[k, i] * x[k]
        x[i] = t / low[i, i]
