"""S5 targets (issue 11): one in-process run per case, with the numbers the targets name.

Per case: RMS tracking error per joint and mean |omega0|, rms omega0 over the metrics window,
saturated joint-steps inside and outside the window, worst |qdot_d|, |qddot_d| (whole run and
window), the settling time of the start and (capture) post-capture transients (last time
max|e| exceeds ``--settle-deg`` within 10 s of the event), and, with the payload reading, the
worst relative error of the estimated mass from 2 s on (2 s after a capture).

    PYTHONPATH=$PWD .venv/bin/python bench/bench_s5.py --cases paper_1khz,paper_paper,noise \
        [--duration 40] [--json out.json] [--override '{"planner": {"reference.ramp_time": 0.0}}']

Not a test: it only measures (docs/method.md, S5, quotes its output).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from spacebot_ros.params import load_params
from spacebot_ros.sim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]
NOISE = {"noise.enabled": True, "noise.position_std": 1e-4, "noise.velocity_std": 1e-3}
BASE = ["config/default.yaml", "config/planner_arns_payload.yaml"]
CASES: dict[str, tuple[list[str], dict]] = {
    "paper_1khz": (BASE + ["config/schemes/s5_model_pso_elm_1khz.yaml"], {}),
    "paper_paper": (BASE + ["config/schemes/s5_model_pso_elm_paper.yaml"], {}),
    "ablation_ct": (BASE + ["config/schemes/s5_model_ct_1khz.yaml"], {}),
    "noise": (BASE + ["config/schemes/s5_model_pso_elm_1khz.yaml"], {"plant": NOISE}),
    "noise_paper": (BASE + ["config/schemes/s5_model_pso_elm_paper.yaml"], {"plant": NOISE}),
    "capture": (
        ["config/default.yaml", "config/scenario_capture.yaml", "config/planner_arns_payload.yaml",
         "config/schemes/s5_model_pso_elm_1khz.yaml"],
        {},
    ),
    "capture_ct": (
        ["config/default.yaml", "config/scenario_capture.yaml", "config/planner_arns_payload.yaml",
         "config/schemes/s5_model_ct_1khz.yaml"],
        {},
    ),
    "no_payload": (
        BASE + ["config/schemes/s5_model_pso_elm_1khz.yaml"],
        {"plant": {"payload.mode": "none"}},
    ),
    "s4_1khz": (BASE + ["config/schemes/s4_pso_elm_1khz.yaml"], {}),
    "decentral": (BASE + ["config/schemes/s4_pso_elm_tuned_paper.yaml"], {}),
}


class Recorder:
    """Wraps planner and controller: per-step qd_d, qdd_d, error, saturation, estimate."""

    def __init__(self, sim: Simulator) -> None:
        self.rows: list[tuple] = []
        self.mass: list[tuple[float, float]] = []
        planner, ctrl = sim.planner, sim.controller
        p_step, c_step = planner.step, ctrl.step
        self.planner = planner

        def planner_step(meas):  # noqa: ANN001, ANN202
            ref = p_step(meas)
            self._ref = (meas, ref)
            est = getattr(planner, "payload_estimate", lambda: None)()
            if est is not None:
                self.mass.append((meas.t, est["mass"] if est["valid"] else math.nan))
            return ref

        planner.step = planner_step
        self.wrap_controller(ctrl, c_step)

    def wrap_controller(self, ctrl, c_step) -> None:  # noqa: ANN001
        def record(out):  # noqa: ANN001, ANN202
            meas, ref = self._ref
            self.rows.append((meas.t, np.abs(ref.qd_d).max(), np.abs(ref.qdd_d).max(),
                              np.abs(meas.theta - ref.q_d).max(), int(out.saturated.sum())))
            return out

        ctrl.step = lambda meas, ref: record(c_step(meas, ref))
        if hasattr(ctrl, "end_step"):
            e_step = ctrl.end_step
            ctrl.end_step = lambda ctx, beta: record(e_step(ctx, beta))


def settle(t: np.ndarray, err: np.ndarray, t0: float, tol_deg: float) -> float:
    """Seconds after t0 (within 10 s) until max|e| stays below tol_deg."""
    sel = (t >= t0) & (t < t0 + 10.0)
    above = np.flatnonzero(np.degrees(err[sel]) > tol_deg)
    return 0.0 if above.size == 0 else float(t[sel][above[-1]] - t0 + (t[1] - t[0]))


def run_case(name: str, duration: float, settle_deg: float, extra: dict | None = None) -> dict:
    files, over = CASES[name]
    over = {k: dict(v) for k, v in over.items()}
    for section, values in (extra or {}).items():
        over.setdefault(section, {}).update(values)
    over.setdefault("/**", {})["run.duration"] = float(duration)
    params = load_params([ROOT / f for f in files], over)
    sim = Simulator(params)
    rec = Recorder(sim)
    res = sim.run(bag_root=None)
    a = np.array(rec.rows)
    t, qd, qdd, err, sat = a.T
    lo, hi = params.shared["run.metrics_window"]
    win = (t >= lo) & (t <= hi)
    m = res.metrics
    out = {
        "case": name,
        "rms_deg": [round(x, 5) for x in m["tracking_error_deg"]["rms"]],
        "omega0_mean_abs": m["omega0_deg_s"]["mean_abs"][0],
        "omega0_rms": m["omega0_deg_s"]["rms"][0],
        "sat_total": int(sat.sum()),
        "sat_window": int(sat[win].sum()),
        "sat_last_t": float(t[sat > 0].max()) if (sat > 0).any() else None,
        "max_qd_d": float(qd.max()),
        "max_qdd_d": float(qdd.max()),
        "max_qd_d_window": float(qd[win].max()),
        "max_qdd_d_window": float(qdd[win].max()),
        "settle_start_s": settle(t, err, 0.0, settle_deg),
        "wall_s": round(res.wall_time, 1),
    }
    cap = params.node("plant")
    if cap["payload.mode"] == "capture":
        out["settle_capture_s"] = settle(t, err, cap["payload.capture_time"], settle_deg)
    if rec.mass:
        tm, mass = np.array(rec.mass).T
        t_ok = 2.0 + (cap["payload.capture_time"] if cap["payload.mode"] == "capture" else 0.0)
        truth = cap["payload.mass"]
        sel = tm >= t_ok
        rel = np.abs(mass[sel] - truth) / truth
        out["mass_worst_rel_from_2s"] = float(np.nanmax(rel)) if sel.any() else None
        out["mass_invalid_from_2s"] = int(np.isnan(rel).sum())
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="paper_1khz")
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--settle-deg", type=float, default=0.01)
    ap.add_argument("--json")
    ap.add_argument("--override", default="{}",
                    help='JSON {section: {key: value}} layered last, e.g. the "before" planner')
    args = ap.parse_args()
    results = []
    for name in args.cases.split(","):
        r = run_case(name, args.duration, args.settle_deg, json.loads(args.override))
        print(json.dumps(r), flush=True)
        results.append(r)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
