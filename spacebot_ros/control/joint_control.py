"""Decoupled per-joint robust adaptive control (Eqs. 7-8, 20-26, 29-31) and PSO-ELM (Scheme 4).

Plant seen by joint i (Eq. 7): thdd_i = D'_i + tau_i / M_ii. Law (Eq. 20), with the signs of
spec section 5 (the printed Eqs. 26/30/31 assume the opposite error convention from Eq. 8):

    e = q - q_d,  ed = qd - qd_d,  r = ed + Lambda e                      (Eq. 8)
    tau_i = M_ii (tau_PD + tau_A + tau_R)                                 (Eq. 20)
    tau_PD = qdd_r - K r,       qdd_r = qdd_d - Lambda ed
    tau_A  = -h(x) beta_hat,    beta_hat_dot = +gamma h(x) r - sigma beta_hat  (Eqs. 25-26)
    tau_R  = -E_max sat(r / phi)   (boundary layer, default)  or  -E_max sign(r)   (Eq. 30)

Substituting into Eq. (7) gives rdot = -K r + (D' - h beta_hat) - E_max sat(r/phi). If
D' = h beta* + eps with |eps| <= E_max, then Q = M_ii (r^2/2 + |beta_hat - beta*|^2/(2 gamma))
(Eq. 32 with torque-unit weights M_ii beta and gain M_ii gamma) has
Qdot = M_ii (-K r^2 + r eps - E_max r sat(r/phi)) <= -M_ii K r^2 whenever |r| >= phi
(Eq. 34), and Qdot <= M_ii phi max|eps| inside the layer. The leakage sigma (0 = the paper)
adds -(M_ii sigma / gamma) (beta_hat - beta*).beta_hat: bounded instead of asymptotic, and it is
what keeps the four laws from drifting against each other through the arm's coupling, which the
argument above (D'_i exogenous) ignores; docs/method.md §4 has the derivation and data.

Gains K, Lambda, gamma, E_max act on accelerations (the bracket of Eq. 20 is in rad/s^2);
the torques reported (tau_pd, tau_a, tau_r) are M_ii times them, in N m, and sum to the
unsaturated command.

Integration of the adaptive state beta (n, l), two ways:

* :meth:`JointController.step` - one 1 kHz zero-order-hold control step: evaluate the law with
  beta_k, apply beta_{k+1} = beta_k + dt beta_dot (explicit Euler), then :meth:`observe`.
* :meth:`JointController.evaluate` (or :meth:`torque` / :meth:`derivative`) - pure functions of
  an explicit beta, for a caller that integrates beta with the plant inside its RK4 stages
  (continuous coupling); it then assigns ``controller.beta`` and calls :meth:`observe` once
  per control step with the evaluation at the step's start.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .networks import N_INPUTS, input_scale, make_features
from .pso import PRESETS, PSO

KINDS = ("pd", "rbf", "elm", "robust_elm", "pso_elm")
ROBUST = ("boundary", "sign")


@dataclass(frozen=True)
class PSOSettings:
    """PSO-ELM settings (Scheme 4; Eqs. 21, 27-28).

    Every ``period`` control steps one PSO iteration scores every particle of every joint on
    the last ``window`` samples (x_i, Dhat_i), Dhat_i = thdd_i - tau_i / M_ii (Eq. 21), by
    ridge least squares; ``ridge`` is the per-sample ridge (lambda = ridge * window).
    ``dhat_filter_tau`` [s] is a first-order low-pass on Dhat (0 = off). New features are
    adopted only if their score is below (1 - margin) x the score of the features in use.
    ``refresh_pbest`` re-scores the personal bests on the current window each iteration (the
    window slides, so old scores go stale) at twice the cost. ``s_max`` is the search box
    |A|, |b| <= s_max (Table 2: S and V clamped to +-1); with V_max = v_frac of the preset
    times s_max. The window-LS fitness prefers sharper features (larger |A|), so the box is
    an active constraint: particles end up on its faces with either preset.
    """

    preset: str = "default"
    n_particles: int = 20
    period: int = 200
    window: int = 150
    ridge: float = 1e-3
    margin: float = 0.0
    refresh_pbest: bool = True
    dhat_filter_tau: float = 0.005
    w: float | None = None
    c1: float | None = None
    c2: float | None = None
    s_max: float = 1.0


@dataclass(frozen=True)
class Scheme:
    """Controller configuration; ``kind`` selects the paper's scheme (Section 6).

    pd: S0, PD only (tau_A = tau_R = 0). rbf: S1, PD + RBF adaptive. elm: S2, PD + ELM
    adaptive. robust_elm: S3, S2 + robust term. pso_elm: S4, S3 + PSO of the ELM features.
    K, Lambda, E_max may be scalars or one value per joint. ``torque_limit`` [N m] (a scalar
    or one per joint) clips the command (None = no limit); clipped joint-steps are counted.
    ``use_qdd_d=False`` replaces qdd_d by 0 in both qdd_r and the network input (spec
    section 4 pitfall: under Eq. 19 a raw qdd_d carries the measured acceleration).
    ``input_scaling``: "scaled" (x / input_scale) or "raw" (the paper). ``gamma`` is per the
    scaled features; with raw inputs the paper's 1.
    ``leakage`` sigma [1/s] adds the sigma-modification beta_hat_dot = gamma h r - sigma beta_hat
    (0 = the paper's Eq. 26): without it the per-joint laws, coupled through the arm, drift.
    """

    kind: str = "robust_elm"
    K: float | tuple[float, ...] = 250.0
    Lambda: float | tuple[float, ...] = 2.0
    gamma: float = 50.0
    leakage: float = 0.0
    E_max: float | tuple[float, ...] = 2.0
    phi: float = 0.05
    robust: str = "boundary"
    input_scaling: str = "scaled"
    input_scale: tuple[float, ...] | None = None
    l: int = 60  # noqa: E741 (the paper's name for the hidden-node count)
    seed: int = 0
    torque_limit: float | tuple[float, ...] | None = None
    use_qdd_d: bool = True
    pso: PSOSettings = field(default_factory=PSOSettings)

    def validate(self) -> None:
        """Raise ValueError naming the field and the allowed values."""

        def pos(name: str, v: object, strict: bool = True) -> None:
            a = np.asarray(v, float)
            ok = np.all(np.isfinite(a)) and (np.all(a > 0) if strict else np.all(a >= 0))
            if not ok:
                rel = "> 0" if strict else ">= 0"
                raise ValueError(f"Scheme.{name} must be finite and {rel}, got {v!r}")

        if self.kind not in KINDS:
            raise ValueError(f"Scheme.kind must be one of {KINDS}, got {self.kind!r}")
        if self.robust not in ROBUST:
            raise ValueError(f"Scheme.robust must be one of {ROBUST}, got {self.robust!r}")
        pos("K", self.K)
        pos("Lambda", self.Lambda)
        pos("gamma", self.gamma, strict=False)
        pos("leakage", self.leakage, strict=False)
        pos("E_max", self.E_max, strict=False)
        pos("phi", self.phi)
        if int(self.l) < 1:
            raise ValueError(f"Scheme.l must be >= 1, got {self.l!r}")
        if self.torque_limit is not None:
            pos("torque_limit", self.torque_limit)
        input_scale(self.input_scaling, self.input_scale)
        p = self.pso
        if p.preset not in PRESETS:
            raise ValueError(f"Scheme.pso.preset must be one of {sorted(PRESETS)}")
        if p.n_particles < 1 or p.period < 1:
            raise ValueError("Scheme.pso.n_particles and period must be >= 1")
        if self.kind == "pso_elm" and p.window <= self.l:
            # with W <= l every candidate fits the window exactly: the score cannot rank them
            raise ValueError(f"Scheme.pso.window must exceed l = {self.l}, got {p.window}")
        pos("pso.ridge", p.ridge)
        pos("pso.s_max", p.s_max)
        pos("pso.dhat_filter_tau", p.dhat_filter_tau, strict=False)
        if not 0.0 <= p.margin < 1.0:
            raise ValueError(f"Scheme.pso.margin must be in [0, 1), got {p.margin}")


class LawEval(NamedTuple):
    """One evaluation of the control law for all joints (torques in N m, per joint)."""

    tau: np.ndarray  # applied (clipped) torque
    tau_cmd: np.ndarray  # unclipped M (tau_PD + tau_A + tau_R)
    tau_pd: np.ndarray  # M tau_PD
    tau_a: np.ndarray  # M tau_A
    tau_r: np.ndarray  # M tau_R
    beta_dot: np.ndarray  # (n, l) adaptive law, Eq. (26)
    r: np.ndarray
    e: np.ndarray
    ed: np.ndarray
    x: np.ndarray  # (n, 5) network input, Eq. (22)
    h: np.ndarray  # (n, l) hidden-layer output
    saturated: np.ndarray  # bool (n,)


@dataclass
class PSOEvent:
    """Outcome of one PSO-ELM iteration (per joint)."""

    iteration: int
    score_in_use: np.ndarray  # regularized LS score of the features in use, on the window
    score_best: np.ndarray  # best candidate's score on the same window
    adopted: np.ndarray  # bool: new features adopted
    tau_a_jump: np.ndarray  # |M (h_new beta_new - h_old beta_old)| at the current sample, N m
    mismatch_rms: np.ndarray  # rms of M (h_new beta_new - h_old beta_old) over the window, N m


@dataclass
class StepInfo:
    """What one control step did: torques and their parts (N m), saturation, PSO outcome."""

    tau: np.ndarray
    tau_pd: np.ndarray
    tau_a: np.ndarray
    tau_r: np.ndarray
    r: np.ndarray
    e: np.ndarray
    saturated: np.ndarray
    saturation_count: int  # cumulative clipped joint-steps
    pso: PSOEvent | None = None


def _per_joint(v: float | tuple[float, ...], n: int, name: str) -> np.ndarray:
    a = np.asarray(v, float)
    if a.ndim == 0:
        return np.full(n, float(a))
    if a.shape != (n,):
        raise ValueError(f"Scheme.{name} must be a scalar or have {n} values, got {v!r}")
    return a.copy()


class JointController:
    """Per-joint robust adaptive controller for n joints, vectorized over joints (Eq. 20)."""

    def __init__(self, scheme: Scheme, n_joints: int):
        scheme.validate()
        self.scheme = scheme
        self.n = int(n_joints)
        n = self.n
        self.K = _per_joint(scheme.K, n, "K")
        self.Lambda = _per_joint(scheme.Lambda, n, "Lambda")
        self.E_max = _per_joint(scheme.E_max, n, "E_max")
        self.gamma = float(scheme.gamma)
        self.leakage = float(scheme.leakage)
        self.inv_phi = 1.0 / float(scheme.phi)
        self.limit = (
            np.full(n, np.inf)
            if scheme.torque_limit is None
            else _per_joint(scheme.torque_limit, n, "torque_limit")
        )
        self._neg_limit = -self.limit
        self._neg_E = -self.E_max
        self._ones = np.ones(n)
        self.use_qdd_d = bool(scheme.use_qdd_d)
        self.adaptive = scheme.kind != "pd"
        self.robust = scheme.kind in ("robust_elm", "pso_elm")
        self.sign_robust = scheme.robust == "sign"
        ss = np.random.SeedSequence(scheme.seed)
        feat_ss, pso_ss = ss.spawn(2)
        scale = input_scale(scheme.input_scaling, scheme.input_scale)
        self.features = (
            make_features(
                "rbf" if scheme.kind == "rbf" else "elm",
                n,
                scheme.l,
                np.random.default_rng(feat_ss),
                scale,
            )
            if self.adaptive
            else None
        )
        self.l = scheme.l if self.adaptive else 0
        self.beta = np.zeros((n, self.l))
        self.saturation_count = 0
        self.saturation_per_joint = np.zeros(n, dtype=np.int64)
        self.steps = 0
        self._zeros = np.zeros(n)
        self.pso: PSOELM | None = None
        if scheme.kind == "pso_elm":
            self.pso = PSOELM(self, np.random.default_rng(pso_ss))

    # ----------------------------------------------------------------- pure law
    def _common(self, q, qd, q_d, qd_d, qdd_d):  # noqa: ANN001, ANN202
        """e, ed, r, qdd_r - K r, and the augmented network input X = [x; 1] (6, n)."""
        e = np.subtract(q, q_d)
        ed = np.subtract(qd, qd_d)
        lam = self.Lambda
        r = lam * e
        r += ed
        qdd = np.asarray(qdd_d, float) if self.use_qdd_d else self._zeros
        u = lam * ed
        np.subtract(qdd, u, out=u)
        u -= self.K * r
        X = np.array((qdd, qd_d, q_d, e, ed, self._ones))
        return e, ed, r, u, X

    def _robust(self, r: np.ndarray) -> np.ndarray:
        """u_R = -E_max sat(r / phi) (boundary layer) or -E_max sign(r) (Eq. 30, signs of 8)."""
        if self.sign_robust:
            return self._neg_E * np.sign(r)
        z = r * self.inv_phi
        np.maximum(z, -1.0, out=z)
        np.minimum(z, 1.0, out=z)
        z *= self._neg_E
        return z

    def _terms(self, beta, q, qd, q_d, qd_d, qdd_d):  # noqa: ANN001, ANN202
        """The law's lines once for both paths: e, ed, r, u_PD = qdd_r - K r, X, h, h beta
        (Eq. 25), beta_dot (Eq. 26), u_R (Eq. 30); None for a term the scheme lacks."""
        e, ed, r, u_pd, X = self._common(q, qd, q_d, qd_d, qdd_d)
        if self.adaptive:
            hz = self.features.hidden(X.T[:, :, None])  # (n, l, 1)
            h = hz[:, :, 0]
            hb = np.matmul(beta[:, None, :], hz)[:, 0, 0]
            beta_dot = h * (self.gamma * r)[:, None]
            if self.leakage:
                beta_dot -= self.leakage * beta
        else:
            h = np.empty((self.n, 0))
            hb = None
            beta_dot = h
        u_r = self._robust(r) if self.robust else None
        return e, ed, r, u_pd, X, h, hb, beta_dot, u_r

    def evaluate(
        self,
        beta: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
        q_d: np.ndarray,
        qd_d: np.ndarray,
        qdd_d: np.ndarray,
        M_ii: np.ndarray,
    ) -> LawEval:
        """Torque, parts and beta_dot for the given beta (pure); tau = M u_PD + M u_A + M u_R,
        the parts summed (:meth:`rate` forms M (u_PD + u_A + u_R), as it always has)."""
        e, ed, r, u_pd, X, h, hb, beta_dot, u_r = self._terms(beta, q, qd, q_d, qd_d, qdd_d)
        x = X[:N_INPUTS].T
        u_a = self._zeros if hb is None else np.negative(hb)
        if u_r is None:
            u_r = self._zeros
        M = np.asarray(M_ii, float)
        tau_pd, tau_a, tau_r = M * u_pd, M * u_a, M * u_r
        tau_cmd = tau_pd + tau_a
        tau_cmd += tau_r
        tau = np.maximum(tau_cmd, self._neg_limit)
        np.minimum(tau, self.limit, out=tau)
        sat = tau != tau_cmd
        return LawEval(tau, tau_cmd, tau_pd, tau_a, tau_r, beta_dot, r, e, ed, x, h, sat)

    def rate(
        self,
        beta: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
        q_d: np.ndarray,
        qd_d: np.ndarray,
        qdd_d: np.ndarray,
        M_ii: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """(applied torque, beta_dot) only: what an integrator stage needs (pure, lean)."""
        _, _, _, u, _, _, hb, beta_dot, u_r = self._terms(beta, q, qd, q_d, qd_d, qdd_d)
        if hb is not None:
            u -= hb
        if u_r is not None:
            u += u_r
        u *= M_ii
        np.maximum(u, self._neg_limit, out=u)
        np.minimum(u, self.limit, out=u)
        return u, beta_dot

    def torque(
        self,
        beta: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
        q_d: np.ndarray,
        qd_d: np.ndarray,
        qdd_d: np.ndarray,
        M_ii: np.ndarray,
    ) -> np.ndarray:
        """Applied torque (N m) for an explicit beta (pure)."""
        return self.evaluate(beta, q, qd, q_d, qd_d, qdd_d, M_ii).tau

    def derivative(
        self,
        beta: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
        q_d: np.ndarray,
        qd_d: np.ndarray,
        qdd_d: np.ndarray,
    ) -> np.ndarray:
        """beta_hat_dot = gamma h r - sigma beta (Eq. 26, sign per spec section 5, with the
        optional leakage sigma), pure; shape (n, l)."""
        ones = np.ones(self.n)
        return self.evaluate(beta, q, qd, q_d, qd_d, qdd_d, ones).beta_dot

    # ------------------------------------------------------------ stateful step
    def step(
        self,
        dt: float,
        q: np.ndarray,
        qd: np.ndarray,
        q_d: np.ndarray,
        qd_d: np.ndarray,
        qdd_d: np.ndarray,
        M_ii: np.ndarray,
        thdd: np.ndarray | None = None,
    ) -> StepInfo:
        """One zero-order-hold control step: torque from beta_k, then Euler beta_{k+1}.

        ``thdd`` is the joint acceleration measured over the previous control interval
        (caused by the previous command), used only by PSO-ELM; None = finite difference of
        qd.
        """
        ev, event = self.step_eval(dt, q, qd, q_d, qd_d, qdd_d, M_ii, thdd)
        return StepInfo(
            ev.tau,
            ev.tau_pd,
            ev.tau_a,
            ev.tau_r,
            ev.r,
            ev.e,
            ev.saturated,
            self.saturation_count,
            event,
        )

    def step_eval(
        self,
        dt: float,
        q: np.ndarray,
        qd: np.ndarray,
        q_d: np.ndarray,
        qd_d: np.ndarray,
        qdd_d: np.ndarray,
        M_ii: np.ndarray,
        thdd: np.ndarray | None = None,
    ) -> tuple[LawEval, PSOEvent | None]:
        """:meth:`step` without the StepInfo: the evaluation and the PSO outcome."""
        ev = self.evaluate(self.beta, q, qd, q_d, qd_d, qdd_d, M_ii)
        if self.adaptive:
            self.beta = self.beta + dt * ev.beta_dot
        return ev, self.observe(dt, ev, qd, M_ii, thdd)

    def observe(
        self,
        dt: float,
        ev: LawEval,
        qd: np.ndarray,
        M_ii: np.ndarray,
        thdd: np.ndarray | None = None,
    ) -> PSOEvent | None:
        """Once per control step, after beta has been advanced: count saturation, feed PSO."""
        self.steps += 1
        if ev.saturated.any():
            self.saturation_count += int(np.count_nonzero(ev.saturated))
            self.saturation_per_joint += ev.saturated
        if self.pso is None:
            return None
        return self.pso.observe(dt, ev, np.asarray(qd, float), np.asarray(M_ii, float), thdd)


class PSOELM:
    """Scheme 4: PSO over each joint's ELM features (A_i, b_i), scored on a sliding window.

    Samples: at control step k the controller stores (x_k, tau_k / M_ii); at step k+1 the
    acceleration over [k, k+1] (the caller's ``thdd``, or (qd_{k+1} - qd_k) / dt) gives
    Dhat_k = thdd - tau_k / M_ii (Eq. 21), low-passed by a first-order filter
    y += a (Dhat - y), a = dt / (dhat_filter_tau + dt). The last ``window`` pairs
    (x_k, y_k) per joint form the window.

    Score of a candidate (A, b) of joint i (a particle, Eq. 27): the regularized LS objective
    min_beta (|H beta - y|^2 + lam |beta|^2) / W with H = features(A, b) on the window and
    lam = ridge * W. All particles, the features in use and (optionally) the personal bests of
    all joints are scored by one batched float32 feature evaluation and one batched Cholesky of
    the augmented Gram matrix (:meth:`score`); the features in use and the best candidate are
    re-scored in float64 (:meth:`exact`) and the best is adopted only where it scores below the
    features in use ("if the tracking error is on the rise, the original particle values are
    maintained").

    Carry-over at adoption (so tau_A does not jump): beta_new is the ridge LS fit of
    h_new beta_new to the current output h_old beta_old over the window, then corrected
    along h_new(x_k) by the minimum-norm step that makes h_new(x_k) beta_new equal
    h_old(x_k) beta_old at the newest sample exactly. The jump at that sample is therefore
    zero to round-off; the rms mismatch over the window bounds what follows and is reported.
    """

    def __init__(self, ctrl: JointController, rng: np.random.Generator):
        s = ctrl.scheme.pso
        self.ctrl = ctrl
        self.cfg = s
        feats = ctrl.features
        assert feats is not None
        self.n, self.l = ctrl.n, ctrl.l
        self.W = int(s.window)
        self.dim = self.l * (N_INPUTS + 1)
        p = PRESETS[s.preset]
        sm = float(s.s_max)
        vm = p.v_frac * sm  # V_max = v_frac (S_max - S_min) / 2
        self.swarm = PSO(
            self.dim,
            s.n_particles,
            p.w if s.w is None else s.w,
            p.c1 if s.c1 is None else s.c1,
            p.c2 if s.c2 is None else s.c2,
            -sm,
            sm,
            -vm,
            vm,
            rng,
            n_swarms=self.n,
            init_positions=feats.params()[:, None, :],  # particle 0 = the features in use
        )
        self.xbuf = np.zeros((self.n, self.W, N_INPUTS))
        self.dbuf = np.zeros((self.n, self.W))
        self.count = 0  # samples pushed
        self._pending: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self._y: np.ndarray | None = None
        self.events: deque[PSOEvent] = deque(maxlen=10000)
        self.iterations = 0
        self.adoptions = np.zeros(self.n, dtype=np.int64)
        self._diag = np.arange(self.l)
        self._span = -1  # steps before an iteration that collect samples (set on first use)
        self._work: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def observe(
        self,
        dt: float,
        ev: LawEval,
        qd: np.ndarray,
        M_ii: np.ndarray,
        thdd: np.ndarray | None,
    ) -> PSOEvent | None:
        """Push the sample completed by this step; every ``period`` steps run one iteration.

        Only the last ``window`` samples before an iteration are ever scored, so samples are
        collected only over the ``window`` steps before it, plus ``10 dhat_filter_tau`` for
        the low-pass to forget its start (e^-10); with period <= that span, every step.
        """
        if self._span < 0:
            self._span = self.W + int(np.ceil(10.0 * self.cfg.dhat_filter_tau / dt))
        to_next = (-self.ctrl.steps) % self.cfg.period  # steps until the next iteration
        if to_next < self._span:
            if self._pending is not None:
                x_prev, u_prev, qd_prev = self._pending
                acc = (qd - qd_prev) / dt if thdd is None else np.asarray(thdd, float)
                dh = acc - u_prev
                tf = self.cfg.dhat_filter_tau
                if self._y is None or tf <= 0.0:
                    self._y = dh
                else:
                    self._y = self._y + (dt / (tf + dt)) * (dh - self._y)
                j = self.count % self.W
                self.xbuf[:, j] = x_prev
                self.dbuf[:, j] = self._y
                self.count += 1
        else:
            self._y = None
        if to_next <= self._span:
            self._pending = (ev.x, ev.tau / M_ii, qd.copy())
        else:
            self._pending = None
        if to_next == 0 and self.count >= self.W:
            return self.iterate(ev.x, M_ii)
        return None

    def score(self, A: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Regularized LS score (n, C) of candidates A (n, C, l, 5), b (n, C, l) on the window.

        One Gram matrix per candidate of the augmented rows [H^T; y^T] (l + 1, W): its leading
        block is H^T H, its last column H^T y and y.y. With the ridge on the leading block, the
        square of the last diagonal entry of its Cholesky factor is the Schur complement
        y.y - y^T H (H^T H + lam I)^-1 H^T y = W x score, so one batched Cholesky replaces the
        solve. Features and Gram products in float32, y.y and the factorization in float64:
        the score is then good to ~1e-3 relative when the fit is 1e4 x better than y.y, enough
        to rank the swarm; :meth:`exact` re-scores the two candidates a decision rests on.
        """
        n, C = A.shape[:2]
        nl, W = self.l, self.W
        Ha, G32, G = self._buffers(C)
        self.ctrl.features.batch_into(self.xbuf, A, b, Ha[:, :, :nl])
        y = self.dbuf
        Ha[:, :, nl] = y[:, None, :]
        np.matmul(Ha, np.swapaxes(Ha, -1, -2), out=G32)
        G[...] = G32
        G[..., self._diag, self._diag] += self.cfg.ridge * W
        G[..., nl, nl] = np.einsum("nw,nw->n", y, y)[:, None]
        try:
            return np.linalg.cholesky(G)[..., nl, nl] ** 2 / W
        except np.linalg.LinAlgError:  # a candidate fits to round-off: take the long way
            rhs = G[..., :nl, nl : nl + 1]
            beta = np.linalg.solve(G[..., :nl, :nl], rhs)
            return (G[..., nl, nl] - np.einsum("ncl,ncl->nc", rhs[..., 0], beta[..., 0])) / W

    def _buffers(self, C: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Work arrays of :meth:`score`, kept: fresh multi-MB arrays each iteration cost as
        much again in page faults as the arithmetic."""
        if self._work is None or self._work[0].shape[1] != C:
            n, k, W = self.n, self.l + 1, self.W
            self._work = (
                np.empty((n, C, k, W), dtype=np.float32),
                np.empty((n, C, k, k), dtype=np.float32),
                np.empty((n, C, k, k), dtype=np.float64),
            )
        return self._work

    def exact(self, A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Float64 score of a few candidates A (n, k, l, 5), b (n, k, l) per joint.

        Returns (score (n, k), H (n, k, W, l), H^T H + lam I (n, k, l, l)), the latter two for
        the carry-over of beta at adoption.
        """
        Ht = self.ctrl.features.batch(self.xbuf, A, b, dtype=np.float64)  # (n, k, l, W)
        G = np.matmul(Ht, np.swapaxes(Ht, -1, -2))
        G[..., self._diag, self._diag] += self.cfg.ridge * self.W
        y = self.dbuf
        rhs = np.matmul(Ht, y[:, None, :, None])
        beta = np.linalg.solve(G, rhs)
        yy = np.einsum("nw,nw->n", y, y)[:, None]
        obj = (yy - np.einsum("ncl,ncl->nc", rhs[..., 0], beta[..., 0])) / self.W
        return obj, np.swapaxes(Ht, -1, -2), G

    def iterate(self, x_now: np.ndarray, M_ii: np.ndarray) -> PSOEvent:
        """One PSO iteration for all joints: score, tell, maybe adopt (with beta carry-over).

        The swarm is told the float32 scores; the decision compares the float64 scores of the
        features in use and of the best candidate.
        """
        feats = self.ctrl.features
        sw = self.swarm
        m, n = sw.m, self.n
        parts = [sw.ask(), feats.params()[:, None, :]]
        if self.cfg.refresh_pbest:
            parts.append(sw.pbest)
        P = np.concatenate(parts, axis=1)  # (n, C, dim)
        A, b = feats.unflatten(P)
        obj = self.score(A, b)
        sw.tell(obj[:, :m], obj[:, m + 1 :] if self.cfg.refresh_pbest else None)
        cand = np.concatenate([obj[:, :m], obj[:, m + 1 :]], axis=1)
        cidx = np.argmin(cand, axis=1)
        cidx = np.where(cidx < m, cidx, cidx + 1)  # index into P / obj
        ar = np.arange(n)
        pick = np.stack([np.full(n, m), cidx], axis=1)  # (n, 2): in use, best candidate
        A2, b2 = A[ar[:, None], pick], b[ar[:, None], pick]
        obj2, H, G = self.exact(A2, b2)
        cur, best = obj2[:, 0], obj2[:, 1]
        adopt = best < (1.0 - self.cfg.margin) * cur
        jump = np.zeros(n)
        mism = np.zeros(n)
        if adopt.any():
            beta = self.ctrl.beta
            h_old_now = feats(x_now)
            for i in np.flatnonzero(adopt):
                Hn, Ho = H[i, 1], H[i, 0]  # (W, l)
                y_old = Ho @ beta[i]
                bn = np.linalg.solve(G[i, 1], Hn.T @ y_old)
                feats.set_features(A2[i, 1], b2[i, 1], joint=i)
                hn = feats(x_now)[i]
                target = h_old_now[i] @ beta[i]
                bn = bn + hn * ((target - hn @ bn) / (hn @ hn))
                jump[i] = abs(M_ii[i] * (hn @ bn - target))
                mism[i] = M_ii[i] * np.sqrt(np.mean((Hn @ bn - y_old) ** 2))
                beta[i] = bn
            self.adoptions += adopt
        self.iterations += 1
        ev = PSOEvent(self.iterations, cur.copy(), best.copy(), adopt, jump, mism)
        self.events.append(ev)
        return ev
