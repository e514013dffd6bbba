"""Per-joint robust adaptive law (Eqs. 20-26, 30-34) and PSO-ELM (Scheme 4) on synthetic plants.

Synthetic 1-DOF plant per joint: thdd = D(q, qd) + tau / M with the smooth uncertainty
D = -3 sin(q) - 0.8 qd + 1.5, tracking q_d = 0.5 sin(0.8 t) + 0.3 sin(1.7 t) from
e(0) = 0.2 rad. The closed loop (plant + beta) is integrated by RK4 at 1 ms with the law
evaluated at every stage (continuous coupling). Three copies run as three "joints" of one
controller with identical features: the law as designed, the adaptive sign flipped
(beta_dot -> -beta_dot), and adaptation off (gamma effectively 0).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.special import expit

from spacebot_ros.control.joint_control import JointController, PSOSettings, Scheme
from spacebot_ros.control.networks import ELMFeatures, RBFFeatures, input_scale

M_PLANT = 2.0
K, GAMMA, E_MAX, PHI, LAM = 5.0, 20.0, 2.0, 0.02, 2.0
DT, T_END = 1e-3, 10.0


def reference(t: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q = 0.5 * np.sin(0.8 * t) + 0.3 * np.sin(1.7 * t)
    qd = 0.4 * np.cos(0.8 * t) + 0.51 * np.cos(1.7 * t)
    qdd = -0.32 * np.sin(0.8 * t) - 0.867 * np.sin(1.7 * t)
    o = np.ones(n)
    return q * o, qd * o, qdd * o


def uncertainty(q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    return -3.0 * np.sin(q) - 0.8 * qd + 1.5


@pytest.fixture(scope="module")
def closed_loop() -> dict:
    n = 3
    signs = np.array([1.0, -1.0, 0.0])  # as designed, flipped, no adaptation
    scheme = Scheme(
        kind="robust_elm", K=K, Lambda=LAM, gamma=GAMMA, E_max=E_MAX, phi=PHI, torque_limit=1e3
    )
    ctrl = JointController(scheme, n)
    A0, b0 = ctrl.features.A[0].copy(), ctrl.features.b[0].copy()
    for i in range(n):
        ctrl.features.set_features(A0, b0, joint=i)
    Mv = np.full(n, M_PLANT)

    def f(t, q, qd, beta):  # noqa: ANN001, ANN202
        q_d, qd_d, qdd_d = reference(t, n)
        ev = ctrl.evaluate(beta, q, qd, q_d, qd_d, qdd_d, Mv)
        thdd = uncertainty(q, qd) + ev.tau / M_PLANT
        return qd, thdd, signs[:, None] * ev.beta_dot, ev

    steps = int(round(T_END / DT))
    q = reference(0.0, n)[0] + 0.2
    qd = np.zeros(n)
    beta = np.zeros((n, scheme.l))
    log = {k: [] for k in ("t", "q", "qd", "beta", "beta_dot", "r", "e", "thdd", "x", "sat")}
    for k in range(steps):
        t = k * DT
        k1 = f(t, q, qd, beta)
        ev = k1[3]
        for key, val in (
            ("t", t),
            ("q", q),
            ("qd", qd),
            ("beta", beta),
            ("beta_dot", k1[2]),
            ("r", ev.r),
            ("e", ev.e),
            ("thdd", k1[1]),
            ("x", ev.x),
            ("sat", ev.saturated),
        ):
            log[key].append(np.copy(val))
        k2 = f(t + DT / 2, q + DT / 2 * k1[0], qd + DT / 2 * k1[1], beta + DT / 2 * k1[2])
        k3 = f(t + DT / 2, q + DT / 2 * k2[0], qd + DT / 2 * k2[1], beta + DT / 2 * k2[2])
        k4 = f(t + DT, q + DT * k3[0], qd + DT * k3[1], beta + DT * k3[2])
        q = q + DT / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + DT / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        beta = beta + DT / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
    out = {k: np.array(v) for k, v in log.items()}
    out["ctrl"] = ctrl
    return out


def lyapunov(log: dict, ctrl: JointController, j: int) -> dict:
    """Q = M (r^2/2 + |beta - beta*|^2 / (2 gamma)) and its exact Qdot along joint j's run.

    beta* = least-squares fit of D on h(x) over the trajectory actually flown (ridge 1e-8 per
    sample); eps = D - h beta* is the approximation error that the robust term must dominate.
    """
    f = ctrl.features
    H = expit((log["x"][:, j] / f.scale) @ f.A[j].T + f.b[j])
    Dv = uncertainty(log["q"][:, j], log["qd"][:, j])
    beta_star = np.linalg.solve(H.T @ H + 1e-8 * len(H) * np.eye(H.shape[1]), H.T @ Dv)
    eps = Dv - H @ beta_star
    r = log["r"][:, j]
    t = log["t"]
    _, qd_d, qdd_d = reference(t, 1)
    ed = log["qd"][:, j] - qd_d
    rdot = log["thdd"][:, j] - qdd_d + LAM * ed
    bt = log["beta"][:, j] - beta_star
    Q = M_PLANT * (0.5 * r**2 + np.einsum("kl,kl->k", bt, bt) / (2 * GAMMA))
    Qdot = M_PLANT * (r * rdot + np.einsum("kl,kl->k", bt, log["beta_dot"][:, j]) / GAMMA)
    return {"Q": Q, "Qdot": Qdot, "r": r, "eps_max": float(np.abs(eps).max())}


def test_lyapunov_function_nonincreasing_outside_boundary_layer(closed_loop: dict) -> None:
    """Eq. (34) with a boundary layer: Qdot <= -M K r^2 if |r| >= phi, <= M phi eps_max inside."""
    L = lyapunov(closed_loop, closed_loop["ctrl"], 0)
    # precondition of Eq. (34): the approximation error is dominated by the robust gain
    assert L["eps_max"] < 0.05 * E_MAX
    out = np.abs(L["r"]) >= PHI
    assert out.sum() > 100  # the transient spends >0.1 s outside the layer (measured 173)
    scale = 1e-9 * max(1.0, float(np.abs(L["Qdot"]).max()))
    assert np.max(L["Qdot"][out] + M_PLANT * K * L["r"][out] ** 2) <= scale
    assert np.max(L["Qdot"]) <= M_PLANT * PHI * L["eps_max"] + scale
    # the integrated trajectory agrees: per-step increase of Q never exceeds the robust bound
    dQ = np.diff(L["Q"])
    assert np.max(dQ) <= DT * M_PLANT * PHI * L["eps_max"] + 1e-9
    # so Q never rises above Q(0) by more than the robust bound integrated over the run; it
    # need not go to zero: without persistent excitation beta_hat does not converge to beta*
    assert np.max(L["Q"]) <= L["Q"][0] + T_END * M_PLANT * PHI * L["eps_max"]
    assert L["Q"][-1] < L["Q"][0]


def test_tracking_error_converges_with_adaptation(closed_loop: dict) -> None:
    e = closed_loop["e"]
    late = closed_loop["t"] > T_END - 3.0
    rms = np.sqrt(np.mean(e[late] ** 2, axis=0))
    assert abs(e[0, 0]) == pytest.approx(0.2, abs=1e-12)
    assert rms[0] < 3e-3  # rad; measured 1.5e-3
    assert rms[0] < rms[2] / 10.0  # adaptation off (PD + robust only): measured 0.033 rad
    assert not closed_loop["sat"][:, 0].any()


def test_flipped_adaptive_sign_does_not_converge(closed_loop: dict) -> None:
    e = closed_loop["e"]
    late = closed_loop["t"] > T_END - 3.0
    assert np.sqrt(np.mean(e[late, 1] ** 2)) > 1.0  # rad; the correct sign reaches 1.5e-3
    assert closed_loop["sat"][:, 1].sum() > 100  # it runs into the torque limit
    # and the Lyapunov check of the test above fails for it
    L = lyapunov(closed_loop, closed_loop["ctrl"], 1)
    out = np.abs(L["r"]) >= PHI
    assert np.max(L["Qdot"][out] + M_PLANT * K * L["r"][out] ** 2) > 1.0


def test_step_is_euler_of_derivative_and_torque_parts_follow_the_law() -> None:
    n = 4
    ctrl = JointController(Scheme(kind="robust_elm", K=30.0, gamma=7.0, phi=0.05), n)
    rng = np.random.default_rng(3)
    ctrl.beta = rng.normal(size=(n, 60))
    beta0 = ctrl.beta.copy()
    q, qd, q_d, qd_d, qdd_d = (rng.normal(size=n) * s for s in (1.0, 1.0, 1.0, 1.0, 1.0))
    M = np.array([1.0, 2.0, 0.5, 3.0])
    dt = 1e-3
    info = ctrl.step(dt, q, qd, q_d, qd_d, qdd_d, M)
    bdot = ctrl.derivative(beta0, q, qd, q_d, qd_d, qdd_d)
    np.testing.assert_allclose(ctrl.beta, beta0 + dt * bdot, rtol=0, atol=1e-15)
    np.testing.assert_allclose(info.tau, ctrl.torque(beta0, q, qd, q_d, qd_d, qdd_d, M))
    e, ed = q - q_d, qd - qd_d
    r = ed + 2.0 * e
    x = np.stack([qdd_d, qd_d, q_d, e, ed], axis=1)
    h = ctrl.features(x)
    np.testing.assert_allclose(info.tau_pd, M * (qdd_d - 2.0 * ed - 30.0 * r), rtol=1e-14)
    np.testing.assert_allclose(info.tau_a, -M * np.sum(h * beta0, axis=1), rtol=1e-12)
    np.testing.assert_allclose(info.tau_r, -M * 2.0 * np.clip(r / 0.05, -1, 1), rtol=1e-14)
    # 1e-12: the compiled law (law_kernels) sums z = W [x; 1] in another order than numpy's
    # matmul, and a saturated neuron's h ~ exp(z) carries |z| eps of it
    np.testing.assert_allclose(bdot, 7.0 * h * r[:, None], rtol=1e-12)
    np.testing.assert_allclose(info.tau, info.tau_pd + info.tau_a + info.tau_r, rtol=1e-14)
    sign = JointController(Scheme(kind="robust_elm", robust="sign"), n)
    ev = sign.evaluate(np.zeros((n, 60)), q, qd, q_d, qd_d, qdd_d, M)
    np.testing.assert_allclose(ev.tau_r, -M * 2.0 * np.sign(r), rtol=0)


def test_schemes_without_robust_or_adaptive_terms_have_them_zero() -> None:
    n = 2
    args = (np.array([0.3, -0.2]), np.array([0.1, 0.0]), np.zeros(n), np.zeros(n), np.zeros(n))
    M = np.ones(n)
    pd = JointController(Scheme(kind="pd"), n)
    ev = pd.evaluate(pd.beta, *args, M)
    assert np.all(ev.tau_a == 0) and np.all(ev.tau_r == 0) and pd.beta.shape == (n, 0)
    for kind in ("rbf", "elm"):
        c = JointController(Scheme(kind=kind), n)
        c.beta[:] = 1.0
        ev = c.evaluate(c.beta, *args, M)
        assert np.all(ev.tau_r == 0) and np.all(np.abs(ev.tau_a) > 0)
    assert isinstance(JointController(Scheme(kind="rbf"), n).features, RBFFeatures)


def test_use_qdd_d_false_removes_feedforward_and_network_input() -> None:
    n = 2
    c = JointController(Scheme(kind="elm", use_qdd_d=False), n)
    ev = c.evaluate(
        c.beta, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.full(n, 5.0), [1, 1]
    )
    assert np.all(ev.x[:, 0] == 0.0) and np.all(ev.tau_pd == 0.0)
    c2 = JointController(Scheme(kind="elm"), n)
    ev2 = c2.evaluate(
        c2.beta, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.full(n, 5.0), [1, 1]
    )
    np.testing.assert_allclose(ev2.tau_pd, 5.0)


def test_saturation_is_counted_and_torque_clipped() -> None:
    n, lim = 3, 4.0
    c = JointController(Scheme(kind="robust_elm", K=50.0, torque_limit=lim), n)
    rng = np.random.default_rng(1)
    expected = 0
    for _ in range(200):
        q = rng.normal(scale=0.1, size=n)
        M = np.full(n, 1.5)
        ev = c.evaluate(c.beta, q, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), M)
        expected += int(np.sum(np.abs(ev.tau_cmd) > lim))
        info = c.step(1e-3, q, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), M)
        assert np.all(np.abs(info.tau) <= lim)
    assert 50 < expected < 600  # the limit is hit often but not always
    assert c.saturation_count == expected == info.saturation_count
    assert c.saturation_per_joint.sum() == expected


def test_input_scaling_makes_features_see_the_tracking_error() -> None:
    """Raw inputs (the paper): a 1 mrad error moves h < 1e-3; the default scale, ~30x more."""
    x0 = np.array([[0.5, 0.8, 1.2, 0.0, 0.0]])
    x1 = x0 + np.array([[0.0, 0.0, 0.0, 1e-3, 1e-3]])
    dh = {}
    for mode in ("raw", "scaled"):
        f = ELMFeatures(1, 60, rng=2, scale=input_scale(mode))
        dh[mode] = float(np.abs(f(x1) - f(x0)).max())
    assert dh["raw"] < 1e-3
    assert dh["scaled"] > 30 * dh["raw"]


def test_rbf_features_follow_printed_formula() -> None:
    f = RBFFeatures(2, 60, rng=4)
    x = np.array([[0.1, 0.2, 0.3, 0.004, 0.01], [-1.0, 0.5, 2.0, -0.01, 0.0]])
    fx = np.einsum("nlk,nk->nl", f.A, x / f.scale) + f.b
    expected = np.exp(-((fx - f.centre) ** 2) / (2 * f.sigma) ** 2)
    np.testing.assert_allclose(f(x), expected, rtol=1e-12)
    assert f.sigma.min() >= 0.05 and np.all((f.b >= 0) & (f.b <= 1))


@pytest.mark.parametrize("cls", [ELMFeatures, RBFFeatures])
def test_batched_candidate_features_match_per_sample_features(cls: type) -> None:
    """The float32 batch used to score particles equals the per-step map to float32 accuracy."""
    n, C, W, nh = 3, 4, 25, 60
    rng = np.random.default_rng(8)
    f = cls(n, nh, rng=1)
    X = rng.normal(size=(n, W, 5)) * np.array(f.scale)
    A = rng.uniform(-1, 1, size=(n, C, nh, 5))
    b = rng.uniform(-1, 1, size=(n, C, nh))
    Ht = f.batch(X, A, b)
    assert Ht.shape == (n, C, nh, W) and Ht.dtype == np.float32
    ref = np.empty((n, C, nh, W))
    for c in range(C):
        g = copy.deepcopy(f)
        g.set_features(A[:, c], b[:, c])
        for w in range(W):
            ref[:, c, :, w] = g(X[:, w])
    np.testing.assert_allclose(Ht, ref, atol=2e-6)


def test_scheme_validation_names_the_bad_field() -> None:
    for bad, field in (
        (dict(kind="lqr"), "kind"),
        (dict(K=-1.0), "K"),
        (dict(phi=0.0), "phi"),
        (dict(robust="tanh"), "robust"),
        (dict(gamma=float("nan")), "gamma"),
        (dict(pso=PSOSettings(margin=1.5)), "margin"),
    ):
        with pytest.raises(ValueError, match=field):
            JointController(Scheme(**bad), 2)


# ------------------------------------------------------------------------------- PSO-ELM
N_PSO = 2
M_PSO = np.array([2.0, 0.5])
PERIOD = 50


@pytest.fixture(scope="module")
def pso_run() -> dict:
    """Scheme 4 on two synthetic joints, zoh at 1 kHz, with snapshots around every iteration."""
    sc = Scheme(
        kind="pso_elm",
        K=20.0,
        gamma=20.0,
        phi=0.02,
        seed=7,
        pso=PSOSettings(period=PERIOD, window=120, n_particles=20),
    )
    c = JointController(sc, N_PSO)
    dt = 1e-3
    q = reference(0.0, N_PSO)[0] + 0.1
    qd = np.zeros(N_PSO)
    records, tau_a, errs = [], [], []
    for k in range(2500):
        t = k * dt
        q_d, qd_d, qdd_d = reference(t, N_PSO)
        snap = None
        if (c.steps + 1) % PERIOD == 0:
            snap = (copy.deepcopy(c.features), c.beta.copy())
            ev0 = c.evaluate(c.beta, q, qd, q_d, qd_d, qdd_d, M_PSO)
        info = c.step(dt, q, qd, q_d, qd_d, qdd_d, M_PSO)
        tau_a.append(info.tau_a)
        errs.append(info.e)
        if info.pso is not None:
            assert snap is not None
            records.append(
                dict(
                    k=k,
                    ev=info.pso,
                    old_feats=snap[0],
                    beta_euler=snap[1] + dt * ev0.beta_dot,
                    x=ev0.x,
                    new_feats=copy.deepcopy(c.features),
                    beta_new=c.beta.copy(),
                    X=c.pso.xbuf.copy(),
                    Y=c.pso.dbuf.copy(),
                )
            )
        d = uncertainty(q, qd) + 0.5 * np.sin(3.0 * t)
        acc = d + info.tau / M_PSO
        q, qd = q + dt * qd + 0.5 * dt * dt * acc, qd + dt * acc
    return dict(ctrl=c, records=records, tau_a=np.array(tau_a), e=np.array(errs))


def ridge_score64(feats: ELMFeatures, X: np.ndarray, Y: np.ndarray, ridge: float) -> np.ndarray:
    """Reference float64 score, per joint: min_beta (|H beta - y|^2 + lam |beta|^2) / W."""
    out = []
    for i in range(X.shape[0]):
        xs = X[i] / feats.scale
        H = 1.0 / (1.0 + np.exp(-(xs @ feats.A[i].T + feats.b[i])))
        W, lam = len(H), ridge * len(H)
        beta = np.linalg.solve(H.T @ H + lam * np.eye(H.shape[1]), H.T @ Y[i])
        out.append((np.sum((H @ beta - Y[i]) ** 2) + lam * beta @ beta) / W)
    return np.array(out)


def test_pso_elm_never_adopts_features_scoring_worse(pso_run: dict) -> None:
    recs = pso_run["records"]
    ridge = pso_run["ctrl"].scheme.pso.ridge
    assert len(recs) >= 40
    n_adopt = 0
    for rec in recs:
        ev = rec["ev"]
        assert np.all(ev.score_best[ev.adopted] < ev.score_in_use[ev.adopted])
        old = ridge_score64(rec["old_feats"], rec["X"], rec["Y"], ridge)
        new = ridge_score64(rec["new_feats"], rec["X"], rec["Y"], ridge)
        np.testing.assert_allclose(old, ev.score_in_use, rtol=1e-3)
        # kept features are unchanged; adopted ones score no worse in exact arithmetic
        assert np.all(new[ev.adopted] <= old[ev.adopted] * (1 + 1e-4))
        assert np.all(new[~ev.adopted] == old[~ev.adopted])
        n_adopt += int(ev.adopted.sum())
    assert n_adopt >= 10  # the property is exercised


def test_pso_elm_adoption_keeps_adaptive_torque_continuous(pso_run: dict) -> None:
    recs = [r for r in pso_run["records"] if r["ev"].adopted.any()]
    tau_a = pso_run["tau_a"]
    step_change = np.abs(np.diff(tau_a, axis=0))
    typical = np.percentile(step_change, 99, axis=0)
    naive = []
    for rec in recs:
        a = rec["ev"].adopted
        t_old = rec["old_feats"](rec["x"]) * rec["beta_euler"]
        t_new = rec["new_feats"](rec["x"]) * rec["beta_new"]
        jump = M_PSO * np.abs(t_new.sum(1) - t_old.sum(1))
        # at the adoption sample the adaptive torque is matched to round-off ...
        assert np.all(jump[a] <= 1e-9)
        np.testing.assert_allclose(rec["ev"].tau_a_jump[a], jump[a], atol=1e-9)
        # ... whereas keeping beta with the new features would jump by this much
        t_keep = rec["new_feats"](rec["x"]) * rec["beta_euler"]
        naive.append((M_PSO * np.abs(t_keep.sum(1) - t_old.sum(1)))[a].max())
        k = rec["k"]
        if k + 1 < len(tau_a):  # and the change into the next step is an ordinary one
            assert np.all(np.abs(tau_a[k + 1] - tau_a[k])[a] <= 2.0 * typical[a] + 0.02)
        assert np.all(rec["ev"].mismatch_rms[a] < 0.1)  # N m over the window
    # N m: early adoptions (features far from the old ones) would jump without carry-over
    assert np.max(naive) > 0.5


def test_pso_elm_iterates_every_period_inside_the_box_and_tracks(pso_run: dict) -> None:
    c = pso_run["ctrl"]
    late = np.sqrt(np.mean(pso_run["e"][-1000:] ** 2, axis=0))
    assert np.all(late < 3e-3)  # rad, from e(0) = 0.1
    assert c.pso.iterations == pytest.approx(2500 / PERIOD - 2, abs=1)
    # the swarm stays inside the box of Table 2
    assert np.abs(c.pso.swarm.s).max() <= 1.0 and np.abs(c.features.A).max() <= 1.0
