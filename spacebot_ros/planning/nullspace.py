"""Singularity avoidance in the null space of Eq. (19): keep |a| off zero (docs/method.md §6).

Eq. (19) plans ``qdot_d = thetadot + k_omega a^+ omega0 + (I - a^+ a^T)(xi_dot - thetadot)``.
The reactionless condition ``a^T thetadot = c`` (``omega0 = c - a^T thetadot``, c = L_cm / H_omega,
§3.1) asks the arm for a rate |c| / |a| along a: where |a| -> 0 (the singular H_omega_phi of
Eq. 13) that rate grows without bound, the damped pseudo-inverse gives up part of the omega0
compensation (§5.4) and the base turns. Without a payload (or with a light one) the paper's
null-space drift xi_dot = (1, 1, 1, 1) (Table 2) takes the arm there every few seconds.

xi_dot is free in Eqs. (13) and (19); the classical use of that freedom (Nakamura & Hanafusa's
gradient projection) is to add the gradient of a measure to avoid - here ln|a(theta)|^2 of the
planner's current model (nominal + the payload estimate):

    xi_eff = xi_dot + v s(|a|) u,    u = P g / |P g|,   g = grad_theta ln|a|^2

with s a smoothstep from 0 at |a| = ``on`` to 1 at |a| = ``full`` (fractions of the nominal
|a(theta0)|, the reference of ``pinv.*``) and v (rad/s) the avoidance speed; P = I - a a^T /
|a|^2 (the part of g along a would be dropped by Eq. 19 anyway). Eq. (19) projects xi_eff onto
the null space of a^T, so its omega0 term - the reactionless objective - is untouched; only
the direction the arm drifts in changes. s depends on the configuration only, so the addition
changes as fast as |a| does (a barrier on dh/dt, tried first, had to counter the fast
range-space flow a c / |a|^2 at the last moment: 5-10 rad/s demanded within ~20 ms, 1-20 deg of
tracking error at 0.5-10 kg); its rate of change is bounded too (``max_accel``), and an
optional first-order low-pass (``tau``) smooths it. It acts only for a light arm
(``payload_weight`` of the estimated mass) and below |a| = on; otherwise the gradient is not
even evaluated and xi_dot is the paper's to the bit (the paper's 20 kg case: |a| >= 0.5
|a(theta0)| throughout). The gradient is taken by forward differences of a on a private
``MomentumMap`` (own Pinocchio data: the planner's cached kinematics stay intact), of the model
Eq. (19) uses this step.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from spacebot_ros.dynamics.momentum_map import MomentumMap

FD_STEP = 1e-6  # rad: forward difference of a(theta); a is smooth, |d2a/dtheta2| ~ |a|
AOf = Callable[[MomentumMap, np.ndarray], np.ndarray]


def smoothstep(x: float) -> float:
    """3x^2 - 2x^3 on [0, 1], clipped: a C1 gate."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


def payload_weight(mass: float, full: float, off: float) -> float:
    """1 for an estimated payload mass <= full, 0 from off on, a smoothstep between.

    The avoidance is for a light arm: a light or absent payload leaves |a| small over much of
    the workspace, and its joint inertia makes the null-space acceleration cheap. A heavy payload
    keeps |a| large by itself (the paper's 20 kg: >= 0.5 |a(theta0)|), but where it does come
    near, the same avoidance speed costs its inertia times the acceleration in torque (10 kg: 0.3-
    0.7 deg of tracking error from saturation, measured), so there the damped pseudo-inverse
    alone handles the singularity (§5.4), as before.
    """
    if off <= full:
        return 1.0 if mass <= full else 0.0
    return smoothstep((off - mass) / (off - full))


class SingularityAvoidance:
    """The null-space term of the module docstring; ``gain`` 0 = off (the paper's xi_dot).

    ``a_ref``: the nominal |a(theta0)|; ``on_ratio``, ``full_ratio``: the gate as fractions of
    it; ``gain``: v (rad/s); ``tau``: low-pass time constant (s, 0 = none).
    """

    def __init__(self, mmap: MomentumMap, a_ref: float, on_ratio: float, full_ratio: float,
                 gain: float, tau: float = 0.0, dt: float = 1e-3,
                 max_accel: float = 0.0) -> None:
        self.mmap = MomentumMap(mmap.robot)  # private workspace (module docstring)
        self.n = mmap.n
        self.on = float(on_ratio) * a_ref
        self.full = min(float(full_ratio), float(on_ratio)) * a_ref
        self.gain = float(gain)
        self.alpha = dt / (tau + dt) if tau > 0.0 else 1.0
        self.max_step = float(max_accel) * dt if max_accel > 0.0 else math.inf  # |db| per step
        self.b = np.zeros(self.n)  # the (low-passed) addition to xi_dot: planner state
        self.active_steps = 0  # steps where the term changed xi_dot (b != 0)
        self.last_speed = 0.0  # |b| of the latest step (rad/s)
        self.last_active = False  # b != 0 after the latest step

    @property
    def enabled(self) -> bool:
        return self.gain > 0.0 and self.on > 0.0

    def scale(self, a_norm: float) -> float:
        """s(|a|): 0 at or above ``on``, 1 at or below ``full``."""
        if a_norm >= self.on:
            return 0.0
        if self.on <= self.full:
            return 1.0
        return smoothstep((self.on - a_norm) / (self.on - self.full))

    def gradient(self, q: np.ndarray, a: np.ndarray, a_of: AOf) -> np.ndarray:
        """grad_theta ln|a|^2 at q by forward differences; ``a_of(mmap, q)`` is a at q."""
        n0 = float(a @ a)
        grad = np.empty(self.n)
        nb = q.size - self.n
        for i in range(self.n):
            qi = q.copy()
            qi[nb + i] += FD_STEP
            ai = a_of(self.mmap, qi)
            grad[i] = (float(ai @ ai) - n0) / (FD_STEP * n0)
        return grad

    def xi_dot(self, xi_dot: np.ndarray, q: np.ndarray, a: np.ndarray, a_of: AOf,
               weight: float = 1.0) -> np.ndarray:
        """xi_eff (module docstring) for the a Eq. (19) uses at the measured q.

        ``weight`` in [0, 1] multiplies s (the light-payload gate, ``payload_weight``). Returns
        ``xi_dot`` itself (the paper's, unchanged to the bit) while s = 0 and the addition has
        decayed.
        """
        self.last_speed = 0.0
        if not self.enabled:
            return xi_dot
        a_norm = math.sqrt(float(a @ a))
        s = weight * self.scale(a_norm) if a_norm > 0.0 and weight > 0.0 else 0.0
        b = self.b
        if s <= 0.0:
            if not self.last_active:  # b == 0 (a flag: b.any() is ~2 µs a step)
                return xi_dot
            target = np.zeros(self.n)
        else:
            g = self.gradient(q, a, a_of)
            g -= a * (float(a @ g) / float(a @ a))  # its null-space part: Eq. (19) keeps only it
            norm = math.sqrt(float(g @ g))
            target = g * (self.gain * s / norm) if norm > 0.0 else np.zeros(self.n)
        step = self.alpha * (target - b)
        size = math.sqrt(float(step @ step))
        if size > self.max_step:  # acceleration bound on the addition
            step *= self.max_step / size
        b += step
        if s <= 0.0 and float(b @ b) < 1e-24:  # decayed: back to the paper's xi_dot exactly
            b[:] = 0.0
            self.last_active = False
            return xi_dot
        self.last_active = True
        self.active_steps += 1
        self.last_speed = math.sqrt(float(b @ b))
        return xi_dot + b
