"""The common interface of the online identifiers (``rls``) and their shared rank-one kernel.

Split from ``rls`` (which re-exports :class:`Identifier`) to keep each module short; the
conventions (one sample is ``psi`` (p,), ``phi`` (n_out,); ``phi = Theta.T @ psi``; the
estimate is (p, n_out) with one ``PN`` for all outputs) are those of ``rls``'s docstring.
"""

from __future__ import annotations

import abc
import copy as _copy
import math
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def _positive_int(value: Any, name: str) -> int:
    """Validate a dimension-like integer parameter (ROS parameters may arrive as floats)."""
    if isinstance(value, bool) or int(value) != value or int(value) < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def _check_rows(psi_rows: FloatArray, phi: FloatArray) -> None:
    """One scalar test for NaN/inf in all rows: refused before any row is absorbed.

    ``np.add.reduce`` is ``.sum()`` without its Python wrapper (~1 µs less per call).
    """
    if not math.isfinite(np.add.reduce(psi_rows, axis=None) + np.add.reduce(phi, axis=None)):
        raise ValueError("psi and phi must be finite")


class Identifier(abc.ABC):
    """Common interface of the online identifiers (Eqs. 17-18).

    Attributes exposed read-only: ``estimate`` (p, n_out), ``eps1`` -- the a-priori residual
    ``phi - Theta_hat(k)^T psi`` of the newest sample (Eq. 18a), ``eps2`` -- the second
    residual (meaning depends on the identifier, see its docstring), ``eps_post`` -- the
    a-posteriori residual of the newest sample after the complete update, ``trace_pn``,
    ``pn`` and ``n_samples`` (samples seen since the last reset).

    The state is explicit: :meth:`state` returns a dict of copies, :meth:`load_state` puts
    one back, :meth:`copy` clones the identifier, :meth:`reset` restores ``PN(0) = delta I``
    and ``theta0``.
    """

    kind: ClassVar[str] = ""
    param_names: ClassVar[tuple[str, ...]] = ("delta", "theta0")

    def __init__(
        self, p: int, n_out: int, delta: float = 1.2, theta0: ArrayLike | None = None
    ) -> None:
        self._p = _positive_int(p, "p")
        self._n_out = _positive_int(n_out, "n_out")
        delta = float(delta)
        if not (math.isfinite(delta) and delta > 0.0):
            raise ValueError(f"delta must be finite and > 0 (PN(0) = delta*I), got {delta!r}")
        self._delta = delta
        if theta0 is None:
            t0 = np.zeros((self._p, self._n_out))
        else:
            t0 = np.array(theta0, dtype=np.float64)
            if t0.size != self._p * self._n_out or (t0.ndim == 2 and t0.shape != self.shape):
                raise ValueError(f"theta0 must have shape {self.shape}, got {t0.shape}")
            t0 = t0.reshape(self.shape)
            if not np.all(np.isfinite(t0)):
                raise ValueError("theta0 must be finite")
        self._theta0 = t0
        self._theta = np.empty(self.shape)
        self._pn = np.empty((self._p, self._p))
        self._outer_pp = np.empty((self._p, self._p))  # scratch for the rank-one terms
        self._eps1 = np.zeros(self._n_out)
        self._eps2 = np.zeros(self._n_out)
        self._n = 0
        self.reset()

    # ------------------------------------------------------------------ interface
    @abc.abstractmethod
    def _step(self, psi: FloatArray, phi: FloatArray) -> None:
        """Advance the recursion by one validated sample."""

    def update(self, psi: ArrayLike, phi: ArrayLike) -> FloatArray:
        """Feed one sample ``(psi, phi)``; return a copy of the new estimate (p, n_out)."""
        psi_a = np.asarray(psi, dtype=np.float64)
        if psi_a.shape != (self._p,):
            if psi_a.size != self._p:
                raise ValueError(f"psi must have shape ({self._p},), got {psi_a.shape}")
            psi_a = psi_a.reshape(self._p)
        phi_a = np.asarray(phi, dtype=np.float64)
        if phi_a.shape != (self._n_out,):
            if phi_a.size != self._n_out:
                raise ValueError(f"phi must have shape ({self._n_out},), got {phi_a.shape}")
            phi_a = phi_a.reshape(self._n_out)
        # One scalar test catches NaN/inf anywhere: a single bad sample would otherwise
        # poison PN for good (SW-RLS would even keep it in its window).
        if not math.isfinite(float(psi_a.sum()) + float(phi_a.sum())):
            raise ValueError("psi and phi must be finite")
        self._step(psi_a, phi_a)
        self._n += 1
        return self._theta.copy()

    def update_rows(self, psi_rows: FloatArray, phi: FloatArray,
                    eps1: FloatArray, eps2: FloatArray) -> None:
        """Feed rows ``psi_rows[i]`` (r, p) with scalar observations ``phi[i]`` (r,) one after
        another, exactly as r calls of ``update`` would (single-output identifiers only), and
        store each row's eps1 / eps2 in ``eps1[i]`` / ``eps2[i]``. The caller passes float64
        arrays of the right shapes; one finiteness test covers all rows, so a bad row is refused
        before any is absorbed. No estimate copy is made (the payload reading's fast path).
        """
        _check_rows(psi_rows, phi)
        for i in range(psi_rows.shape[0]):
            self._step(psi_rows[i], phi[i : i + 1])
            self._n += 1
            eps1[i] = self._eps1[0]
            eps2[i] = self._eps2[0]

    def reset(self) -> None:
        """Forget all data: ``Theta_hat = theta0``, ``PN = delta * I`` (Eq. 18, k = 0)."""
        self._theta[...] = self._theta0
        self._pn[...] = 0.0
        np.fill_diagonal(self._pn, self._delta)
        self._eps1[...] = 0.0
        self._eps2[...] = 0.0
        self._n = 0

    def state(self) -> dict[str, Any]:
        """Return the complete mutable state as a dict of copies (for explicit state keeping)."""
        return {
            "kind": self.kind,
            "theta": self._theta.copy(),
            "pn": self._pn.copy(),
            "eps1": self._eps1.copy(),
            "eps2": self._eps2.copy(),
            "n_samples": self._n,
        }

    def load_state(self, state: dict[str, Any]) -> None:
        """Restore a state produced by :meth:`state` of an identifier of the same kind/shape."""
        if state.get("kind") != self.kind:
            raise ValueError(f"state of kind {state.get('kind')!r} given to {self.kind!r}")
        self._theta[...] = state["theta"]
        self._pn[...] = state["pn"]
        self._eps1[...] = state["eps1"]
        self._eps2[...] = state["eps2"]
        self._n = int(state["n_samples"])

    def copy(self) -> Identifier:
        """Independent clone (parameters and state)."""
        return _copy.deepcopy(self)

    # ------------------------------------------------------------------ read-only views
    @property
    def p(self) -> int:
        """Regressor length."""
        return self._p

    @property
    def n_out(self) -> int:
        """Number of outputs (columns of the estimate)."""
        return self._n_out

    @property
    def shape(self) -> tuple[int, int]:
        """Shape of the estimate, ``(p, n_out)``."""
        return (self._p, self._n_out)

    @property
    def delta(self) -> float:
        """Prior scale: ``PN(0) = delta * I``."""
        return self._delta

    @property
    def theta0(self) -> FloatArray:
        """Initial estimate (the prior mean the fit is regularized toward)."""
        return self._theta0.copy()

    @property
    def estimate(self) -> FloatArray:
        """Current estimate ``Theta_hat``, shape (p, n_out) (a copy)."""
        return self._theta.copy()

    def head(self, k: int) -> FloatArray:
        """The first k entries of Theta-hat's first column (a copy): a reading's payload part."""
        return self._theta[:k, 0].copy()

    @property
    def pn(self) -> FloatArray:
        """Current ``PN`` (inverse of the regularized information matrix), a copy."""
        return self._pn.copy()

    @property
    def eps1(self) -> FloatArray:
        """A-priori residual of the newest sample, ``phi - Theta_hat(k)^T psi`` (Eq. 18a)."""
        return self._eps1.copy()

    @property
    def eps2(self) -> FloatArray:
        """Second residual; see the concrete class for its meaning."""
        return self._eps2.copy()

    @property
    def eps_post(self) -> FloatArray:
        """A-posteriori residual of the newest sample after the complete update."""
        return self._eps2.copy()

    @property
    def trace_pn(self) -> float:
        """``trace(PN)``: a cheap scalar health/excitation monitor."""
        return float(self._pn.trace())  # np.trace's own work, without its Python wrapper

    @property
    def n_samples(self) -> int:
        """Samples fed since construction or the last :meth:`reset`."""
        return self._n

    def __repr__(self) -> str:
        return f"{type(self).__name__}(p={self._p}, n_out={self._n_out}, n={self._n})"

    # ------------------------------------------------------------------ shared kernel
    def _add_sample(self, psi: FloatArray, phi: FloatArray, lam: float) -> float:
        """Rank-one update with sample (psi, phi), Eq. (18a) (``lam = 1``) or forgetting.

        Writes eps1, updates Theta and PN in place and returns the denominator
        ``lam + psi^T PN psi``. ``PN`` is updated as ``PN - (PN psi)(PN psi)^T / d``, not as
        Eq. (18a)'s ``[I - Delta psi^T] PN``: equal in exact arithmetic, but the product
        ``a_i a_j`` is bit-exactly symmetric, so PN stays exactly symmetric with no
        separate symmetrization pass.
        """
        pn = self._pn
        pn_psi = pn @ psi
        d = lam + float(psi @ pn_psi)
        np.subtract(phi, psi @ self._theta, out=self._eps1)
        inv_d = 1.0 / d
        # np.outer(a, b) is a[:, None] * b[None, :]: the same products, without its wrapper.
        self._theta += (pn_psi * inv_d)[:, None] * self._eps1
        outer = np.multiply(pn_psi[:, None], pn_psi, out=self._outer_pp)
        outer *= inv_d
        pn -= outer
        return d
