"""Compiled per-joint law (Eq. 20 with the ELM network of Eqs. 23-26 and the robust term of
Eq. 30): ``JointController.evaluate`` and ``rate`` for the ELM schemes (S2-S5), in one call.

Why compiled: the law is ~25 numpy calls on arrays of 4 joints x 60 neurons, ~40 µs a step of
call overhead against ~1 µs of arithmetic; every 1 kHz step of S3, S4 and S5 pays it. The
loops below do the same operations in the same order as ``joint_control`` (e.g. r = Lambda e +
ed, the torque parts summed (pd + a) + r); the sigmoid is 1 / (1 + exp(-z)) per neuron and
the products are summed in index order, so the numbers differ from numpy's in the last bits.

Robust modes: ``ROBUST_NONE`` (no u_R), ``ROBUST_BOUNDARY`` (-E_max sat(r / phi)),
``ROBUST_SIGN`` (-E_max sign(r)).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

ROBUST_NONE, ROBUST_BOUNDARY, ROBUST_SIGN = 0, 1, 2


def law_buffer_size(n: int, nl: int) -> int:
    """Length of ``elm_law``'s output buffer for n joints of nl neurons (``law_fields``)."""
    return 13 * n + 2 * n * nl


def law_fields(buf: np.ndarray, n: int, nl: int) -> tuple[np.ndarray, ...]:
    """Views of ``elm_law``'s output buffer, in LawEval's order without ``saturated``:
    (tau, tau_cmd, tau_pd, tau_a, tau_r, beta_dot, r, e, ed, x, h). One buffer in, views out:
    a compiled function that returns twelve arrays pays ~0.8 µs for each (numba boxes every
    one), ~9 µs a step of the ~13 µs the law cost; the views cost ~1 µs together."""
    tau, tau_cmd, tau_pd, tau_a, tau_r, r, e, ed = buf[: 8 * n].reshape(8, n)
    x = buf[8 * n: 13 * n].reshape(n, 5)
    beta_dot = buf[13 * n: 13 * n + n * nl].reshape(n, nl)
    h = buf[13 * n + n * nl:].reshape(n, nl)
    return tau, tau_cmd, tau_pd, tau_a, tau_r, beta_dot, r, e, ed, x, h


@njit(cache=True)
def elm_law(weights: np.ndarray, beta: np.ndarray, q: np.ndarray, qd: np.ndarray,
            q_d: np.ndarray, qd_d: np.ndarray, qdd_d: np.ndarray, m_ii: np.ndarray,
            lam: np.ndarray, gain: np.ndarray, gamma: float, leakage: float, inv_phi: float,
            neg_e: np.ndarray, limit: np.ndarray, use_qdd: bool, robust: int, buf: np.ndarray,
            sat: np.ndarray) -> None:
    """LawEval's fields for ``weights`` = the features' W (n, l, 6) of z = W [x; 1], into
    ``buf`` (``law_fields`` lays it out) and the saturation flags into ``sat``."""
    n, nl = beta.shape
    rows = buf[: 8 * n].reshape((8, n))
    tau, tau_cmd, tau_pd, tau_a, tau_r = rows[0], rows[1], rows[2], rows[3], rows[4]
    r, e, ed = rows[5], rows[6], rows[7]
    x = buf[8 * n: 13 * n].reshape((n, 5))
    beta_dot = buf[13 * n: 13 * n + n * nl].reshape((n, nl))
    h = buf[13 * n + n * nl:].reshape((n, nl))
    for i in range(n):
        ei = q[i] - q_d[i]
        edi = qd[i] - qd_d[i]
        ri = lam[i] * ei + edi
        qdd = qdd_d[i] if use_qdd else 0.0
        u_pd = (qdd - lam[i] * edi) - gain[i] * ri
        x[i, 0], x[i, 1], x[i, 2], x[i, 3], x[i, 4] = qdd, qd_d[i], q_d[i], ei, edi
        hb = 0.0
        gr = gamma * ri
        for j in range(nl):
            w = weights[i, j]
            z = (((((w[0] * qdd + w[1] * qd_d[i]) + w[2] * q_d[i]) + w[3] * ei) + w[4] * edi)
                 + w[5])
            hj = 1.0 / (1.0 + math.exp(-z))
            h[i, j] = hj
            hb += beta[i, j] * hj
            bd = hj * gr
            if leakage != 0.0:
                bd -= leakage * beta[i, j]
            beta_dot[i, j] = bd
        if robust == ROBUST_BOUNDARY:
            zr = min(max(ri * inv_phi, -1.0), 1.0)
            u_r = zr * neg_e[i]
        elif robust == ROBUST_SIGN:
            u_r = neg_e[i] * np.sign(ri)
        else:
            u_r = 0.0
        tpd, ta, tr = u_pd * m_ii[i], -hb * m_ii[i], u_r * m_ii[i]
        cmd = (tpd + ta) + tr
        t = min(max(cmd, -limit[i]), limit[i])
        tau[i], tau_cmd[i], tau_pd[i], tau_a[i], tau_r[i] = t, cmd, tpd, ta, tr
        sat[i] = t != cmd
        r[i], e[i], ed[i] = ri, ei, edi


@njit(cache=True)
def direction_saturate_into(tau_cmd: np.ndarray, limit: np.ndarray, tau: np.ndarray,
                            over: np.ndarray) -> float:
    """S5's torque saturation into ``tau`` and ``over``, returning the scale: the uniform
    scale that brings every |tau_i| within limit_i, then a clip (tau * scale can exceed a
    limit by an ulp; the plant node clips, and counts, anything above it, the in-process plant
    does not: clipped here, both integrate the same torque), with the over-limit flags
    |tau_cmd| > limit. The ratio max_i |tau_i| / limit_i keeps a NaN, as numpy's reduction
    does (a NaN command passes through unscaled: the plant refuses it)."""
    n = tau_cmd.shape[0]
    ratio = abs(tau_cmd[0]) / limit[0]
    for i in range(n):
        a = abs(tau_cmd[i])
        over[i] = a > limit[i]
        r = a / limit[i]
        if ratio == ratio and (r > ratio or r != r):
            ratio = r
    if not ratio > 1.0:
        for i in range(n):
            tau[i] = tau_cmd[i]
        return 1.0
    s = 1.0 / ratio
    for i in range(n):
        tau[i] = min(max(tau_cmd[i] * s, -limit[i]), limit[i])
    return s


@njit(cache=True)
def direction_saturate_flags(tau_cmd: np.ndarray, limit: np.ndarray):
    """``direction_saturate_into`` with new arrays: (tau, over, scale)."""
    n = tau_cmd.shape[0]
    tau, over = np.empty(n), np.empty(n, np.bool_)
    s = direction_saturate_into(tau_cmd, limit, tau, over)
    return tau, over, s


@functools.cache
def warm_up() -> None:
    """Load the law now, not at a loop's first step (``normal_kernels.warm_up``)."""
    v = np.zeros(1)
    elm_law(np.zeros((1, 1, 6)), np.zeros((1, 1)), v, v, v, v, v, np.ones(1), v, v, 1.0, 0.0,
            1.0, v, np.ones(1), True, ROBUST_BOUNDARY, np.empty(law_buffer_size(1, 1)),
            np.empty(1, np.bool_))
    direction_saturate_flags(np.ones(1), np.ones(1))
