"""PSO (Eqs. 27-28): convergence of the default preset, clamps, determinism, paper preset facts."""

from __future__ import annotations

import numpy as np
import pytest

from spacebot_ros.control.pso import PRESETS, PSO


def sphere(x: np.ndarray) -> np.ndarray:
    return np.sum(x * x, axis=-1)


def rastrigin(x: np.ndarray) -> np.ndarray:
    return 10.0 * x.shape[-1] + np.sum(x * x - 10.0 * np.cos(2 * np.pi * x), axis=-1)


@pytest.mark.parametrize("dim", [2, 3, 4, 5])
def test_default_preset_reaches_sphere_minimum(dim: int) -> None:
    pso = PSO.preset("default", dim, rng=dim, n_swarms=4, s_min=-5.12, s_max=5.12)
    g, gf = pso.minimize(sphere, 300)
    assert np.all(gf < 1e-12)  # measured < 1e-18 in every swarm
    assert np.all(np.abs(g) < 1e-6)


@pytest.mark.parametrize("dim,min_basin", [(2, 0.9), (3, 0.9), (4, 0.5), (5, 0.25)])
def test_default_preset_reaches_rastrigin_global_minimum(dim: int, min_basin: float) -> None:
    """16 independent swarms (40 particles, 500 iterations): the best reaches f < 1e-8, and
    at least ``min_basin`` of them end in the global basin (measured 1, 1, 0.75, 0.44); the
    rest stop in a local minimum at f ~ 1, as a gbest PSO does on Rastrigin."""
    pso = PSO.preset("default", dim, rng=dim, n_swarms=16, s_min=-5.12, s_max=5.12, n_particles=40)
    g, gf = pso.minimize(rastrigin, 500)
    best = int(np.argmin(gf))
    assert gf[best] < 1e-8
    assert np.max(np.abs(g[best])) < 1e-4
    assert np.mean(gf < 1e-8) >= min_basin


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_positions_and_velocities_respect_clamps(preset: str) -> None:
    rng = np.random.default_rng(0)
    pso = PSO.preset(preset, 7, rng=1, n_swarms=3, s_min=-2.0, s_max=3.0, v_max=0.5)
    for _ in range(60):
        s = pso.ask()
        pso.tell(rastrigin(s) + rng.normal(size=s.shape[:2]))  # noisy fitness, many moves
        assert np.all(pso.s >= -2.0) and np.all(pso.s <= 3.0)
        assert np.all(pso.v >= -0.5) and np.all(pso.v <= 0.5)


def test_same_seed_gives_identical_results_and_another_seed_differs() -> None:
    runs = []
    for seed in (11, 11, 12):
        pso = PSO.preset("default", 4, rng=seed, n_swarms=2, s_min=-5.12, s_max=5.12)
        g, gf = pso.minimize(rastrigin, 50)
        runs.append((g, gf, pso.s.copy()))
    for a, b in zip(runs[0], runs[1], strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(runs[0][2], runs[2][2])


def test_paper_preset_pins_every_particle_to_the_clamps() -> None:
    """Table 2 (w = 2, c1 = c2 = 0.2, S, V in +-1): a measured fact, not a feature.

    |w v| grows until V_max; then w V_max - (c1 + c2) (S_max - S_min) = 1.2 > V_max keeps
    it there, so each coordinate is pinned at +-1 and the swarm stops searching.
    """
    dim = 360  # one joint's ELM (A: 60 x 5, b: 60)
    pso = PSO.preset("paper", dim, rng=0, n_swarms=4)
    assert pso.m == 20 and pso.w == 2.0 and pso.c1 == pso.c2 == 0.2
    fractions = []
    for _ in range(30):
        pso.tell(sphere(pso.ask()))
        fractions.append(pso.clamp_fraction())
    pos, vel = np.array(fractions).T
    assert pos[0] < 0.5  # not at the start (measured 0.36 after 1 iteration) ...
    assert pos[-1] == 1.0 and vel[-1] == 1.0  # ... but all of them after 30 (measured: 20)
    frozen = pso.gbest_f.copy()
    pso.minimize(sphere, 100)
    np.testing.assert_array_equal(pso.gbest_f, frozen)  # and it never improves again
    # the default preset on the same problem keeps searching and improving
    d = PSO.preset("default", dim, rng=0, n_swarms=4)
    d.minimize(sphere, 30)
    f30 = d.gbest_f.copy()
    d.minimize(sphere, 100)
    assert d.clamp_fraction()[0] < 0.05  # measured 0.009
    assert np.all(d.gbest_f < 0.85 * f30)  # measured 0.68-0.75 of f30
    assert np.all(d.gbest_f < frozen)


def test_pbest_refresh_follows_a_moving_fitness() -> None:
    """With re-scored personal bests the swarm tracks a minimum that moves (PSO-ELM's window)."""
    out = {}
    for refresh in (False, True):
        pso = PSO.preset("default", 3, rng=5, n_swarms=8, s_min=-5.0, s_max=5.0)
        for k in range(250):
            c = np.full(3, 1.0 if k >= 50 else -1.0)  # the optimum jumps at k = 50
            fit = lambda x, c=c: sphere(x - c)  # noqa: E731
            pso.tell(fit(pso.s), fit(pso.pbest) if refresh else None)
        out[refresh] = np.abs(pso.gbest - 1.0).max()
    assert out[True] < 1e-6  # measured 2e-8
    assert out[False] > 1.5  # stale scores keep gbest at the old optimum (measured 2.0)
