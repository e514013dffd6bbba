"""Sweep throughput on Dask: cases per minute with 1 and 2 local workers, and Dask's overhead.

For each spec (quick.yaml, and the first ``--mc-cases`` cases of payload_mc.yaml) it runs the
same cases serially in this process (``run_case`` in a loop: no Dask), then as a sweep on an
embedded LocalCluster of 1 and of 2 worker processes (fresh results directory each, cluster
start-up excluded). Overhead of Dask per case = (1-worker sweep wall - serial wall) / cases;
also the round trip of a no-op task. Asserts nothing about speed; the machine is shared, so
read the ratio (2 workers / 1 worker, target >= 1.7) together with the load printed.

    .venv/bin/python bench/bench_sweep.py [--mc-cases 40] [--mc-duration 40.0] [--skip-mc]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import yaml

from spacebot_ros.sweep.case import run_case
from spacebot_ros.sweep.runner import local_cluster, run_sweep
from spacebot_ros.sweep.spec import SweepSpec, load_spec

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = ROOT / "config" / "sweeps"


def spec_with(path: Path, tmp: Path, duration: float | None, limit: int | None) -> SweepSpec:
    """The spec, optionally with run.duration (and the metrics window) overridden, cut to limit."""
    if duration is None:
        spec = load_spec(path)
    else:
        doc = yaml.safe_load(path.read_text())
        fixed = doc["sweep"].setdefault("set", {}) or {}
        fixed["run.duration"] = float(duration)
        fixed["run.metrics_window"] = [min(5.0, duration / 8), float(duration)]
        doc["sweep"]["set"] = fixed
        tmp_spec = tmp / path.name
        tmp_spec.write_text(yaml.safe_dump(doc))
        spec = load_spec(tmp_spec)
    if limit is not None:
        spec.cases = spec.cases[:limit]
    return spec


def serial(spec: SweepSpec) -> float:
    start = time.perf_counter()
    for case in spec.cases:
        run_case(case)
    return time.perf_counter() - start


def on_dask(spec: SweepSpec, workers: int, tmp: Path) -> tuple[float, float]:
    """(sweep wall time, mean no-op task round trip) on a fresh LocalCluster."""
    from dask.distributed import Client

    cluster = local_cluster(workers)
    with Client(cluster) as client:
        client.submit(sum, [1], pure=False).result()  # warm
        t0 = time.perf_counter()
        for i in range(50):
            client.submit(sum, [i], pure=False).result()
        noop = (time.perf_counter() - t0) / 50
        out = tempfile.mkdtemp(dir=tmp)
        with open(os.devnull, "w") as null:
            outcome = run_sweep(spec, out, client=client, progress=null)
    cluster.close()
    assert outcome.ran == len(spec.cases), outcome
    return outcome.wall_time, noop


def bench(label: str, spec: SweepSpec, tmp: Path) -> None:
    n = len(spec.cases)
    load0 = os.getloadavg()[0]
    t_serial = serial(spec)
    t1, noop1 = on_dask(spec, 1, tmp)
    t2, noop2 = on_dask(spec, 2, tmp)
    load1 = os.getloadavg()[0]
    print(f"\n{label}: {n} cases; load average {load0:.1f} -> {load1:.1f} on "
          f"{os.cpu_count()} cores")
    print(f"  {'run':22} {'wall s':>8} {'cases/min':>10}")
    for name, wall in (("serial, no Dask", t_serial), ("Dask, 1 worker", t1),
                       ("Dask, 2 workers", t2)):
        print(f"  {name:22} {wall:8.1f} {60 * n / wall:10.1f}")
    print(f"  2 workers / 1 worker: {t1 / t2:.2f}x   Dask overhead per case (1 worker - "
          f"serial): {(t1 - t_serial) / n * 1e3:.0f} ms   no-op task round trip: "
          f"{noop1 * 1e3:.1f} ms (1 worker), {noop2 * 1e3:.1f} ms (2 workers)", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mc-cases", type=int, default=40)
    ap.add_argument("--mc-duration", type=float, default=None,
                    help="override run.duration of payload_mc (default: the spec's 40 s)")
    ap.add_argument("--skip-mc", action="store_true")
    ap.add_argument("--skip-quick", action="store_true")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        if not args.skip_quick:
            bench("quick.yaml", spec_with(SWEEPS / "quick.yaml", tmp_path, None, None), tmp_path)
        if not args.skip_mc:
            spec = spec_with(SWEEPS / "payload_mc.yaml", tmp_path, args.mc_duration,
                             args.mc_cases)
            dur = args.mc_duration or 40.0
            bench(f"payload_mc.yaml, first {len(spec.cases)} cases, {dur:g} s each", spec,
                  tmp_path)


if __name__ == "__main__":
    main()
