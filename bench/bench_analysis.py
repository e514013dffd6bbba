"""Benchmark: time to analyse a 40 s run (about 200 000 messages), against plain rosbags passes.

Run from /work/main:  .venv/bin/python bench/bench_analysis.py [--bag DIR] [--repeats N]
Without --bag it uses the newest run under ``--bag-root`` (default bags/bench_analysis/) that
spans the requested duration, creating one with the in-process simulator if there is none.
Prints best-of-N wall times, in the same run, of:
  bare     AnyReader open + iterate every message, no decoding (the floor);
  decode   the same, deserializing every message (what any rosbags analysis pays);
  read_run the analysis pass: metrics (Tables 3-6) and decimated series;
  analyze  the whole `spacebot analyze` command: tables, Markdown/CSV/JSON and all PNGs.
Target (issue 6): analyze <= 10 s.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))  # the checkout, not an older installed copy

from rosbags.highlevel import AnyReader  # noqa: E402

from spacebot_ros.analysis import cli  # noqa: E402
from spacebot_ros.analysis.bagread import read_run  # noqa: E402


def find_or_make_bag(root: Path, duration: float) -> Path:
    """Newest run under ``root`` lasting ``duration`` s; simulate one if there is none."""
    for cand in sorted(root.glob("*/metadata.yaml"), reverse=True):
        try:
            with AnyReader([cand.parent]) as reader:
                if reader.duration / 1e9 >= duration - 0.01:
                    return cand.parent
        except Exception:  # an unreadable leftover is not a benchmark input
            continue
    from spacebot_ros.params import load_params
    from spacebot_ros.paths import default_params_file
    from spacebot_ros.sim.simulator import Simulator

    params = load_params(
        [default_params_file()], {"/**": {"run.duration": duration, "run.name": "bench-analysis"}}
    )
    print(f"simulating a {duration:g} s run into {root} ...", file=sys.stderr)
    return Simulator(params).run(root).bag


def bare_pass(bag: Path) -> int:
    n = 0
    with AnyReader([bag]) as reader:
        for _ in reader.messages():
            n += 1
    return n


def decode_pass(bag: Path) -> int:
    n = 0
    with AnyReader([bag]) as reader:
        des = reader.deserialize
        for conn, _, raw in reader.messages():
            des(raw, conn.msgtype)
            n += 1
    return n


def analyze(bag: Path) -> int:
    with tempfile.TemporaryDirectory() as out, contextlib.redirect_stdout(io.StringIO()):
        rc = cli.main([str(bag), "--out", out])
    if rc != 0:
        raise SystemExit(f"spacebot analyze failed on {bag} (exit {rc})")
    return 0


def best_of(func, bag: Path, repeats: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = func(bag)
        best = min(best, time.perf_counter() - t0)
    return best, out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bag", type=Path, help="run directory to analyse")
    ap.add_argument("--bag-root", type=Path, default=ROOT / "bags" / "bench_analysis")
    ap.add_argument("--duration", type=float, default=40.0, help="simulated seconds if created")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    bag = args.bag or find_or_make_bag(args.bag_root, args.duration)
    with AnyReader([bag]) as reader:
        total, span = reader.message_count, reader.duration / 1e9
    print(f"bag: {bag}  ({total} messages, {span:.3f} s)")
    t_bare, n = best_of(bare_pass, bag, args.repeats)
    t_dec, _ = best_of(decode_pass, bag, args.repeats)
    t_run, run = best_of(lambda b: read_run(b, max_points=20_000), bag, args.repeats)
    t_all, _ = best_of(analyze, bag, args.repeats)
    print(f"{'pass':<10}{'best s':>9}{'msgs/s':>12}{'x bare':>9}")
    for name, t in (("bare", t_bare), ("decode", t_dec), ("read_run", t_run), ("analyze", t_all)):
        print(f"{name:<10}{t:9.3f}{n / t:12.0f}{t / t_bare:9.2f}")
    err = run.metrics["tracking_error_deg"]
    print(
        f"read_run kept {run.kept_bytes / 1e6:.2f} MB of series; window count {err['count']}; "
        f"target analyze <= 10 s: {'met' if t_all <= 10.0 else 'MISSED'}"
    )


if __name__ == "__main__":
    main()
