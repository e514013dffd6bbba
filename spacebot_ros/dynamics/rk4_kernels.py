"""Compiled RK4 bookkeeping of the planar plant (``plant.rk4``): the stage arguments and the
weighted sum, around Pinocchio's ABA, which stays the dynamics; and the step's joint
disturbance (``plant.JointDisturbance``).

Why compiled: an RK4 step of the 7-dof planar robot is four ABA calls (~2.5 µs each) and ~27
numpy operations on 7-element vectors (~0.4 µs of call each, nothing of arithmetic), about as
much again as the dynamics; every 1 kHz step of every scheme pays it. The loops below do
numpy's operations element by element in the same order (q + c v, then the grouped weights
v + 2 (v2 + v3) + v4 and a4 + 2 (a2 + a3) + a1), without fused multiply-adds (numba's default
keeps IEEE semantics), so the state is bit for bit the one of the numpy lines they replace.
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit


@njit(cache=True)
def stage(q: np.ndarray, v: np.ndarray, dq: np.ndarray, a: np.ndarray, c: float,
          q_out: np.ndarray, v_out: np.ndarray, a_keep: np.ndarray) -> None:
    """The next stage's arguments q_out = q + c dq, v_out = v + c a, and a copy of this stage's
    acceleration ``a`` (Pinocchio's buffer, overwritten by the next ABA) into ``a_keep``."""
    for i in range(q.shape[0]):
        q_out[i] = q[i] + c * dq[i]
        v_out[i] = v[i] + c * a[i]
        a_keep[i] = a[i]


@njit(cache=True)
def combine(q: np.ndarray, v: np.ndarray, v2: np.ndarray, v3: np.ndarray, v4: np.ndarray,
            a1: np.ndarray, a2: np.ndarray, a3: np.ndarray, a4: np.ndarray,
            sixth: float, q_new: np.ndarray, v_new: np.ndarray) -> None:
    """RK4's new (q, v) into ``q_new``, ``v_new`` (not q, v themselves): q + h/6 (v + 2 (v2 +
    v3) + v4), v + h/6 ((a4 + 2 (a2 + a3)) + a1). Outputs are arguments: a compiled function
    returning arrays pays ~0.8 µs to box each."""
    for i in range(q.shape[0]):
        q_new[i] = q[i] + sixth * ((v[i] + 2.0 * (v2[i] + v3[i])) + v4[i])
        v_new[i] = v[i] + sixth * ((a4[i] + 2.0 * (a2[i] + a3[i])) + a1[i])


@njit(cache=True)
def joint_disturbance(theta_dot: np.ndarray, rand: np.ndarray, coulomb: float, sine: float,
                      random_amplitude: float, out: np.ndarray) -> None:
    """``out`` = coulomb sign(thetadot) + sine + random_amplitude rand, in numpy's order
    ((sign c) + sine) + (rand R): the Section 6 disturbance of one step (~3 µs of small-array
    calls as numpy)."""
    for i in range(out.shape[0]):
        out[i] = (np.sign(theta_dot[i]) * coulomb + sine) + rand[i] * random_amplitude


@functools.cache
def warm_up() -> None:
    """Load the kernels now, not at a loop's first step (``normal_kernels.warm_up``)."""
    x = np.zeros(2)
    stage(x, x, x, x, 0.5, np.empty(2), np.empty(2), np.empty(2))
    combine(x, x, x, x, x, x, x, x, x, 1.0, np.empty(2), np.empty(2))
    joint_disturbance(x, x, 1.0, 0.5, 1.0, np.empty(2))
