"""``spacebot animate`` on a 40 s run at 20 fps: wall time, frames and peak memory (issue 14).

The target is <= 30 s on 2 cores. The 40 s bag is made first by the in-process simulator
(not timed); the render runs in a child process so its peak RSS is its own.

    .venv/bin/python bench/bench_animate.py [--duration 40] [--fps 20]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import json, resource, sys, time
from spacebot_ros.analysis.animate import animate
t0 = time.perf_counter()
path, frames = animate(sys.argv[1], sys.argv[2], float(sys.argv[3]))
wall = time.perf_counter() - t0
print(json.dumps({"frames": frames, "wall_s": wall, "bytes": path.stat().st_size,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=40.0)
    parser.add_argument("--fps", type=float, default=20.0)
    args = parser.parse_args()
    sys.path.insert(0, str(ROOT))
    from spacebot_ros.params import load_params
    from spacebot_ros.paths import default_params_file
    from spacebot_ros.sim.simulator import Simulator

    with tempfile.TemporaryDirectory() as tmp:
        params = load_params([default_params_file()], {"/**": {"run.duration": args.duration}})
        bag = Simulator(params).run(tmp).bag
        out = Path(tmp) / "run.gif"
        got = subprocess.run([sys.executable, "-c", CHILD, str(bag), str(out), str(args.fps)],
                             capture_output=True, text=True, check=True, cwd=ROOT)
        res = json.loads(got.stdout)
    print(f"animate {args.duration:g} s run at {args.fps:g} fps: {res['frames']} frames in "
          f"{res['wall_s']:.2f} s ({1e3 * res['wall_s'] / res['frames']:.1f} ms/frame), "
          f"GIF {res['bytes'] / 1e6:.1f} MB, peak RSS {res['peak_rss_mb']:.0f} MB "
          f"(target <= 30 s)")


if __name__ == "__main__":
    main()
