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
