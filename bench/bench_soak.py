"""Soak run of the node graph (issue 7): does a long realtime run stay healthy?

Runs ``spacebot-bringup`` in realtime mode for ``--duration`` seconds (default 600) with the
recorder, samples the resident memory (VmRSS) of every node process every ``--sample``
seconds, and afterwards reads the plant's 1 Hz ``/diagnostics`` from the bag. Prints one table
of RSS at start / end per process (growth says whether something leaks: a recorder whose
backlog grows, a node keeping per-step history) and one of the loop's figures over time
(rate, stale steps, latency p99, watchdog) in ``--rows`` slices of the run, so a slow drift
shows up as a trend rather than hiding in a whole-run average.

    python bench/bench_soak.py [--duration 600] [--sample 1] [--rows 10] [--domain 97]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from spacebot_ros.bringup.processes import node_pids

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "default.yaml"
NODES = ("plant", "planner", "controller", "recorder")


def rss_mb(pid: int) -> float | None:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        return None
    return None


def plant_diagnostics(bag: Path) -> list[dict[str, str]]:
    """The plant's 1 Hz status values, in order (strings, as published)."""
    from rosbags.highlevel import AnyReader

    rows = []
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == "/diagnostics"]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            for st in msg.status:
                if st.name == "spacebot/plant":
                    rows.append({kv.key: kv.value for kv in st.values})
    return rows


def _f(d: dict[str, str], key: str) -> float:
    try:
        return float(d.get(key, "nan"))
    except ValueError:
        return float("nan")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=600.0, help="simulated = wall seconds")
    ap.add_argument("--sample", type=float, default=1.0, help="seconds between RSS samples")
    ap.add_argument("--rows", type=int, default=10, help="slices of the run in the table")
    ap.add_argument("--domain", type=int, default=97, help="ROS_DOMAIN_ID of the run")
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args(argv)

    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(args.domain)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    with tempfile.TemporaryDirectory(prefix="spacebot-soak-") as tmp_s:
        tmp = Path(tmp_s)
        result_file = tmp / "result.json"
        cmd = [
            sys.executable,
            "-m",
            "spacebot_ros.bringup",
            "-p",
            str(CONFIG),
            "--mode",
            "realtime",
            "--duration",
            str(args.duration),
            "--bag-root",
            str(tmp / "bags"),
            "--json",
            str(result_file),
            "--quiet",
        ]
        proc = subprocess.Popen(
            cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT
        )
        started = threading.Event()
        err: list[str] = []

        def pump() -> None:
            for line in proc.stderr:
                err.append(line)
                if "starting realtime run" in line:
                    started.set()

        threading.Thread(target=pump, daemon=True).start()
        while not started.wait(0.2):
            if proc.poll() is not None:
                print("".join(err), file=sys.stderr)
                return 1
        pids = node_pids(proc.pid)
        samples: dict[str, list[tuple[float, float]]] = {n: [] for n in pids}
        t0 = time.monotonic()
        while proc.poll() is None:
            now = time.monotonic() - t0
            for name, pid in pids.items():
                mb = rss_mb(pid)
                if mb is not None and now <= args.duration:  # the loop, not the shutdown
                    samples[name].append((now, mb))
            time.sleep(args.sample)
        proc.communicate()
        result = json.loads(result_file.read_text()) if result_file.is_file() else None
        diag = plant_diagnostics(Path(result["bag"])) if result and result.get("bag") else []
    print(f"soak: realtime, {args.duration:g} s, exit {proc.returncode}")
    print(f"{'process':<12}{'RSS start MB':>14}{'RSS end MB':>12}{'growth MB':>11}{'samples':>9}")
    rss = {}
    for name in NODES:
        s = samples.get(name) or []
        if not s:
            continue
        rss[name] = {"start_mb": s[0][1], "end_mb": s[-1][1], "samples": len(s)}
        print(f"{name:<12}{s[0][1]:14.1f}{s[-1][1]:12.1f}{s[-1][1] - s[0][1]:11.1f}{len(s):9d}")
    periodic = [d for d in diag if d.get("final") != "true"]
    rows = []
    if periodic:
        per = max(1, len(periodic) // max(1, args.rows))
        print(
            f"{'t (s)':>8}{'rate Hz':>9}{'stale':>7}{'stale %':>9}{'p99 ms':>8}{'max ms':>8}"
            f"{'watchdog':>10}{'rejected':>10}"
        )
        for i in range(0, len(periodic), per):
            chunk = periodic[i : i + per]
            steps = sum(_f(d, "window_steps") for d in chunk)
            stale = sum(_f(d, "window_stale_steps") for d in chunk)
            row = {
                "t": _f(chunk[-1], "t"),
                "rate_hz": sum(_f(d, "window_rate_hz") for d in chunk) / len(chunk),
                "stale_steps": stale,
                "stale_fraction": stale / steps if steps else float("nan"),
                "p99_ms": max(_f(d, "window_latency_p99_ms") for d in chunk),
                "max_ms": max(_f(d, "window_latency_max_ms") for d in chunk),
                "watchdog_steps": _f(chunk[-1], "watchdog_steps"),
                "rejected": _f(chunk[-1], "rejected_torques"),
            }
            rows.append(row)
            print(
                f"{row['t']:8.1f}{row['rate_hz']:9.1f}{stale:7.0f}"
                f"{100 * row['stale_fraction']:9.2f}{row['p99_ms']:8.3f}{row['max_ms']:8.2f}"
                f"{row['watchdog_steps']:10.0f}{row['rejected']:10.0f}"
            )
    if result:
        tm = result["reports"]["plant"]["timing"]
        print(
            f"whole run: {tm.get('rate_hz', float('nan')):.1f} Hz, stale "
            f"{100 * tm.get('stale_fraction', float('nan')):.2f} %, p99 "
            f"{tm.get('latency_p99_ms', float('nan')):.3f} ms"
        )
    if args.json:
        Path(args.json).write_text(
            json.dumps({"rss": rss, "over_time": rows, "exit": proc.returncode}, indent=2)
        )
    return 0 if proc.returncode == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
