"""The streaming window statistics: the one-channel float path equals the array one."""

from __future__ import annotations

import math

import numpy as np

from spacebot_ros.metrics import ScalarWindowStats, WindowStats


def test_scalar_stats_equal_the_array_stats_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    t = np.arange(2000) * 1e-3
    x = rng.normal(0.0, 0.2, t.size) + 0.01
    arr, flt = WindowStats(0.5, 1.5, 1), ScalarWindowStats(0.5, 1.5)
    for ti, xi in zip(t.tolist(), x.tolist(), strict=True):
        arr.add(ti, [xi])
        flt.add(ti, xi)
    assert flt.result() == arr.result()
    assert flt.result()["count"] == 1001  # 0.5 and 1.5 themselves included


def test_scalar_stats_keep_a_nan_and_report_an_empty_window_as_nan() -> None:
    arr, flt = WindowStats(0.0, 1.0, 1), ScalarWindowStats(0.0, 1.0)
    for ti, xi in ((0.1, 1.0), (0.2, math.nan), (0.3, 5.0)):
        arr.add(ti, [xi])
        flt.add(ti, xi)
    assert math.isnan(flt.result()["max_abs"][0]) and math.isnan(arr.result()["max_abs"][0])
    empty = ScalarWindowStats(5.0, 6.0)
    empty.add(1.0, 2.0)
    assert empty.result()["count"] == 0 and math.isnan(empty.result()["rms"][0])
    assert empty.result().keys() == WindowStats(5.0, 6.0, 1).result().keys()


def test_compiled_window_add_equals_the_numpy_sums_bit_for_bit() -> None:
    """``WindowStats.add`` (one compiled call) against the numpy lines it replaced, over
    samples inside and outside the window, with a NaN that, once seen, stays in max_abs."""
    rng = np.random.default_rng(4)
    stats = WindowStats(0.2, 0.8, 3)
    total, total_abs, total_sq, max_abs = (np.zeros(3) for _ in range(4))
    count = 0
    for k, t in enumerate(np.linspace(0.0, 1.0, 500)):
        x = rng.normal(0.0, 10.0, 3)
        if k == 300:
            x[1] = math.nan
        stats.add(float(t), x)
        if 0.2 - 1e-12 <= t <= 0.8 + 1e-12:
            count += 1
            total += x
            total_abs += np.abs(x)
            total_sq += x * x
            np.maximum(max_abs, np.abs(x), out=max_abs)
    assert stats.count == count
    for got, want in ((stats.total, total), (stats.total_abs, total_abs),
                      (stats.total_sq, total_sq), (stats.max_abs, max_abs)):
        np.testing.assert_array_equal(got, want)
    assert math.isnan(stats.max_abs[1]) and not math.isnan(stats.max_abs[0])
