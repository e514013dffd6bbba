"""The base's and the arm's share of the angular momentum (Eq. 10-12), from a bag's states.

Reactionless control is judged on how the angular momentum about the system CoM is shared:
``L = H_w w0 + H_wphi thetadot`` (Eq. 10): the base's part ``H_w w0`` must stay near zero while
the arm's part ``H_wphi thetadot`` carries the momentum. The bag records only the total, so the
split is computed here from the recorded states (base pose and twist, joint states) and the
robot's parameters in run_info, with planar kinematics in numpy (no Pinocchio in analysis).
The payload counts from ``held_from`` on (attached: always; capture: after the merge).
For 2-D vectors, (c - g) x (w z x (c - p)) = w (c - g) . (c - p), which is what is summed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from spacebot_ros.analysis.runmeta import SHARED_SECTION, section


def _u(phi: np.ndarray) -> np.ndarray:
    return np.stack((np.cos(phi), np.sin(phi)), axis=-1)


def angular_split(
    info: dict[str, Any] | None,
    t: np.ndarray,
    base: np.ndarray,
    omega0: np.ndarray,
    theta: np.ndarray,
    theta_dot: np.ndarray,
) -> tuple[np.ndarray, np.ndarray] | None:
    """(H_w w0, H_wphi thetadot) in kg m^2/s at each sample, or None without robot parameters.

    ``base``: k x 3 (x0, y0, alpha [rad]); ``omega0``: k [rad/s]; ``theta``, ``theta_dot``:
    k x n [rad, rad/s].
    """
    shared, plant = section(info, SHARED_SECTION), section(info, "plant")
    try:
        m = [float(shared["robot.base.mass"])] + [float(x) for x in shared["robot.links.mass"]]
        inertia = [float(shared["robot.base.inertia"])] + [
            float(x) for x in shared["robot.links.inertia"]
        ]
        a = [float(x) for x in shared["robot.links.a"]]
        b = [float(x) for x in shared["robot.links.b"]]
        b0 = float(shared["robot.base.joint1_offset"])
    except (KeyError, TypeError, ValueError):
        return None
    n = len(a)
    if theta.shape[1] != n:
        return None
    k = len(t)
    mode = plant.get("payload.mode", "none")
    held = np.zeros(k, bool)
    if mode == "attached":
        held[:] = True
    elif mode == "capture":
        held = t > float(plant.get("payload.capture_time", np.inf)) - 1e-12
    r0 = base[:, :2]
    alpha = base[:, 2]
    phi = alpha[:, None] + np.cumsum(theta, axis=1)  # k x n absolute link angles
    joints = [r0 + b0 * _u(alpha)]  # p_1 .. p_n, then the tip
    coms = [r0]
    for i in range(n):
        ui = _u(phi[:, i])
        coms.append(joints[i] + a[i] * ui)
        joints.append(joints[i] + (a[i] + b[i]) * ui)
    masses = [np.full(k, mi) for mi in m]
    inertias = [np.full(k, ii) for ii in inertia]
    if mode in ("attached", "capture"):
        un = _u(phi[:, -1])
        perp = _u(phi[:, -1] + np.pi / 2)
        coms.append(
            joints[n]
            + float(plant.get("payload.offset", 0.0)) * un
            + float(plant.get("payload.lateral_offset", 0.0)) * perp
        )
        masses.append(np.where(held, float(plant.get("payload.mass", 0.0)), 0.0))
        inertias.append(np.where(held, float(plant.get("payload.inertia", 0.0)), 0.0))
    c = np.stack(coms, axis=1)  # k x bodies x 2
    mass = np.stack(masses, axis=1)  # k x bodies
    izz = np.stack(inertias, axis=1)
    g = (mass[:, :, None] * c).sum(axis=1) / mass.sum(axis=1)[:, None]
    rel = c - g[:, None, :]

    def about(p: np.ndarray, bodies: slice) -> np.ndarray:
        """Sum over ``bodies`` of m (c - g).(c - p) + I: the momentum per unit rate about p."""
        lever = (rel[:, bodies] * (c[:, bodies] - p[:, None, :])).sum(axis=2)
        return (mass[:, bodies] * lever + izz[:, bodies]).sum(axis=1)

    l_base = about(r0, slice(0, None)) * omega0
    l_arm = np.zeros(k)
    for j in range(n):  # joint j+1 at joints[j] turns links j+1..n (and the payload)
        l_arm += about(joints[j], slice(j + 1, None)) * theta_dot[:, j]
    return l_base, l_arm


def rebase_before_capture(
    info: dict[str, Any] | None, t: np.ndarray, x: np.ndarray
) -> tuple[np.ndarray, str | None]:
    """The momentum series with L about the CoM before the capture recomputed, and a note.

    Live, the plant can place the free object only at the grasp point (where it is known to be
    once grasped), so L about the CoM moves with that point before the capture. An object at
    rest was all along where it is grasped: with the CoM r_g(t_c+) of the first merged sample,
    L_cm(t) = L_origin(t) - r_g(t) x P, and r_g(t) x P = r_g(t_c+) x P (the CoM of a free
    system moves along P). ``x`` columns: P_x, P_y, L_cm, L_origin, com_x, com_y.
    """
    plant = section(info, "plant")
    if plant.get("payload.mode") != "capture" or x.shape[1] < 6:
        return x, None
    t_c = float(plant.get("payload.capture_time", np.inf))
    after = np.nonzero(t > t_c + 1e-12)[0]
    if not len(after):
        return x, (
            f"the run ended before the capture at {t_c:g} s: L about the CoM is as the plant "
            "published it, with the object at the moving grasp point (where the object is, "
            "is known only once it is grasped), so it drifts; P and L about the origin are exact"
        )
    if np.any(np.asarray(plant.get("payload.velocity", [0.0, 0.0]), float) != 0.0):
        return x, (
            "L before the capture as the plant published it (object at the grasp point): a "
            "moving object's path is not rebuilt"
        )
    gx, gy = x[after[0], 4], x[after[0], 5]
    before = t <= t_c + 1e-12
    out = x.copy()
    out[before, 2] = x[before, 3] - (gx * x[before, 1] - gy * x[before, 0])
    return out, (
        f"L about the CoM before the capture at {t_c:g} s recomputed with the object (at rest) "
        "where it is grasped; the plant publishes it at the moving grasp point"
    )
