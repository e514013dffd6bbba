"""Compiled kernels of ``normal``: one step of the normal equations of RLS / forgetting RLS /
SW-RLS (Eqs. 17-18 as a regularized least-squares fit) and its Cholesky solve.

Why compiled: a step of ``NormalEquations`` is ~15 small numpy / LAPACK calls on 7 x 8 arrays
(the payload reading: 3 rows a step, two identifiers on the same rows), each ~1-2 µs of Python
and wrapper around almost no arithmetic: ~20-30 µs a step an identifier. Here the same
operations, in the same order, are loops over the arrays (numba, ``cache=True``: compiled once
per checkout, loaded in ~0.1 s after that): ~3 µs. Arithmetic is the textbook one (products
summed in index order, Cholesky-Banachiewicz, forward and back substitution), so the numbers
differ from numpy's and LAPACK's in the last bits only.

Return codes of the steps: ``OK``; ``NOT_FINITE`` - a row holds NaN or inf, and nothing was
changed (refused before any row is absorbed, as ``base._check_rows``); ``NOT_SPD`` - the data
were absorbed but the Cholesky factorization failed (round-off on a singular R: the caller
solves again with LU, as ``normal`` did with LAPACK's ``dposv``).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from spacebot_ros.dynamics.linalg_kernels import cholesky, cholesky_solve_vector

OK, NOT_FINITE, NOT_SPD = 0, 1, 2


@njit(cache=True)
def cholesky_solve(info: np.ndarray, theta: np.ndarray, pn: np.ndarray) -> bool:
    """R Theta = b and PN = R^-1 for ``info`` = [R | b] (p x p+1, R symmetric positive
    definite; its lower triangle is read). False (outputs unchanged) if R is not positive
    definite in floating point."""
    p = info.shape[0]
    low = np.zeros((p, p))
    if not cholesky(info, p, False, low):
        return False
    cholesky_solve_vector(low, info[:, p], np.empty(p), theta)
    inv = np.zeros((p, p))  # L^-1 (lower), then PN = L^-T L^-1
    for i in range(p):
        inv[i, i] = 1.0 / low[i, i]
        for j in range(i):
            t = 0.0
            for k in range(j, i):
                t -= low[i, k] * inv[k, j]
            inv[i, j] = t / low[i, i]
    for i in range(p):
        for j in range(i + 1):
            t = 0.0
            for k in range(i, p):
                t += inv[k, i] * inv[k, j]
            pn[i, j] = t
            pn[j, i] = t
    return True


@njit(cache=True)
def _residuals(psi: np.ndarray, phi: np.ndarray, theta: np.ndarray, out: np.ndarray) -> None:
    """out[:r] = phi - psi theta."""
    r, p = psi.shape
    for i in range(r):
        t = phi[i]
        for k in range(p):
            t -= psi[i, k] * theta[k]
        out[i] = t


@njit(cache=True)
def _finite(psi: np.ndarray, phi: np.ndarray) -> bool:
    s = 0.0
    for x in psi.flat:
        s += x
    for x in phi:
        s += x
    return math.isfinite(s)


@njit(cache=True)
def _gram(psi: np.ndarray, phi: np.ndarray, block: np.ndarray) -> None:
    """block = Psi^T [Psi | phi] (p x p+1)."""
    r, p = psi.shape
    for i in range(p):
        for j in range(p):
            t = 0.0
            for k in range(r):
                t += psi[k, i] * psi[k, j]
            block[i, j] = t
        t = 0.0
        for k in range(r):
            t += psi[k, i] * phi[k]
        block[i, p] = t


@njit(cache=True)
def growing_step(info: np.ndarray, lam: float, psi: np.ndarray, phi: np.ndarray,
                 theta: np.ndarray, pn: np.ndarray, eps1: np.ndarray, eps2: np.ndarray,
                 block: np.ndarray) -> int:
    """RLS (lam = 1) / forgetting RLS: eps1 against the old Theta, R <- lam R + G, b <- lam b +
    g, solve, eps2 against the new Theta."""
    if not _finite(psi, phi):
        return NOT_FINITE
    _residuals(psi, phi, theta, eps1)
    _gram(psi, phi, block)
    if lam != 1.0:
        info *= lam
    info += block
    if not cholesky_solve(info, theta, pn):
        return NOT_SPD
    _residuals(psi, phi, theta, eps2)
    return OK


@njit(cache=True)
def window_finish(ring_rows: np.ndarray, counters: np.ndarray, full: bool, psi: np.ndarray,
                  phi: np.ndarray, theta: np.ndarray, eps2: np.ndarray) -> None:
    """The end of an SW-RLS step once Theta is solved: eps2 of the rows that leave the window
    (0 while it fills), this step's rows into their slot, the head on."""
    r, p = psi.shape
    head = counters[0]
    old = ring_rows[head]
    for i in range(r):
        if full:
            t = old[i, p]
            for k in range(p):
                t -= old[i, k] * theta[k]
            eps2[i] = t
        else:
            eps2[i] = 0.0
        for k in range(p):
            old[i, k] = psi[i, k]
        old[i, p] = phi[i]
    counters[0] = (head + 1) % ring_rows.shape[0]


