"""Tests of the online identifiers (paper Eqs. 17-18; docs/method.md §3).

The reference for every recursion is the batch regularized least-squares solution
``argmin sum_i w_i |phi_i - Theta^T psi_i|^2 + w0 tr((Theta-theta0)^T (delta I)^-1 (Theta-theta0))``
over the samples the recursion is supposed to remember.
"""

from __future__ import annotations

import numpy as np
import pytest

from spacebot_ros.identification.rls import (
    RLS,
    ForgettingRLS,
    Identifier,
    SlidingWindowRLS,
    make_identifier,
)

DELTA = 1.2


def batch_ls(
    psi: np.ndarray,
    phi: np.ndarray,
    delta: float,
    theta0: np.ndarray,
    weights: np.ndarray | None = None,
    prior_weight: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Weighted regularized LS: return (Theta, PN = inverse information matrix)."""
    w = np.ones(len(psi)) if weights is None else weights
    info = prior_weight * np.eye(psi.shape[1]) / delta + psi.T @ (w[:, None] * psi)
    rhs = prior_weight * theta0 / delta + psi.T @ (w[:, None] * phi)
    return np.linalg.solve(info, rhs), np.linalg.inv(info)


def random_problem(
    rng: np.random.Generator, k: int, p: int, n_out: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random regressors, noisy observations of a random Theta, random theta0."""
    psi = rng.standard_normal((k, p))
    theta = rng.standard_normal((p, n_out))
    phi = psi @ theta + 0.1 * rng.standard_normal((k, n_out))
    theta0 = rng.standard_normal((p, n_out))
    return psi, phi, theta0


def feed(ident: Identifier, psi: np.ndarray, phi: np.ndarray) -> None:
    for a, b in zip(psi, phi, strict=True):
        ident.update(a, b)


@pytest.mark.parametrize(
    ("p", "n_out", "u", "k"),
    [
        (3, 1, 10, 10),
        (3, 1, 10, 11),
        (5, 4, 20, 137),
        (8, 2, 8, 500),
        (1, 3, 1, 50),
        (4, 2, 30, 61),
    ],
)
def test_sw_rls_equals_batch_regularized_ls_over_last_window(
    p: int, n_out: int, u: int, k: int
) -> None:
    rng = np.random.default_rng(1000 * p + 10 * u + k)
    psi, phi, theta0 = random_problem(rng, k, p, n_out)
    sw = SlidingWindowRLS(p, n_out, window=u, delta=DELTA, theta0=theta0)
    feed(sw, psi, phi)
    theta_ref, pn_ref = batch_ls(psi[-u:], phi[-u:], DELTA, theta0)
    np.testing.assert_allclose(sw.estimate, theta_ref, rtol=0, atol=1e-8)
    np.testing.assert_allclose(sw.pn, pn_ref, rtol=0, atol=1e-10)
    # Removing one sample too many or too few gives a different fit: the check is sharp.
    if k > u:
        theta_off, _ = batch_ls(psi[-u - 1 :], phi[-u - 1 :], DELTA, theta0)
        assert np.abs(theta_off - theta_ref).max() > 1e-4
    assert sw.n_window == u and sw.n_samples == k


def test_sw_rls_before_window_fills_equals_batch_over_all_samples() -> None:
    rng = np.random.default_rng(7)
    psi, phi, theta0 = random_problem(rng, 15, 4, 2)
    sw = SlidingWindowRLS(4, 2, window=40, delta=DELTA, theta0=theta0)
    feed(sw, psi, phi)
    theta_ref, _ = batch_ls(psi, phi, DELTA, theta0)
    np.testing.assert_allclose(sw.estimate, theta_ref, rtol=0, atol=1e-8)
    assert not sw.removed
    np.testing.assert_array_equal(sw.eps2, np.zeros(2))


@pytest.mark.parametrize(("p", "n_out", "k"), [(1, 1, 5), (4, 1, 200), (6, 3, 1000)])
def test_rls_equals_batch_regularized_ls_over_all_samples(p: int, n_out: int, k: int) -> None:
    rng = np.random.default_rng(p * k)
    psi, phi, theta0 = random_problem(rng, k, p, n_out)
    rls = RLS(p, n_out, delta=DELTA, theta0=theta0)
    feed(rls, psi, phi)
    theta_ref, pn_ref = batch_ls(psi, phi, DELTA, theta0)
    np.testing.assert_allclose(rls.estimate, theta_ref, rtol=0, atol=1e-8)
    np.testing.assert_allclose(rls.pn, pn_ref, rtol=0, atol=1e-10)
    assert rls.trace_pn == pytest.approx(np.trace(pn_ref), rel=1e-8)


@pytest.mark.parametrize(("lam", "p", "n_out", "k"), [(0.995, 3, 1, 400), (0.95, 5, 4, 150)])
def test_forgetting_rls_equals_exponentially_weighted_batch(
    lam: float, p: int, n_out: int, k: int
) -> None:
    rng = np.random.default_rng(int(lam * 1000) + k)
    psi, phi, theta0 = random_problem(rng, k, p, n_out)
    frls = ForgettingRLS(p, n_out, lam=lam, delta=DELTA, theta0=theta0)
    feed(frls, psi, phi)
    weights = lam ** np.arange(k - 1, -1, -1, dtype=float)
    theta_ref, pn_ref = batch_ls(psi, phi, DELTA, theta0, weights, prior_weight=lam**k)
    np.testing.assert_allclose(frls.estimate, theta_ref, rtol=0, atol=1e-8)
    np.testing.assert_allclose(frls.pn, pn_ref, rtol=1e-8, atol=1e-12)
    theta_unweighted, _ = batch_ls(psi, phi, DELTA, theta0)
    assert np.abs(theta_unweighted - theta_ref).max() > 1e-3  # weighting really matters


def test_residuals_are_a_priori_and_a_posteriori_as_documented() -> None:
    rng = np.random.default_rng(3)
    u, p, n_out = 12, 3, 2
    psi, phi, theta0 = random_problem(rng, 30, p, n_out)
    for ident in (RLS(p, n_out, theta0=theta0), ForgettingRLS(p, n_out, lam=0.9)):
        feed(ident, psi[:-1], phi[:-1])
        before = ident.estimate
        after = ident.update(psi[-1], phi[-1])
        np.testing.assert_allclose(ident.eps1, phi[-1] - psi[-1] @ before, atol=1e-12)
        np.testing.assert_allclose(ident.eps2, phi[-1] - psi[-1] @ after, atol=1e-12)
        np.testing.assert_allclose(ident.eps_post, ident.eps2, atol=0)
    sw = SlidingWindowRLS(p, n_out, window=u, theta0=theta0)
    feed(sw, psi[:-1], phi[:-1])
    before = sw.estimate
    after = sw.update(psi[-1], phi[-1])
    # Eq. (18b): eps2 is the removed sample's residual against Theta_1, the fit over u+1.
    theta_1, _ = batch_ls(psi[-u - 1 :], phi[-u - 1 :], DELTA, theta0)
    assert sw.removed
    np.testing.assert_allclose(sw.eps1, phi[-1] - psi[-1] @ before, atol=1e-12)
    np.testing.assert_allclose(sw.eps2, phi[-u - 1] - psi[-u - 1] @ theta_1, atol=1e-9)
    np.testing.assert_allclose(sw.eps_post, phi[-1] - psi[-1] @ after, atol=1e-12)


def test_sw_rls_recovers_a_parameter_jump_within_the_window_while_rls_stays_biased() -> None:
    rng = np.random.default_rng(11)
    p, n_out, u, n_before = 3, 2, 200, 3000
    theta_a = np.array([[1.0, -0.5], [0.3, 0.8], [-0.7, 0.2]])
    theta_b = theta_a + np.array([[1.0, 0.5], [-0.8, 1.0], [0.6, -1.0]])
    n = n_before + u
    psi = rng.standard_normal((n, p))
    theta_t = np.where(np.arange(n)[:, None, None] < n_before, theta_a, theta_b)
    phi = np.einsum("kp,kpo->ko", psi, theta_t) + 1e-3 * rng.standard_normal((n, n_out))
    sw = SlidingWindowRLS(p, n_out, window=u)
    rls = RLS(p, n_out)
    err_sw_half = np.inf
    for i in range(n):
        sw.update(psi[i], phi[i])
        rls.update(psi[i], phi[i])
        if i == n_before + u // 2 - 1:
            err_sw_half = np.abs(sw.estimate - theta_b).max()
        if i == n_before - 1:
            err_before = max(
                np.abs(sw.estimate - theta_a).max(), np.abs(rls.estimate - theta_a).max()
            )
    err_sw = np.abs(sw.estimate - theta_b).max()
    err_rls = np.abs(rls.estimate - theta_b).max()
    assert err_before < 0.01  # both had identified the old values
    assert err_sw_half > 0.2  # half a window after the jump the old data still weigh in
    # u samples after the jump only new data remain; what is left is the prior's pull
    # toward theta0 = 0, about |theta_b| / (delta u) ~ 8e-3.
    assert err_sw < 0.02
    assert err_rls > 0.5  # RLS still ~94 % on the old values (3000 old vs 200 new samples)


def test_sw_rls_100k_updates_keep_pn_symmetric_positive_definite_and_estimate_accurate() -> None:
    rng = np.random.default_rng(5)
    n, u, p, n_out = 100_000, 200, 4, 2
    t = np.arange(n) * 1e-3
    # Planner-like regressors: a constant, a small slow signal, a well excited one, and one
    # nearly collinear with the constant (a barely excited direction, as docs/method.md §3.5 shows).
    psi = np.column_stack(
        [
            np.ones(n),
            0.01 * np.sin(2 * np.pi * 0.2 * t) + 1e-3 * rng.standard_normal(n),
            rng.standard_normal(n),
            1.0 + 1e-4 * rng.standard_normal(n),
        ]
    )
    theta = rng.standard_normal((p, n_out))
    phi = psi @ theta + 1e-3 * rng.standard_normal((n, n_out))
    sw = SlidingWindowRLS(p, n_out, window=u)
    feed(sw, psi, phi)
    pn = sw.pn
    assert sw.n_recomputes == 0  # the pure Eq. (18a)/(18b) recursion was exercised
    assert np.abs(pn - pn.T).max() == 0.0
    assert np.linalg.eigvalsh(pn).min() > 0.0
    assert np.all(np.isfinite(sw.estimate))
    theta_ref, pn_ref = batch_ls(psi[-u:], phi[-u:], DELTA, np.zeros((p, n_out)))
    assert np.abs(pn - pn_ref).max() / np.abs(pn_ref).max() < 1e-8
    np.testing.assert_allclose(sw.estimate, theta_ref, rtol=0, atol=1e-6)


def test_sw_rls_downdate_guard_keeps_accuracy_when_a_spike_leaves_the_window() -> None:
    rng = np.random.default_rng(9)
    n, u, p, n_out = 3000, 50, 4, 2
    psi = rng.standard_normal((n, p))
    psi[::97] *= 1e3  # rare spikes: removing one is a near-singular downdate
    phi = psi @ rng.standard_normal((p, n_out)) + 1e-3 * rng.standard_normal((n, n_out))
    sw = SlidingWindowRLS(p, n_out, window=u)
    feed(sw, psi, phi)
    theta_ref, pn_ref = batch_ls(psi[-u:], phi[-u:], DELTA, np.zeros((p, n_out)))
    assert sw.n_recomputes >= 25  # the guard fired on (nearly) every spike removal
    assert np.abs(sw.pn - pn_ref).max() / np.abs(pn_ref).max() < 1e-9
    np.testing.assert_allclose(sw.estimate, theta_ref, rtol=0, atol=1e-8)


def test_forgetting_pn_max_bounds_windup_but_keeps_forgetting_in_excited_directions() -> None:
    rng = np.random.default_rng(2)
    n, jump_at = 5000, 3000
    psi = np.column_stack([rng.standard_normal((n, 2)), np.zeros(n)])  # 3rd never excited
    gain = np.where(np.arange(n) < jump_at, 2.0, -1.0)
    phi = (psi[:, 0] * gain)[:, None]
    free = ForgettingRLS(3, 1, lam=0.99)
    capped = ForgettingRLS(3, 1, lam=0.99, pn_max=100.0)
    feed(free, psi, phi)
    feed(capped, psi, phi)
    assert free.trace_pn > 1e20  # 1.2 * 0.99**-5000 ~ 2e22: the windup is real
    assert np.linalg.eigvalsh(capped.pn).max() <= 100.0 * (1 + 1e-12)
    assert capped.n_clamps > 0
    # 2000 samples after the jump (lam**2000 ~ 2e-9) the new gain is identified exactly:
    # the clamp must not have switched forgetting off in the excited directions.
    np.testing.assert_allclose(capped.estimate[:2, 0], [-1.0, 0.0], atol=1e-6)


def test_state_copy_and_reset_keep_the_state_explicit() -> None:
    rng = np.random.default_rng(4)
    psi, phi, theta0 = random_problem(rng, 80, 3, 2)
    for kind, params in (("rls", {}), ("forgetting", {"lam": 0.97}), ("sw_rls", {"window": 9})):
        ident = make_identifier(kind, 3, 2, theta0=theta0, **params)
        feed(ident, psi[:40], phi[:40])
        snap = ident.state()
        twin = ident.copy()
        feed(ident, psi[40:], phi[40:])
        feed(twin, psi[40:], phi[40:])
        np.testing.assert_array_equal(twin.estimate, ident.estimate)
        end = ident.estimate
        ident.load_state(snap)
        assert ident.n_samples == 40
        feed(ident, psi[40:], phi[40:])
        np.testing.assert_array_equal(ident.estimate, end)
        ident.reset()
        assert ident.n_samples == 0
        np.testing.assert_array_equal(ident.estimate, theta0)
        np.testing.assert_array_equal(ident.pn, DELTA * np.eye(3))
        assert ident.trace_pn == pytest.approx(3 * DELTA, rel=1e-15)
        feed(ident, psi[40:], phi[40:])
        np.testing.assert_array_equal(twin.estimate, end)  # the clone was independent


def test_make_identifier_rejects_unknown_kind_with_message_listing_allowed_kinds() -> None:
    with pytest.raises(ValueError, match="unknown identifier kind 'kalman'") as err:
        make_identifier("kalman", 3, 1)
    for kind in ("rls", "forgetting", "sw_rls"):
        assert repr(kind) in str(err.value)
    with pytest.raises(ValueError, match="window"):
        make_identifier("rls", 3, 1, window=10)


def test_make_identifier_builds_each_kind_with_its_parameters() -> None:
    sw = make_identifier("sw_rls", 4, 2, window=37, delta=2.0)
    assert isinstance(sw, SlidingWindowRLS) and sw.window == 37 and sw.delta == 2.0
    fr = make_identifier("forgetting", 4, 1, lam=0.9)
    assert isinstance(fr, ForgettingRLS) and fr.lam == 0.9
    rl = make_identifier("rls", 2, 3)
    assert isinstance(rl, RLS) and rl.estimate.shape == (2, 3)
    assert rl.trace_pn == pytest.approx(2 * 1.2, rel=1e-15)


def test_update_rejects_bad_shapes_and_non_finite_samples_without_changing_state() -> None:
    ident = SlidingWindowRLS(3, 2, window=5)
    ident.update([1.0, 2.0, 3.0], [0.5, 0.1])
    before = ident.state()
    with pytest.raises(ValueError, match="psi"):
        ident.update([1.0, 2.0], [0.5, 0.1])
    with pytest.raises(ValueError, match="phi"):
        ident.update([1.0, 2.0, 3.0], [0.5])
    with pytest.raises(ValueError, match="finite"):
        ident.update([1.0, np.nan, 3.0], [0.5, 0.1])
    after = ident.state()
    np.testing.assert_array_equal(after["theta"], before["theta"])
    np.testing.assert_array_equal(after["pn"], before["pn"])
    assert ident.n_samples == 1
    with pytest.raises(ValueError, match="lam"):
        ForgettingRLS(3, 1, lam=1.5)
    with pytest.raises(ValueError, match="delta"):
        RLS(3, 1, delta=0.0)
    with pytest.raises(ValueError, match="theta0"):
        RLS(3, 2, theta0=np.zeros((2, 3)))


def test_sw_rls_periodic_refresh_matches_recursion_and_counts_refreshes() -> None:
    rng = np.random.default_rng(21)
    psi, phi, theta0 = random_problem(rng, 100, 3, 2)
    plain = SlidingWindowRLS(3, 2, window=15, theta0=theta0)
    refreshed = make_identifier("sw_rls", 3, 2, window=15, theta0=theta0, refresh_every=7)
    feed(plain, psi, phi)
    feed(refreshed, psi, phi)
    assert refreshed.n_recomputes == 100 // 7 and plain.n_recomputes == 0
    np.testing.assert_allclose(refreshed.estimate, plain.estimate, rtol=0, atol=1e-10)
    np.testing.assert_allclose(refreshed.pn, plain.pn, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("kind", "window", "spike_at"),
    [("rls", None, None), ("sw_rls", 10, None), ("sw_rls", 11, None), ("sw_rls", 10, 40)],
)
def test_block_update_rows_equals_the_sequential_rank_one_steps(
    kind: str, window: int | None, spike_at: int | None
) -> None:
    """``update_rows``'s rank-k block (identification.block) against the base class's row by
    row recursion: estimate, PN, every row's eps1/eps2 and the ring buffer, over the window
    filling (u = 11: mid-block), wrapping around and a spike that trips the downdate guard."""
    rng = np.random.default_rng(7)
    p, r = 7, 3
    make = (lambda: RLS(p, 1, delta=1e3)) if window is None else (
        lambda: SlidingWindowRLS(p, 1, window=window, delta=1e3))
    block, seq = make(), make()
    theta = rng.standard_normal(p)
    for step in range(60):
        psi = rng.standard_normal((r, p))
        psi[:, 4:] = np.eye(r)  # the payload reading's [-Y | I_3] shape
        if step == spike_at:
            psi[0, :4] *= 1e4
        phi = psi @ theta + 1e-3 * rng.standard_normal(r)
        e_b, e_s = np.zeros((2, r)), np.zeros((2, r))
        block.update_rows(psi, phi, e_b[0], e_b[1])
        Identifier.update_rows(seq, psi, phi, e_s[0], e_s[1])
        np.testing.assert_allclose(e_b, e_s, rtol=1e-8, atol=1e-11)
        np.testing.assert_allclose(block.estimate, seq.estimate, rtol=1e-8, atol=1e-11)
        scale = np.abs(seq.pn).max()
        np.testing.assert_allclose(block.pn, seq.pn, rtol=0, atol=1e-10 * scale)
        assert np.array_equal(block.pn, block.pn.T)
        np.testing.assert_allclose(block.eps1, seq.eps1, rtol=1e-8, atol=1e-11)
        np.testing.assert_allclose(block.eps2, seq.eps2, rtol=1e-8, atol=1e-11)
        assert block.n_samples == seq.n_samples
    if window is not None:
        sb, ss = block.state(), seq.state()
        for key in ("buf_psi", "buf_phi", "head", "n_window", "removed", "n_recomputes"):
            np.testing.assert_array_equal(sb[key], ss[key])
        assert (block.n_recomputes > 0) == (spike_at is not None)
