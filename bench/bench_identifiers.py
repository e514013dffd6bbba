"""Micro benchmark: µs per update of each identifier (docs/method.md §3; a 1 kHz node calls these).

Run from /work/main:  PYTHONPATH=/work/main /tmp/probe/bin/python bench/bench_identifiers.py
Prints, for p in {4, 9} and n_out in {1, 4}, the best-of-``--repeats`` µs per update of RLS,
forgetting RLS and SW-RLS (window filled first, so every timed SW-RLS update does both
Eq. 18a and Eq. 18b), and the SW-RLS / RLS ratio measured in the same run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from spacebot_ros.identification.rls import Identifier, make_identifier

KINDS: dict[str, dict[str, float]] = {
    "rls": {},
    "forgetting": {"lam": 0.995},
    "sw_rls": {"window": 200},
}


def time_updates(ident: Identifier, psi: np.ndarray, phi: np.ndarray, repeats: int) -> float:
    """Best-of-``repeats`` mean µs per ``update`` over the pre-generated samples."""
    best = float("inf")
    n = psi.shape[0]
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(n):
            ident.update(psi[i], phi[i])
        best = min(best, (time.perf_counter() - t0) / n * 1e6)
    return best


def main(argv: list[str] | None = None) -> None:
    """Run the benchmark grid and print one line per (p, n_out)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=5000, help="updates per timing run")
    ap.add_argument("--repeats", type=int, default=5, help="timing runs (best is kept)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)

    print(f"{'p':>3} {'n_out':>5} " + " ".join(f"{k + ' µs':>14}" for k in KINDS) + "  sw/rls")
    for p in (4, 9):
        for n_out in (1, 4):
            theta = rng.standard_normal((p, n_out))
            psi = rng.standard_normal((args.n, p))
            phi = psi @ theta + 1e-3 * rng.standard_normal((args.n, n_out))
            us: dict[str, float] = {}
            for kind, params in KINDS.items():
                ident = make_identifier(kind, p, n_out, **params)
                for i in range(int(KINDS["sw_rls"]["window"]) + 1):  # fill the window
                    ident.update(psi[i], phi[i])
                us[kind] = time_updates(ident, psi, phi, args.repeats)
            cols = " ".join(f"{us[k]:14.1f}" for k in KINDS)
            print(f"{p:3d} {n_out:5d} {cols}  {us['sw_rls'] / us['rls']:6.2f}")


if __name__ == "__main__":
    main()
