"""Compiled torque of Scheme S5 (``model_based``) from the law's acceleration command: the
joint-space model, the robust bound referred to torque, tau = M* u + c* and the saturation
that keeps the direction, in one call.

Why compiled: on the planar model these are ~100 flops, but as Python they were five calls a
step with their own small arrays - the Schur complements (``schur_kernels``), the robust
scale diag(M*_nom) / diag(M*_hat) (``model_based.robust_scale``), the scaled law evaluation,
the matrix-vector product and ``law_kernels.direction_saturate_into`` - ~19 µs of call
overhead. The operations are those of the Python lines they replace, in their order
(``ModelBasedController._scaled``: tau + (tau_r s - tau_r)); M* u is summed in index order,
so the last bits may differ from numpy's product.
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit

from spacebot_ros.control.law_kernels import direction_saturate_into
from spacebot_ros.dynamics.schur_kernels import joint_space, joint_space_diagonal


@njit(cache=True)
def s5_torque(m: np.ndarray, c: np.ndarray, m_nom: np.ndarray, scale_robust: bool, nb: int,
              u: np.ndarray, u_r: np.ndarray, limit: np.ndarray, m_star: np.ndarray,
              c_star: np.ndarray, tau: np.ndarray, over: np.ndarray) -> float:
    """S5's torque into ``tau``, its over-limit flags into ``over``; returns the saturation's
    scale. ``u``: the law's command (rad/s^2, unit inertias), ``u_r`` its robust part; ``m``,
    ``c``: crba's M (upper triangle read) and nonLinearEffects of the identified model,
    ``m_nom``: the nominal model's crba M (read only if ``scale_robust``). Writes M*, c* into
    ``m_star``, ``c_star``; with ``scale_robust``, u_r becomes u_r M*_nom,ii / M*_ii and u
    its sum with it (in place, as ``_scaled``)."""
    joint_space(m, c, nb, m_star, c_star)
    nt = m_star.shape[0]
    if scale_robust:
        diag = np.empty(nt)
        joint_space_diagonal(m_nom, nb, diag)
        for i in range(nt):
            tr = u_r[i] * (diag[i] / m_star[i, i])
            u[i] = u[i] + (tr - u_r[i])
            u_r[i] = tr
    tau_cmd = np.empty(nt)
    for i in range(nt):
        t = 0.0
        for j in range(nt):
            t += m_star[i, j] * u[j]
        tau_cmd[i] = t + c_star[i]
    return direction_saturate_into(tau_cmd, limit, tau, over)


@functools.cache
def warm_up() -> None:
    """Load the kernel now, not at a loop's first step (``normal_kernels.warm_up``)."""
    m, c, u = np.eye(4), np.zeros(4), np.zeros(3)
    s5_torque(m, c, m, True, 1, u, u.copy(), np.ones(3), np.empty((3, 3)), np.empty(3),
              np.empty(3), np.empty(3, np.bool_))
