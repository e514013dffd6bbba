"""What the planar and the 3-D payload readings share: a momentum regression with an online
identifier behind it (``payload.py``: 3 rows, 7 unknowns; ``spatial_payload.py``: 6 rows, 16).

Both identify the payload's inertial parameters pi together with the system's constant momenta
from ``[momenta of the nominal robot] = [-Y(q, v) | 1] [pi; momenta]`` (the paper's Eq. 17 form,
its momenta constant by Eq. 10), one block of rows per control step. The prior is "no payload,
the first sample's nominal momenta", so the identifier is built on the first ``absorb``; a
capture restarts it. Everything about the identifier - its kind, its form (the normal
equations of ``normal.py`` or Eq. 18's recursion), building, restarting, reading it and its
explicit state - is here once; each reading adds its regression and the names of its
unknowns.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from spacebot_ros.identification import normal_kernels
from spacebot_ros.identification.normal import NormalEquations
from spacebot_ros.identification.rls import Identifier, identifier_for_rows

FORMS = ("normal", "recursive")
"""How the identifier is computed: its normal equations (``normal``) or Eq. 18's recursion."""


class MomentumReading:
    """pi and the momenta online from one block of ``ROWS`` momentum rows a step."""

    N_PI: ClassVar[int]  # payload parameters (the first N_PI unknowns)
    ROWS: ClassVar[int]  # momentum rows a step (the remaining unknowns, one per row)

    def __init__(self, kind: str, *, window: int = 1000, lam: float = 0.999,
                 delta: float = 1.2, pn_max: float | None = None, form: str = "normal") -> None:
        if form not in FORMS:
            raise ValueError(f"unknown identifier form {form!r}; allowed: {FORMS}")
        self.kind = kind
        # forgetting with a PN clamp has no batch form: it stays recursive
        self.form = "recursive" if kind == "forgetting" and pn_max is not None else form
        self._opts = {"window": int(window), "lam": float(lam), "delta": float(delta),
                      "pn_max": pn_max}
        self.ident: Identifier | NormalEquations | None = None
        self.eps1 = np.zeros(self.ROWS)
        self.eps2 = np.zeros(self.ROWS)
        self.n_steps = 0
        if self.form == "normal":
            # load the compiled steps now: the identifier itself is built at the first absorb,
            # inside a loop's first step, where loading them cost ~0.1 s (a stalled first step)
            normal_kernels.warm_up()

    @property
    def n_params(self) -> int:
        return self.N_PI + self.ROWS

    def _build(self, theta0: np.ndarray) -> Identifier | NormalEquations:
        if self.form == "normal":
            o = self._opts
            return NormalEquations(self.kind, self.n_params, self.ROWS, window=o["window"],
                                   lam=o["lam"], delta=o["delta"], theta0=theta0)
        return identifier_for_rows(self.kind, self.n_params, self.ROWS, theta0=theta0,
                                   **self._opts)

    def absorb(self, psi: np.ndarray, phi: np.ndarray) -> None:
        """Absorb one step's rows psi (ROWS x n_params), phi (ROWS,). Lets a planner with two
        identifiers on the same data build the rows once; the rows are read, never kept or
        changed."""
        if self.ident is None:
            self.ident = self._build(np.r_[np.zeros(self.N_PI), np.asarray(phi, float)])
        self.ident.update_rows(psi, phi, self.eps1, self.eps2)
        self.n_steps += 1

    def restart(self) -> None:
        """Forget everything (a capture changed all the unknowns): the next ``absorb`` builds a
        fresh identifier on its own sample's prior."""
        self.ident = None

    @property
    def estimate(self) -> np.ndarray:
        """(pi, momenta), a copy; zeros before the first update."""
        return np.zeros(self.n_params) if self.ident is None else self.ident.estimate[:, 0]

    @property
    def pi(self) -> np.ndarray:
        """The payload part of the estimate (a copy)."""
        return np.zeros(self.N_PI) if self.ident is None else self.ident.head(self.N_PI)

    @property
    def trace_pn(self) -> float:
        return 0.0 if self.ident is None else self.ident.trace_pn

    def information_matrix(self) -> np.ndarray:
        """PN^-1: the (regularized) information matrix of the data the identifier holds."""
        if self.ident is None:
            return np.eye(self.n_params) / self._opts["delta"]
        if isinstance(self.ident, NormalEquations):
            return self.ident.information
        return np.linalg.inv(self.ident.pn)

    def state(self) -> dict[str, Any]:
        """Complete state (copies)."""
        return {
            "ident": None if self.ident is None else self.ident.state(),
            "theta0": None if self.ident is None else self.ident.theta0,
            "eps1": self.eps1.copy(),
            "eps2": self.eps2.copy(),
            "n_steps": self.n_steps,
        }

    def load_state(self, state: dict[str, Any]) -> None:
        """Restore a state produced by ``state`` of a reading built with the same options."""
        if state["ident"] is None:
            self.ident = None
        else:
            self.ident = self._build(np.asarray(state["theta0"])[:, 0])
            self.ident.load_state(state["ident"])
        self.eps1[...] = state["eps1"]
        self.eps2[...] = state["eps2"]
        self.n_steps = int(state["n_steps"])
