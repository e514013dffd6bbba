"""sha256 of a 3 s in-process run's bag (every topic but run_info, which holds the git revision)
per scheme preset: run before and after a refactor that must not change a single number.

    PYTHONPATH=$PWD .venv/bin/python bench/bag_digest.py > before.txt   # ... edit ...
    PYTHONPATH=$PWD .venv/bin/python bench/bag_digest.py | diff before.txt -

Used for issue 10's clean-up of control/joint_control.py (``evaluate`` and ``rate`` sharing
``_terms``): identical digests for the four presets below, both couplings.
"""

from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path

from rosbags.highlevel import AnyReader

from spacebot_ros.params import load_params
from spacebot_ros.sim.simulator import Simulator

CONFIG = Path(__file__).resolve().parents[1] / "config"
PRESETS = ("s4_pso_elm_1khz", "s4_pso_elm_paper", "s3_robust_elm_paper", "s2_elm_1khz")


def digest(preset: str, duration: float = 3.0) -> str:
    files = [CONFIG / "default.yaml", CONFIG / "planner_arns_payload.yaml",
             CONFIG / "schemes" / f"{preset}.yaml"]
    params = load_params(files, {"/**": {"run.duration": duration}})
    res = Simulator(params).run(tempfile.mkdtemp())
    h = hashlib.sha256()
    with AnyReader([res.bag]) as reader:
        for conn, t_ns, raw in reader.messages():
            if conn.topic.endswith("run_info"):
                continue
            h.update(conn.topic.encode())
            h.update(str(t_ns).encode())
            h.update(raw)
    return h.hexdigest()


if __name__ == "__main__":
    for name in PRESETS:
        print(name, digest(name), flush=True)
