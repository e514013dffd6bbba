"""The paper's metrics (Tables 3-6): mean and mean-square of a signal over a time window.

"Mean-square" is reported as the root of the mean square (RMS), in the signal's own unit: the
paper tabulates it in degrees (and deg/s), which only an RMS can be. Accumulators stream, so a
40 s run or a long bag needs no arrays.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numba import njit


@njit(cache=True)
def _window_add(x: np.ndarray, total: np.ndarray, total_abs: np.ndarray, total_sq: np.ndarray,
                max_abs: np.ndarray) -> None:
    """``WindowStats.add``'s sums in one compiled call, element by element in numpy's order;
    max_abs as ``np.maximum``: a NaN on either side gives NaN."""
    for i in range(x.shape[0]):
        xi = x[i]
        ax = abs(xi)
        total[i] += xi
        total_abs[i] += ax
        total_sq[i] += xi * xi
        m = max_abs[i]
        if m == m and (ax > m or ax != ax):
            max_abs[i] = ax


@functools.cache
def warm_up() -> None:
    """Load ``_window_add`` (once per process; ``identification.normal_kernels.warm_up``)."""
    x = np.zeros(1)
    _window_add(x, x.copy(), x.copy(), x.copy(), x.copy())


@dataclass
class WindowStats:
    """Streaming mean, mean |x|, RMS and max |x| of each channel for samples with lo <= t <= hi."""

    lo: float
    hi: float
    n_channels: int
    count: int = 0
    total: np.ndarray = field(init=False)
    total_abs: np.ndarray = field(init=False)
    total_sq: np.ndarray = field(init=False)
    max_abs: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        warm_up()  # load the compiled add now, not at a loop's first sample
        self.total = np.zeros(self.n_channels)
        self.total_abs = np.zeros(self.n_channels)
        self.total_sq = np.zeros(self.n_channels)
        self.max_abs = np.zeros(self.n_channels)

    def add(self, t: float, x: np.ndarray) -> None:
        if not self.lo - 1e-12 <= t <= self.hi + 1e-12:
            return
        self.count += 1
        # compiled: as five numpy calls on a 4-vector this was ~3 µs a sample, every 1 kHz step
        _window_add(np.asarray(x, float), self.total, self.total_abs, self.total_sq,
                    self.max_abs)

    def add_many(self, t: np.ndarray, x: np.ndarray) -> None:
        """Vectorized add of samples ``x`` (k x n_channels) taken at times ``t`` (k)."""
        t = np.asarray(t, float)
        x = np.asarray(x, float).reshape(len(t), self.n_channels)
        sel = (t >= self.lo - 1e-12) & (t <= self.hi + 1e-12)
        x = x[sel]
        if not len(x):
            return
        self.count += len(x)
        self.total += x.sum(axis=0)
        self.total_abs += np.abs(x).sum(axis=0)
        self.total_sq += (x * x).sum(axis=0)
        np.maximum(self.max_abs, np.abs(x).max(axis=0), out=self.max_abs)

    def result(self) -> dict[str, list[float]]:
        """mean, mean_abs, rms, max_abs per channel (NaN when the window held no sample)."""
        if self.count == 0:
            nan = [float("nan")] * self.n_channels
            return {"mean": nan, "mean_abs": nan, "rms": nan, "max_abs": nan, "count": 0}
        n = self.count
        return {
            "mean": (self.total / n).tolist(),
            "mean_abs": (self.total_abs / n).tolist(),
            "rms": np.sqrt(self.total_sq / n).tolist(),
            "max_abs": self.max_abs.tolist(),
            "count": n,
        }


class ScalarWindowStats:
    """``WindowStats`` of one channel on Python floats: the same sums in the same order (IEEE
    doubles either way, so the same result), without ~2 µs of small-array calls a sample;
    the simulator's omega0 and |omega0| take one sample every 1 kHz step."""

    def __init__(self, lo: float, hi: float) -> None:
        self.lo, self.hi = lo - 1e-12, hi + 1e-12
        self.count = 0
        self.total = self.total_abs = self.total_sq = self.max_abs = 0.0

    def add(self, t: float, x: float) -> None:
        if not self.lo <= t <= self.hi:
            return
        self.count += 1
        self.total += x
        ax = abs(x)
        self.total_abs += ax
        self.total_sq += x * x
        if ax > self.max_abs or ax != ax:  # np.maximum's: a NaN, once seen, stays
            if self.max_abs == self.max_abs:
                self.max_abs = ax

    def result(self) -> dict[str, list[float]]:
        """``WindowStats.result`` of the channel (one-element lists)."""
        if self.count == 0:
            return {"mean": [math.nan], "mean_abs": [math.nan], "rms": [math.nan],
                    "max_abs": [math.nan], "count": 0}
        n = self.count
        return {"mean": [self.total / n], "mean_abs": [self.total_abs / n],
                "rms": [math.sqrt(self.total_sq / n)], "max_abs": [self.max_abs], "count": n}


def window_fields(lo: float, hi: float, end: float) -> dict[str, list[float]]:
    """What a result says about its window: the one actually used, ``window_s`` = the
    requested [lo, hi] clipped to the run's end (a 10 s run's 5-40 s window is 5-10 s), and
    ``window_requested_s`` when the two differ (a window past the run's end held no sample:
    then ``window_s`` is the requested one and the metrics are NaN with count 0)."""
    lo, hi, end = float(lo), float(hi), float(end)
    if lo >= end or hi <= end:
        return {"window_s": [lo, hi]}
    return {"window_s": [lo, end], "window_requested_s": [lo, hi]}


def base_turn(metrics: Mapping[str, Any]) -> tuple[Mapping[str, Any], float]:
    """How a run's base turned, as every table reports it: omega0's window statistics (the
    planar base's omega0; a URDF robot's 3-D base, told by its ``attitude_change_deg``: the
    norm |omega0|) and the attitude's change over the run (alpha's drift; the rotation angle),
    NaN where the metrics have none."""
    spatial = "attitude_change_deg" in metrics
    om = metrics["omega0_norm_deg_s" if spatial else "omega0_deg_s"]
    turn = float(metrics.get("attitude_change_deg" if spatial else "alpha_drift_deg", math.nan))
    return om, turn
