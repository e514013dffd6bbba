"""Command-line entry points for pip users (``spacebot ...``, ``spacebot-sim``).

On a full ROS 2 install the same commands are ``ros2 run spacebot_ros <exe>`` (launchers in
``lib/spacebot_ros/``). Every command validates its parameter files before doing anything else
and exits 2, naming file and key, when they are bad.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from spacebot_ros.params import ConfigError
from spacebot_ros.params.arguments import (
    add_params_arguments,
    add_selection_arguments,
    params_from_args,
)
from spacebot_ros.params.loader import files_read

EXIT_BAD_INPUT = 2


def _print_progress(t: float, duration: float, rtf: float, omega: float) -> None:
    print(f"  t = {t:7.2f} / {duration:.2f} s   {rtf:6.1f}x real time   "
          f"|omega0| = {omega * 57.29577951308232:8.4f} deg/s", file=sys.stderr, flush=True)


def sim_main(argv: Sequence[str] | None = None) -> int:
    """Run the default (or given) scenario in the in-process simulator and write a bag."""
    parser = argparse.ArgumentParser(
        prog="spacebot-sim",
        description="In-process simulator: plant, planner and controller in one process, "
                    "no DDS; writes bags/<run-id>/ (rosbag2, MCAP) and prints the paper's metrics.")
    add_params_arguments(parser)
    add_selection_arguments(parser)
    parser.add_argument("--bag-root", default="bags", help="where run directories are created")
    parser.add_argument("--no-bag", action="store_true", help="do not record")
    parser.add_argument("--json", metavar="FILE", help="also write the result as JSON")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress lines")
    parser.add_argument("--baseline", action="store_true",
                        help="also run the baseline (the same files with the arm held and PD), "
                             "no bag, and print the base's figures beside this run's")
    args = parser.parse_args(argv)
    try:
        params = params_from_args(args)
    except ConfigError as exc:
        print(f"spacebot-sim: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from spacebot_ros.analysis import method_report  # heavy imports only once input is good
    from spacebot_ros.sim.simulator import Simulator

    sim = Simulator(params)
    print(f"spacebot-sim: parameter files: {files_read(params)}",
          file=sys.stderr)
    for note in params.notes:  # a preset's per-joint values fitted to a URDF robot
        print(f"spacebot-sim: per-joint values: {note}", file=sys.stderr)
    print(f"spacebot-sim: scenario {params.shared['run.name']!r}, "
          f"{params.shared['run.duration']:g} s at dt = {params.shared['run.dt']:g} s",
          file=sys.stderr)
    result = sim.run(None if args.no_bag else args.bag_root,
                     progress=None if args.quiet else _print_progress)
    baseline = None
    if args.baseline and result.metrics["tracking_error_deg"]["count"]:
        baseline = method_report.run_baseline(params)
    print(method_report.report(result, params, baseline))
    if args.json:
        Path(args.json).write_text(json.dumps({
            "bag": str(result.bag) if result.bag else None, "metrics": result.metrics,
            "baseline": baseline,
            "momentum_drift": result.momentum_drift, "wall_time_s": result.wall_time,
            "real_time_factor": result.real_time_factor}, indent=2))
    return 0


def bag_main(argv: Sequence[str] | None = None) -> int:
    """``spacebot bag repair DIR...``: recover run directories left by a killed writer."""
    parser = argparse.ArgumentParser(prog="spacebot bag", description="Bag maintenance.")
    sub = parser.add_subparsers(dest="action", required=True)
    rep = sub.add_parser("repair", help="rebuild the MCAP summary and metadata.yaml of a run "
                                        "whose writer was killed; keeps the damaged file")
    rep.add_argument("dirs", nargs="+", metavar="DIR")
    rep.add_argument("--force", action="store_true", help="repair even if it reads fine")
    args = parser.parse_args(argv)
    from spacebot_ros.bag.repair import RepairError, RepairInputError, repair

    status = 0  # 2: a path that is no run directory (bad input); 1: a repair that failed
    for path in args.dirs:
        try:
            print(repair(path, force=args.force).describe())
        except RepairError as exc:
            print(f"spacebot bag repair: {exc}", file=sys.stderr)
            status = max(status, EXIT_BAD_INPUT if isinstance(exc, RepairInputError) else 1)
    return status


def analyze_main(argv: Sequence[str] | None = None) -> int:
    """``spacebot analyze BAG...``: the paper's tables and figures from recorded runs."""
    from spacebot_ros.analysis.cli import main as analysis_main

    return analysis_main(argv)


def plan_compare_main(argv: Sequence[str] | None = None) -> int:
    """``spacebot plan-compare``: the reactionless planners side by side."""
    from spacebot_ros.compare.plan_compare import main as plan_main

    return plan_main(argv)


def compare_main(argv: Sequence[str] | None = None) -> int:
    """``spacebot compare``: schemes S0-S5 in both settings, Tables 3-6."""
    from spacebot_ros.compare.compare_schemes import main as schemes_main

    return schemes_main(argv)


def animate_main(argv: Sequence[str] | None = None) -> int:
    """``spacebot animate BAG``: a GIF / MP4 of a recorded run (docs/visualization.md)."""
    from spacebot_ros.analysis.animate import main as animate_cli

    return animate_cli(argv)


def sweep_main(argv: Sequence[str] | None = None) -> int:
    """``spacebot sweep SPEC --out DIR``: grid / Monte Carlo sweeps on Dask (issue 13)."""
    from spacebot_ros.sweep.cli import main as sweep_cli

    return sweep_cli(argv)


COMMANDS = {"sim": sim_main, "sweep": sweep_main, "analyze": analyze_main,
            "plan-compare": plan_compare_main, "compare": compare_main, "bag": bag_main,
            "animate": animate_main}


def main(argv: Sequence[str] | None = None) -> int:
    """``spacebot <command> ...``: one front door for every command."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in COMMANDS:
        helping = bool(argv) and argv[0] in ("-h", "--help")
        if argv and not helping:  # name the problem, then the choices
            print(f"spacebot: unknown command {argv[0]!r}; allowed: {', '.join(COMMANDS)}",
                  file=sys.stderr)
        print("usage: spacebot {" + ",".join(COMMANDS) + "} ...\n"
              "  sim   run a scenario in the in-process simulator (spacebot sim --help)\n"
              "  analyze  tables 3-6 and figures 6-9 from bags (spacebot analyze --help)\n"
              "  sweep SPEC --out DIR  grid / Monte Carlo sweeps on Dask (spacebot sweep -h)\n"
              "  compare  controller schemes S0-S5, paper and 1 kHz settings (compare -h)\n"
              "  plan-compare  reactionless planners side by side (plan-compare -h)\n"
              "  bag   bag maintenance: spacebot bag repair DIR (after a hard kill)\n"
              "  animate  GIF / MP4 of a recorded run (spacebot animate BAG --help)",
              file=sys.stdout if helping else sys.stderr)
        return 0 if helping else EXIT_BAD_INPUT
    return COMMANDS[argv[0]](argv[1:])


def _entry(func) -> None:
    sys.exit(func())


def sim_entry() -> None:
    _entry(sim_main)


def analyze_entry() -> None:
    _entry(analyze_main)


def plan_compare_entry() -> None:
    _entry(plan_compare_main)


def compare_entry() -> None:
    _entry(compare_main)


def sweep_entry() -> None:
    _entry(sweep_main)


def spacebot_entry() -> None:
    _entry(main)


if __name__ == "__main__":
    spacebot_entry()
