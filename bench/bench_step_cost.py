"""Per-step cost of the in-process loop by component (planner, controller, plant, bag), per scheme.

The loop is the simulator's own (``Simulator.run``) with a timer around each component: CPU
time of the thread (a loaded machine inflates it less than wall time), ~0.5 us per timer. Also
prints the whole loop's real-time factor with its bag (``Simulator.run``, no timers; wall time,
so it moves with the load). Compare before/after back to back on the same load, and say so.

    .venv/bin/python bench/bench_step_cost.py [--duration 10] [--cases default,s4_pso_elm]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sim_digest import CASES  # noqa: E402

from spacebot_ros.bag.writer import RunBag  # noqa: E402
from spacebot_ros.params import load_params  # noqa: E402
from spacebot_ros.sim.simulator import Simulator  # noqa: E402


def component_costs(files: list[Path], duration: float) -> dict[str, float]:
    """Mean microseconds per step of each component over one run with its bag."""
    params = load_params(files, {"/**": {"run.duration": duration}})
    sim = Simulator(params)
    cost = dict.fromkeys(("planner", "controller", "plant", "momentum", "bag"), 0.0)
    clock = time.thread_time  # CPU time of this thread: less sensitive to the load
    with tempfile.TemporaryDirectory() as tmp:
        bag: RunBag = sim._open_bag(tmp)
        dt_ns = int(round(sim.dt * 1e9))
        meas = sim.plant.measure()
        try:
            for k in range(sim.steps):
                t0 = clock()
                ref = sim.planner.step(meas)
                t1 = clock()
                np.degrees(meas.theta - ref.q_d)
                mom = sim.plant.momentum()
                t2 = clock()
                out = sim.controller.step(meas, ref)
                t3 = clock()
                sim._record(bag, k * dt_ns, meas, ref, out.tau, mom)
                t4 = clock()
                meas = sim.plant.step(out.tau)
                t5 = clock()
                cost["planner"] += t1 - t0
                cost["momentum"] += t2 - t1
                cost["controller"] += t3 - t2
                cost["bag"] += t4 - t3
                cost["plant"] += t5 - t4
        finally:
            bag.close()
    us = {k: v / sim.steps * 1e6 for k, v in cost.items()}
    us["total"] = sum(us.values())
    return us


def loop_rtf(files: list[Path], duration: float, repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        params = load_params(files, {"/**": {"run.duration": duration}})
        with tempfile.TemporaryDirectory() as tmp:
            best = min(best, Simulator(params).run(tmp).wall_time)
    return duration / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--cases", default=",".join(CASES))
    args = ap.parse_args()
    names = ("planner", "controller", "plant", "momentum", "bag", "total")
    print(f"{args.duration:g} s at 1 kHz with the MCAP bag; us/step (one timed run), RTF "
          f"(untimed loop, best of {args.repeats})")
    print(f"{'case':14}" + "".join(f"{n:>11}" for n in names) + f"{'RTF':>8}")
    for case in args.cases.split(","):
        us = component_costs(CASES[case], args.duration)
        rtf = loop_rtf(CASES[case], args.duration, args.repeats)
        print(f"{case:14}" + "".join(f"{us[n]:11.1f}" for n in names) + f"{rtf:8.1f}",
              flush=True)


if __name__ == "__main__":
    main()
