"""``spacebot sweep SPEC.yaml --out DIR`` (and ``ros2 run spacebot_ros sweep``).

The spec is parsed, expanded and every case validated before any worker starts; a bad spec
exits 2 naming file, key and what is allowed. Ctrl-C stops the sweep and keeps every finished
row (exit 130); a rerun with the same spec and DIR runs only what is missing.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from spacebot_ros.params import ConfigError

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="spacebot sweep",
        description="Grid and Monte Carlo sweeps of the in-process simulator on Dask; one row "
                    "per case in DIR/results.parquet and results.csv, figures at the end.")
    ap.add_argument("spec", nargs="?", metavar="SPEC.yaml", help="sweep specification")
    ap.add_argument("--out", metavar="DIR", help="results directory (created; reruns resume)")
    ap.add_argument("--workers", type=int, metavar="N",
                    help="worker processes of the embedded LocalCluster (default: one per core)")
    ap.add_argument("--scheduler", metavar="ADDRESS",
                    help="use an existing Dask cluster, e.g. tcp://HOST:8786")
    ap.add_argument("--bags", action="store_true", help="also write each case's bag in DIR/bags")
    ap.add_argument("--report", metavar="DIR",
                    help="only write the figures and worst cases of an existing DIR")
    ap.add_argument("--no-report", action="store_true", help="no figures at the end")
    ap.add_argument("--limit", type=int, metavar="N",
                    help="run only the first N cases (draw by draw, every preset on each)")
    ap.add_argument("--dry-run", action="store_true",
                    help="validate and list the cases; run nothing")
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    from spacebot_ros.sweep.report import report

    if args.report:
        if not Path(args.report).is_dir():  # bad input, not a failed sweep
            print(f"spacebot sweep --report {args.report}: no such directory", file=sys.stderr)
            return 2
        return 0 if report(args.report) else 1
    if not args.spec or not args.out:
        print("spacebot sweep: SPEC.yaml and --out DIR are required (or --report DIR)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.workers is not None and args.workers < 1:
        print(f"spacebot sweep: --workers {args.workers}: allowed: an integer >= 1",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    from spacebot_ros.sweep.spec import load_spec

    try:
        spec = load_spec(args.spec)
    except ConfigError as exc:
        print(f"spacebot sweep: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.limit is not None:
        if args.limit < 1:
            print(f"spacebot sweep: --limit {args.limit}: allowed: an integer >= 1",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
        spec.cases = spec.cases[:args.limit]
    presets = sorted({c.preset for c in spec.cases})
    print(f"spacebot sweep: {spec.name!r}: {len(spec.cases)} cases ({len(presets)} presets: "
          f"{', '.join(presets)}; axes: {', '.join(spec.axis_keys) or 'none'})", file=sys.stderr)
    if args.dry_run:
        for c in spec.cases:
            print(f"{c.case_id}  {c.preset:12} {c.axes}")
        return 0
    from spacebot_ros.sweep.runner import run_sweep

    outcome = run_sweep(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                        bags=args.bags)
    print(f"spacebot sweep: {outcome.ran} run, {outcome.skipped} already in {args.out}, "
          f"{outcome.failed} not ok; {outcome.wall_time:.1f} s "
          f"({outcome.cases_per_minute:.1f} cases/min)", file=sys.stderr)
    if outcome.interrupted:
        print("spacebot sweep: interrupted; finished rows are kept, rerun to resume",
              file=sys.stderr)
        return EXIT_INTERRUPTED
    if not args.no_report:
        report(args.out)
    return 0
