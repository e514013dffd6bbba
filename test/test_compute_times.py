"""The nodes' compute-time statistics: bounded memory, percentiles within the bins' 1 %."""

import numpy as np

from spacebot_ros.nodes.diagnostics import ComputeTimes, percentiles_ms


def test_histogram_percentiles_match_the_exact_ones_within_one_percent():
    rng = np.random.default_rng(7)
    times = np.exp(rng.normal(np.log(2e-4), 0.6, 50_000))  # ~0.2 ms, a long right tail
    stats = ComputeTimes()
    for t in times:
        stats.add(float(t))
    got, exact = stats.percentiles_ms(), percentiles_ms(times)
    assert got["count"] == exact["count"] == len(times)
    assert got["max_ms"] == exact["max_ms"]
    for key in ("p50_ms", "p99_ms"):
        assert abs(got[key] / exact[key] - 1) < 0.011, (key, got[key], exact[key])


def test_memory_does_not_grow_with_the_number_of_steps():
    stats = ComputeTimes()
    size = stats.counts.nbytes
    for t in np.linspace(1e-7, 200.0, 100_000):
        stats.add(float(t))
    assert stats.counts.nbytes == size and stats.count == 100_000
    assert stats.percentiles_ms()["max_ms"] == 200.0 * 1e3


def test_empty_and_nonfinite_give_nan_like_the_exact_figures():
    stats = ComputeTimes()
    stats.add(float("nan"))
    assert stats.percentiles_ms()["count"] == 0 and np.isnan(stats.percentiles_ms()["p50_ms"])
