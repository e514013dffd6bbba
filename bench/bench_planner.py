"""Micro benchmark: µs per reactionless-planner step, each reading x identifier (issue 3).

Run from /work/main:  PYTHONPATH=/work/main .venv/bin/python bench/bench_planner.py
A 1 kHz planner node has 1000 µs per step for everything; the planner's share must be far below.
Measurements are recorded once from a closed-loop run (Eq. 19 nominal + computed torque) and
replayed to every planner, so each times exactly ``planner.step``; the hold planner is timed in
the same run as the floor (its cost is the Reference it builds). Best of ``--repeats``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from spacebot_ros.control.tracking import ComputedTorqueController
from spacebot_ros.dynamics.plant import Measurement, Plant
from spacebot_ros.factory import make_planner
from spacebot_ros.params import load_params
from spacebot_ros.planning.arns import ArnsPlanner
from spacebot_ros.planning.hold import HoldPlanner
from spacebot_ros.planning.rns import RnsPlanner

ROOT = Path(__file__).resolve().parents[1]


def record(params, steps: int) -> list[Measurement]:
    """Measurements of a closed loop, to replay."""
    plant = Plant(params.node("plant"))
    planner = make_planner(params.node("planner"))
    ctl = ComputedTorqueController(params.node("controller"))
    meas, out = plant.measure(), []
    for _ in range(steps):
        out.append(meas)
        meas = plant.step(ctl.step(meas, planner.step(meas)).tau)
    return out


def time_planner(make, meas: list[Measurement], repeats: int) -> float:
    """Best-of-``repeats`` µs per step of a fresh planner over the recorded measurements."""
    best = float("inf")
    for _ in range(repeats):
        planner = make()
        t0 = time.perf_counter()
        for m in meas:
            planner.step(m)
        best = min(best, (time.perf_counter() - t0) / len(meas) * 1e6)
    return best


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="recorded steps replayed per run")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    base = load_params(
        [ROOT / "config" / "default.yaml"],
        {
            "planner": {"kind": "arns", "reading": "nominal"},
            "controller": {"torque_limit": [1000.0] * 4},
        },
    )
    meas = record(base, args.steps)

    def node(**over):
        return base.with_overrides({"planner": over}).node("planner")

    cases = {
        "hold": lambda: HoldPlanner(node(kind="hold")),
        "rns_open_loop nominal": lambda: RnsPlanner(node(kind="rns_open_loop")),
        "arns nominal": lambda: ArnsPlanner(node(reading="nominal")),
    }
    for reading in ("theta", "payload"):
        for kind in ("rls", "forgetting", "sw_rls"):
            cases[f"arns {reading} {kind}"] = lambda r=reading, k=kind: ArnsPlanner(
                node(reading=r, **{"identifier.kind": k})
            )
    us = {name: time_planner(make, meas, args.repeats) for name, make in cases.items()}
    hold = us["hold"]
    print(f"{'planner':28s} {'µs/step':>9s} {'- hold':>9s} {'% of 1 ms':>9s}")
    for name, t in us.items():
        print(f"{name:28s} {t:9.1f} {t - hold:9.1f} {t / 10.0:8.1f}%")


if __name__ == "__main__":
    main()
