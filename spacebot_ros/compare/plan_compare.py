"""``spacebot plan-compare``: the reactionless planners side by side on both scenarios (issue 3).

Cases (docs/method.md §3.8): the arm held still; open-loop RNS (Eq. 13) on the nominal model and on
the true model (the ORACLE, handed the plant's payload in code, for comparison only); the
Eq. (19) feedback form on the nominal model; Eq. (19) with the paper's ``theta`` reading and with
the ``payload`` reading, each with RLS, forgetting RLS and SW-RLS. Scenarios: ``paper`` (the
parameter files as given: Table 1/2, payload attached) and ``capture`` (the same files plus
``config/scenario_capture.yaml``: the payload merged at its capture time).

Every case runs in the in-process simulator with the computed-torque stand-in controller of
``control.tracking`` (the paper's controllers are the next issue) and enters one row of the
table, printed (signed mean omega0 beside the paper's signed Table 5, mean |omega0|, RMS beside
its Table 6) and written as JSON. Bags are opt-in (``--bags`` or ``--bag-root``: 37 MB per 40 s
case plus the planner's IdentifierState per step for Fig. 7), and their total size is printed.
Cases run in a process pool of at most 2.

A URDF robot's parameter file among ``-p`` (config/robots/<name>.yaml, docs/robots.md) runs the
cases that apply to it (:data:`URDF_CASES`: hold, Eq. (19) nominal and with the 3-D payload
reading, and S5), with the stand-in on the robot's joint-space dynamics; the columns are then
|omega0|'s mean and RMS and the base's attitude change (a rotation angle), and no paper values
are shown. Its ``paper`` scenario is the robot file's own; ``capture`` needs the robot's capture
file (``--capture-file``, e.g. config/robots/spatial7_capture_target.yaml).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from spacebot_ros.analysis.paper_values import WINDOW_S as PAPER_WINDOW_S
from spacebot_ros.compare.identifiability import format_identifiability, identifiability
from spacebot_ros.compare.plan_recording import recording_simulator
from spacebot_ros.compare.stand_in import (
    CT_KD,
    CT_KP,
    DEFAULT_TORQUE_LIMIT,
    build_controller,
    build_planner,
)
from spacebot_ros.metrics import base_turn
from spacebot_ros.params import ConfigError, Params
from spacebot_ros.params.schema import SHARED
from spacebot_ros.paths import config_dir

PROG = "spacebot plan-compare"
MAX_JOBS = 2
CAPTURE_FILE = "scenario_capture.yaml"
DEFAULT_BAG_ROOT = "bags/plan-compare"
SCENARIOS = ("paper", "capture")

# Tables 5 and 6 of the paper (5-40 s), deg/s: mean and "mean square" of omega0 per scheme.
PAPER_TABLE5_MEAN = {"RBF": -0.217, "ELM": -0.191, "robust ELM": -0.187, "proposed": -0.172}
PAPER_TABLE6_MS = {"RBF": 0.402, "ELM": 0.381, "robust ELM": 0.392, "proposed": 0.378}

@dataclass(frozen=True)
class Case:
    """One row of the comparison: planner-section overrides, and whether it is the oracle."""

    name: str
    label: str
    planner: dict[str, Any] = field(default_factory=dict)
    oracle: bool = False
    tracker: str = "ct"  # ct: the computed-torque stand-in; s5: scheme S5 (its 1 kHz preset)


S5_PRESET = "schemes/s5_model_pso_elm_1khz.yaml"
"""The S5 row's controller and planner keys (the keys S5 needs from the planner) come from it."""


