"""``spacebot compare``: the joint controllers S0-S5 side by side on the paper scenario.

Runs every scheme preset ``config/schemes/<scheme>_<setting>.yaml`` layered over the paper
scenario in the in-process simulator, in both settings:

* ``paper`` - the continuous-time law evaluated inside the integrator, K = 500 (Table 2): the
  setting the paper's Simulink run most likely had;
* ``1khz`` - the 1 kHz zero-order-hold loop the node graph runs, at the largest K that is
  stable with a margin (docs/method.md §4, K study).

Each run writes one bag under ``--bag-root`` and gives the paper's Tables 3-6 (5-40 s): mean and
mean-square (RMS) of each joint's tracking error in degrees, mean and mean-square of the
spacecraft angular velocity in deg/s. The tables are printed per setting with the paper's values
beside ours (Tables 3-6) and saved as CSV and JSON, with the paper's qualitative claims
evaluated from the numbers. Runs go through a process pool of at most 2.

The scenario is whatever the parameter files say: ``--scenario FILE`` (repeatable), else
``config/default.yaml`` plus :data:`PLANNER_FILE` (ARNS, Eq. 19, with SW-RLS identifying the
payload). When the files still select the ``hold`` planner (no reactionless planner configured),
the same planner is selected by :data:`FALLBACK_PLANNER`, and the run says so. The paper's own
reading (SW-RLS on Theta, ``config/planner_arns_theta.yaml``) is one ``--scenario`` away; with it
S1-S4 saturate or diverge at 1 kHz (docs/method.md §4, "Scenario").
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spacebot_ros.compare.scheme_tables import (  # noqa: F401 - re-exported (bench, tests)
    LABELS,
    PAPER_KEY,
    SCHEMES,
    SETTING_TITLES,
    SETTINGS,
    SHORT_KEY,
    claims,
    format_setting,
    label,
    ordered,
    tables,
    write_outputs,
)
from spacebot_ros.metrics import base_turn
from spacebot_ros.params import ConfigError, load_params
from spacebot_ros.params.loader import parse_override
from spacebot_ros.params.schema import SHARED
from spacebot_ros.paths import config_dir

PROG = "spacebot compare"
MAX_JOBS = 2
EXIT_BAD_INPUT = 2

PLANNER_FILE = "planner_arns_payload.yaml"
"""The planner layered over default.yaml for the paper scenario: ARNS with SW-RLS (payload)."""
FALLBACK_PLANNER: dict[str, Any] = {
    "kind": "arns",
    "reading": "payload",
    "identifier.kind": "sw_rls",
}
"""Planner used when the scenario files leave the ``hold`` stand-in selected (no
:data:`PLANNER_FILE`): ARNS (Eq. 19) with SW-RLS, the ``payload`` reading, as in that file."""


PLUGIN_SETTING_PRESET = "s0_pd"
"""A plugin controller has no preset of its own: it runs in each setting over S0's preset
(coupling, integrator substeps, planner one step ahead, torque limit, seed), with
``controller.scheme`` set to it; its own parameters keep their declared defaults unless
``--set controller:<name>.<key>=...`` says otherwise."""


def known_schemes() -> list[str]:
    """S0-S5, then every installed controller plugin (params/plugins.py)."""
    from spacebot_ros.params.plugins import plugin_names

    return [*SCHEMES, *plugin_names("controller")]


# ------------------------------------------------------------------------- the scenario
def config_root() -> Path:
    """The ``config/`` holding ``schemes/``: this checkout's, else the installed share's."""
    for cand in (Path(__file__).resolve().parents[2] / "config", config_dir()):
        if (cand / "schemes").is_dir():
            return cand
    return config_dir()


def preset_file(scheme: str, setting: str, root: Path | None = None) -> Path:
    """``config/schemes/<scheme>_<setting>.yaml``."""
    return (root or config_root()) / "schemes" / f"{scheme}_{setting}.yaml"


@dataclass
class Scenario:
    """The parameter files of the paper scenario and what, if anything, had to be added."""

    files: list[Path]
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    note: str = ""
    urdf: str = ""  # a robot file among them (robot.urdf): its presets fitted, no paper values

    def describe(self) -> str:
        names = ", ".join(str(f) for f in self.files)
        return names + (f"; {self.note}" if self.note else "")


def paper_scenario(files: Sequence[str | Path] | None = None, root: Path | None = None) -> Scenario:
    """The files of the paper scenario (see the module docstring), validated."""
    cfg = root or config_root()
    if files:
        paths = [Path(f) for f in files]
    else:
        planner = cfg / PLANNER_FILE
        paths = [cfg / "default.yaml", *([planner] if planner.is_file() else [])]
    params = load_params(paths)
    urdf = params.shared["robot.urdf"]
    if params.get("planner", "kind") == "hold":
        return Scenario(
            paths,
            {"planner": dict(FALLBACK_PLANNER)},
            "planner: the files select 'hold'; using "
            + ", ".join(f"{k}={v}" for k, v in FALLBACK_PLANNER.items()),
            urdf,
        )
    return Scenario(paths, urdf=urdf)


def merge(*layers: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Section-wise merge of override dicts, later layers winning."""
    out: dict[str, dict[str, Any]] = {}
    for layer in layers:
        for section, entries in layer.items():
            out.setdefault(section, {}).update(entries)
    return out


