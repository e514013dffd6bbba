"""Particle swarm optimization (Eqs. 27-28), vectorized over a batch of independent swarms.

One :class:`PSO` holds ``n_swarms`` swarms of ``n_particles`` particles in ``dim``
dimensions (PSO-ELM runs one swarm per joint). Ask/tell interface: :meth:`ask` returns the
positions to score, :meth:`tell` takes their fitness (lower is better), updates the personal
and global bests and moves the swarm by Eq. (28):

    v <- clip(w v + c1 R1 (p - s) + c2 R2 (g - s), V_min, V_max)
    s <- clip(s + v, S_min, S_max)

with R1, R2 ~ U(0, 1) drawn per particle and coordinate. Positions and velocities are
clamped exactly as the paper states ("to avoid overrun"); nothing else is done at a wall.

Presets (:data:`PRESETS`):

* ``paper`` - Table 2: m = 20, w = 2, c1 = c2 = 0.2, S and V clamped to +-1. Faithful, and
  degenerate: with w = 2 the inertia term doubles |v| each iteration while the attraction
  terms add at most (c1 + c2)(S_max - S_min) = 0.8, so once |v| reaches V_max it stays
  there (w V_max - 0.8 > V_max) and every coordinate is pinned at a clamp, i.e. the swarm
  freezes at corners of the box (measured by :meth:`PSO.clamp_fraction`).
* ``default`` - Clerc-Kennedy constriction (w = 0.7298, c1 = c2 = 1.49618), m = 20,
  V_max = half the position range: the standard convergent setting.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PSOPreset:
    """Coefficients of Eq. (28); V_max = v_frac (S_max - S_min) / 2 unless V is given."""

    n_particles: int
    w: float
    c1: float
    c2: float
    v_frac: float


PRESETS: dict[str, PSOPreset] = {
    # Table 2: V_max = -V_min = 1 = S_max, i.e. v_frac = 1 for the +-1 box.
    "paper": PSOPreset(n_particles=20, w=2.0, c1=0.2, c2=0.2, v_frac=1.0),
    "default": PSOPreset(n_particles=20, w=0.7298, c1=1.49618, c2=1.49618, v_frac=0.5),
}


class PSO:
    """A batch of independent particle swarms minimizing a fitness (Eqs. 27-28).

    Shapes: positions and velocities (n_swarms, n_particles, dim); fitness
    (n_swarms, n_particles). ``init_positions`` (broadcastable to that shape, or with fewer
    particles, which fill the first slots) seeds particles, e.g. with the features in use;
    the rest are U(S_min, S_max). Initial velocities are U(V_min, V_max).
    """

    def __init__(
        self,
        dim: int,
        n_particles: int,
        w: float,
        c1: float,
        c2: float,
        s_min: float | np.ndarray,
        s_max: float | np.ndarray,
        v_min: float | np.ndarray,
        v_max: float | np.ndarray,
        rng: np.random.Generator | int,
        n_swarms: int = 1,
        init_positions: np.ndarray | None = None,
    ):
        if dim < 1 or n_particles < 1 or n_swarms < 1:
            raise ValueError("dim, n_particles and n_swarms must be >= 1")
        self.dim, self.m, self.n_swarms = int(dim), int(n_particles), int(n_swarms)
        self.w, self.c1, self.c2 = float(w), float(c1), float(c2)
        self.s_min = np.broadcast_to(np.asarray(s_min, float), (dim,)).copy()
        self.s_max = np.broadcast_to(np.asarray(s_max, float), (dim,)).copy()
        self.v_min = np.broadcast_to(np.asarray(v_min, float), (dim,)).copy()
        self.v_max = np.broadcast_to(np.asarray(v_max, float), (dim,)).copy()
        if np.any(self.s_min >= self.s_max) or np.any(self.v_min >= self.v_max):
            raise ValueError("need s_min < s_max and v_min < v_max")
        self.rng = np.random.default_rng(rng)
        shape = (self.n_swarms, self.m, self.dim)
        self.s = self.rng.uniform(self.s_min, self.s_max, size=shape)
        self.v = self.rng.uniform(self.v_min, self.v_max, size=shape)
        if init_positions is not None:
            p = np.asarray(init_positions, float)
            if p.ndim == 3 and p.shape[1] < self.m:
                self.s[:, : p.shape[1]] = np.clip(p, self.s_min, self.s_max)
            else:
                self.s[...] = np.clip(np.broadcast_to(p, shape), self.s_min, self.s_max)
        self.pbest = self.s.copy()
        self.pbest_f = np.full((self.n_swarms, self.m), np.inf)
        self.gbest = self.s[:, 0].copy()
        self.gbest_f = np.full(self.n_swarms, np.inf)
        self.iteration = 0

    @classmethod
    def preset(
        cls,
        name: str,
        dim: int,
        rng: np.random.Generator | int,
        n_swarms: int = 1,
        s_min: float = -1.0,
        s_max: float = 1.0,
        n_particles: int | None = None,
        v_max: float | None = None,
        init_positions: np.ndarray | None = None,
    ) -> PSO:
        """A swarm batch from :data:`PRESETS` (``paper`` | ``default``) over [s_min, s_max]."""
        if name not in PRESETS:
            raise ValueError(f"PSO preset must be one of {sorted(PRESETS)}, got {name!r}")
        p = PRESETS[name]
        vm = p.v_frac * 0.5 * (s_max - s_min) if v_max is None else float(v_max)
        return cls(
            dim,
            p.n_particles if n_particles is None else n_particles,
            p.w,
            p.c1,
            p.c2,
            s_min,
            s_max,
            -vm,
            vm,
            rng,
            n_swarms,
            init_positions,
        )

    def ask(self) -> np.ndarray:
        """Positions to be scored, (n_swarms, n_particles, dim). Do not modify."""
        return self.s

    def tell(self, fitness: np.ndarray, pbest_fitness: np.ndarray | None = None) -> None:
        """Record the fitness of :meth:`ask`'s positions, update bests, apply Eq. (28).

        ``pbest_fitness`` (same shape) re-scores the stored personal bests, for a fitness
        that changes over time (PSO-ELM's sliding window); without it old scores are kept.
        """
        f = np.asarray(fitness, float).reshape(self.n_swarms, self.m)
        if pbest_fitness is not None:
            self.pbest_f = np.asarray(pbest_fitness, float).reshape(self.n_swarms, self.m).copy()
        better = f < self.pbest_f
        self.pbest[better] = self.s[better]
        self.pbest_f[better] = f[better]
        idx = np.argmin(self.pbest_f, axis=1)
        ar = np.arange(self.n_swarms)
        self.gbest_f = self.pbest_f[ar, idx].copy()
        self.gbest = self.pbest[ar, idx].copy()
        # Eq. (28)
        r1 = self.rng.random(self.s.shape)
        r2 = self.rng.random(self.s.shape)
        v = (
            self.w * self.v
            + self.c1 * r1 * (self.pbest - self.s)
            + self.c2 * r2 * (self.gbest[:, None, :] - self.s)
        )
        np.clip(v, self.v_min, self.v_max, out=v)
        s = self.s + v
        np.clip(s, self.s_min, self.s_max, out=s)
        self.v, self.s = v, s
        self.iteration += 1

    def minimize(
        self, f: Callable[[np.ndarray], np.ndarray], iters: int
    ) -> tuple[np.ndarray, np.ndarray]:
        """Run ``iters`` ask/score/tell rounds of a batched fitness f: (S, m, dim) -> (S, m).

        Returns the global best positions (n_swarms, dim) and their fitness (n_swarms,).
        """
        for _ in range(int(iters)):
            self.tell(f(self.ask()))
        return self.gbest.copy(), self.gbest_f.copy()

    def clamp_fraction(self, rtol: float = 1e-12) -> tuple[float, float]:
        """Fractions of position and velocity coordinates sitting on their clamps."""

        def at(x: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
            tol = rtol * (hi - lo)
            return float(np.mean((x <= lo + tol) | (x >= hi - tol)))

        return at(self.s, self.s_min, self.s_max), at(self.v, self.v_min, self.v_max)
