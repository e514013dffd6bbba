"""Diagnostics and timing figures the nodes report: /diagnostics messages, percentiles, CPU."""

from __future__ import annotations

import json
import math
import resource
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from spacebot_ros.nodes.convert import set_stamp


def diagnostic_array(t_ns: int, name: str, level_ok: bool, message: str, values: Mapping[str, Any]):
    """A DiagnosticArray with one status; values formatted as strings (diagnostic_msgs)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    arr = DiagnosticArray()
    set_stamp(arr.header.stamp, t_ns)
    status = DiagnosticStatus(
        level=DiagnosticStatus.OK if level_ok else DiagnosticStatus.WARN,
        name=name,
        message=message,
        hardware_id="spacebot",
    )
    status.values = [KeyValue(key=k, value=_fmt(v)) for k, v in values.items()]
    arr.status = [status]
    return arr


def diagnostics_type() -> Any:
    from diagnostic_msgs.msg import DiagnosticArray

    return DiagnosticArray


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v)
    return str(v)


def percentiles_ms(seconds: Sequence[float] | np.ndarray) -> dict[str, float]:
    """p50 / p99 / max in milliseconds (NaN when empty)."""
    a = np.asarray(seconds, dtype=float)
    a = a[np.isfinite(a)]
    if not len(a):
        return {"p50_ms": math.nan, "p99_ms": math.nan, "max_ms": math.nan, "count": 0}
    return {
        "p50_ms": float(np.percentile(a, 50) * 1e3),
        "p99_ms": float(np.percentile(a, 99) * 1e3),
        "max_ms": float(a.max() * 1e3),
        "count": int(len(a)),
    }


def warm_up() -> None:
    """Pay numpy's one-time costs before the loop: the first np.percentile of a process takes
    ~23 ms here (lazy imports), which at the plant's first 1 Hz status (step 1000) held that
    step's torque and was the realtime run's maximum latency."""
    percentiles_ms(np.array([1e-3, 2e-3, 3e-3]))
    np.std(np.array([1.0, 2.0]))


def cpu_seconds() -> float:
    """CPU time (user + system) of this process so far."""
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


class ComputeTimes:
    """Per-step compute times in bounded memory: a log-spaced histogram plus exact count and max.

    A node used to keep every step's time in a list for its end-of-run report (about 40 B a
    step: +24.6 MB over a 10-minute soak). The histogram's bins are 1 % wide from 1 us to
    100 s, so p50 / p99 are within 1 % of the exact order statistic (the bin's geometric
    middle is reported) and ``max_ms`` is exact; memory is the same for a 1 s and a 1 day run.
    """

    LOW = 1e-6
    RATIO = 1.01
    BINS = int(math.ceil(math.log(1e8) / math.log(1.01))) + 2  # [< LOW], ..., [>= 100 s]

    def __init__(self) -> None:
        self.counts = np.zeros(self.BINS, dtype=np.int64)
        self.count = 0
        self.max_s = -math.inf
        self._log_ratio = math.log(self.RATIO)

    def add(self, seconds: float) -> None:
        if not math.isfinite(seconds):
            return
        if seconds < self.LOW:
            i = 0
        else:
            i = min(self.BINS - 1, 1 + int(math.log(seconds / self.LOW) / self._log_ratio))
        self.counts[i] += 1
        self.count += 1
        if seconds > self.max_s:
            self.max_s = seconds

    def _quantile(self, q: float) -> float:
        rank = q * (self.count - 1)  # numpy's 'linear' rank, taken at its bin
        i = int(np.searchsorted(np.cumsum(self.counts), math.floor(rank) + 1))
        if i == 0:
            return self.LOW / 2
        lo = self.LOW * self.RATIO ** (i - 1)
        return min(lo * math.sqrt(self.RATIO), self.max_s)

    def percentiles_ms(self) -> dict[str, float]:
        """p50 / p99 / max in milliseconds (NaN when empty), as ``percentiles_ms`` gives."""
        if not self.count:
            return {"p50_ms": math.nan, "p99_ms": math.nan, "max_ms": math.nan, "count": 0}
        return {
            "p50_ms": self._quantile(0.50) * 1e3,
            "p99_ms": self._quantile(0.99) * 1e3,
            "max_ms": self.max_s * 1e3,
            "count": self.count,
        }