# ------------------------------------------------------------------------------ one run
@dataclass(frozen=True)
class Job:
    """One run: a scheme preset in a setting, over the scenario, with extra overrides."""

    scheme: str
    setting: str
    files: tuple[str, ...]
    overrides: dict[str, dict[str, Any]]
    bag_root: str | None


def make_jobs(
    scenario: Scenario,
    schemes: Sequence[str] = SCHEMES,
    settings: Sequence[str] = SETTINGS,
    bag_root: str | None = None,
    extra: Mapping[str, Mapping[str, Any]] | None = None,
    root: Path | None = None,
) -> list[Job]:
    """One job per (setting, scheme), the preset layered last over the scenario files."""
    jobs = []
    for setting in settings:
        for scheme in schemes:
            own = scheme in SCHEMES
            preset = preset_file(scheme if own else PLUGIN_SETTING_PRESET, setting, root)
            plugin = {} if own else {"controller": {"scheme": scheme},
                                     SHARED: {"run.name": f"{scheme}_{setting}"}}
            files = (*map(str, scenario.files), str(preset))
            jobs.append(
                Job(scheme, setting, files, merge(scenario.overrides, plugin, extra or {}),
                    bag_root)
            )
    return jobs


def run_job(job: Job) -> dict[str, Any]:
    """Run one job in this process; return its metrics (plain JSON-able values)."""
    from spacebot_ros.sim.simulator import Simulator  # heavy imports in the worker only

    params = load_params(job.files, job.overrides)
    sim = Simulator(params)
    res = sim.run(job.bag_root)
    m = res.metrics
    finite = bool(np.all(np.isfinite(res.final_q)) and np.all(np.isfinite(res.final_v)))
    urdf = params.shared["robot.urdf"] or None
    om, _turn = base_turn(m)  # a URDF robot's base turns in 3-D: |omega0| (scheme_tables)
    return {
        "scheme": job.scheme,
        "setting": job.setting,
        "label": label(job.scheme),
        "coupling": params.shared["run.coupling"],
        "K": list(params.get("controller", "gains.K")),
        "mii": params.get("controller", "mii"),
        "substeps": params.get("plant", "integrator.substeps"),
        "planner": {
            k: params.get("planner", k)
            for k in ("kind", "reading", "identifier.kind")
            if k in params.values["planner"]
        },
        "window_s": m["window_s"],
        "error_mean_deg": m["tracking_error_deg"]["mean"],
        "error_rms_deg": m["tracking_error_deg"]["rms"],
        "error_max_deg": m["tracking_error_deg"]["max_abs"],
        "robot": urdf,
        "omega_mean_deg_s": om["mean"][0],
        "omega_rms_deg_s": om["rms"][0],
        "omega_mean_abs_deg_s": om["mean_abs"][0],
        "attitude_change_deg": m.get("attitude_change_deg"),
        "saturated_joint_steps": m["saturated_joint_steps"],
        "steps": res.steps,
        "sim_time_s": res.sim_time,
        "wall_time_s": res.wall_time,
        "real_time_factor": res.real_time_factor,
        "finite": finite,
        "bag": str(res.bag) if res.bag else None,
    }


def run_jobs(
    jobs: Sequence[Job], processes: int = MAX_JOBS, progress: Any = None
) -> list[dict[str, Any]]:
    """Run jobs in a pool of ``processes`` (at most 2); results in job order."""
    processes = max(1, min(int(processes), MAX_JOBS, len(jobs)))
    if processes == 1:
        out = []
        for job in jobs:
            out.append(run_job(job))
            if progress:
                progress(out[-1])
        return out
    with ProcessPoolExecutor(max_workers=processes) as pool:
        futures = [pool.submit(run_job, job) for job in jobs]
        out = []
        for fut in futures:
            out.append(fut.result())
            if progress:
                progress(out[-1])
        return out


