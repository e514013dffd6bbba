"""Under load (issue 12's acceptance): a 40 s lockstep and a 20 s realtime run at default
settings, each while two CPU-bound processes run beside them, must complete with full bags.

The load is made here (two pure-Python busy loops, one per core of a 2-core machine), the load
average is printed, and for each run: exit status, wall time, messages per per-step topic
against the steps, the steps the bag says it lacks (metadata.yaml custom_data
``spacebot.missing``), and, realtime, the stale fraction. Optionally also with
``--priority N`` (realtime only) to show the priority no longer starves anything.

    python bench/bench_load.py [--burners 2] [--lockstep 40] [--realtime 20] [--priority 0]
        [--second-graph] [-p FILE]... [--set SEC:KEY=VAL]...

``--second-graph`` also runs another graph (the default scenario, lockstep, no bag) on another
``ROS_DOMAIN_ID`` for as long as the measured runs take; ``-p`` / ``--set`` go to the measured
runs (e.g. the proposed method: ``-p config/planner_arns_payload.yaml -p
config/schemes/s5_model_pso_elm_1khz.yaml``).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "default.yaml"
PLANT_TOPICS = ("/spacebot/joint_states", "/spacebot/base_twist", "/spacebot/base_pose",
                "/spacebot/momentum", "/clock")


def burn() -> None:
    x = 0
    while True:
        x = (x * 1103515245 + 12345) & 0xFFFFFFFF


def run(mode: str, duration: float, priority: int, tmp: Path, domain: int,
        files: list[str] = (), sets: list[str] = ()) -> dict:
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    out = tmp / f"{mode}.json"
    cmd = [sys.executable, "-m", "spacebot_ros.bringup", "-p", str(CONFIG), "--mode", mode,
           "--duration", str(duration), "--bag-root", str(tmp / mode), "--json", str(out),
           "--quiet", "--priority", str(priority),
           *[a for f in files for a in ("-p", f)], *[a for kv in sets for a in ("--set", kv)]]
    t0 = time.monotonic()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.monotonic() - t0
    row: dict = {"mode": mode, "duration_s": duration, "exit": proc.returncode,
                 "wall_s": round(wall, 1), "load_1min": round(os.getloadavg()[0], 1)}
    bags = sorted((tmp / mode).glob("*/metadata.yaml"))
    if bags:
        meta = yaml.safe_load(bags[-1].read_text())["rosbag2_bagfile_information"]
        row["counts"] = {t["topic_metadata"]["name"]: t["message_count"]
                         for t in meta["topics_with_message_count"]}
        missing = json.loads(meta.get("custom_data", {}).get("spacebot.missing", "{}") or "{}")
        row["missing"] = {k: v["missing"] for k, v in missing.get("topics", {}).items()}
    if out.is_file():
        res = json.loads(out.read_text())
        timing = res["reports"].get("plant", {}).get("timing", {})
        row["stale_fraction"] = timing.get("stale_fraction")
        row["rtf"] = res.get("real_time_factor")
        row["problems"] = res.get("problems")
    if proc.returncode != 0:
        row["stderr_tail"] = proc.stderr[-1500:]
    return row


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--burners", type=int, default=2)
    ap.add_argument("--lockstep", type=float, default=40.0)
    ap.add_argument("--realtime", type=float, default=20.0)
    ap.add_argument("--priority", type=int, default=0)
    ap.add_argument("--domain", type=int, default=91)
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--second-graph", action="store_true",
                    help="also run another graph (default scenario, lockstep) on another domain")
    ap.add_argument("-p", dest="files", action="append", default=[])
    ap.add_argument("--set", dest="sets", action="append", default=[])
    args = ap.parse_args()
    burners = [mp.Process(target=burn, daemon=True) for _ in range(args.burners)]
    for b in burners:
        b.start()
    second = None
    if args.second_graph:
        env = {**os.environ, "ROS_DOMAIN_ID": str(args.domain + 50)}
        env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        second = subprocess.Popen(
            [sys.executable, "-m", "spacebot_ros.bringup", "-p", str(CONFIG), "--duration",
             "100000", "--no-record", "--quiet"], env=env, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL)
    rows = []
    try:
        time.sleep(2.0)
        with tempfile.TemporaryDirectory(prefix="bench-load-") as tmp:
            for mode, dur in (("lockstep", args.lockstep), ("realtime", args.realtime)):
                if dur > 0:
                    rows.append(run(mode, dur, args.priority, Path(tmp), args.domain,
                                    args.files, args.sets))
                    print(json.dumps(rows[-1], indent=1), flush=True)
    finally:
        for b in burners:
            b.terminate()
        if second is not None:
            second.terminate()
            second.wait(timeout=30)
    def complete(r: dict) -> bool:
        """Lockstep: every per-step topic full. Realtime: every state the plant published is
        in the bag; the loop's answers may be fewer (a state not answered within its tick is
        a stale step, counted, not a lost message)."""
        miss = r.get("missing", {})
        keys = miss if r["mode"] == "lockstep" else [k for k in miss if k in PLANT_TOPICS]
        return r["exit"] == 0 and bool(miss) and not any(miss[k] for k in keys)

    ok = all(complete(r) for r in rows)
    print(f"{args.burners} CPU-bound processes{' and a second graph' if second else ''} beside "
          "the runs: "
          f"{'every run complete, full bags' if ok else 'NOT all complete'}")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
