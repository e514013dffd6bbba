"""Online linear-regression identifiers for the reactionless planner (paper §3.1; method.md §3).

The planner identifies a coefficient matrix from the linear regression of Eq. (17),
``Psi Theta = Phi``, one sample per control tick. Convention used throughout this module:

* one sample is a regressor ``psi`` of shape ``(p,)`` and an observation ``phi`` of shape
  ``(n_out,)``;
* the model is ``phi = Theta.T @ psi`` (equivalently ``psi @ Theta``, Eq. 17 row-wise);
* the estimate ``Theta_hat`` has shape ``(p, n_out)``. Every output column shares one ``PN``
  matrix, because ``PN`` depends on the regressors only (multi-output RLS).

Three identifiers sit behind :class:`Identifier` so the ``theta`` and ``payload`` planners
can swap them by a parameter (:func:`make_identifier`):

* :class:`RLS` -- standard recursive least squares, ``PN(0) = delta * I``;
* :class:`ForgettingRLS` -- RLS with exponential forgetting factor ``lam``;
* :class:`SlidingWindowRLS` -- SW-RLS exactly as Eq. (18a)/(18b): add the newest sample,
  then remove the one ``u`` steps old, so the estimate is the regularized least-squares
  fit over the last ``u`` samples only (no "saturation" after an abrupt change).

What each estimate equals (in exact arithmetic; the tests check this to 1e-8), with
``R0 = (delta I)^-1``:

* RLS after ``k`` samples: ``argmin sum_{i<=k} |phi_i - Theta^T psi_i|^2
  + tr((Theta - theta0)^T R0 (Theta - theta0))``;
* ForgettingRLS: the same with weights ``lam^(k-i)`` on sample ``i`` and ``lam^k`` on the
  prior (the prior is forgotten too);
* SlidingWindowRLS: the same as RLS but the sum runs over the last ``min(k, u)`` samples;
  the prior is never removed.

Each update is O(p^2 + p n_out) with a handful of small numpy calls (tens of µs for
``p <= 10``), so a 1 kHz node can afford it; see ``bench/bench_identifiers.py``.
"""

from __future__ import annotations

import abc
import copy as _copy
import math
from typing import Any, ClassVar

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

__all__ = [
    "IDENTIFIER_KINDS",
    "ForgettingRLS",
    "Identifier",
    "RLS",
    "SlidingWindowRLS",
    "make_identifier",
]


def _positive_int(value: Any, name: str) -> int:
    """Validate a dimension-like integer parameter (ROS parameters may arrive as floats)."""
    if isinstance(value, bool) or int(value) != value or int(value) < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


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
        if not math.isfinite(float(psi_rows.sum()) + float(phi.sum())):
            raise ValueError("psi and phi must be finite")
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
        return float(np.trace(self._pn))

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


class RLS(Identifier):
    """Standard RLS, ``PN(0) = delta I`` (Eq. 18a alone, never removing a sample).

    ``eps2`` is the a-posteriori residual of the newest sample after the update,
    ``phi - Theta_hat(k+1)^T psi``, computed as ``eps1 / (1 + psi^T PN(k) psi)`` (identical
    in exact arithmetic, one call cheaper).
    """

    kind: ClassVar[str] = "rls"

    def _step(self, psi: FloatArray, phi: FloatArray) -> None:
        d = self._add_sample(psi, phi, 1.0)
        np.multiply(self._eps1, 1.0 / d, out=self._eps2)


