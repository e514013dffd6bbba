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
``p <= 10``), so a 1 kHz node can afford it; see ``bench/bench_identifiers.py``. Several rows
per control step (the payload reading's 3, and SW-RLS's 3 removals) go in as one rank-k block
(``update_rows``, module ``block``): the same steps with fewer numpy calls. The interface and
the rank-one kernel live in ``base``.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from spacebot_ros.identification.base import (
    FloatArray,
    Identifier,
    _check_rows,
    _positive_int,
)
from spacebot_ros.identification.block import rank_k_update

__all__ = [
    "IDENTIFIER_KINDS",
    "ForgettingRLS",
    "Identifier",
    "RLS",
    "SlidingWindowRLS",
    "make_identifier",
]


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

    def update_rows(self, psi_rows: FloatArray, phi: FloatArray,
                    eps1: FloatArray, eps2: FloatArray) -> None:
        """As :meth:`Identifier.update_rows`, as one rank-r block (``block``; same result)."""
        if self._n_out != 1:
            super().update_rows(psi_rows, phi, eps1, eps2)
            return
        _check_rows(psi_rows, phi)
        r = psi_rows.shape[0]
        res = rank_k_update(self._pn, self._theta[:, 0], psi_rows, phi, (1.0,) * r)
        assert res is not None  # only a removal can trip the guard
        e, d = res
        eps1[:r] = e
        eps2[:r] = [ei * (1.0 / di) for ei, di in zip(e, d, strict=True)]
        self._eps1[0], self._eps2[0] = eps1[r - 1], eps2[r - 1]
        self._n += r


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

    def update_rows(self, psi_rows: FloatArray, phi: FloatArray,
                    eps1: FloatArray, eps2: FloatArray) -> None:
        """As :meth:`Identifier.update_rows`: the r adds, each followed by its removal once the
        window is full (add_1, remove_1, add_2, ...), as one rank-2r block (``block``). The
        sequential path serves the rest: the window filling mid-block, ``refresh_every``, the
        downdate guard (tested on the block's denominators before anything changes)."""
        r = psi_rows.shape[0]
        u, nw, h = self._window, self._n_window, self._head
        if self._n_out != 1 or self._refresh_every is not None or r > u or nw < u < nw + r:
            super().update_rows(psi_rows, phi, eps1, eps2)
            return
        _check_rows(psi_rows, phi)
        old: slice | np.ndarray = slice(h, h + r) if h + r <= u else np.arange(h, h + r) % u
        if nw < u:  # adds only
            rows, ph, signs = psi_rows, phi, (1.0,) * r
        else:
            rows, ph = np.empty((2 * r, self._p)), np.empty(2 * r)
            rows[0::2], rows[1::2] = psi_rows, self._buf_psi[old]
            ph[0::2], ph[1::2] = phi, self._buf_phi[old, 0]
            signs = (1.0, -1.0) * r
        res = rank_k_update(self._pn, self._theta[:, 0], rows, ph, signs, self._downdate_tol)
        if res is None:  # a removal trips the guard: the sequential path recomputes there
            super().update_rows(psi_rows, phi, eps1, eps2)
            return
        e = res[0]
        if nw < u:
            self._buf_psi[nw : nw + r], self._buf_phi[nw : nw + r, 0] = psi_rows, phi
            self._n_window += r
            self._removed = False
            eps1[:r], eps2[:r] = e, 0.0
        else:
            self._buf_psi[old], self._buf_phi[old, 0] = psi_rows, phi
            self._head = (h + r) % u
            self._removed = True
            eps1[:r], eps2[:r] = e[0::2], e[1::2]
        self._eps1[0], self._eps2[0] = eps1[r - 1], eps2[r - 1]
        self._n += r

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