CASES: tuple[Case, ...] = (
    Case("hold", "arm held still", {"kind": "hold"}),
    Case("rns_nominal", "open-loop RNS Eq.(13), nominal model", {"kind": "rns_open_loop"}),
    Case(
        "rns_oracle",
        "open-loop RNS Eq.(13), TRUE model [ORACLE]",
        {"kind": "rns_open_loop"},
        oracle=True,
    ),
    Case(
        "eq19_nominal",
        "Eq.(19), nominal a (no identification)",
        {"kind": "arns", "reading": "nominal"},
    ),
    *(
        Case(
            f"theta_{k}",
            f"Eq.(19) + theta reading, {lbl}",
            {"kind": "arns", "reading": "theta", "identifier.kind": k},
        )
        for k, lbl in (("rls", "RLS"), ("forgetting", "forgetting RLS"), ("sw_rls", "SW-RLS"))
    ),
    *(
        Case(
            f"payload_{k}",
            f"Eq.(19) + payload reading, {lbl}",
            {"kind": "arns", "reading": "payload", "identifier.kind": k},
        )
        for k, lbl in (("rls", "RLS"), ("forgetting", "forgetting RLS"), ("sw_rls", "SW-RLS"))
    ),
    Case(
        "payload_s5",
        "Eq.(19) + payload, S5 tracker",
        {"kind": "arns", "reading": "payload", "identifier.kind": "sw_rls"},
        tracker="s5",
    ),
)
CASE_BY_NAME = {c.name: c for c in CASES}
URDF_CASES = ("hold", "eq19_nominal", "payload_rls", "payload_forgetting", "payload_sw_rls",
              "payload_s5")
"""The cases a free-flyer URDF robot runs (the open-loop RNS and the theta reading are written
for the paper's planar model; the loader refuses them for a URDF robot)."""


# --------------------------------------------------------------------------- one run
def s5_overrides(n_joints: int, torque_limit: float | None,
                 files: Sequence[str | Path] | None = None) -> dict[str, dict[str, Any]]:
    """Controller section and S5 planner keys of :data:`S5_PRESET` (over default.yaml, or over
    ``files``: a URDF robot's, whose per-joint values the preset's 4-joint lists give way to)."""
    from spacebot_ros.params import load_params
    from spacebot_ros.params.controller_schema import CONTROLLER_PARAMS

    cfg = config_dir() if (config_dir() / S5_PRESET).is_file() else Path(__file__).resolve(
    ).parents[2] / "config"
    # the preset names no planner (it takes config/planner_arns_payload.yaml's): without one
    # the S5 scheme is refused over the default's holding planner
    base = list(files) if files else [cfg / "default.yaml"]
    s5 = load_params([*base, cfg / "planner_arns_payload.yaml", cfg / S5_PRESET])
    ctrl = {k: s5.get("controller", k) for k in CONTROLLER_PARAMS}
    if torque_limit is not None:
        ctrl["torque_limit"] = [float(torque_limit)] * n_joints
    keys = ("identifier.window", "estimate.identifier", "estimate.reset_residual",
            "estimate.min_steps", "reference.ramp_time", "pinv.threshold", "pinv.max_damping")
    return {"controller": ctrl, "planner": {k: s5.get("planner", k) for k in keys}}


def run_case(job: dict[str, Any]) -> dict[str, Any]:
    """Worker: run one (scenario, case) and return its table row (picklable)."""
    params: Params = job["params"]
    planner = build_planner(params, job["oracle"])
    if job.get("tracker") == "s5":
        from spacebot_ros.control.model_based import ModelBasedController

        controller = ModelBasedController(params.node("controller"))
    else:
        controller = build_controller(params, job["kp"], job["kd"])
    sim = recording_simulator(params, planner, controller, job["diag_every"])
    result = sim.run(job["bag_root"])
    m = result.metrics
    om, turn = base_turn(m)  # a URDF robot's: |omega0| and the rotation angle in 3-D
    return {
        "scenario": job["scenario"],
        "case": job["case"],
        "label": job["label"],
        "planner": getattr(planner, "label", type(planner).__name__),
        "tracker": job.get("tracker", "ct"),
        "k_omega": float(params.node("planner")["k_omega"]),
        "window_s": m["window_s"],
        **({"window_requested_s": m["window_requested_s"]} if "window_requested_s" in m else {}),
        "sim_time_s": result.sim_time,
        "omega0_mean_abs_deg_s": om["mean_abs"][0],
        "omega0_rms_deg_s": om["rms"][0],
        "omega0_mean_deg_s": om["mean"][0],
        "omega0_max_abs_deg_s": om["max_abs"][0],
        "alpha_drift_deg": turn,
        "robot": params.shared["robot.urdf"] or None,
        "tracking_rms_deg": m["tracking_error_deg"]["rms"],
        "saturated_joint_steps": m["saturated_joint_steps"],
        "momentum_drift": result.momentum_drift,
        "bag": None if result.bag is None else str(result.bag),
        "wall_time_s": result.wall_time,
    }


