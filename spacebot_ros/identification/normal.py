"""The payload reading's identifiers kept as their normal equations: the same estimates as the
recursions of ``rls`` (RLS, forgetting RLS, SW-RLS Eq. 18), at a fraction of the cost.

Why: the payload reading feeds 3 momentum rows a step to two identifiers (the planner's SW-RLS
and S5's RLS), and SW-RLS removes 3 more. As recursions (``block``: a rank-k update of PN per
step) they were the largest single cost of the proposed pipeline's step (~55 µs of ~270 µs on
an idle core). Every one of them estimates a regularized least-squares fit, which ``rls``'s
docstring states exactly:

    Theta = argmin  sum_i w_i |phi_i - psi_i^T Theta|^2 + w_0 |Theta - theta0|^2 / delta

(RLS: w = 1 over all rows; SW-RLS: w = 1 over the last u steps' rows, the prior never removed;
forgetting: w_i = lam^(k - i), the prior's weight lam^k too). Its normal equations are
R Theta = b with the information matrix R = w_0 I / delta + sum_i w_i psi_i psi_i^T and
b = w_0 theta0 / delta + sum_i w_i psi_i phi_i. A step adds its block's [G | g] = Psi^T [Psi | phi]
(one 7 x 8 product), SW-RLS subtracts the block that leaves the window (kept in a ring), and one
Cholesky solve gives Theta and PN = R^-1 together, and no downdate to guard (Eq. 18b's
denominators near zero, which the recursion must detect, do not arise). The step itself is one
compiled call (``normal_kernels``): as ~15 numpy and LAPACK calls on 7 x 8 arrays it cost
~20-30 µs, almost all call overhead.

Round-off: subtracting the blocks that leave the window lets R drift by ~1e-16 |G| a step; R
and b are re-summed exactly from the ring every ``u`` steps, so the drift never accumulates
over more than one window. RLS and SW-RLS equal the recursions to round-off (tests: 1e-9
relative, through an abrupt change); forgetting weighs whole steps by lam (the recursion, fed
row by row, weighs a step's rows by lam^(2/3), lam^(1/3), 1: a shade different).

The residuals: ``eps1`` is each row's a priori residual against the estimate before the step
(the recursion's is against the estimate after the block's earlier rows: the same for the
first row); ``eps2`` is the a posteriori residual of the newest rows (RLS, forgetting) or of
the rows that left the window, against the new estimate (SW-RLS).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

from spacebot_ros.identification import normal_kernels as kernels
from spacebot_ros.identification.base import FloatArray, _positive_int

NORMAL_KINDS = ("rls", "forgetting", "sw_rls")


class NormalEquations:
    """RLS / forgetting RLS / SW-RLS over blocks of ``rows`` rows a step, as normal equations.

    ``window`` (sw_rls) is in steps (blocks) and ``lam`` (forgetting) per step, as the payload
    reading's parameters are (``identifier_for_rows`` converts them to per-row values for the
    recursions). The interface is the part of ``Identifier`` the payload reading uses.
    """

    param_names: ClassVar[tuple[str, ...]] = ("window", "lam", "delta", "theta0")

    def __init__(self, kind: str, p: int, rows: int, *, window: int = 200, lam: float = 1.0,
                 delta: float = 1.2, theta0: Any = None) -> None:
        if kind not in NORMAL_KINDS:
            raise ValueError(f"unknown identifier kind {kind!r}; allowed: {NORMAL_KINDS}")
        self.kind = kind
        self._p, self._r = _positive_int(p, "p"), _positive_int(rows, "rows")
        self._window = _positive_int(window, "window")
        self._lam = float(lam)
        if kind == "forgetting" and not 0.0 < self._lam <= 1.0:
            raise ValueError(f"lam must be in (0, 1], got {lam!r}")
        self._delta = float(delta)
        if not (math.isfinite(self._delta) and self._delta > 0.0):
            raise ValueError(f"delta must be finite and > 0, got {delta!r}")
        t0 = np.zeros(self._p) if theta0 is None else np.array(theta0, float).reshape(self._p)
        self._theta0 = t0
        self._prior = np.zeros((self._p, self._p + 1))  # [I / delta | theta0 / delta]
        np.fill_diagonal(self._prior, 1.0 / self._delta)
        self._prior[:, self._p] = t0 / self._delta
        n_ring = self._window if kind == "sw_rls" else 0
        self._ring = np.zeros((n_ring, self._p, self._p + 1))  # each step's [G | g]
        self._ring_rows = np.zeros((n_ring, self._r, self._p + 1))  # its [Psi | phi]
        self._block = np.empty((self._p, self._p + 1))  # scratch [G | g] (growing kinds)
        # head, steps in the window, steps since the last re-sum, window full this step
        self._counters = np.zeros(4, np.int64)
        self._theta = np.empty(self._p)
        self._pn = np.empty((self._p, self._p))
        kernels.warm_up()  # before any loop's first step (once per process)
        self.reset()

    def reset(self) -> None:
        """Forget all data: Theta = theta0, R = I / delta."""
        self._info = self._prior.copy()
        self._theta[...] = self._theta0
        self._ring[...] = 0.0
        self._ring_rows[...] = 0.0
        self._counters[...] = 0
        self._n = 0
        self._eps1 = np.zeros(1)
        self._eps2 = np.zeros(1)
        self._pn[...] = np.eye(self._p) * self._delta

    # ------------------------------------------------------------------ the step
    def _solve(self) -> None:
        """Theta and PN = R^-1 from R [Theta | PN] = [b | I]: the kernels' Cholesky solve. R is
        the prior plus Gram blocks, positive definite; should round-off ever make the
        factorization fail, numpy's LU solve serves instead."""
        if not kernels.cholesky_solve(self._info, self._theta, self._pn):
            self._lu_solve()

    def _lu_solve(self) -> None:
        p = self._p
        rhs = np.concatenate((self._info[:, p:], np.eye(p)), axis=1)
        x = np.linalg.solve(self._info[:, :p], rhs)
        self._theta[...], self._pn[...] = x[:, 0], x[:, 1:]

    def update_rows(self, psi_rows: FloatArray, phi: FloatArray,
                    eps1: FloatArray, eps2: FloatArray) -> None:
        """Absorb one step's rows ``psi_rows`` (r, p), ``phi`` (r,); write each row's residuals
        into ``eps1`` / ``eps2`` (module docstring). Rows with NaN or inf are refused
        (ValueError) before anything changes."""
        r = psi_rows.shape[0]
        if r != self._r or psi_rows.shape[1] != self._p:
            raise ValueError(f"expected {self._r} rows of {self._p} a step, got {psi_rows.shape}")
        psi_rows = np.ascontiguousarray(psi_rows, float)
        phi = np.ascontiguousarray(phi, float)
        if self.kind == "sw_rls":
            code = kernels.window_step(self._info, self._prior, self._ring, self._ring_rows,
                                       self._counters, psi_rows, phi, self._theta, self._pn,
                                       eps1, eps2)
            if code == kernels.NOT_SPD:
                self._lu_solve()
                kernels.window_finish(self._ring_rows, self._counters, bool(self._counters[3]),
                                      psi_rows, phi, self._theta, eps2)
        else:
            lam = self._lam if self.kind == "forgetting" else 1.0
            code = kernels.growing_step(self._info, lam, psi_rows, phi, self._theta, self._pn,
                                        eps1, eps2, self._block)
            if code == kernels.NOT_SPD:
                self._lu_solve()
                eps2[:r] = phi - psi_rows @ self._theta
        if code == kernels.NOT_FINITE:
            raise ValueError("psi and phi must be finite")
        self._eps1[0], self._eps2[0] = eps1[r - 1], eps2[r - 1]
        self._n += r

    # ------------------------------------------------------------------ reading it
    @property
    def estimate(self) -> FloatArray:
        """Theta-hat (p, 1), a copy."""
        return self._theta.reshape(self._p, 1).copy()

    def head(self, k: int) -> FloatArray:
        """The first k entries of Theta-hat (a copy): a reading's payload part."""
        return self._theta[:k].copy()

    @property
    def information(self) -> FloatArray:
        """R, the (regularized) information matrix of the data held (a copy)."""
        return self._info[:, : self._p].copy()

    @property
    def pn(self) -> FloatArray:
        """PN = R^-1 (the recursions' PN), from the step's solve."""
        return self._pn.copy()

    @property
    def trace_pn(self) -> float:
        return float(self._pn.trace())

    @property
    def theta0(self) -> FloatArray:
        return self._theta0.reshape(self._p, 1).copy()

    @property
    def eps1(self) -> FloatArray:
        return self._eps1.copy()

    @property
    def eps2(self) -> FloatArray:
        return self._eps2.copy()

    @property
    def n_samples(self) -> int:
        """Rows absorbed since the last reset."""
        return self._n

    @property
    def n_window(self) -> int:
        """SW-RLS: steps the window holds, ``min(steps, window)``."""
        return int(self._counters[1])

    # ------------------------------------------------------------------ explicit state
    def state(self) -> dict[str, Any]:
        """Complete state (copies)."""
        return {"kind": self.kind, "form": "normal", "info": self._info.copy(),
                "theta": self._theta.copy(), "ring": self._ring.copy(),
                "ring_rows": self._ring_rows.copy(), "head": int(self._counters[0]),
                "n_window": int(self._counters[1]), "since_sum": int(self._counters[2]),
                "eps1": self._eps1.copy(), "eps2": self._eps2.copy(), "n_samples": self._n}

    def load_state(self, state: dict[str, Any]) -> None:
        """Restore a state of ``state`` from an identifier of the same kind and shape."""
        if state.get("kind") != self.kind or state.get("form") != "normal":
            raise ValueError(f"state of kind {state.get('kind')!r} ({state.get('form')!r}) "
                             f"given to a normal-equations {self.kind!r}")
        self._info[...] = state["info"]
        self._theta[...] = state["theta"]
        self._ring[...] = state["ring"]
        self._ring_rows[...] = state["ring_rows"]
        self._counters[:3] = int(state["head"]), int(state["n_window"]), int(state["since_sum"])
        self._eps1[...], self._eps2[...] = state["eps1"], state["eps2"]
        self._n = int(state["n_samples"])
        self._solve()
