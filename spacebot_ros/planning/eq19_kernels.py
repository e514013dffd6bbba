"""Compiled Eq. (19) and reference integration of the planar planners (``rns``, ``arns``), and
the payload readings' change detector (``arns.capture_detected``).

Why compiled: after the identification, a planner step forms the damped row pseudo-inverse of
a-hat, Eq. (19)'s joint rates, the ramp that phases the correction in, and the integrated
reference (q_d, qdot_d, the low-passed qddot_d) - ~25 numpy operations on 4-element vectors,
~15 µs a step of call overhead around ~50 multiplications. Here the same expressions as
``rns.damped_pinv_row``, ``rns.feedback_rates``, ``arns.ramp_correction`` and
``rns.ReferenceIntegrator`` (their docstrings say why each is so), loop by loop; the two dot
products are summed in index order, so the last bits may differ from numpy's.
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

FILTERED, OMIT, RAW = 0, 1, 2  # ``rns.QDD_MODES`` in order


@njit(cache=True)
def _dot(x: np.ndarray, y: np.ndarray) -> float:
    t = 0.0
    for i in range(x.shape[0]):
        t += x[i] * y[i]
    return t


@njit(cache=True)
def feedback_rates(a: np.ndarray, theta_dot: np.ndarray, omega0: float, xi_dot: np.ndarray,
                   k_omega: float, threshold: float, max_damping: float, s: float,
                   out: np.ndarray) -> None:
    """``out`` = Eq. (19) qdot_d = xi_dot + a^+ (k_omega omega0 - a^T (xi_dot - thetadot)) with
    the damped a^+ = a / (|a|^2 + rho^2) (``damped_pinv_row``), then the ramp
    thetadot + s (qdot_d - thetadot) for s < 1 (``ramp_correction``; s <= 0 holds thetadot)."""
    n = a.shape[0]
    s2 = _dot(a, a)
    rho2 = 0.0
    if threshold > 0.0 and s2 < threshold * threshold:
        rho2 = max_damping * max_damping * (1.0 - s2 / (threshold * threshold))
    den = s2 + rho2
    aw = 0.0
    for i in range(n):
        aw += a[i] * (xi_dot[i] - theta_dot[i])
    c = k_omega * omega0 - aw
    for i in range(n):
        pinv = a[i] / den if den != 0.0 else 0.0
        out[i] = xi_dot[i] + pinv * c
    if s < 1.0:
        s = max(s, 0.0)
        for i in range(n):
            out[i] = theta_dot[i] + s * (out[i] - theta_dot[i])


@njit(cache=True)
def integrate(q_d: np.ndarray, qd_prev: np.ndarray, qdd: np.ndarray, has_prev: bool,
              qd_d: np.ndarray, dt: float, mode: int, alpha: float, ref_q: np.ndarray,
              ref_qd: np.ndarray, ref_qdd: np.ndarray) -> None:
    """One ``ReferenceIntegrator`` step, in place: the reference (``ref_q`` = q_d, ``ref_qd`` =
    qdot_d, ``ref_qdd`` = qddot_d) out, then q_d += dt qdot_d, the filter state ``qdd`` and
    ``qd_prev`` = qdot_d. qddot_d: 0 for ``OMIT`` or without a previous qdot_d, the difference
    (``RAW``) or its first-order low-pass with gain ``alpha`` (``FILTERED``)."""
    for i in range(q_d.shape[0]):
        x = qd_d[i]
        if not has_prev or mode == OMIT:
            acc = 0.0
        else:
            raw = (x - qd_prev[i]) / dt
            acc = raw if mode == RAW else qdd[i] + alpha * (raw - qdd[i])
        qdd[i] = acc
        qd_prev[i] = x
        ref_q[i] = q_d[i]
        ref_qd[i] = x
        ref_qdd[i] = acc
        q_d[i] = q_d[i] + dt * x


@njit(cache=True)
def eq19_reference(a: np.ndarray, theta_dot: np.ndarray, omega0: float, xi_dot: np.ndarray,
                   k_omega: float, threshold: float, max_damping: float, s: float,
                   q_d: np.ndarray, qd_prev: np.ndarray, qdd: np.ndarray, has_prev: bool,
                   dt: float, mode: int, alpha: float, ref_q: np.ndarray, ref_qd: np.ndarray,
                   ref_qdd: np.ndarray) -> None:
    """``feedback_rates`` into ``ref_qd``, ``integrate`` it, and the ramp on the feed-forward:
    qddot_d holds the measured thetaddot (Eq. 19), so while s < 1 it is scaled by s too."""
    feedback_rates(a, theta_dot, omega0, xi_dot, k_omega, threshold, max_damping, s, ref_qd)
    integrate(q_d, qd_prev, qdd, has_prev, ref_qd, dt, mode, alpha, ref_q, ref_qd, ref_qdd)
    if s < 1.0:
        for i in range(ref_qdd.shape[0]):
            ref_qdd[i] *= s


@njit(cache=True)
def residual_exceeds(residual: np.ndarray, eps1: np.ndarray, alpha: float,
                     threshold: float) -> bool:
    """``residual`` += alpha (eps1[:len(residual)] - residual) in place; then whether
    threshold > 0 and max |residual| > threshold (``arns.capture_detected``; NaN entries
    are passed over)."""
    big = 0.0
    for i in range(residual.shape[0]):
        r = residual[i] + alpha * (eps1[i] - residual[i])
        residual[i] = r
        if abs(r) > big:
            big = abs(r)
    return threshold > 0.0 and big > threshold


@functools.cache
def warm_up() -> None:
    """Load the kernels now, not at a loop's first step (``normal_kernels.warm_up``)."""
    x = np.zeros(2)
    eq19_reference(np.ones(2), x, 0.0, x, 1.0, 0.1, 0.1, 0.5, np.zeros(2), np.zeros(2),
                   np.zeros(2), True, 1e-3, FILTERED, 0.5, np.empty(2), np.empty(2), np.empty(2))
    integrate(np.zeros(2), np.zeros(2), np.zeros(2), False, x, 1e-3, FILTERED, 0.5, np.empty(2),
              np.empty(2), np.empty(2))
    residual_exceeds(np.zeros(2), np.zeros(3), 0.2, 1.0)
