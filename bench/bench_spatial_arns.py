"""The 3-D ARNS targets: one in-process run per case, with the numbers docs/method.md quotes
("The method on spatial robots").

Per case: RMS tracking error per joint, mean / RMS |omega0| (deg/s) and the base attitude change
(deg) over the metrics window, saturated joint-steps, and with the payload reading the worst
relative errors of the identified mass and inertia tensor (Frobenius; about the payload's CoM
and about the tip frame's origin) from ``--id-from`` s on, and how many steps used the
identified J_r.

    PYTHONPATH=$PWD .venv/bin/python bench/bench_spatial_arns.py \
        -p config/default.yaml -p config/robots/spatial7.yaml -p config/planner_arns_payload.yaml \
        [--scheme s4_pso_elm] [--planner hold] [--duration 40] [--set KEY=VALUE ...]

Not a test: it only measures. ``--set`` takes ``[section:]key=value`` (YAML value), as
spacebot-sim's.
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import yaml

from spacebot_ros.dynamics.spatial_map import body_from_pi, inertia_matrix, pi_from_body
from spacebot_ros.dynamics.urdf_plant import payload_inertia_cm, rotation_angle
from spacebot_ros.params import load_params
from spacebot_ros.planning.spatial_arns import SpatialArnsPlanner
from spacebot_ros.sim.simulator import Simulator


def overrides(sets: list[str]) -> dict[str, dict]:
    """``[section:]key=value`` strings as load_params overrides (no section: shared)."""
    out: dict[str, dict] = {}
    for item in sets:
        lhs, value = item.split("=", 1)
        section, key = lhs.split(":", 1) if ":" in lhs else ("/**", lhs)
        out.setdefault(section, {})[key] = yaml.safe_load(value)
    return out


class Recorder:
    """Wraps the planner: the attitude at the window's start, a SpatialArnsPlanner's pi-hat
    after each step."""

    def __init__(self, planner, t_start: float) -> None:  # noqa: ANN001 - any Planner
        self.planner = planner
        self.t_start = t_start
        self.attitude_start: np.ndarray | None = None
        self.rows: list[tuple[float, np.ndarray]] = []

    def step(self, meas):  # noqa: ANN001, ANN201 - the Planner protocol
        if self.attitude_start is None and meas.t >= self.t_start - 1e-9:
            self.attitude_start = meas.attitude.copy()
        ref = self.planner.step(meas)
        ident = getattr(self.planner, "payload_id", None)
        if isinstance(self.planner, SpatialArnsPlanner) and ident is not None:
            self.rows.append((meas.t, ident.pi))
        return ref

    def payload_estimate(self):  # noqa: ANN201 - the planner's, for S5 (Simulator.estimate_link)
        return self.planner.payload_estimate()


def identification_errors(rows: list[tuple[float, np.ndarray]], truth: np.ndarray,
                          t_from: float) -> dict[str, float]:
    """Worst relative errors from ``t_from`` on: mass, I about the CoM, I about the origin."""
    m_t, _c_t, icm_t = body_from_pi(truth)
    io_t = inertia_matrix(truth)
    worst = {"mass_pct": 0.0, "inertia_cm_frob_pct": 0.0, "inertia_origin_frob_pct": 0.0}
    final = dict(worst)
    for t, pi in rows:
        if t < t_from - 1e-12:
            continue
        if pi[0] == 0.0:
            errs = {k: math.inf for k in worst}
        else:
            m, _c, icm = body_from_pi(pi)
            errs = {"mass_pct": 100.0 * abs(m - m_t) / m_t,
                    "inertia_cm_frob_pct": 100.0 * float(np.linalg.norm(icm - icm_t)
                                                         / np.linalg.norm(icm_t)),
                    "inertia_origin_frob_pct": 100.0 * float(
                        np.linalg.norm(inertia_matrix(pi) - io_t) / np.linalg.norm(io_t))}
        worst = {k: max(worst[k], errs[k]) for k in worst}
        final = errs
    return {**{f"worst_{k}": v for k, v in worst.items()},
            **{f"final_{k}": v for k, v in final.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-p", "--params", action="append", required=True)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--scheme")
    ap.add_argument("--planner")
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--window", type=float, nargs=2, default=(5.0, 40.0))
    ap.add_argument("--id-from", type=float, default=2.0)
    ap.add_argument("--json")
    args = ap.parse_args()
    over = overrides(args.set)
    shared = over.setdefault("/**", {})
    shared["run.duration"] = args.duration
    shared["run.metrics_window"] = [float(args.window[0]), min(args.window[1], args.duration)]
    if args.scheme:
        over.setdefault("controller", {})["scheme"] = args.scheme
    if args.planner:
        over.setdefault("planner", {})["kind"] = args.planner
    params = load_params(args.params, over)
    sim = Simulator(params)
    rec = Recorder(sim.planner, float(args.window[0]))
    sim.planner = rec
    result = sim.run(None)
    m = result.metrics
    norm = m["omega0_norm_deg_s"]
    window_change = math.nan
    if rec.attitude_start is not None:
        window_change = math.degrees(rotation_angle(rec.attitude_start, sim.plant.attitude()))
    out = {"planner": getattr(rec.planner, "label", type(rec.planner).__name__),
           "scheme": params.values["controller"]["scheme"],
           "window_s": m["window_s"],
           "rms_error_deg": [float(x) for x in np.ravel(m["tracking_error_deg"]["rms"])],
           "omega0_norm_deg_s": {"mean": float(np.ravel(norm["mean"])[0]),
                                 "rms": float(np.ravel(norm["rms"])[0])},
           "attitude_change_window_deg": window_change,
           "attitude_change_run_deg": m["attitude_change_deg"],
           "saturated_joint_steps": m["saturated_joint_steps"],
           "rtf": result.real_time_factor}
    if rec.rows:
        plant = params.values["plant"]
        truth = pi_from_body(plant["payload.mass"], plant["payload.com"],
                             payload_inertia_cm(plant))
        out["identification"] = identification_errors(rec.rows, truth, args.id_from)
        out["identified_steps"] = rec.planner.identified_steps
    print(json.dumps(out, indent=1, default=float))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1, default=float)


if __name__ == "__main__":
    main()
