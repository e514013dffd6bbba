"""What the robot markers cost the in-process simulator with a bag (issue 14).

Alternates runs with markers (viewer.rate 50 Hz, the default) and without (the decimation set
past the run's length), so machine load hits both alike; prints the real-time factors and the
cost of one MarkerArray (geometry + fast encoder).

    .venv/bin/python bench/bench_markers.py [--duration 5] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    import numpy as np

    from spacebot_ros.bag import encode
    from spacebot_ros.params import load_params
    from spacebot_ros.paths import default_params_file
    from spacebot_ros.sim.simulator import Simulator
    from spacebot_ros.viz.markers import robot_markers

    params = load_params([default_params_file()], {"/**": {"run.duration": args.duration}})
    rtf: dict[str, list[float]] = {"markers": [], "none": []}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.repeats):
            for case in rtf:
                sim = Simulator(params)
                if case == "none":
                    sim.marker_every = sim.steps + 1  # step 0 only
                rtf[case].append(sim.run(tmp).real_time_factor)
    sim = Simulator(params)
    q = np.r_[0.1, 0.2, 0.3, params.shared["initial.theta"]]
    enc = encode.MarkerArrayEncoder()
    n = 2000
    t0 = time.perf_counter()
    for k in range(n):
        enc(k * 20_000_000, robot_markers(sim.geometry, q, k * 0.02, 0.01))
    per = (time.perf_counter() - t0) / n
    print(f"simulator with bag, {args.duration:g} s runs, {args.repeats} alternating repeats:")
    for case, xs in rtf.items():
        print(f"  {case:8s} real-time factor {statistics.median(xs):.2f} "
              f"(runs {', '.join(f'{x:.2f}' for x in xs)})")
    print(f"  one MarkerArray: {1e6 * per:.0f} us (geometry + encoder), "
          f"{50 * per * 1e3:.1f} ms per simulated second at 50 Hz")


if __name__ == "__main__":
    main()
