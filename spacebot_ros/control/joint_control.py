"""Decoupled per-joint robust adaptive control (Eqs. 7-8, 20-26, 29-31) and PSO-ELM (Scheme 4).

Plant seen by joint i (Eq. 7): thdd_i = D'_i + tau_i / M_ii. Law (Eq. 20), with the signs of
docs/method.md §4.1 (the printed Eqs. 26/30/31 assume the opposite error convention from Eq. 8):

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

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .law_kernels import (
    ROBUST_BOUNDARY,
    ROBUST_NONE,
    ROBUST_SIGN,
    elm_law,
    law_buffer_size,
    law_fields,
)
from .law_kernels import warm_up as warm_up_law
from .networks import N_INPUTS, input_scale, make_features
from .pso import PRESETS
from .pso_elm import PSOELM, PSOEvent, PSOSettings

KINDS = ("pd", "rbf", "elm", "robust_elm", "pso_elm")
ROBUST = ("boundary", "sign")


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
        if not 1 <= p.spread_steps <= p.period:
            raise ValueError(
                f"Scheme.pso.spread_steps must be in [1, pso.period = {p.period}], "
                f"got {p.spread_steps}"
            )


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
        # the ELM schemes' evaluate() in one compiled call (law_kernels); RBF and PD: numpy
        self._compiled = self.adaptive and self.features.kind == "elm"
        self._robust_mode = (ROBUST_NONE if not self.robust else
                             ROBUST_SIGN if self.sign_robust else ROBUST_BOUNDARY)
        if self._compiled:
            warm_up_law()  # before any loop's first step (once per process)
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
        the parts summed (:meth:`rate` forms M (u_PD + u_A + u_R), as it always has). The ELM
        schemes run it compiled (``law_kernels.elm_law``, the same lines)."""
        if self._compiled:
            f = np.asarray  # the kernel takes float arrays (a pass-through for them)
            n, nl = beta.shape
            buf, sat = np.empty(law_buffer_size(n, nl)), np.empty(n, np.bool_)
            elm_law(self.features._W, f(beta, float), f(q, float), f(qd, float), f(q_d, float),
                    f(qd_d, float), f(qdd_d, float), f(M_ii, float), self.Lambda, self.K,
                    self.gamma, self.leakage, self.inv_phi, self._neg_E, self.limit,
                    self.use_qdd_d, self._robust_mode, buf, sat)
            return LawEval(*law_fields(buf, n, nl), sat)
        e, ed, r, u_pd, X, h, hb, beta_dot, u_r = self._terms(beta, q, qd, q_d, qd_d, qdd_d)
        x = X[:N_INPUTS].T
        u_a = self._zeros if hb is None else np.negative(hb)
        if u_r is None:
            u_r = self._zeros
        # the three parts times M in one product, summed in the order (pd + a) + r: reducing
        # axis 0 adds the rows one after the other (fewer small-array calls, same numbers)
        parts = np.array((u_pd, u_a, u_r))
        parts *= M_ii
        tau_pd, tau_a, tau_r = parts
        tau_cmd = np.add.reduce(parts, axis=0)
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
        """beta_hat_dot = gamma h r - sigma beta (Eq. 26, sign per docs/method.md §4.1, with the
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
        """:meth:`step` without the StepInfo: the evaluation and the PSO outcome (this step's
        :meth:`background` share included, as a loop calls it after the torque is out)."""
        ev = self.evaluate(self.beta, q, qd, q_d, qd_d, qdd_d, M_ii)
        if self.adaptive:
            self.beta = self.beta + dt * ev.beta_dot
        self.observe(dt, ev, qd, M_ii, thdd)
        return ev, self.background()

    def observe(
        self,
        dt: float,
        ev: LawEval,
        qd: np.ndarray,
        M_ii: np.ndarray,
        thdd: np.ndarray | None = None,
    ) -> None:
        """Once per control step, after beta has been advanced: count saturation, feed PSO (a
        PSO iteration that falls due starts here; :meth:`background` scores it)."""
        self.steps += 1
        if ev.saturated.any():
            self.saturation_count += int(np.count_nonzero(ev.saturated))
            self.saturation_per_joint += ev.saturated
        if self.pso is not None:
            self.pso.observe(dt, ev, np.asarray(qd, float), np.asarray(M_ii, float), thdd)

    def background(self) -> PSOEvent | None:
        """Once per control step after :meth:`observe`, off the torque's path: this step's
        share of a PSO iteration in progress (``pso.spread_steps``); its event when it decides.
        """
        return None if self.pso is None else self.pso.background()
