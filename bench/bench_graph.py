"""Benchmark of the ROS 2 node graph: realtime loop figures and lockstep speed, per scenario.

For each mode, with and without the recorder, runs ``spacebot-bringup`` on config/default.yaml
plus the scenario files given (``-p``, ``--set``) and reports what its result JSON says:
realtime - achieved rate, state->torque latency p50/p99/max, fraction of stale steps;
lockstep - real-time factor; both - CPU per process during the loop (start-up excluded) and the
paper's tables over run.metrics_window (RMS error, omega0), so a realtime run can be held
against the lockstep one. ``--trace`` turns on graph.trace and prints where the state->torque
time goes, hop by hop (plant publish, DDS to the controller, its compute, DDS back, and the
planner's share). The load average before each run is printed: on a shared machine it says
how idle "idle" was.

Targets: the default scenario >= 99.9 % fresh, p99 <= 0.5 ms; ARNS payload + S4 / S5 1 kHz
>= 99.5 % fresh, p99 <= 0.8 ms, max <= 3 ms, >= 999 Hz; lockstep with the recorder
RTF >= 2 (default) and >= 1.5 (proposed); idle 2-core machine, recorder on, 10 s.

    python bench/bench_graph.py [--duration 10] [--repeat 1] [--json out.json]
    python bench/bench_graph.py --trace --recorder on -p config/planner_arns_payload.yaml \
        -p config/schemes/s4_pso_elm_1khz.yaml
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "default.yaml"
NODES = ("plant", "planner", "controller", "recorder", "viewer")


def run(
    mode: str,
    record: bool,
    duration: float,
    domain: int,
    tmp: Path,
    files: list[str] = (),
    sets: list[str] = (),
    priority: int = 0,
) -> dict:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    out = tmp / f"{mode}-{'rec' if record else 'norec'}-{domain}.json"
    cmd = [
        sys.executable,
        "-m",
        "spacebot_ros.bringup",
        "-p",
        str(CONFIG),
        *[a for f in files for a in ("-p", f)],
        *[a for kv in sets for a in ("--set", kv)],
        "--priority",
        str(priority),
        "--mode",
        mode,
        "--duration",
        str(duration),
        "--bag-root",
        str(tmp / "bags"),
        "--json",
        str(out),
        "--quiet",
    ]
    if not record:
        cmd.append("--no-record")
    load = os.getloadavg()[0]
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120 + 20 * duration)
    if proc.returncode != 0 or not out.is_file():
        raise RuntimeError(f"bringup failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    res = json.loads(out.read_text())
    reports = res["reports"]
    plant = reports["plant"]
    steps = plant["steps"]
    wall = plant["wall_time"]
    row = {
        "mode": mode,
        "recorder": record,
        "load_before": load,
        "steps": steps,
        "wall_s": wall,
        "real_time_factor": res["real_time_factor"],
        "cpu_ms_per_step": {
            n: 1e3 * reports[n]["cpu_loop_s"] / steps for n in NODES if n in reports
        },
        "cpu_core_percent": {
            n: 100 * reports[n]["cpu_loop_s"] / wall for n in NODES if n in reports
        },
        "watchdog_trips": plant.get("faults", {}).get("watchdog_trips", 0),
        "watchdog_steps": plant.get("faults", {}).get("watchdog_steps", 0),
        "alpha_drift_deg": plant.get("alpha_drift_deg"),
        "planner_states": reports.get("planner", {}).get("steps"),
        "saturated_joint_steps": reports.get("controller", {}).get("saturated_joint_steps"),
        "exit_ok": bool(res.get("ok")),
    }
    row["cpu_ms_per_step_all"] = sum(row["cpu_ms_per_step"].values())
    m = res.get("metrics", {})
    if m.get("tracking_error_deg", {}).get("count"):
        row["tables"] = {  # the paper's Tables 4 and 5-6 over run.metrics_window
            "rms_error_deg": m["tracking_error_deg"]["rms"],
            "omega0_mean_abs_deg_s": m["omega0_deg_s"]["mean_abs"][0],
            "omega0_rms_deg_s": m["omega0_deg_s"]["rms"][0],
            "window_s": m["window_s"],
        }
    ctrl = reports.get("controller", {})
    if "late_references" in ctrl:
        row["late_references"] = ctrl["late_references"]
        row["late_by_steps"] = ctrl.get("late_by_steps")
    if "trace" in plant:
        row["hops"] = hops(reports)
    if mode == "realtime":
        t = plant["timing"]
        row.update(
            {
                "rate_hz": t["rate_hz"],
                "latency_p50_ms": t["latency_p50_ms"],
                "latency_p99_ms": t["latency_p99_ms"],
                "latency_max_ms": t["latency_max_ms"],
                "stale_fraction": t["stale_fraction"],
                "jitter_ms": t["jitter_ms"],
            }
        )
    return row


def hops(reports: dict) -> dict[str, dict[str, float]]:
    """Per-hop p50 / p99 / max (ms) of the critical path from the nodes' graph.trace marks.

    All marks are time.perf_counter (CLOCK_MONOTONIC), one clock for every process here.
    """
    import numpy as np

    tr = {n: {k: np.asarray(v, float) for k, v in r["trace"].items()}
          for n, r in reports.items() if "trace" in r}
    p, c = tr["plant"], tr.get("controller")
    spans = {"plant: publish the state": p["pub_end"] - p["pub_start"]}
    if c is not None:
        spans.update({
            "state out -> controller's first input": c["first_input"] - p["pub_start"],
            "controller: first input -> set complete": c["ready"] - c["first_input"],
            "controller: set complete -> torque out": c["published"] - c["ready"],
            "torque out -> plant has it": p["torque_in"] - c["published"],
            "controller: torque out -> callback done": c["done"] - c["published"],
        })
    if (q := tr.get("planner")) is not None:
        spans.update({
            "state out -> planner's first input": q["first_input"] - p["pub_start"],
            "planner: first input -> set complete": q["ready"] - q["first_input"],
            "planner: set complete -> reference out": q["published"] - q["ready"],
            "planner: reference out -> callback done": q["done"] - q["published"],
        })
    spans["state out -> torque in (latency)"] = p["torque_in"] - p["pub_start"]
    spans["torque in -> step integrated"] = p["integrated"] - p["torque_in"]
    out = {}
    for name, d in spans.items():
        d = d[np.isfinite(d)] * 1e3
        if d.size:
            out[name] = {"p50_ms": float(np.percentile(d, 50)),
                         "p99_ms": float(np.percentile(d, 99)), "max_ms": float(d.max()),
                         "n": int(d.size)}
    return out


def fmt(row: dict) -> str:
    head = (
        f"{row['mode']:8s} recorder {'on ' if row['recorder'] else 'off'} "
        f"(load {row['load_before']:.2f}): "
    )
    if row["mode"] == "realtime":
        body = (
            f"{row['rate_hz']:7.1f} Hz, latency p50/p99/max {row['latency_p50_ms']:.3f}/"
            f"{row['latency_p99_ms']:.3f}/{row['latency_max_ms']:.3f} ms, stale "
            f"{100 * row['stale_fraction']:.2f} %, jitter {row['jitter_ms']:.3f} ms"
        )
    else:
        body = f"real-time factor {row['real_time_factor']:.2f}"
    cpu = ", ".join(
        f"{n} {row['cpu_core_percent'][n]:.0f} % ({row['cpu_ms_per_step'][n]:.3f} ms/step)"
        for n in row["cpu_core_percent"]
    )
    text = f"{head}{body}\n{' ' * 10}CPU during the loop: {cpu}"
    if "tables" in row:
        t = row["tables"]
        rms = " / ".join(f"{v:.4f}" for v in t["rms_error_deg"])
        text += (f"\n{' ' * 10}tables: RMS error {rms} deg, mean|omega0| "
                 f"{t['omega0_mean_abs_deg_s']:.4f} deg/s, RMS omega0 {t['omega0_rms_deg_s']:.4f}")
    if "late_references" in row:
        text += f"\n{' ' * 10}states answered with an older step's reference: " \
                f"{row['late_references']} (late by 1 / 2 / 3 / >=4 steps: " \
                f"{row.get('late_by_steps')})"
    for name, h in row.get("hops", {}).items():
        text += (f"\n{' ' * 10}{name:44s} p50 {h['p50_ms']:6.3f}  p99 {h['p99_ms']:6.3f}  "
                 f"max {h['max_ms']:7.3f} ms")
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    parser.add_argument("--repeat", type=int, default=1, help="runs per configuration")
    parser.add_argument("--json", help="write all rows here")
    parser.add_argument("-p", dest="files", action="append", default=[],
                        help="parameter file layered over config/default.yaml (repeatable)")
    parser.add_argument("--set", dest="sets", action="append", default=[],
                        help="KEY=VALUE override (repeatable), as bringup's --set")
    parser.add_argument("--modes", default="realtime,lockstep")
    parser.add_argument("--priority", type=int, default=0,
                        help="bringup --priority (realtime: SCHED_FIFO of the loop threads)")
    parser.add_argument("--trace", action="store_true",
                        help="graph.trace on: print the per-hop breakdown of the critical path")
    parser.add_argument("--recorder", default="off,on", help="off,on | on | off")
    args = parser.parse_args(argv)
    if args.trace:
        args.sets.append("/**:graph.trace=true")
    rows = []
    domain = 140 + os.getpid() % 40
    with tempfile.TemporaryDirectory(prefix="bench-graph-") as tmp:
        for _ in range(args.repeat):
            for mode in args.modes.split(","):
                for record in [r == "on" for r in args.recorder.split(",")]:
                    domain += 1
                    row = run(mode, record, args.duration, domain, Path(tmp), args.files,
                              args.sets, args.priority)
                    rows.append(row)
                    print(fmt(row), flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
