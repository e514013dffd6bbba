"""Why Theta is poorly identifiable: the information matrix of the SW-RLS window along a run
(``spacebot plan-compare --identifiability``, docs/method.md §3.5)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from spacebot_ros.compare.stand_in import DEFAULT_TORQUE_LIMIT, build_controller
from spacebot_ros.interfaces import after_step
from spacebot_ros.params import Params


# --------------------------------------------------------------------------- identifiability
def identifiability(
    params: Params,
    window: int | None = None,
    torque_limit: float | None = DEFAULT_TORQUE_LIMIT,
    times: Sequence[float] = (2.0, 5.0, 10.0, 20.0, 30.0, 40.0),
) -> list[dict[str, Any]]:
    """Why Theta = [c; a] of ``omega0 = c - a^T thetadot`` is poorly identifiable in closed loop.

    Runs the paper scenario with Eq. (19) + theta reading + SW-RLS, and feeds the same samples
    to shadow RLS and forgetting identifiers (not in the loop). At ``times`` it reports the
    spectrum of the SW-RLS window's data information matrix sum(psi psi^T), the angle between
    its weakest direction and the true Theta (from the true model: analysis only), the relative
    error of Theta-hat, the window's residual RMS against the RMS of omega0 itself (Theta-hat
    fits the data), and |a-hat| / |a| of each identifier.
    """
    from spacebot_ros.dynamics.model import PayloadParams, RobotParams
    from spacebot_ros.dynamics.momentum_map import MomentumMap, PayloadInertia
    from spacebot_ros.dynamics.plant import Plant
    from spacebot_ros.identification.theta import ThetaIdentifier, identifier_options
    from spacebot_ros.planning.arns import ArnsPlanner
    from spacebot_ros.planning.rns import measured_q

    over: dict[str, Any] = {"kind": "arns", "reading": "theta", "identifier.kind": "sw_rls"}
    if window is not None:
        over["identifier.window"] = window
    sections: dict[str, dict[str, Any]] = {"planner": over}
    if torque_limit is not None:
        n = len(params.shared["robot.links.mass"])
        sections["controller"] = {"torque_limit": [float(torque_limit)] * n}
    params = params.with_overrides(sections)
    node = params.node("planner")
    plant = Plant(params.node("plant"))
    planner = ArnsPlanner(node)
    controller = build_controller(params)
    robot = RobotParams.from_params(params.shared)
    mmap = MomentumMap(robot)
    truth = PayloadInertia.from_payload_params(
        robot, PayloadParams.from_params(params.node("plant"))
    )
    opts = identifier_options(node)
    shadows: dict[str, ThetaIdentifier] = {}
    dt = float(params.shared["run.dt"])
    marks = {int(round(t / dt)) - 1 for t in times}
    steps = int(round(min(max(times), params.shared["run.duration"]) / dt))
    meas = plant.measure()
    out: list[dict[str, Any]] = []
    for k in range(steps):
        ref = planner.step(meas)
        if not shadows:
            prior = planner.theta_id.ident.theta0[:, 0]
            shadows = {
                kind: ThetaIdentifier(kind, robot.n_joints, prior, **opts)
                for kind in ("rls", "forgetting")
            }
        for sh in shadows.values():
            sh.update(meas.theta_dot, meas.omega0)
        if k in marks:
            a_true = mmap.rows(measured_q(meas), truth).a
            theta_true = np.r_[meas.omega0 + float(a_true @ meas.theta_dot), a_true]
            st = planner.theta_id.ident.state()
            psi_w, phi_w = st["buf_psi"][: st["n_window"]], st["buf_phi"][: st["n_window"]]
            w, vecs = np.linalg.eigh(psi_w.T @ psi_w)
            est = planner.theta_id.estimate
            resid = phi_w[:, 0] - psi_w @ est
            a_norm = float(np.linalg.norm(a_true))
            out.append(
                {
                    "t": meas.t,
                    "info_eigenvalues": w.tolist(),
                    "cos_weakest_true": float(
                        abs(vecs[:, 0] @ theta_true) / np.linalg.norm(theta_true)
                    ),
                    "theta_rel_error": float(
                        np.linalg.norm(est - theta_true) / np.linalg.norm(theta_true)
                    ),
                    "a_rel_error": float(np.linalg.norm(est[1:] - a_true) / a_norm),
                    "fit_rms": float(np.sqrt(np.mean(resid**2))),
                    "omega0_rms": float(np.sqrt(np.mean(phi_w[:, 0] ** 2))),
                    "a_ratio": {
                        "sw_rls": float(np.linalg.norm(est[1:]) / a_norm),
                        **{
                            kind: float(np.linalg.norm(sh.estimate[1:]) / a_norm)
                            for kind, sh in shadows.items()
                        },
                    },
                }
            )
        tau = controller.step(meas, ref).tau
        after_step(controller)
        meas = plant.step(tau)
    return out


def format_identifiability(rows: list[dict[str, Any]]) -> str:
    """The identifiability report as a table."""
    lines = [
        "theta reading, SW-RLS in the loop (shadow RLS / forgetting fed the same samples)",
        f"{'t s':>5s} | {'eig of window sum(psi psi^T), ascending':44s} | {'cos':>5s} | "
        f"{'dTh/Th':>7s} {'da/a':>6s} | {'fit rms':>8s} {'w0 rms':>8s} | "
        f"{'|a^|/|a|: sw':>12s} {'rls':>6s} {'fgt':>6s}",
    ]
    for r in rows:
        eig = " ".join(f"{x:8.1e}" for x in r["info_eigenvalues"])
        ar = r["a_ratio"]
        lines.append(
            f"{r['t']:5.1f} | {eig:44s} | {r['cos_weakest_true']:5.3f} | "
            f"{r['theta_rel_error']:7.2f} {r['a_rel_error']:6.2f} | "
            f"{r['fit_rms']:8.1e} {r['omega0_rms']:8.1e} | {ar['sw_rls']:12.2f} "
            f"{ar['rls']:6.2f} {ar['forgetting']:6.2f}"
        )
    lines.append(
        "cos: |cos| of the angle between the weakest eigenvector and the true "
        "Theta = [c; a]; rms in rad/s"
    )
    return "\n".join(lines)


