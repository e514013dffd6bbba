"""bringup: start the node graph (plant, planner, controller, recorder), run it, report.

``spacebot-bringup`` for pip users, ``ros2 run spacebot_ros bringup`` on a ROS install. The
parameter files are validated before any process starts (exit 2 naming file and key); each
node then gets the same files with ``--ros-args --params-file`` (plus one file of the command
line's overrides). Every node runs in its own process from this Python (``sys.executable``),
under a line protocol on its stdin/stdout (``spacebot_ros.nodes.runtime``): bringup waits until
each node reports that all its publisher/subscriber pairs matched, starts the loop, shows
progress, stops the nodes in order (loop first, the recorder last, once it holds every step),
checks the bag and prints the result table. Exit 0 only when all of that went well.

DDS stays on this host unless ROS_AUTOMATIC_DISCOVERY_RANGE is set otherwise (docs/graph.md
shows how to spread the nodes over machines).
"""

from __future__ import annotations

import faulthandler
import json
import signal
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from spacebot_ros.bringup.options import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    PROG,
    build_parser,
    configure,
)
from spacebot_ros.bringup.preflight import preflight
from spacebot_ros.bringup.report import format_timing, summarize
from spacebot_ros.bringup.supervisor import Bringup
from spacebot_ros.params import ConfigError
from spacebot_ros.params.loader import files_read


def main(argv: Sequence[str] | None = None) -> int:
    """Run the node graph; 0 only when every node ran, the bag is complete and checked."""
    args = build_parser().parse_args(argv)
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # kill -USR1: Python stacks
    try:
        cfg = configure(args)
        run = Bringup(cfg, args)
    except ConfigError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    problems = preflight(run)
    if problems:
        for p in problems:
            print(f"{PROG}: cannot start: {p}", file=sys.stderr)
        print(f"{PROG}: nothing was started", file=sys.stderr)
        return EXIT_BAD_INPUT
    return execute(run)


def execute(run: Bringup) -> int:
    from spacebot_ros.analysis import method_report
    from spacebot_ros.bag.writer import new_run_dir

    params = run.params

    def interrupt(signum: int, _frame: Any) -> None:
        if not run.interrupted:
            run.say(f"{signal.Signals(signum).name}: stopping the nodes, finalizing the bag")
        run.interrupted = True

    old = {s: signal.signal(s, interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    bag_dir = None
    if run.record and "recorder" in run.names:
        bag_dir = new_run_dir(
            params.values["recorder"]["bag_root"], params.shared["run.name"], "graph"
        ).resolve()
    with tempfile.TemporaryDirectory(prefix="spacebot-bringup-") as tmp:
        try:
            run.say(f"parameter files: {files_read(params)}")
            for note in params.notes:  # a preset's per-joint values fitted to a URDF robot
                run.say(f"per-joint values: {note}")
            run.say(
                f"scenario {params.shared['run.name']!r}, {run.mode}, "
                f"{params.shared['run.duration']:g} s at dt = {params.shared['run.dt']:g} s;"
                f" starting {', '.join(run.names)}"
            )
            run.start(Path(tmp), bag_dir)
            if run.wait_ready(float(run.cfg.graph["graph.ready_timeout"])):
                run.run_loop()
        finally:
            plant = run.children.get("plant")
            finished = plant.finished if plant is not None else None
            steps = finished.get("steps", 0) if finished else run.steps
            run.stop(steps, bool(finished and finished.get("complete")))
            if run.priority:  # supervision is over: the summary's bag reading is no loop
                from spacebot_ros.nodes.priority import drop_realtime_priority, thread_ids

                drop_realtime_priority(thread_ids())
            for s, h in old.items():
                signal.signal(s, h)
    reports = {n: c.done for n, c in run.children.items() if c.done is not None}
    if "plant" in run.children and run.children["plant"].finished is not None:
        reports["plant"] = {
            **run.children["plant"].finished,
            **{
                k: v
                for k, v in reports.get("plant", {}).items()
                if k in ("cpu_s", "exit_code", "node", "package_dir")
            },
        }
    for name, child in run.children.items():
        code = child.proc.returncode
        named = any(p.startswith(f"{name} exited") for p in run.problems)
        if code not in (0, None) and not run.interrupted and not named and not run.faulted:
            run.problems.append(child.explain(f"{name} exited with code {code}"))
    result = summarize(run, reports, bag_dir)
    if run.interrupted:
        run.say(f"interrupted; bag {bag_dir} finalized" if bag_dir else "interrupted")
        return EXIT_INTERRUPTED
    if result is not None:
        baseline = None
        if run.args.baseline and result.metrics["tracking_error_deg"].get("count"):
            baseline = method_report.run_baseline(params)
        print(method_report.report(result, params, baseline))
        print(format_timing(result, run.mode))
        if run.args.json:
            Path(run.args.json).write_text(
                json.dumps(
                    {
                        "bag": str(result.bag) if result.bag else None,
                        "mode": run.mode,
                        "metrics": result.metrics,
                        "baseline": baseline,
                        "momentum_drift": result.momentum_drift,
                        "wall_time_s": result.wall_time,
                        "real_time_factor": result.real_time_factor,
                        "reports": reports,
                        "problems": run.problems,
                        "ok": not run.problems,
                    },
                    indent=2,
                    default=str,
                )
            )
    if run.problems:
        for p in run.problems:
            run.say(f"FAILED: {p}")
        return EXIT_FAILED
    run.say("all nodes ran, bag complete" if bag_dir else "all nodes ran")
    return EXIT_OK


def entry() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry()
