"""The critical-path work against its baseline, interleaved in one run (medians of repeats).

Each configuration runs as "before" (the old wiring, set back by parameters: the state on three
topics, the planner in the torque's path, a PSO iteration in one step, nobody niced) and "now"
(the defaults of the files), alternating, so both see the same machine. Realtime rows: rate,
state->torque latency, stale steps, late references and the tables over run.metrics_window;
lockstep rows: real-time factor. On a 2-core VM the spread between repeats is large (stale
steps of one configuration moved 18-47 % in one hour here): compare medians, same run only.

    python bench/bench_critical_path.py [--repeat 3] [--duration 10] [--json out.json]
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
ARNS = str(ROOT / "config" / "planner_arns_payload.yaml")
BEFORE = ["/**:graph.loop_state=false", "/**:graph.background_nice=0",
          "/**:run.pipeline_planner=false"]
CASES = {
    "default (hold + PD)": ([], [], ["/**:run.pipeline_planner=true"]),
    "ARNS payload + S4 1 kHz": (
        [ARNS, str(ROOT / "config" / "schemes" / "s4_pso_elm_1khz.yaml")],
        ["controller:pso.spread_steps=1"], []),
    "ARNS payload + S5 1 kHz": (
        [ARNS, str(ROOT / "config" / "schemes" / "s5_model_pso_elm_1khz.yaml")],
        ["controller:pso.spread_steps=1"], []),
}


def summary(rows: list[dict]) -> dict:
    """Medians over the repeats (and the range of the stale fraction)."""
    def med(key: str) -> float:
        return statistics.median(r[key] for r in rows)

    out = {"n": len(rows)}
    if rows[0]["mode"] == "realtime":
        stale = [100 * r["stale_fraction"] for r in rows]
        out.update(rate_hz=med("rate_hz"), p50_ms=med("latency_p50_ms"),
                   p99_ms=med("latency_p99_ms"), max_ms=med("latency_max_ms"),
                   stale_percent=statistics.median(stale),
                   stale_range=[min(stale), max(stale)])
        late = [r.get("late_references", 0) for r in rows]
        out["late_references"] = statistics.median(late)
    else:
        out["rtf"] = med("real_time_factor")
    tables = [r["tables"] for r in rows if "tables" in r]
    if tables:
        out["rms_error_deg"] = [statistics.median(t["rms_error_deg"][j] for t in tables)
                                for j in range(len(tables[0]["rms_error_deg"]))]
        out["omega0_mean_abs_deg_s"] = statistics.median(
            t["omega0_mean_abs_deg_s"] for t in tables)
    out["cpu_ms_per_step"] = {n: statistics.median(r["cpu_ms_per_step"][n] for r in rows)
                              for n in rows[0]["cpu_ms_per_step"]}
    return out


def fmt(case: str, which: str, mode: str, s: dict) -> str:
    head = f"{case:26s} {which:6s} {mode:8s}"
    if mode == "realtime":
        body = (f"{s['rate_hz']:6.1f} Hz  p50/p99/max {s['p50_ms']:.3f}/{s['p99_ms']:.3f}/"
                f"{s['max_ms']:.2f} ms  stale {s['stale_percent']:5.1f} % "
                f"({s['stale_range'][0]:.1f}-{s['stale_range'][1]:.1f})  "
                f"late refs {s['late_references']:.0f}")
    else:
        body = f"RTF {s['rtf']:.2f}"
    cpu = " / ".join(f"{v:.2f}" for v in s["cpu_ms_per_step"].values())
    text = f"{head} {body}  CPU ms/step {cpu}"
    if "rms_error_deg" in s:
        rms = " / ".join(f"{v:.4f}" for v in s["rms_error_deg"])
        text += f"\n{'':42s}RMS error {rms} deg, mean|omega0| " \
                f"{s['omega0_mean_abs_deg_s']:.4f} deg/s"
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--cases", default=",".join(CASES), help="comma-separated subset")
    parser.add_argument("--json", help="write every row and the medians here")
    args = parser.parse_args(argv)
    cases = [c for c in CASES if c in args.cases.split(",")]
    rows: dict[tuple[str, str, str], list[dict]] = {}
    domain = 180 + os.getpid() % 30
    with tempfile.TemporaryDirectory(prefix="bench-critical-") as tmp:
        for mode, repeat in (("realtime", args.repeat), ("lockstep", 1)):
            for _ in range(repeat):
                for case in cases:
                    files, before_extra, now_extra = CASES[case]
                    for which, sets in (("before", BEFORE + before_extra), ("now", now_extra)):
                        domain += 1
                        row = run(mode, True, args.duration, domain, Path(tmp), files, sets)
                        rows.setdefault((case, which, mode), []).append(row)
                        print(f"  {case} / {which} / {mode}: stale "
                              f"{100 * row.get('stale_fraction', 0):.1f} %, RTF "
                              f"{row['real_time_factor']:.2f}", flush=True)
    out = {}
    print()
    for (case, which, mode), rs in rows.items():
        s = summary(rs)
        out[f"{case} | {which} | {mode}"] = {"summary": s, "rows": rs}
        print(fmt(case, which, mode, s))
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
