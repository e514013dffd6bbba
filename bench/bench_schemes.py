"""Cost of the joint controllers S0-S4: per step, PSO amortized, and the in-process loop's speed.

Run from the repository root:  .venv/bin/python bench/bench_schemes.py [--duration 10]

Prints figures, asserts nothing about speed (replaces bench_controllers.py):

1. the law alone (``JointController``, n = 4, l = 60) on precomputed signals: median and p99
   of one zero-order-hold ``step``, one full ``evaluate`` and one lean ``rate`` (what the
   continuous coupling pays per RK4 stage), as a ratio to PD in the same run;
2. the Controller-interface step (``AdaptiveController.step``, M_ii from the nominal model
   included) with each scheme's 1 kHz preset;
3. PSO-ELM: one iteration (median, ms), amortized per step at the preset's period, worst step;
4. the in-process loop (``Simulator``, no bag) with each preset in both settings, on the hold
   planner (controller cost visible) and on the paper scenario (ARNS planner): real-time
   factor, and wall time per step relative to S0 in the same setting.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from spacebot_ros.compare.compare_schemes import (  # noqa: E402
    LABELS,
    SCHEMES,
    merge,
    paper_scenario,
    preset_file,
)
from spacebot_ros.control.adaptive import AdaptiveController  # noqa: E402
from spacebot_ros.control.joint_control import JointController, PSOSettings, Scheme  # noqa: E402
from spacebot_ros.params import load_params  # noqa: E402

N = 4
KINDS = {
    "s0_pd": "pd",
    "s1_rbf": "rbf",
    "s2_elm": "elm",
    "s3_robust_elm": "robust_elm",
    "s4_pso_elm": "pso_elm",
}


def signals(steps: int, dt: float) -> list[tuple[np.ndarray, ...]]:
    """A smooth reference and a slightly perturbed state, precomputed: only the law is timed."""
    w = np.random.default_rng(0).uniform(0.5, 2.0, N)
    out = []
    for k in range(steps):
        t = k * dt
        q_d, qd_d, qdd_d = np.sin(w * t), w * np.cos(w * t), -(w**2) * np.sin(w * t)
        out.append((q_d + 1e-3 * np.sin(3 * t), qd_d + 3e-3 * np.cos(3 * t), q_d, qd_d, qdd_d))
    return out


def _timed(fn, reps: int) -> float:  # noqa: ANN001
    fn()
    t0 = time.perf_counter()
    for _ in range(reps):
        fn()
    return (time.perf_counter() - t0) / reps * 1e6


def bench_law(steps: int, period: int) -> dict[str, dict[str, float]]:
    dt = 1e-3
    sig = signals(steps, dt)
    M = np.array([3.0, 2.0, 1.0, 0.8])
    out = {}
    for name, kind in KINDS.items():
        sc = Scheme(
            kind=kind,
            K=400.0,
            gamma=100.0,
            leakage=0.5,
            torque_limit=500.0,
            use_qdd_d=True,
            pso=PSOSettings(period=period),
        )
        c = JointController(sc, N)
        iters: list[float] = []
        if c.pso is not None:
            inner = c.pso.iterate

            def timed(*a, _inner=inner, _iters=iters, **k):  # noqa: ANN002, ANN003, ANN202
                t0 = time.perf_counter()
                r = _inner(*a, **k)
                _iters.append(time.perf_counter() - t0)
                return r

            c.pso.iterate = timed  # type: ignore[method-assign]
        per = np.empty(steps)
        for k, (q, qd, q_d, qd_d, qdd_d) in enumerate(sig):
            t0 = time.perf_counter()
            c.step(dt, q, qd, q_d, qd_d, qdd_d, M)
            per[k] = time.perf_counter() - t0
        q, qd, q_d, qd_d, qdd_d = sig[-1]
        warm = per[steps // 10 :] * 1e6
        res = {
            "median_us": float(np.median(warm)),
            "p99_us": float(np.percentile(warm, 99)),
            "mean_us": float(np.mean(warm)),
            "max_us": float(np.max(warm)),
            "evaluate_us": _timed(
                lambda c=c, s=(q, qd, q_d, qd_d, qdd_d): c.evaluate(c.beta, *s, M), 3000
            ),
            "rate_us": _timed(lambda c=c, s=(q, qd, q_d, qd_d, qdd_d): c.rate(c.beta, *s, M), 3000),
        }
        if iters:
            it = float(np.median(iters))
            res.update(
                pso_iter_ms=it * 1e3, pso_amortized_us=it / period * 1e6, pso_iters=len(iters)
            )
        out[name] = res
    return out


def bench_pso_variants(reps: int = 20) -> dict[str, float]:
    """One PSO-ELM iteration (ms) on a full window, per variant (the cost does not depend on
    the data): the presets' setting, without the personal-best refresh, the paper's preset."""
    out = {}
    for name, pso in (
        ("default, pbest refresh", PSOSettings()),
        ("default, no pbest refresh", PSOSettings(refresh_pbest=False)),
        ("paper preset (w = 2)", PSOSettings(preset="paper")),
    ):
        c = JointController(Scheme(kind="pso_elm", pso=pso), N)
        e = c.pso
        assert e is not None
        rng = np.random.default_rng(0)
        e.xbuf[:] = rng.normal(size=e.xbuf.shape) * 0.1
        e.dbuf[:] = rng.normal(size=e.dbuf.shape)
        e.count = e.W
        x, M = np.zeros((N, 5)), np.ones(N)
        times = []
        for _ in range(reps):
            t0 = time.perf_counter()
            e.iterate(x, M)
            times.append(time.perf_counter() - t0)
        out[name] = float(np.median(times)) * 1e3
    return out


def bench_interface(reps: int) -> dict[str, float]:
    from spacebot_ros.sim.simulator import Simulator

    out = {}
    for scheme in SCHEMES:
        p = load_params([ROOT / "config" / "default.yaml", preset_file(scheme, "1khz")])
        sim = Simulator(p)
        meas = sim.plant.measure()
        ref = sim.planner.step(meas)
        ctrl = sim.controller
        assert isinstance(ctrl, AdaptiveController)
        out[scheme] = _timed(lambda c=ctrl, m=meas, r=ref: c.step(m, r), reps)
    return out


def bench_loop(duration: float, scenario: str) -> dict[tuple[str, str], dict[str, float]]:
    from spacebot_ros.sim.simulator import Simulator

    if scenario == "hold":
        files, over = [ROOT / "config" / "default.yaml"], {}
    else:
        sc = paper_scenario()
        files, over = list(sc.files), sc.overrides
    out = {}
    for setting in ("1khz", "paper"):
        for scheme in SCHEMES:
            p = load_params(
                [*files, preset_file(scheme, setting)],
                merge(over, {"/**": {"run.duration": float(duration)}}),
            )
            res = Simulator(p).run(None)
            out[(setting, scheme)] = {
                "rtf": res.real_time_factor,
                "us_per_step": res.wall_time / res.steps * 1e6,
            }
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000, help="law steps per scheme (part 1)")
    ap.add_argument("--duration", type=float, default=10.0, help="simulated s per loop run")
    ap.add_argument("--skip-loop", action="store_true", help="parts 1-3 only")
    args = ap.parse_args(argv)

    period = 1000
    law = bench_law(args.steps, period)
    pd = law["s0_pd"]["median_us"]
    print(f"1. law alone, n = {N} joints, l = 60, {args.steps} zoh steps (PSO period {period})")
    print(
        f"   {'scheme':16s} {'median':>8s} {'p99':>8s} {'max':>9s} {'x PD':>6s} "
        f"{'evaluate':>9s} {'rate':>8s}"
    )
    for s, r in law.items():
        print(
            f"   {LABELS[s]:16s} {r['median_us']:6.1f}us {r['p99_us']:6.1f}us "
            f"{r['max_us']:7.0f}us {r['median_us'] / pd:6.2f} {r['evaluate_us']:7.1f}us "
            f"{r['rate_us']:6.1f}us"
        )
    r4 = law["s4_pso_elm"]
    print(
        f"3. PSO-ELM: one iteration {r4['pso_iter_ms']:.2f} ms (median of {r4['pso_iters']}), "
        f"amortized {r4['pso_amortized_us']:.1f} us/step at period {period} "
        f"({r4['pso_iter_ms'] * 1e3 / 200:.1f} us/step at period 200); worst step "
        f"{r4['max_us'] / 1e3:.1f} ms (the iteration runs inside one step)"
    )
    variants = bench_pso_variants()
    print(
        "   one iteration by variant: " + "; ".join(f"{k} {v:.2f} ms" for k, v in variants.items())
    )
    iface = bench_interface(3000)
    print("2. AdaptiveController.step (M_ii from the nominal model included), 1 kHz presets:")
    print("   " + "  ".join(f"{LABELS[s]} {v:.1f}us" for s, v in iface.items()))
    if args.skip_loop:
        return
    for scenario in ("hold", "paper"):
        loop = bench_loop(args.duration, scenario)
        what = (
            "hold planner (default.yaml)"
            if scenario == "hold"
            else "paper scenario (" + paper_scenario().describe() + ")"
        )
        print(f"4. in-process loop, {args.duration:g} s per run, no bag, {what}:")
        print(f"   {'setting':8s}" + "".join(f"{LABELS[s]:>16s}" for s in SCHEMES))
        for setting in ("1khz", "paper"):
            base = loop[(setting, "s0_pd")]["us_per_step"]
            cells = "".join(
                f"{loop[(setting, s)]['rtf']:7.1f}x "
                f"({loop[(setting, s)]['us_per_step'] / base:4.2f})"
                for s in SCHEMES
            )
            print(f"   {setting:8s}{cells}")
        print("   (real-time factor; in brackets wall time per step relative to S0)")


if __name__ == "__main__":
    main()
