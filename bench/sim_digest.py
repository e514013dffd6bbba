"""Digest of every message a simulator run records (all topics but run_info), per scheme.

Speed work on the loop must not change one bit of what it computes: run this before and after
and compare. The digest is SHA-256 over (topic, timestamp, serialized bytes) of every message
read back with rosbags' AnyReader, so it covers the plant state, the reference, the torque,
the momentum and the identifier diagnostics at every step.

    .venv/bin/python bench/sim_digest.py [--duration 10] [--json FILE]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import tempfile
from pathlib import Path

from rosbags.highlevel import AnyReader

from spacebot_ros.params import load_params
from spacebot_ros.sim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]
CFG = ROOT / "config"
PLANNER = CFG / "planner_arns_payload.yaml"
CASES: dict[str, list[Path]] = {
    "default": [CFG / "default.yaml"],
    **{s: [CFG / "default.yaml", PLANNER, CFG / "schemes" / f"{s}_1khz.yaml"]
       for s in ("s0_pd", "s1_rbf", "s2_elm", "s3_robust_elm", "s4_pso_elm",
                 "s5_model_pso_elm")},
}


def bag_digest(bag: Path) -> tuple[str, int]:
    """(sha256 hex, message count) over every message except run_info."""
    h = hashlib.sha256()
    count = 0
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if not c.topic.endswith("run_info")]
        for conn, stamp, raw in reader.messages(connections=conns):
            h.update(conn.topic.encode())
            h.update(int(stamp).to_bytes(8, "little"))
            h.update(bytes(raw))
            count += 1
    return h.hexdigest(), count


def run_digest(files: list[Path], duration: float) -> dict:
    params = load_params(files, {"/**": {"run.duration": duration}})
    with tempfile.TemporaryDirectory() as tmp:
        result = Simulator(params).run(tmp)
        digest, count = bag_digest(result.bag)
    return {"digest": digest, "messages": count, "rtf": result.real_time_factor}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args()
    out = {}
    for name in args.cases.split(","):
        out[name] = run_digest(CASES[name], args.duration)
        print(f"{name:14} {out[name]['digest'][:16]}  {out[name]['messages']:7d} messages  "
              f"{out[name]['rtf']:6.1f}x real time", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
