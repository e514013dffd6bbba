"""Rank-k block form of k sequential RLS rank-one steps (adds and SW-RLS removals), for speed.

A planner step feeds the identifiers 3 momentum rows (the payload reading), and SW-RLS removes
3 old ones: 6 rank-one steps of Eq. (18a)/(18b) of ~9 small numpy calls each (~1 µs per call
at these sizes). The same k steps in one block take ~17 calls plus a k x k LDL^T in Python
floats (bench/bench_identifiers.py, p = 7: SW-RLS ~50 -> ~35 µs a step, RLS ~25 -> ~21 µs), and
compute the same thing:

With K = PN Psi^T (the block's rows at its start) and S = Psi PN Psi^T + diag(s) (s_j = +1 for an
added row, -1 for a removed one), the LDL^T factorization S = L D L^T without pivoting *is* the
sequential recursion: d_j = s_j + psi_j^T PN_(j-1) psi_j is step j's denominator, the innovation
e = L^-1 (phi - Psi Theta) holds each row's residual against the estimate after the rows before
it (eps1 of an added row, Eq. 18b's eps2 of a removed one), and W = K L^-T has step j's
PN_(j-1) psi_j as its column j. So

    Theta += W D^-1 e,    PN -= W D^-1 W^T

equals the k rank-one steps in exact arithmetic (only the round-off differs), and the
denominators are there to test against SW-RLS's downdate guard before anything is changed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def ldl_innovations(
    s: list[list[float]], eps: list[float], signs: Sequence[float], remove_tol: float
) -> tuple[list[float], list[float], list[list[float]]] | None:
    """LDL^T of S + diag(signs) (S symmetric k x k), the innovations e = L^-1 eps and L^-1.

    Returns (d, e, rows of X = L^-1), or None as soon as a removed row's denominator has
    -d < remove_tol (SW-RLS's guard: the caller then takes the sequential path, whose guard
    fires at that row). One pass, Python floats: for k <= 6 cheaper than any numpy call chain.
    """
    k = len(eps)
    low: list[list[float]] = []  # sub-diagonal rows of L
    d: list[float] = []
    e: list[float] = []
    xs: list[list[float]] = []
    for i, si in enumerate(s):
        li: list[float] = []
        ai: list[float] = []  # a_ij = L_ij d_j
        for j in range(i):
            lj = low[j]
            x = si[j]
            for m in range(j):
                x -= ai[m] * lj[m]
            ai.append(x)
            li.append(x / d[j])
        x = si[i] + signs[i]
        ee = eps[i]
        xi = [0.0] * k  # row i of L^-1: X_i = e_i^T - sum_m L_im X_m
        xi[i] = 1.0
        for m in range(i):
            lm = li[m]
            x -= ai[m] * lm
            ee -= lm * e[m]
            xm = xs[m]
            for j in range(m + 1):
                xi[j] -= lm * xm[j]
        if signs[i] < 0.0 and -x < remove_tol:
            return None
        low.append(li)
        d.append(x)
        e.append(ee)
        xs.append(xi)
    return d, e, xs


def rank_k_update(
    pn: FloatArray,
    theta: FloatArray,
    rows: FloatArray,
    phi: FloatArray,
    signs: Sequence[float],
    remove_tol: float = 0.0,
) -> tuple[list[float], list[float]] | None:
    """Apply k sequential rank-one steps (module docstring) to ``pn`` (p, p), ``theta`` (p,) in
    place; ``rows`` (k, p), ``phi`` (k,) in processing order, ``signs`` +1 add / -1 remove.

    Returns (innovations e, denominators d) per row, or None - with nothing changed - when a
    removal would trip the downdate guard ``-d < remove_tol``. PN is symmetrized after the
    update (W D^-1 W^T is not bit-exactly symmetric), so it stays exactly symmetric.
    """
    k_mat = pn @ rows.T  # (p, k)
    fac = ldl_innovations((rows @ k_mat).tolist(), (phi - rows @ theta).tolist(), signs,
                          remove_tol)
    if fac is None:
        return None
    d, e, xs = fac
    w = k_mat @ np.array(xs).T  # column j: PN_(j-1) psi_j
    wd = w / np.array(d)
    theta += wd @ np.array(e)
    pn -= wd @ w.T
    pn += pn.T
    pn *= 0.5
    return e, d