# --------------------------------------------------------------------------- parameters
def scenario_params(args: argparse.Namespace, scenario: str) -> Params:
    """The validated parameters of a scenario: the files given (+ the capture file)."""
    from spacebot_ros.params.arguments import params_from_args
    from spacebot_ros.paths import default_params_file

    ns = copy.copy(args)
    files = list(args.params or [str(default_params_file())])
    if scenario == "capture":
        files.append(
            str(
                Path(args.capture_file)
                if args.capture_file
                else capture_file(Path(files[0]).parent)
            )
        )
    ns.params = files
    return params_from_args(ns)


def capture_file(first_dir: Path) -> Path:
    """The capture override file: beside the first parameter file, else the package's config."""
    candidates = [
        first_dir / CAPTURE_FILE,
        config_dir() / CAPTURE_FILE,
        Path(__file__).resolve().parents[2] / "config" / CAPTURE_FILE,
    ]
    return next((c for c in candidates if c.is_file()), candidates[0])


def case_overrides(
    scenario: str,
    case: Case,
    extra_planner: dict[str, Any],
    torque_limit: float | None,
    n_joints: int,
) -> dict[str, dict[str, Any]]:
    over: dict[str, dict[str, Any]] = {
        "planner": {
            **case.planner,
            **(extra_planner if case.planner.get("kind") == "arns" else {}),
        },
        SHARED: {"run.name": f"plan-compare-{scenario}-{case.name}"},
    }
    if torque_limit is not None:
        over["controller"] = {"torque_limit": [float(torque_limit)] * n_joints}
    return over


# --------------------------------------------------------------------------- the table
def _f(x: float, width: int = 9, digits: int = 4) -> str:
    return f"{x:{width}.{digits}f}" if math.isfinite(x) else f"{'nan':>{width}}"


def format_table(rows: list[dict[str, Any]], scenarios: Sequence[str]) -> str:
    """Cases down, scenarios across: mean |omega0|, RMS omega0 (deg/s), final attitude drift."""
    by = {(r["scenario"], r["case"]): r for r in rows}
    names = [c.name for c in CASES if any((s, c.name) in by for s in scenarios)]
    head1 = f"{'case':52s}"
    head2 = f"{'':52s}"
    for s in scenarios:
        win = next((by[(s, n)]["window_s"] for n in names if (s, n) in by), [math.nan] * 2)
        head1 += f" | {s + f' ({win[0]:g}-{win[1]:g} s)':^42s}"
        head2 += f" | {'mean w0':>9s} {'mean|w0|':>9s} {'rms w0':>9s} {'drift':>11s}"
    lines = [head1, head2 + "", "-" * len(head2)]
    for n in names:
        k = next((by[(s, n)].get("k_omega") for s in scenarios if (s, n) in by), None)
        kw = "" if k is None or CASE_BY_NAME[n].planner.get("kind") != "arns" else f" k_w={k:g}"
        line = f"{(CASE_BY_NAME[n].label + kw)[:52]:52s}"
        for s in scenarios:
            r = by.get((s, n))
            if r is None:
                line += f" | {'':42s}"
            else:
                line += (
                    f" | {_f(r['omega0_mean_deg_s'])} {_f(r['omega0_mean_abs_deg_s'])}"
                    f" {_f(r['omega0_rms_deg_s'])}"
                    f" {_f(r['alpha_drift_deg'], 10, 3)}°"
                )
        lines.append(line)
    lines.append("-" * len(head2))
    robot = next((r["robot"] for r in rows if r.get("robot")), None)
    if robot:
        lines.append(f"robot {robot}: w0 is |omega0| (deg/s: mean, mean, RMS), 'drift' the "
                     "base's attitude change over the run (a rotation angle, deg); the paper's "
                     "Tables 5-6 are for its planar robot: no paper values")
        return "\n".join(lines)
    lines.append(
        "units: deg/s for omega0 (signed mean as the paper's Table 5, mean |.|, and "
        "root-mean-square as its Table 6), deg for the base attitude drift alpha(end) - alpha(0)"
    )
    lines.append(
        "paper Table 5 signed mean omega0 (deg/s), compare with 'mean w0': "
        + ", ".join(f"{k} {v:+.3f}" for k, v in PAPER_TABLE5_MEAN.items())
    )
    lines.append(
        "paper Table 6 mean-square omega0 (deg/s, an RMS), compare with 'rms w0': "
        + ", ".join(f"{k} {v:.3f}" for k, v in PAPER_TABLE6_MS.items())
    )
    lines += window_notes(rows, scenarios)
    return "\n".join(lines)