class ForgettingRLS(Identifier):
    """RLS with exponential forgetting factor ``lam`` in (0, 1].

    Per sample: ``d = lam + psi^T PN psi``, ``Theta += PN psi eps1^T / d``,
    ``PN = (PN - PN psi psi^T PN / d) / lam``. The estimate equals the weighted batch
    solution with weight ``lam^(k-i)`` on sample ``i`` and ``lam^k`` on the prior.

    Pitfall (windup): in a direction the regressors never excite, PN grows by ``1/lam``
    per step (0.995^-40000 ~ 1e87 after 40 s at 1 kHz). ``pn_max`` (default ``None``,
    off) clamps the eigenvalues of PN at ``pn_max`` (an eigendecomposition, done only when
    ``trace(PN) > pn_max``). Only the unexcited directions are touched, so forgetting keeps
    working in the excited ones (rescaling the whole PN instead would cancel the 1/lam and
    stop forgetting everywhere). When the clamp acts, the batch equivalence above no longer
    holds.

    ``eps2`` is the a-posteriori residual of the newest sample after the update,
    ``phi - Theta_hat(k+1)^T psi = eps1 * lam / d``.
    """

    kind: ClassVar[str] = "forgetting"
    param_names: ClassVar[tuple[str, ...]] = ("lam", "delta", "theta0", "pn_max")

    def __init__(
        self,
        p: int,
        n_out: int,
        lam: float = 0.995,
        delta: float = 1.2,
        theta0: ArrayLike | None = None,
        pn_max: float | None = None,
    ) -> None:
        lam = float(lam)
        if not (0.0 < lam <= 1.0):
            raise ValueError(f"lam must be in (0, 1], got {lam!r}")
        if pn_max is not None:
            pn_max = float(pn_max)
            if not (math.isfinite(pn_max) and pn_max > 0.0):
                raise ValueError(f"pn_max must be finite and > 0, got {pn_max!r}")
        self._lam = lam
        self._inv_lam = 1.0 / lam
        self._pn_max = pn_max
        self._n_clamps = 0
        super().__init__(p, n_out, delta=delta, theta0=theta0)

    @property
    def lam(self) -> float:
        """Forgetting factor."""
        return self._lam

    @property
    def n_clamps(self) -> int:
        """Updates in which the ``pn_max`` eigenvalue clamp acted."""
        return self._n_clamps

    def reset(self) -> None:
        """Forget all data (``PN = delta I``, ``Theta_hat = theta0``)."""
        super().reset()
        self._n_clamps = 0

    def state(self) -> dict[str, Any]:
        """Complete state (copies), including the clamp counter."""
        st = super().state()
        st["n_clamps"] = self._n_clamps
        return st

    def load_state(self, state: dict[str, Any]) -> None:
        """Restore a state produced by :meth:`state`."""
        super().load_state(state)
        self._n_clamps = int(state["n_clamps"])

    def _step(self, psi: FloatArray, phi: FloatArray) -> None:
        d = self._add_sample(psi, phi, self._lam)
        if self._lam != 1.0:
            self._pn *= self._inv_lam
        np.multiply(self._eps1, self._lam / d, out=self._eps2)
        if self._pn_max is not None and float(np.trace(self._pn)) > self._pn_max:
            w, v = np.linalg.eigh(self._pn)
            if w[-1] > self._pn_max:
                np.minimum(w, self._pn_max, out=w)
                clamped = (v * w) @ v.T
                self._pn[...] = 0.5 * (clamped + clamped.T)  # keep PN exactly symmetric
                self._n_clamps += 1


