"""Batches for the recorder and real-time priority, against their baselines in the same run.

Per case (the default scenario; ARNS payload + S4 / S5 1 kHz), interleaved so every variant
sees the same machine, recorder and viewer on, 10 s:

* ``before``: ``graph.batch_steps = 0``, one DDS delivery per message and step (the wiring of
  the previous revision);
* ``now``: the defaults (a RecordBatch per producer every 20 steps, loop_reference, the
  viewer on view_state);
* with ``--planner-every M``: ``now`` with the planner on every M-th state (multi-rate);
* with ``--priorities``: ``now`` with ``--priority N`` on every thread of the plant and the
  controller (``graph.rt_threads=all``, ``graph.rt_nodes=torque_path``) and on their loop
  threads only (``graph.rt_threads=loop``); with ``--planner-every`` too, those with the
  multi-rate planner, and "+ planner": the planner one level below them (``graph.rt_nodes=
  loop``, the default with a priority).

Each realtime row: rate, fresh steps, state->torque p50 / p99 / max, watchdog trips, the base's
attitude change, the planner's answered states, CPU per process per step and in total, and the
deliveries per step of the wiring (computed from wiring.WIRING for the run's configuration);
lockstep rows: the real-time factor. Medians over ``--repeat`` runs.

    python bench/bench_batches.py [--repeat 3] [--duration 10] [--priorities 80]
        [--planner-every 4] [--cases default,s4,s5] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_graph import run  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
ARNS = str(ROOT / "config" / "planner_arns_payload.yaml")
SCHEMES = ROOT / "config" / "schemes"
CASES = {
    "default": ([], ["/**:run.pipeline_planner=true"]),
    "s4": ([ARNS, str(SCHEMES / "s4_pso_elm_1khz.yaml")], []),
    "s5": ([ARNS, str(SCHEMES / "s5_model_pso_elm_1khz.yaml")], []),
}
TITLES = {"default": "default (hold + PD, pipelined)", "s4": "ARNS payload + S4 1 kHz",
          "s5": "ARNS payload + S5 1 kHz"}


def deliveries_per_step(case: str, mode: str, batch_steps: int, view_every: int = 20,
                        planner_every: int = 1) -> float:
    """DDS deliveries a step carries in this configuration (recorder and viewer on), from
    the wiring table: per-step topics x their subscribers, batches and view topics pro rata."""
    from spacebot_ros.nodes.wiring import expected_subscribers

    batched = batch_steps > 0
    arns = case != "default"
    per_step = ["loop_state", "momentum", "reference", "loop_reference", "torque_cmd",
                "controller_terms"]
    if mode == "lockstep":
        per_step.append("clock")
    if arns:  # the payload reading: an estimate and an identifier state every step
        per_step += ["payload_estimate", "identifier_state"]
    m = planner_every
    total = float(sum(expected_subscribers(k, True, True, True, batched, m)
                      for k in per_step if k not in ("reference", "loop_reference")))
    total += sum(expected_subscribers(k, True, True, True, batched, m)
                 for k in ("reference", "loop_reference")) / m  # one answer per M steps
    total += expected_subscribers("plan_state", True, True, True, batched, m) / m
    if batched:
        total += 3.0 / batch_steps  # one RecordBatch per producer
        total += expected_subscribers("view_state", True, True, True, True) / view_every
    total += 1.0 / view_every  # robot_markers -> recorder
    return total


def summary(rows: list[dict]) -> dict:
    ok = [r for r in rows if "error" not in r]
    out: dict = {"n": len(rows), "failed": len(rows) - len(ok)}
    if not ok:
        return out

    def med(key: str) -> float:
        vals = [r[key] for r in ok if r.get(key) is not None]
        return statistics.median(vals) if vals else float("nan")

    if ok[0]["mode"] == "realtime":
        fresh = [100 * (1 - r["stale_fraction"]) for r in ok]
        out.update(rate_hz=med("rate_hz"), p50_ms=med("latency_p50_ms"),
                   p99_ms=med("latency_p99_ms"), max_ms=med("latency_max_ms"),
                   fresh_percent=statistics.median(fresh), fresh_range=[min(fresh), max(fresh)],
                   watchdog_trips=med("watchdog_trips"),
                   alpha_drift_deg=statistics.median(abs(r["alpha_drift_deg"]) for r in ok),
                   planner_states=med("planner_states"))
    else:
        out["rtf"] = med("real_time_factor")
    out["cpu_ms_per_step"] = {n: statistics.median(r["cpu_ms_per_step"].get(n, 0.0) for r in ok)
                              for n in ok[0]["cpu_ms_per_step"]}
    out["cpu_ms_per_step_all"] = med("cpu_ms_per_step_all")
    tables = [r["tables"] for r in ok if "tables" in r]
    if tables:
        out["rms_error_deg"] = [statistics.median(t["rms_error_deg"][j] for t in tables)
                                for j in range(len(tables[0]["rms_error_deg"]))]
        out["omega0_mean_abs_deg_s"] = statistics.median(
            t["omega0_mean_abs_deg_s"] for t in tables)
    return out


def fmt(key: tuple[str, str, str], s: dict, deliveries: float) -> str:
    case, variant, mode = key
    head = f"{TITLES[case]:31s} {variant:22s} {mode:8s}"
    if "cpu_ms_per_step" not in s:
        return f"{head} all {s['n']} runs failed"
    if mode == "realtime":
        body = (f"{s['rate_hz']:6.1f} Hz  fresh {s['fresh_percent']:6.2f} % "
                f"({s['fresh_range'][0]:.1f}-{s['fresh_range'][1]:.1f})  p50/p99/max "
                f"{s['p50_ms']:.3f}/{s['p99_ms']:.3f}/{s['max_ms']:.2f} ms  watchdog "
                f"{s['watchdog_trips']:.0f}  base turned {s['alpha_drift_deg']:.3f} deg  "
                f"planner answered {s['planner_states']:.0f}")
    else:
        body = f"RTF {s['rtf']:.2f}"
    cpu = " / ".join(f"{n} {v:.2f}" for n, v in s["cpu_ms_per_step"].items())
    text = (f"{head} {body}\n{'':8s}CPU ms/step {cpu}; all {s['cpu_ms_per_step_all']:.2f};"
            f" deliveries/step {deliveries:.2f}" + (f"; {s['failed']} runs failed"
                                                    if s["failed"] else ""))
    if "rms_error_deg" in s:
        rms = " / ".join(f"{v:.4f}" for v in s["rms_error_deg"])
        text += f"\n{'':8s}RMS error {rms} deg, mean|omega0| {s['omega0_mean_abs_deg_s']:.4f} deg/s"
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--cases", default="default,s4,s5")
    parser.add_argument("--priorities", default="",
                        help="comma-separated SCHED_FIFO priorities to try on 'now' (e.g. 80)")
    parser.add_argument("--modes", default="realtime,lockstep")
    parser.add_argument("--planner-every", default="",
                        help="comma-separated run.planner_every values to try on 'now' (e.g. 4)")
    parser.add_argument("--json", help="write every row and the medians here")
    parser.add_argument("--only", default="",
                        help="';'-separated variant names to run (default: all of them)")
    args = parser.parse_args(argv)
    cases = [c for c in args.cases.split(",") if c]
    variants: list[tuple[str, list[str], int]] = [
        ("before (batch_steps 0)", ["/**:graph.batch_steps=0"], 0), ("now", [], 0)]
    for every in [int(m) for m in args.planner_every.split(",") if m]:
        variants.append((f"now, planner every {every}", [f"/**:run.planner_every={every}"], 0))
    for prio in [int(p) for p in args.priorities.split(",") if p]:
        tp = "/**:graph.rt_nodes=torque_path"  # plant and controller only
        variants += [(f"now, FIFO {prio} all threads", ["/**:graph.rt_threads=all", tp], prio),
                     (f"now, FIFO {prio} loop thread", ["/**:graph.rt_threads=loop", tp], prio)]
        for every in [int(m) for m in args.planner_every.split(",") if m]:
            variants.append((f"now, FIFO {prio} all threads, planner every {every}",
                             ["/**:graph.rt_threads=all", tp, f"/**:run.planner_every={every}"],
                             prio))
            variants.append((f"now, FIFO {prio} all threads + planner, planner every {every}",
                             ["/**:graph.rt_threads=all", "/**:graph.rt_nodes=loop",
                              f"/**:run.planner_every={every}"], prio))
    if args.only:
        variants = [v for v in variants if v[0] in args.only.split(";")]
    rows: dict[tuple[str, str, str], list[dict]] = {}
    domain = 100 + os.getpid() % 30
    with tempfile.TemporaryDirectory(prefix="bench-batches-") as tmp:
        for mode in args.modes.split(","):
            repeat = args.repeat if mode == "realtime" else 1
            for _ in range(repeat):
                for case in cases:
                    files, sets = CASES[case]
                    for name, extra, prio in variants:
                        if mode == "lockstep" and prio:
                            continue
                        domain += 1
                        try:
                            row = run(mode, True, args.duration, domain, Path(tmp), files,
                                      [*sets, *extra], prio)
                        except RuntimeError as exc:
                            row = {"mode": mode, "error": str(exc)[-400:]}
                        rows.setdefault((case, name, mode), []).append(row)
                        print(f"  {case} / {name} / {mode}: "
                              + (f"fresh {100 * (1 - row['stale_fraction']):.1f} %, "
                                 if "stale_fraction" in row else "")
                              + (f"RTF {row['real_time_factor']:.2f}" if "error" not in row
                                 else "FAILED"), flush=True)
    out = {}
    print()
    for key, rs in rows.items():
        s = summary(rs)
        batch = 0 if "batch_steps 0" in key[1] else 20
        every = int(key[1].rsplit(" ", 1)[1]) if "planner every" in key[1] else 1
        d = deliveries_per_step(key[0], key[2], batch, planner_every=every)
        out[" | ".join(key)] = {"summary": s, "deliveries_per_step": d, "rows": rs}
        print(fmt(key, s, d))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