@njit(cache=True)
def window_step(info: np.ndarray, prior: np.ndarray, ring: np.ndarray, ring_rows: np.ndarray,
                counters: np.ndarray, psi: np.ndarray, phi: np.ndarray, theta: np.ndarray,
                pn: np.ndarray, eps1: np.ndarray, eps2: np.ndarray) -> int:
    """SW-RLS: add this step's block, remove the one ``window`` steps old, re-sum exactly from
    the ring every ``window`` steps, solve, ``window_finish``. ``counters`` = (head, steps in
    the window, steps since the last re-sum, 1 if the window was full this step). On NOT_SPD
    the caller solves and calls ``window_finish`` itself."""
    if not _finite(psi, phi):
        return NOT_FINITE
    window = ring.shape[0]
    head, n_window, since = counters[0], counters[1], counters[2]
    _residuals(psi, phi, theta, eps1)
    full = n_window == window
    slot = ring[head]
    if full:
        info -= slot
    else:
        n_window += 1
    _gram(psi, phi, slot)  # the slot now holds this step's block
    info += slot
    since += 1
    if since >= window:  # bound the add/remove drift: re-sum exactly
        info[...] = prior
        for s in range(n_window):
            info += ring[s]
        since = 0
    counters[1] = n_window
    counters[2] = since
    counters[3] = 1 if full else 0
    if not cholesky_solve(info, theta, pn):
        return NOT_SPD
    window_finish(ring_rows, counters, full, psi, phi, theta, eps2)
    return OK


@functools.cache
def warm_up() -> None:
    """Load the compiled steps for the hot path's argument types (float64, C order) now, not
    at a loop's first step: a process's first call of a numba function costs ~0.4 s (the
    cache read and numba's set-up; ~0.4 s more to import numba), which at a realtime node's
    first step would stall the loop. Once per process (the first ``NormalEquations``)."""
    p, r, w = 2, 1, 2
    info = np.zeros((p, p + 1))
    info[0, 0] = info[1, 1] = 1.0
    theta, pn, eps1, eps2 = np.zeros(p), np.zeros((p, p)), np.zeros(r), np.zeros(r)
    psi, phi = np.ones((r, p)), np.ones(r)
    growing_step(info.copy(), 1.0, psi, phi, theta, pn, eps1, eps2, np.zeros((p, p + 1)))
    counters = np.zeros(4, np.int64)
    window_step(info.copy(), info.copy(), np.zeros((w, p, p + 1)), np.zeros((w, r, p + 1)),
                counters, psi, phi, theta, pn, eps1, eps2)
    window_finish(np.zeros((w, r, p + 1)), counters, False, psi, phi, theta, eps2)
    cholesky_solve(info, theta, pn)