class SlidingWindowRLS(Identifier):
    """Sliding-window RLS, exactly Eq. (18a)/(18b) with window length ``u`` (``window``).

    Each update first adds the newest sample (Eq. 18a, giving ``Theta_1``, ``PN_1``), then,
    once ``u`` samples are already held, removes the sample ``u`` steps old (Eq. 18b): with
    ``psi_o, phi_o`` that sample, ``eps2 = phi_o - Theta_1^T psi_o``,
    ``Delta = PN_1 psi_o / (-1 + psi_o^T PN_1 psi_o)`` (a downdate: the denominator is
    negative), ``PN = PN_1 - Delta psi_o^T PN_1``, ``Theta = Theta_1 + Delta eps2^T``.
    The last ``u`` samples live in a ring buffer. Before ``u`` samples have arrived nothing
    is removed, so the estimate is then plain RLS over all samples.

    ``eps2`` is **Eq. (18b)'s residual of the removed sample** against ``Theta_1`` (zeros
    while nothing has been removed; ``removed`` tells which). The a-posteriori residual of
    the newest sample is ``eps_post``.

    Numerical health (checked over 1e5 updates by the tests):

    * PN is updated in the symmetric form ``PN -/+ a a^T / |d|`` so it stays bit-exactly
      symmetric (this is the symmetrization; no extra pass needed);
    * in exact arithmetic ``g = 1 - psi_o^T PN_1 psi_o >= 1 / (1 + delta |psi_o|^2) > 0``,
      but ``g`` is small when the removed sample carries nearly all the information in some
      direction (a transient spike, a brief excitation), and the downdate then loses about
      ``eps / g^2`` relative accuracy in PN (measured: spikes 1000x the typical regressor
      left 2e-5 relative error in PN after 200 removals). When ``g < downdate_tol``
      (default 1e-3, i.e. the sample holds > 99.9 % of the information along its
      direction) the downdate is replaced by an exact recomputation of PN and Theta from
      the window by a Cholesky solve (the same value in exact arithmetic, O(u p^2), counted
      in ``n_recomputes``; it never fires for smooth, persistently exciting data);
    * ``refresh_every`` (default ``None``, off) optionally does that exact recomputation
      every so many updates, bounding the slow random-walk drift that add/remove pairs
      accumulate (at O(u p^2) cost, amortized).
    """

    kind: ClassVar[str] = "sw_rls"
    param_names: ClassVar[tuple[str, ...]] = (
        "window",
        "delta",
        "theta0",
        "downdate_tol",
        "refresh_every",
    )

    def __init__(
        self,
        p: int,
        n_out: int,
        window: int = 200,
        delta: float = 1.2,
        theta0: ArrayLike | None = None,
        downdate_tol: float = 1e-3,
        refresh_every: int | None = None,
    ) -> None:
        self._window = _positive_int(window, "window")
        self._downdate_tol = float(downdate_tol)
        if not (0.0 < self._downdate_tol < 1.0):
            raise ValueError(f"downdate_tol must be in (0, 1), got {downdate_tol!r}")
        self._refresh_every = (
            None if refresh_every is None else _positive_int(refresh_every, "refresh_every")
        )
        p_i = _positive_int(p, "p")
        n_i = _positive_int(n_out, "n_out")
        self._buf_psi = np.zeros((self._window, p_i))
        self._buf_phi = np.zeros((self._window, n_i))
        self._head = 0  # index of the oldest sample once the buffer is full
        self._n_window = 0
        self._removed = False
        self._n_recomputes = 0
        super().__init__(p_i, n_i, delta=delta, theta0=theta0)

    @property
    def window(self) -> int:
        """Window length ``u``."""
        return self._window

    @property
    def n_window(self) -> int:
        """Samples currently in the window, ``min(n_samples, u)``."""
        return self._n_window

    @property
    def removed(self) -> bool:
        """Whether the last update removed a sample (Eq. 18b ran), i.e. ``eps2`` is set."""
        return self._removed

    @property
    def n_recomputes(self) -> int:
        """Exact recomputations from the window done so far (guard or refresh)."""
        return self._n_recomputes

    @property
    def eps_post(self) -> FloatArray:
        """A-posteriori residual of the newest sample after add and remove."""
        if self._n_window == 0:
            return np.zeros(self._n_out)
        newest = (
            (self._head - 1) % self._window
            if self._n_window == self._window
            else (self._n_window - 1)
        )
        return self._buf_phi[newest] - self._buf_psi[newest] @ self._theta

    def reset(self) -> None:
        """Forget all data and empty the window."""
        super().reset()
        self._buf_psi[...] = 0.0
        self._buf_phi[...] = 0.0
        self._head = 0
        self._n_window = 0
        self._removed = False
        self._n_recomputes = 0

    def state(self) -> dict[str, Any]:
        """Complete state including the ring buffer (copies)."""
        st = super().state()
        st.update(
            buf_psi=self._buf_psi.copy(),
            buf_phi=self._buf_phi.copy(),
            head=self._head,
            n_window=self._n_window,
            removed=self._removed,
            n_recomputes=self._n_recomputes,
        )
        return st

    def load_state(self, state: dict[str, Any]) -> None:
        """Restore a state produced by :meth:`state` (same window length)."""
        super().load_state(state)
        self._buf_psi[...] = state["buf_psi"]
        self._buf_phi[...] = state["buf_phi"]
        self._head = int(state["head"])
        self._n_window = int(state["n_window"])
        self._removed = bool(state["removed"])
        self._n_recomputes = int(state["n_recomputes"])

    def _recompute_from_window(self) -> None:
        """Exact regularized LS over the window: what Eq. (18) tracks recursively."""
        psi_w = self._buf_psi[: self._n_window]
        phi_w = self._buf_phi[: self._n_window]
        inv_delta = 1.0 / self._delta
        info = psi_w.T @ psi_w
        info[np.diag_indices_from(info)] += inv_delta
        rhs = psi_w.T @ phi_w + inv_delta * self._theta0
        cho = scipy.linalg.cho_factor(info, lower=True, check_finite=False)
        self._theta[...] = scipy.linalg.cho_solve(cho, rhs, check_finite=False)
        pn = scipy.linalg.cho_solve(cho, np.eye(self._p), check_finite=False)
        self._pn[...] = 0.5 * (pn + pn.T)
        self._n_recomputes += 1

    def _step(self, psi: FloatArray, phi: FloatArray) -> None:
        self._add_sample(psi, phi, 1.0)  # Eq. (18a): Theta_1, PN_1
        u = self._window
        if self._n_window < u:  # window not full yet: nothing to remove
            self._buf_psi[self._n_window] = psi
            self._buf_phi[self._n_window] = phi
            self._n_window += 1
            self._removed = False
            self._eps2[...] = 0.0
        else:  # Eq. (18b): remove the sample u steps old, then store the newest in its slot
            slot = self._head
            psi_o = self._buf_psi[slot]
            pn = self._pn
            pn_psi = pn @ psi_o
            d = -1.0 + float(psi_o @ pn_psi)
            np.subtract(self._buf_phi[slot], psi_o @ self._theta, out=self._eps2)
            self._buf_psi[slot] = psi
            self._buf_phi[slot] = phi
            self._head = (slot + 1) % u
            self._removed = True
            if -d < self._downdate_tol:
                self._recompute_from_window()
                return
            inv_d = 1.0 / d
            self._theta += (pn_psi * inv_d)[:, None] * self._eps2
            outer = np.multiply(pn_psi[:, None], pn_psi, out=self._outer_pp)
            outer *= inv_d
            pn -= outer
        if self._refresh_every is not None and (self._n + 1) % self._refresh_every == 0:
            self._recompute_from_window()


