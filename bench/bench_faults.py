"""How fast a signal to bringup stops the graph: SIGINT / SIGTERM during a realtime run, time
until every node process is gone and until bringup exits (README promises ~2 s). Measured
here, not asserted in a test (the suite must pass on a machine at load 10).

    python bench/bench_faults.py [--repeat 3] [--domain 93]
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from spacebot_ros.bringup.processes import node_pids

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config" / "default.yaml"


def alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def once(sig: signal.Signals, domain: int) -> tuple[float, float]:
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.Popen(
            [sys.executable, "-m", "spacebot_ros.bringup", "-p", str(CONFIG), "--mode",
             "realtime", "--duration", "30.0", "--bag-root", tmp], env=env,
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        for line in proc.stderr:  # until the plant has stepped 1 s
            m = re.match(r"\s*t =\s*([0-9.]+) /", line)
            if m and float(m.group(1)) >= 1.0:
                break
        pids = node_pids(proc.pid)
        t0 = time.monotonic()
        proc.send_signal(sig)
        while any(alive(p) for p in pids.values()):
            time.sleep(0.01)
        gone = time.monotonic() - t0
        proc.communicate(timeout=120)
        return gone, time.monotonic() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--domain", type=int, default=93)
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f}")
    for sig in (signal.SIGINT, signal.SIGTERM):
        for _ in range(args.repeat):
            gone, done = once(sig, args.domain)
            print(f"{sig.name}: nodes gone after {gone:.2f} s, bringup exited after {done:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
