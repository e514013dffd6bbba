"""Plant-only and whole in-process loop: steps per second and real-time factor (issue 2).

Prints figures; asserts nothing about speed. The baseline in the same run is the bare plant
(RK4 + Pinocchio ABA): the loop's figures are reported as a ratio to it, so a slower machine
shifts both alike.

    .venv/bin/python bench/bench_sim.py [--duration 40] [--repeats 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from spacebot_ros.dynamics.plant import Plant
from spacebot_ros.params import load_params
from spacebot_ros.sim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]


def best_of(repeats: int, func) -> float:
    return min(func() for _ in range(repeats))


def time_plant(params, steps: int) -> float:
    plant = Plant(params.node("plant"))
    tau = np.zeros(plant.n)
    start = time.perf_counter()
    for _ in range(steps):
        plant.step(tau)
    return time.perf_counter() - start


def time_loop(params, bag: bool) -> float:
    sim = Simulator(params)
    with tempfile.TemporaryDirectory() as tmp:
        result = sim.run(tmp if bag else None)
    return result.wall_time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    base = load_params([ROOT / "config" / "default.yaml"],
                       {"/**": {"run.duration": args.duration}})
    steps = int(round(args.duration / base.shared["run.dt"]))
    rows = [("plant only (RK4, 1 substep)", best_of(args.repeats, lambda: time_plant(base, steps)))]
    sub4 = base.with_overrides({"plant": {"integrator.substeps": 4}})
    rows.append(("plant only (RK4, 4 substeps)", best_of(args.repeats,
                                                         lambda: time_plant(sub4, steps))))
    rows.append(("loop: hold + PD, no bag", best_of(args.repeats, lambda: time_loop(base, False))))
    rows.append(("loop: hold + PD, MCAP bag", best_of(args.repeats, lambda: time_loop(base, True))))
    plant_time = rows[0][1]
    print(f"{args.duration:g} s scenario, {steps} steps, best of {args.repeats}")
    print(f"{'case':34} {'wall s':>8} {'steps/s':>10} {'us/step':>8} {'RTF':>7} {'x plant':>8}")
    for name, wall in rows:
        print(f"{name:34} {wall:8.3f} {steps / wall:10.0f} {wall / steps * 1e6:8.1f} "
              f"{args.duration / wall:7.1f} {wall / plant_time:8.2f}")


if __name__ == "__main__":
    main()
