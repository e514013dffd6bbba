"""Cost of one controller step per scheme (n = 4 joints, l = 60), and of PSO-ELM's iterations.

Run from the repository root:  python bench/bench_controllers.py [--steps 4000]

Prints, for each scheme, the median and 99th-percentile wall time of ``JointController.step``
(the 1 kHz zero-order-hold loop), its ratio to the PD step measured in the same run, the
cost of one pure ``evaluate`` (what a continuous-coupling caller pays per RK4 stage), and for
PSO-ELM the time of one PSO iteration, its amortized cost per step (iteration / period) and
the worst single step (the iteration happens inside one step: that is the latency spike a
realtime node sees).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

try:
    from spacebot_ros.core.joint_control import JointController, PSOSettings, Scheme
except ImportError:  # running from a checkout without an install
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from spacebot_ros.core.joint_control import JointController, PSOSettings, Scheme

N_JOINTS = 4


def signals(steps: int, n: int, dt: float) -> list[tuple[np.ndarray, ...]]:
    """Precomputed smooth reference and a slightly perturbed state, so only the law is timed."""
    rng = np.random.default_rng(0)
    w = rng.uniform(0.5, 2.0, n)
    out = []
    for k in range(steps):
        t = k * dt
        q_d, qd_d, qdd_d = np.sin(w * t), w * np.cos(w * t), -(w**2) * np.sin(w * t)
        q = q_d + 1e-3 * np.sin(3 * t)
        qd = qd_d + 3e-3 * np.cos(3 * t)
        out.append((q, qd, q_d, qd_d, qdd_d))
    return out


def time_scheme(scheme: Scheme, sig: list, dt: float) -> dict:
    ctrl = JointController(scheme, N_JOINTS)
    M = np.array([3.0, 2.0, 1.0, 0.8])
    per_step = np.empty(len(sig))
    pso_times: list[float] = []
    if ctrl.pso is not None:  # time the iterations themselves, inside the steps
        inner = ctrl.pso.iterate

        def timed(*a, **k):  # noqa: ANN002, ANN003, ANN202
            t0 = time.perf_counter()
            r = inner(*a, **k)
            pso_times.append(time.perf_counter() - t0)
            return r

        ctrl.pso.iterate = timed  # type: ignore[method-assign]
    for k, (q, qd, q_d, qd_d, qdd_d) in enumerate(sig):
        t0 = time.perf_counter()
        ctrl.step(dt, q, qd, q_d, qd_d, qdd_d, M)
        per_step[k] = time.perf_counter() - t0
    q, qd, q_d, qd_d, qdd_d = sig[-1]
    reps = 2000
    t0 = time.perf_counter()
    for _ in range(reps):
        ctrl.evaluate(ctrl.beta, q, qd, q_d, qd_d, qdd_d, M)
    ev_us = (time.perf_counter() - t0) / reps * 1e6
    warm = per_step[len(per_step) // 10 :]
    res = {
        "median_us": float(np.median(warm) * 1e6),
        "p99_us": float(np.percentile(warm, 99) * 1e6),
        "mean_us": float(np.mean(warm) * 1e6),
        "max_us": float(np.max(warm) * 1e6),
        "evaluate_us": ev_us,
    }
    if pso_times:
        it = float(np.median(pso_times))
        res.update(
            pso_iter_ms=it * 1e3,
            pso_amortized_us=it / scheme.pso.period * 1e6,
            pso_iters=len(pso_times),
        )
    return res


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4000)
    args = ap.parse_args(argv)
    dt = 1e-3
    sig = signals(args.steps, N_JOINTS, dt)
    base = dict(K=250.0, torque_limit=500.0)
    cases = [
        ("pd", Scheme(kind="pd", **base)),
        ("rbf", Scheme(kind="rbf", **base)),
        ("elm", Scheme(kind="elm", **base)),
        ("robust_elm", Scheme(kind="robust_elm", **base)),
        ("pso_elm (default)", Scheme(kind="pso_elm", **base)),
        (
            "pso_elm (no pbest refresh)",
            Scheme(kind="pso_elm", pso=PSOSettings(refresh_pbest=False), **base),
        ),
        ("pso_elm (paper preset)", Scheme(kind="pso_elm", pso=PSOSettings(preset="paper"), **base)),
    ]
    results = {name: time_scheme(s, sig, dt) for name, s in cases}
    pd = results["pd"]["median_us"]
    p = PSOSettings()
    print(
        f"n = {N_JOINTS} joints, l = 60, {args.steps} steps; PSO: {p.n_particles} particles, "
        f"period {p.period} steps, window {p.window} samples"
    )
    print(
        f"{'scheme':28s} {'median':>8s} {'p99':>8s} {'mean':>8s} {'max':>9s} {'x PD':>6s} "
        f"{'evaluate':>9s} {'PSO iter':>9s} {'PSO/step':>9s}"
    )
    for name, r in results.items():
        extra = ""
        if "pso_iter_ms" in r:
            extra = f" {r['pso_iter_ms']:7.2f}ms {r['pso_amortized_us']:7.1f}us"
        print(
            f"{name:28s} {r['median_us']:6.1f}us {r['p99_us']:6.1f}us {r['mean_us']:6.1f}us "
            f"{r['max_us']:7.0f}us {r['median_us'] / pd:6.2f} {r['evaluate_us']:7.1f}us{extra}"
        )


if __name__ == "__main__":
    main()
