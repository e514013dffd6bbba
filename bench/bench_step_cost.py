"""Per-step cost of the in-process loop by component (planner, controller, plant, bag), per scheme.

The loop is the simulator's own single-rate loop (``Simulator.run`` with the planner on every
state: the pipelined planner, the S5 payload estimate link, the controller's ``after_step``
hook) with a timer around each component: CPU
time of the thread (a loaded machine inflates it less than wall time), ~0.5 us per timer. Also
prints the whole loop's real-time factor (``Simulator.run``, no timers; wall time, so it moves
with the load). ``--no-bag`` times the loop without the MCAP bag (the ``momentum`` and ``bag``
columns are then zero): the algorithm's own cost. Compare before/after back to back on the same
load, and say so.

    .venv/bin/python bench/bench_step_cost.py [--duration 10] [--cases default,s4_pso_elm]
    .venv/bin/python bench/bench_step_cost.py --no-bag --cases arns_s4,arns_s5
    .venv/bin/python bench/bench_step_cost.py --no-bag --cases arns_s5,arns_s4 --cpu 1  # one core
    .venv/bin/python bench/bench_step_cost.py --no-bag \
        --cases arns_s5_recursive,arns_s5,arns_s4_recursive,arns_s4
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sim_digest import CASES as DIGEST_CASES  # noqa: E402

from spacebot_ros.bag.writer import RunBag  # noqa: E402
from spacebot_ros.interfaces import after_step, lead_reference  # noqa: E402
from spacebot_ros.params import load_params  # noqa: E402
from spacebot_ros.sim.simulator import Simulator  # noqa: E402

CFG = Path(__file__).resolve().parents[1] / "config"
ARNS = [CFG / "default.yaml", CFG / "planner_arns_payload.yaml"]
CASES: dict[str, list[Path]] = {
    **DIGEST_CASES,
    # the proposed pipeline: SW-RLS ARNS payload planner + S4 / S5 at 1 kHz (issue target)
    "arns_s4": ARNS + [CFG / "schemes" / "s4_pso_elm_1khz.yaml"],
    "arns_s5": ARNS + [CFG / "schemes" / "s5_model_pso_elm_1khz.yaml"],
}
# the same pipeline with the identifiers' recursion (Eq. 18 as written) instead of the normal
# equations (planner.identifier.form): the speed-up measured in the same run
RECURSIVE = {"planner": {"identifier.form": "recursive"}}
CASES.update(arns_s4_recursive=CASES["arns_s4"], arns_s5_recursive=CASES["arns_s5"])
CASE_SETS: dict[str, dict] = {"arns_s4_recursive": RECURSIVE, "arns_s5_recursive": RECURSIVE}
COLUMNS = ("planner", "controller", "after", "plant", "momentum", "bag")


def _params(case: str, duration: float):  # noqa: ANN202
    return load_params(CASES[case], {"/**": {"run.duration": duration}, **CASE_SETS.get(case, {})})


def component_costs(case: str, duration: float, with_bag: bool) -> dict[str, float]:
    """Mean microseconds per step of each component over one run (with its bag if asked)."""
    params = _params(case, duration)
    sim = Simulator(params)
    if sim.continuous:
        raise SystemExit("continuous coupling: time it with Simulator.run (RTF column) only")
    cost = dict.fromkeys(COLUMNS, 0.0)
    clock = time.thread_time  # CPU time of this thread: less sensitive to the load
    with tempfile.TemporaryDirectory() as tmp:
        bag: RunBag | None = sim._open_bag(tmp) if with_bag else None
        dt_ns = int(round(sim.dt * 1e9))
        meas = sim.plant.measure()
        ahead = None
        planner, ctrl, plant = sim.planner, sim.controller, sim.plant
        try:
            for k in range(sim.steps):
                t0 = clock()
                ref = planner.step(meas)
                est = planner.payload_estimate() if sim.estimate_link else None
                if sim.pipeline:
                    planned = (lead_reference(ref, (k + 1) * sim.dt, sim.dt), est)
                    if ahead is not None:
                        ref, est = ahead
                    ahead = planned
                t1 = clock()
                np.degrees(meas.theta - ref.q_d)
                mom = plant.momentum() if bag is not None else None
                t2 = clock()
                if sim.estimate_link:
                    ctrl.set_payload_estimate(est)
                out = ctrl.step(meas, ref)
                t3 = clock()
                after_step(ctrl)
                t4 = clock()
                if bag is not None:
                    sim._record(bag, k * dt_ns, meas, ref, out.tau, mom)
                t5 = clock()
                meas = plant.step(out.tau)
                t6 = clock()
                cost["planner"] += t1 - t0
                cost["momentum"] += t2 - t1
                cost["controller"] += t3 - t2
                cost["after"] += t4 - t3
                cost["bag"] += t5 - t4
                cost["plant"] += t6 - t5
        finally:
            if bag is not None:
                bag.close()
    us = {k: v / sim.steps * 1e6 for k, v in cost.items()}
    us["total"] = sum(us.values())
    return us


def loop_rtf(case: str, duration: float, repeats: int, with_bag: bool) -> float:
    best = math.inf
    for _ in range(repeats):
        params = _params(case, duration)
        with tempfile.TemporaryDirectory() as tmp:
            best = min(best, Simulator(params).run(tmp if with_bag else None).wall_time)
    return duration / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--cases", default=",".join(DIGEST_CASES))
    ap.add_argument("--no-bag", action="store_true", help="no MCAP bag: the algorithm's cost")
    ap.add_argument("--cpu", type=int, default=None,
                    help="pin this process to one CPU (the issue's 'one core')")
    args = ap.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    with_bag = not args.no_bag
    names = (*COLUMNS, "total")
    print(f"{args.duration:g} s at 1 kHz {'with the MCAP bag' if with_bag else 'without a bag'}; "
          f"us/step (one timed run), RTF (untimed loop, best of {args.repeats})"
          + ("" if args.cpu is None else f"; on CPU {args.cpu} only"))
    print(f"{'case':14}" + "".join(f"{n:>11}" for n in names) + f"{'RTF':>8}")
    for case in args.cases.split(","):
        us = component_costs(case, args.duration, with_bag)
        rtf = loop_rtf(case, args.duration, args.repeats, with_bag)
        print(f"{case:14}" + "".join(f"{us[n]:11.1f}" for n in names) + f"{rtf:8.1f}",
              flush=True)


if __name__ == "__main__":
    main()