def window_notes(rows: list[dict[str, Any]], scenarios: Sequence[str]) -> list[str]:
    """What the columns' windows are against the paper's 5-40 s, and the --set that gives a
    window with samples when a run is too short for the one configured."""
    notes = []
    for s in scenarios:
        r = next((r for r in rows if r["scenario"] == s), None)
        if r is None:
            continue
        lo, hi = r["window_s"]
        end = r.get("sim_time_s", hi)
        if not math.isfinite(r["omega0_mean_abs_deg_s"]):
            notes.append(f"[{s}: the window {lo:g}-{hi:g} s holds no sample of this {end:g} s "
                         f"run: set one inside it, e.g. --set run.metrics_window=[0.0,{end:.1f}]]")
        elif r.get("window_requested_s") or (lo, hi) != PAPER_WINDOW_S:
            asked = r.get("window_requested_s") or [lo, hi]
            clip = (f", clipped to the run from {asked[0]:g}-{asked[1]:g} s"
                    if r.get("window_requested_s") else "")
            notes.append(f"[{s}: ours over {lo:g}-{hi:g} s{clip}; the paper's Tables 5-6 above "
                         f"are over {PAPER_WINDOW_S[0]:g}-{PAPER_WINDOW_S[1]:g} s: not like for "
                         "like]")
    return notes


def format_details(rows: list[dict[str, Any]]) -> str:
    """Per run: saturation, worst joint tracking RMS, momentum drift, wall time, bag."""
    out = [
        f"{'scenario':8s} {'case':20s} {'sat.steps':>9s} {'max e rms':>9s} "
        f"{'dL/L':>8s} {'wall s':>6s}  bag"
    ]
    for r in rows:
        out.append(
            f"{r['scenario']:8s} {r['case']:20s} {r['saturated_joint_steps']:9d} "
            f"{max(r['tracking_rms_deg']):8.3f}° {r['momentum_drift']['angular_cm']:8.1e} "
            f"{r['wall_time_s']:6.1f}  {r['bag'] or '-'}"
        )
    return "\n".join(out)


