"""Random-feature maps for the per-joint adaptive term: ELM (Eqs. 22-26) and RBF (Scheme 1).

Each map holds the features of n joints at once, so that one numpy call evaluates every
joint's hidden layer (the 1 kHz loop cannot afford a Python loop over joints). Joint i sees
its own input (Eq. 22)

    x_i = [qdd_d_i, qd_d_i, q_d_i, e_i, ed_i]

and has its own input weights A_i (l, 5) and biases b_i (l,). Only the hidden layer lives
here; the output weights beta (n, l) are the controller's adaptive state.

Input scaling. With the paper's raw inputs, e and ed are ~1000x smaller than q_d, so
A_i x_i hardly depends on the tracking error and the features are blind to it. Each input is
therefore divided by a per-input scale before Eq. (23): x_s = x / scale, with
``DEFAULT_INPUT_SCALE`` = (qdd_d 2 rad/s^2, qd_d 1 rad/s, q_d pi rad, e 0.01 rad,
ed 0.05 rad/s), i.e. the sizes those signals have on the paper's scenario (joint angles within
+-pi, joint rates ~1 rad/s, tracking errors of tenths of a degree). ``input_scale("raw")``
gives scale = 1, the paper's setting. The scale is folded into A once (A x_s = (A/scale) x),
so it costs nothing per step.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.special import expit

N_INPUTS = 5
"""Inputs per joint (Eq. 22): qdd_d, qd_d, q_d, e, ed."""

INPUT_NAMES = ("qdd_d", "qd_d", "q_d", "e", "ed")

DEFAULT_INPUT_SCALE = (2.0, 1.0, float(np.pi), 0.01, 0.05)
"""Per-input divisor (rad/s^2, rad/s, rad, rad, rad/s): makes every scaled input O(1)."""


def input_scale(mode: str = "scaled", scale: Sequence[float] | None = None) -> np.ndarray:
    """Return the (5,) input divisor: ``"raw"`` = ones (the paper), ``"scaled"`` = the default.

    An explicit ``scale`` overrides the default of ``"scaled"``.
    """
    if mode == "raw":
        return np.ones(N_INPUTS)
    if mode != "scaled":
        raise ValueError(f"input scaling must be 'raw' or 'scaled', got {mode!r}")
    s = np.asarray(DEFAULT_INPUT_SCALE if scale is None else scale, dtype=float)
    if s.shape != (N_INPUTS,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError(f"input_scale must be 5 positive finite numbers, got {scale!r}")
    return s


class _RandomFeatures:
    """Shared storage of A (n, l, 5) and b (n, l), with the input scale folded into A.

    Hot path: the activation argument is z = W [x; 1] with one (n, l, 6) weight array W that
    folds in the input scale, the bias and (RBF) the centre and width, so the per-step cost is
    one batched matmul and the activation. :meth:`hidden` takes the augmented input.
    """

    kind = "base"

    def __init__(
        self, n_joints: int, n_hidden: int, A: np.ndarray, b: np.ndarray, scale: np.ndarray
    ):
        if n_joints < 1 or n_hidden < 1:
            raise ValueError("n_joints and n_hidden (l) must be >= 1")
        self.n = int(n_joints)
        self.l = int(n_hidden)
        self.scale = np.asarray(scale, dtype=float).copy()
        self._inv_scale = 1.0 / self.scale
        self.A = np.empty((self.n, self.l, N_INPUTS))
        self.b = np.empty((self.n, self.l))
        self._W = np.empty((self.n, self.l, N_INPUTS + 1))  # z = W [x; 1], the hot path
        self._ones = np.ones((self.n, 1))
        self.set_features(A, b)

    def set_features(self, A: np.ndarray, b: np.ndarray, joint: int | None = None) -> None:
        """Replace the input weights and biases (all joints, or one ``joint``), e.g. from PSO."""
        A = np.asarray(A, dtype=float)
        b = np.asarray(b, dtype=float)
        if joint is None:
            if A.shape != self.A.shape or b.shape != self.b.shape:
                raise ValueError(
                    f"expected A {self.A.shape}, b {self.b.shape}; got {A.shape}, {b.shape}"
                )
            self.A[...] = A
            self.b[...] = b
            self._W[...] = self._effective(A[None], b[None], slice(None))[0]
        else:
            if A.shape != self.A.shape[1:] or b.shape != self.b.shape[1:]:
                raise ValueError(
                    f"expected A {self.A.shape[1:]}, b {self.b.shape[1:]}; got {A.shape}, {b.shape}"
                )
            self.A[joint] = A
            self.b[joint] = b
            self._W[joint] = self._effective(A[None, None], b[None, None], joint)[0, 0]

    def _effective(
        self, A: np.ndarray, b: np.ndarray, joints: slice | int, dtype: type = np.float64
    ) -> np.ndarray:
        """W of z = W [x; 1] for A (..., l, 5), b (..., l) of ``joints`` -> (..., l, 6)."""
        W = np.empty((*b.shape, N_INPUTS + 1), dtype=dtype)
        W[..., :N_INPUTS] = A * self._inv_scale
        W[..., N_INPUTS] = b
        return W

    def params(self) -> np.ndarray:
        """Flattened (A_i, b_i) per joint, shape (n, l*5 + l): the PSO particle layout (Eq. 27)."""
        return np.concatenate([self.A.reshape(self.n, -1), self.b], axis=1)

    def unflatten(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Inverse of :meth:`params`, any leading shape: (..., l*6) -> A (..., l, 5), b (..., l)."""
        k = self.l * N_INPUTS
        return p[..., :k].reshape(*p.shape[:-1], self.l, N_INPUTS), p[..., k:]

    def pre_activation(self, x: np.ndarray) -> np.ndarray:
        """Eq. (23): f_i = A_i x_s,i + b_i for x (n, 5) -> (n, l)."""
        return np.matmul(self.A * self._inv_scale, x[:, :, None])[:, :, 0] + self.b

    def hidden(self, xa: np.ndarray) -> np.ndarray:
        """Hidden-layer output (n, l, 1) for augmented inputs xa = [x; 1] of shape (n, 6, 1)."""
        raise NotImplementedError

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Hidden-layer output h (n, l) for the inputs x (n, 5) of all joints (Eq. 24)."""
        xa = np.concatenate((np.asarray(x, float), self._ones), axis=1)
        return self.hidden(xa[:, :, None])[:, :, 0]

    def batch(
        self, X: np.ndarray, A: np.ndarray, b: np.ndarray, dtype: type = np.float32
    ) -> np.ndarray:
        """Transposed features of C candidate (A, b) per joint on W samples, in one call.

        X (n, W, 5) raw inputs; A (n, C, l, 5); b (n, C, l) -> H^T (n, C, l, W), the layout
        the normal equations of PSO-ELM want (one contiguous matmul, no transpose copy).
        Computed in float32 by default: scoring tolerates it and it halves the cost.
        """
        n, C = A.shape[:2]
        out = np.empty((n, C, self.l, X.shape[1]), dtype=dtype)
        self.batch_into(X, A, b, out)
        return out

    def batch_into(self, X: np.ndarray, A: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
        """:meth:`batch` written into ``out`` (n, C, l, W), which may be a strided view."""
        n, W = X.shape[:2]
        dtype = out.dtype
        Xa = np.empty((n, 1, N_INPUTS + 1, W), dtype=dtype)
        Xa[:, 0, :N_INPUTS] = X.transpose(0, 2, 1)
        Xa[:, 0, N_INPUTS] = 1.0
        np.matmul(self._effective_batch(A, b, dtype), Xa, out=out)
        self._activate_t(out)

    def _effective_batch(self, A: np.ndarray, b: np.ndarray, dtype: type) -> np.ndarray:
        return self._effective(A, b, slice(None), dtype)

    def _activate_t(self, Ft: np.ndarray) -> None:
        raise NotImplementedError


class ELMFeatures(_RandomFeatures):
    """ELM hidden layer, Eqs. (23)-(24) with the sigmoid of Scheme 2: h = 1/(1+exp(-(A x_s + b))).

    A and b are drawn from ``rng`` as U(a_range) and U(b_range); both default to U(-1, 1),
    the PSO search box of Table 2 (S clamped to +-1). Scheme 2 says its initial conditions
    follow Scheme 1, whose biases are U(0, 1); pass ``b_range=(0, 1)`` for that reading.
    """

    kind = "elm"

    def __init__(
        self,
        n_joints: int,
        n_hidden: int = 60,
        rng: np.random.Generator | int = 0,
        scale: np.ndarray | Sequence[float] | None = None,
        a_range: tuple[float, float] = (-1.0, 1.0),
        b_range: tuple[float, float] = (-1.0, 1.0),
    ):
        rng = np.random.default_rng(rng)
        A = rng.uniform(*a_range, size=(n_joints, n_hidden, N_INPUTS))
        b = rng.uniform(*b_range, size=(n_joints, n_hidden))
        super().__init__(
            n_joints, n_hidden, A, b, input_scale() if scale is None else np.asarray(scale)
        )

    def hidden(self, xa: np.ndarray) -> np.ndarray:
        return expit(np.matmul(self._W, xa))

    def _effective_batch(self, A: np.ndarray, b: np.ndarray, dtype: type) -> np.ndarray:
        W = self._effective(A, b, slice(None), dtype)
        W *= 0.5  # sigmoid(z) = (1 + tanh(z/2)) / 2: the halving folded into the weights
        return W

    def _activate_t(self, Ft: np.ndarray) -> None:
        # in place on z/2: tanh is ~3x cheaper than exp here.
        np.tanh(Ft, out=Ft)
        Ft *= 0.5
        Ft += 0.5


class RBFFeatures(_RandomFeatures):
    """RBF hidden layer of Scheme 1: h_j = exp(-(f_j(x) - c_j)^2 / (2 sigma_j)^2), as printed.

    Reading of f: Scheme 1 lists a centre, a width and a *bias* per hidden node, and Scheme 2
    ("all initial conditions in accordance with Scheme 1") differs only in the activation,
    so f is the same hidden-layer input as Eq. (23), f_j = A_j x_s + b_j (a scalar per node,
    A_j ~ U(-1, 1) as for the ELM), with bias b_j ~ U(0, 1), centre c_j ~ U(-1, 1) and width
    sigma_j ~ U(0, 1). The denominator is (2 sigma)^2 = 4 sigma^2 exactly as printed (not the
    usual 2 sigma^2). sigma is floored at ``sigma_min`` (default 0.05): narrower nodes are
    numerically dead spikes; ``sigma_min=0`` keeps the raw draw. On the hot path the centre and
    width are folded into the weights: z = (f - c) / (2 sigma) = W [x; 1], h = exp(-z^2).
    """

    kind = "rbf"

    def __init__(
        self,
        n_joints: int,
        n_hidden: int = 60,
        rng: np.random.Generator | int = 0,
        scale: np.ndarray | Sequence[float] | None = None,
        sigma_min: float = 0.05,
    ):
        rng = np.random.default_rng(rng)
        shape = (n_joints, n_hidden)
        A = rng.uniform(-1.0, 1.0, size=(*shape, N_INPUTS))
        b = rng.uniform(0.0, 1.0, size=shape)
        self.centre = rng.uniform(-1.0, 1.0, size=shape)
        sigma = np.maximum(rng.uniform(0.0, 1.0, size=shape), max(sigma_min, 1e-12))
        self.sigma = sigma
        self._inv_width = 1.0 / (2.0 * sigma)
        super().__init__(
            n_joints, n_hidden, A, b, input_scale() if scale is None else np.asarray(scale)
        )

    def _effective(
        self, A: np.ndarray, b: np.ndarray, joints: slice | int, dtype: type = np.float64
    ) -> np.ndarray:
        iw = self._inv_width[joints]
        W = np.empty((*b.shape, N_INPUTS + 1), dtype=dtype)
        W[..., :N_INPUTS] = A * self._inv_scale * iw[..., None]
        W[..., N_INPUTS] = (b - self.centre[joints]) * iw
        return W

    def _effective_batch(self, A: np.ndarray, b: np.ndarray, dtype: type) -> np.ndarray:
        # candidates (n, C, l): centre and width per joint broadcast over C
        iw = self._inv_width[:, None]
        W = np.empty((*b.shape, N_INPUTS + 1), dtype=dtype)
        W[..., :N_INPUTS] = A * self._inv_scale * iw[..., None]
        W[..., N_INPUTS] = (b - self.centre[:, None]) * iw
        return W

    def hidden(self, xa: np.ndarray) -> np.ndarray:
        z = np.matmul(self._W, xa)
        z *= z
        np.negative(z, out=z)
        return np.exp(z, out=z)

    def _activate_t(self, Ft: np.ndarray) -> None:
        Ft *= Ft
        np.negative(Ft, out=Ft)
        np.exp(Ft, out=Ft)


def make_features(
    kind: str,
    n_joints: int,
    n_hidden: int = 60,
    rng: np.random.Generator | int = 0,
    scale: np.ndarray | Sequence[float] | None = None,
) -> _RandomFeatures:
    """Build the feature map of a scheme: ``"elm"`` (sigmoid) or ``"rbf"`` (Gaussian)."""
    if kind == "elm":
        return ELMFeatures(n_joints, n_hidden, rng, scale)
    if kind == "rbf":
        return RBFFeatures(n_joints, n_hidden, rng, scale)
    raise ValueError(f"feature kind must be 'elm' or 'rbf', got {kind!r}")