IDENTIFIER_KINDS: dict[str, type[Identifier]] = {
    RLS.kind: RLS,
    ForgettingRLS.kind: ForgettingRLS,
    SlidingWindowRLS.kind: SlidingWindowRLS,
}


def make_identifier(kind: str, p: int, n_out: int, **params: Any) -> Identifier:
    """Build an identifier by name (``"rls"``, ``"forgetting"``, ``"sw_rls"``).

    Lets a node choose the identifier from a string parameter; unknown kinds or parameter
    names raise ``ValueError`` listing what is allowed.
    """
    cls = IDENTIFIER_KINDS.get(kind)
    if cls is None:
        allowed = ", ".join(repr(k) for k in IDENTIFIER_KINDS)
        raise ValueError(f"unknown identifier kind {kind!r}; allowed kinds: {allowed}")
    unknown = sorted(set(params) - set(cls.param_names))
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {unknown} for identifier {kind!r}; "
            f"allowed: {', '.join(cls.param_names)}"
        )
    return cls(p, n_out, **params)


def identifier_for_rows(
    kind: str,
    p: int,
    rows_per_step: int,
    *,
    window: int,
    lam: float,
    delta: float,
    pn_max: float | None,
    theta0: np.ndarray,
) -> Identifier:
    """An identifier whose window / forgetting are per control step of ``rows_per_step`` rows."""
    if kind == "sw_rls":
        return make_identifier(
            kind, p, 1, window=window * rows_per_step, delta=delta, theta0=theta0
        )
    if kind == "forgetting":
        return make_identifier(
            kind, p, 1, lam=lam ** (1.0 / rows_per_step), delta=delta, theta0=theta0, pn_max=pn_max
        )
    return make_identifier(kind, p, 1, delta=delta, theta0=theta0)