# --------------------------------------------------------------------------- command line
def build_parser() -> argparse.ArgumentParser:
    from spacebot_ros.params.arguments import add_params_arguments

    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Run the reactionless planners (hold, open-loop RNS nominal/oracle, Eq. 19 "
        "with the nominal, theta and payload readings and each identifier) on the "
        "paper and capture scenarios; print mean |omega0|, RMS omega0 and the base "
        "attitude drift side by side; write a JSON table (with --bags also a bag per case).",
    )
    add_params_arguments(parser)
    parser.add_argument("--scenario", choices=(*SCENARIOS, "both"), default="both")
    parser.add_argument(
        "--capture-file",
        metavar="FILE",
        help=f"override file of the capture scenario (default: config/{CAPTURE_FILE})",
    )
    parser.add_argument(
        "--cases", metavar="NAME,...", help="comma-separated subset of: " + ", ".join(CASE_BY_NAME)
    )
    parser.add_argument(
        "--bags",
        action="store_true",
        help="write a bag per case under --bag-root (tens of MB per 40 s case, ~0.9 GB for "
        "every case on both scenarios; the size written is printed); default: no bags",
    )
    parser.add_argument(
        "--bag-root",
        default=None,
        help=f"where the run directories are created (implies --bags; default {DEFAULT_BAG_ROOT})",
    )
    parser.add_argument(
        "--no-bag", action="store_true", help="record nothing (the default; kept for scripts)"
    )
    parser.add_argument(
        "--json",
        metavar="FILE",
        default=None,
        help="table as JSON (default: <bag-root>/plan_compare.json with --bags, else none)",
    )
    parser.add_argument(
        "--jobs", "-j", type=int, default=MAX_JOBS, help=f"parallel runs (at most {MAX_JOBS})"
    )
    parser.add_argument(
        "--torque-limit",
        type=float,
        default=DEFAULT_TORQUE_LIMIT,
        help="joint torque limit (N m) of the stand-in controller for every case",
    )
    parser.add_argument(
        "--window",
        type=int,
        default=None,
        help="SW-RLS window u (control steps) for the identified cases",
    )
    parser.add_argument(
        "--lam",
        type=float,
        default=None,
        help="forgetting factor per step for the forgetting cases",
    )
    parser.add_argument("--k-omega", type=float, default=None, help="Eq. (19) gain k_omega")
    parser.add_argument(
        "--diag-every", type=int, default=1, help="record IdentifierState every N steps (0: never)"
    )
    parser.add_argument("--quiet", "-q", action="store_true", help="no per-run progress lines")
    parser.add_argument(
        "--identifiability",
        action="store_true",
        help="instead of the table: run the paper scenario with the theta "
        "reading (SW-RLS) and report the window information matrix's "
        "spectrum, how wrong Theta-hat is and how well it fits",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """``spacebot plan-compare``: run, print the table, write bags and JSON. 0 ok, 2 bad input."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not 1 <= args.jobs <= MAX_JOBS:
        print(f"{PROG}: --jobs must be 1..{MAX_JOBS}", file=sys.stderr)
        return 2
    names = list(CASE_BY_NAME) if not args.cases else [s.strip() for s in args.cases.split(",")]
    try:
        urdf = scenario_params(args, "paper").shared["robot.urdf"]
    except ConfigError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    if urdf and not args.cases:
        names = list(URDF_CASES)
    unknown = [n for n in names if n not in CASE_BY_NAME]
    if unknown:
        print(
            f"{PROG}: unknown case(s) {unknown}; allowed: {', '.join(CASE_BY_NAME)}",
            file=sys.stderr,
        )
        return 2
    if args.identifiability:
        try:
            params = scenario_params(args, "paper")
        except ConfigError as exc:
            print(f"{PROG}: {exc}", file=sys.stderr)
            return 2
        print(format_identifiability(identifiability(params, args.window, args.torque_limit)))
        return 0
    scenarios = list(SCENARIOS) if args.scenario == "both" else [args.scenario]
    if urdf and not args.capture_file:
        if args.scenario == "capture":
            print(f"{PROG}: --scenario capture with a URDF robot ({urdf}) needs the robot's "
                  "capture file; allowed: --capture-file FILE, e.g. "
                  "config/robots/spatial7_capture_target.yaml", file=sys.stderr)
            return 2
        scenarios = ["paper"]  # config/scenario_capture.yaml is the planar robot's
    extra: dict[str, Any] = {}
    if args.window is not None:
        extra["identifier.window"] = args.window
    if args.lam is not None:
        extra["identifier.lambda"] = args.lam
    if args.k_omega is not None:
        extra["k_omega"] = args.k_omega
    want_bags = args.bags or args.bag_root is not None
    if want_bags and args.no_bag:
        print(f"{PROG}: --bags/--bag-root and --no-bag contradict each other", file=sys.stderr)
        return 2
    bag_root = (args.bag_root or DEFAULT_BAG_ROOT) if want_bags else None
    jobs: list[dict[str, Any]] = []
    try:
        for scenario in scenarios:
            base = scenario_params(args, scenario)
            n = len(base.shared["robot.joint_names"])
            for name in names:
                case = CASE_BY_NAME[name]
                over = case_overrides(scenario, case, extra, args.torque_limit, n)
                if case.tracker == "s5":
                    s5 = s5_overrides(n, args.torque_limit,
                                      list(args.params) if urdf else None)
                    over["controller"] = s5["controller"]
                    over["planner"] = {**over["planner"], **s5["planner"], **extra}
                params = base.with_overrides(over)
                jobs.append(
                    {
                        "params": params,
                        "scenario": scenario,
                        "case": name,
                        "label": case.label,
                        "oracle": case.oracle,
                        "tracker": case.tracker,
                        "bag_root": bag_root,
                        "kp": CT_KP,
                        "kd": CT_KD,
                        "diag_every": args.diag_every,
                    }
                )
    except ConfigError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    start = time.perf_counter()
    rows = run_all(jobs, args.jobs, quiet=args.quiet)
    print(format_table(rows, scenarios))
    print()
    print(format_details(rows))
    if bag_root is not None:
        print("\n" + bags_written(rows))
    out = (
        Path(args.json)
        if args.json
        else (Path(bag_root) / "plan_compare.json" if bag_root else None)
    )
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(
            json.dumps(
                {
                    "controller": {
                        "kind": "computed_torque_nominal",
                        "kp": CT_KP,
                        "kd": CT_KD,
                        "torque_limit": args.torque_limit,
                    },
                    "paper_table5_mean_deg_s": PAPER_TABLE5_MEAN,
                    "paper_table6_mean_square_deg_s": PAPER_TABLE6_MS,
                    "rows": rows,
                    "wall_time_s": time.perf_counter() - start,
                },
                indent=2,
            )
        )
        print(f"\ntable written to {out}")
    return 0


def bags_written(rows: list[dict[str, Any]]) -> str:
    """One line: how many bags the cases wrote, their total size and where."""
    paths = [Path(r["bag"]) for r in rows if r.get("bag")]
    size = sum(f.stat().st_size for p in paths for f in p.rglob("*") if f.is_file())
    where = sorted({str(p.parent) for p in paths})
    return f"bags: {len(paths)} written, {size / 1e6:.1f} MB in {', '.join(where) or '-'}"


def run_all(jobs: list[dict[str, Any]], n_jobs: int, quiet: bool = False) -> list[dict[str, Any]]:
    """Run the jobs in a process pool of ``n_jobs`` (<= 2); rows in job order."""
    n_jobs = max(1, min(n_jobs, MAX_JOBS))
    if n_jobs == 1:
        rows = []
        for job in jobs:
            rows.append(run_case(job))
            _progress(rows[-1], quiet)
        return rows
    with ProcessPoolExecutor(max_workers=n_jobs) as pool:
        futures = [pool.submit(run_case, job) for job in jobs]
        rows = []
        for fut in futures:
            rows.append(fut.result())
            _progress(rows[-1], quiet)
    return rows


def _progress(row: dict[str, Any], quiet: bool) -> None:
    if not quiet:
        print(
            f"  {row['scenario']:8s} {row['case']:20s} mean|w0| "
            f"{row['omega0_mean_abs_deg_s']:9.4f} deg/s  ({row['wall_time_s']:.1f} s)",
            file=sys.stderr,
            flush=True,
        )


if __name__ == "__main__":
    sys.exit(main())
