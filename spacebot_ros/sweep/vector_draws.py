"""Draws of 3-D payloads for sweeps (issue 24): a CoM offset vector, principal moments that
always belong to a rigid body, an orientation uniform over the rotations.

Each takes the sweep's generator and returns a plain list of three floats, the value a URDF
robot's payload key takes (``payload.com``, ``payload.inertia_xyz``, ``payload.rpy``):

- ``shell``: a vector of uniformly random direction (a normalized 3-D normal draw: uniform on
  the sphere) and a length uniform in [r_min, r_max] - "the CoM 0.1-1 m from the tip frame's
  origin, in any direction";
- ``box``: the principal moments per unit mass of a solid box with sides uniform in
  [a_min, a_max], ((b^2 + c^2) / 12, (a^2 + c^2) / 12, (a^2 + b^2) / 12): independent draws of
  three moments would break the triangle inequality (I_1 <= I_2 + I_3) the loader enforces,
  a box never does. ``relative: plant:payload.mass`` turns them into kg m^2;
- ``rotation``: the URDF roll-pitch-yaw of a rotation uniform on SO(3) (Haar measure: a unit
  quaternion from four normal draws, Shoemake 1992), so no principal-axis orientation is
  favoured, unlike uniform angles.
"""

from __future__ import annotations

import math

import numpy as np

VECTOR_KINDS = ("shell", "box", "rotation")


def shell(rng: np.random.Generator, r_min: float, r_max: float) -> list[float]:
    """A 3-vector: direction uniform on the sphere, length uniform in [r_min, r_max]."""
    d = rng.normal(size=3)
    d /= max(float(np.linalg.norm(d)), 1e-300)
    return (float(rng.uniform(r_min, r_max)) * d).tolist()


def box(rng: np.random.Generator, a_min: float, a_max: float) -> list[float]:
    """Principal moments per unit mass of a solid box, sides uniform in [a_min, a_max] (m)."""
    a, b, c = (float(x) for x in rng.uniform(a_min, a_max, size=3))
    return [(b * b + c * c) / 12.0, (a * a + c * c) / 12.0, (a * a + b * b) / 12.0]


def rotation(rng: np.random.Generator) -> list[float]:
    """URDF (roll, pitch, yaw) of a rotation drawn uniformly on SO(3)."""
    x, y, z, w = (float(v) for v in rng.normal(size=4))
    n = math.sqrt(x * x + y * y + z * z + w * w) or 1.0
    x, y, z, w = x / n, y / n, z / n, w / n
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return rpy_of(r)


def rpy_of(r: np.ndarray) -> list[float]:
    """The URDF roll-pitch-yaw of a rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll)), the
    inverse of ``description.rpy_matrix`` (pitch in [-pi/2, pi/2])."""
    pitch = math.asin(max(-1.0, min(1.0, -float(r[2, 0]))))
    if abs(math.cos(pitch)) > 1e-9:
        roll = math.atan2(float(r[2, 1]), float(r[2, 2]))
        yaw = math.atan2(float(r[1, 0]), float(r[0, 0]))
    else:  # gimbal lock: yaw absorbs roll
        roll, yaw = 0.0, math.atan2(-float(r[0, 1]), float(r[1, 1]))
    return [roll, pitch, yaw]