# --------------------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Run the controller schemes S0-S5 (config/schemes/) on the paper scenario "
        "in the paper setting (continuous, K = 500) and the 1 kHz setting (zoh), "
        "one bag per run, and print the paper's Tables 3-6 beside ours.",
    )
    p.add_argument(
        "--scenario",
        action="append",
        metavar="FILE",
        help="scenario parameter file (repeat to layer); default config/default.yaml "
        f"+ config/{PLANNER_FILE}",
    )
    p.add_argument(
        "--schemes",
        default=",".join(SCHEMES),
        help=f"comma-separated subset of {','.join(SCHEMES)}, and installed controller "
        "plugins by name (entry point group spacebot_ros.controllers), e.g. "
        "s4_pso_elm,s5_model_pso_elm,sliding_pd",
    )
    p.add_argument(
        "--settings",
        default=None,
        help=f"comma-separated subset of {','.join(SETTINGS)}; default both, for a URDF "
        "robot's scenario (config/robots/<name>.yaml) 1khz: the paper setting's continuous "
        "coupling is written for the paper's planar model",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION:KEY=VALUE",
        help="override for every run (after the preset), e.g. run.duration=10.0",
    )
    p.add_argument("--duration", type=float, help="simulated seconds (default: the files', 40)")
    p.add_argument("--bag-root", default="bags", help="where the run directories are created")
    p.add_argument("--no-bag", action="store_true", help="do not record bags")
    p.add_argument(
        "--out",
        metavar="DIR",
        help="where tables.csv and compare.json go (default: <bag-root>/compare-<UTC time>)",
    )
    p.add_argument("--jobs", type=int, default=MAX_JOBS, help="worker processes (at most 2)")
    p.add_argument("--quiet", "-q", action="store_true", help="no per-run progress lines")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``spacebot compare``; returns the exit status."""
    args = build_parser().parse_args(argv)
    schemes = [s.strip() for s in args.schemes.split(",") if s.strip()]
    settings = [s.strip() for s in (args.settings or ",".join(SETTINGS)).split(",")
                if s.strip()]
    known = known_schemes()
    bad = [s for s in schemes if s not in known] + [s for s in settings if s not in SETTINGS]
    if bad or not schemes or not settings:
        print(
            f"{PROG}: unknown scheme or setting {bad!r}; allowed schemes "
            f"{','.join(known)}, settings {','.join(SETTINGS)}",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    try:
        extra: dict[str, dict[str, Any]] = {}
        for text in args.set:
            section, key, value = parse_override(text)
            extra.setdefault(section, {})[key] = value
        if args.duration is not None:
            extra.setdefault(SHARED, {})["run.duration"] = float(args.duration)
        scenario = paper_scenario(args.scenario)
        if scenario.urdf and args.settings is None:
            settings = ["1khz"]
        bag_root = None if args.no_bag else args.bag_root
        jobs = make_jobs(scenario, schemes, settings, bag_root, extra)
        for job in jobs:  # every file and override is checked before anything runs
            load_params(job.files, job.overrides)
    except ConfigError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"{PROG}: scenario {scenario.describe()}", file=sys.stderr)
    print(
        f"{PROG}: {len(jobs)} runs ({', '.join(settings)} x {', '.join(schemes)}) in "
        f"{min(args.jobs, MAX_JOBS)} processes",
        file=sys.stderr,
    )

    def progress(r: Mapping[str, Any]) -> None:
        if not args.quiet:
            print(
                f"  done {r['setting']:5s} {r['label']:14s} wall {r['wall_time_s']:6.1f} s "
                f"({r['real_time_factor']:.1f}x real time)",
                file=sys.stderr,
                flush=True,
            )

    t0 = time.perf_counter()
    results = run_jobs(jobs, args.jobs, progress)
    wall = time.perf_counter() - t0
    tabs = tables(results)
    window = results[0]["window_s"]
    for setting in settings:
        rows = [r for r in results if r["setting"] == setting]
        print(format_setting(setting, tabs[setting], rows, window))
        print()
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    out_dir = Path(args.out) if args.out else Path(args.bag_root) / f"compare-{stamp}"
    meta = {
        "scenario": scenario.describe(),
        "wall_time_s": wall,
        "jobs": min(args.jobs, 2),
        "cpu_time_s": float(sum(r["wall_time_s"] for r in results)),
        "sim_time_s": float(sum(r["sim_time_s"] for r in results)),
    }
    csv_path, json_path = write_outputs(out_dir, results, tabs, meta)
    print(
        f"wall time {wall:.1f} s for {len(results)} runs ({meta['cpu_time_s']:.1f} s of run "
        f"time in {meta['jobs']} processes); tables: {csv_path}, {json_path}"
    )
    if not all(r["finite"] for r in results):
        print(f"{PROG}: some runs diverged (non-finite state)", file=sys.stderr)
    elif any(math.isnan(x) for r in results for x in r["error_rms_deg"]):
        end = min(r["sim_time_s"] for r in results)
        print(f"{PROG}: the metrics window {window[0]:g}-{window[1]:g} s holds no sample of "
              f"these {end:g} s runs; set one inside them, e.g. --set "
              f"run.metrics_window=[0.0,{end:.1f}]", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
