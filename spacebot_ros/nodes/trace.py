"""Per-step wall-clock marks of the loop nodes (``graph.trace``), for the per-hop breakdown.

Every loop node marks, per step, when the first message of the step's input set arrived, when
the set was complete, when its loop output was published and when its callback was done;
the plant marks when it started and ended publishing state k, when torque k came in and when
step k was integrated. The clock is ``time.perf_counter`` (CLOCK_MONOTONIC on Linux, one clock
for every process of the machine), so marks of different nodes subtract. bench/bench_graph.py
reads them from the nodes' reports and prints each hop's p50 / p99. Off by default: the marks
cost a few array writes a step and a few MB in the report.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

NODE_MARKS = ("first_input", "ready", "published", "done")
PLANT_MARKS = ("pub_start", "pub_end", "torque_in", "integrated")


class StepTrace:
    """Named per-step time marks (NaN where a step was never marked)."""

    def __init__(self, steps: int, names: tuple[str, ...]) -> None:
        self.steps = int(steps)
        self.marks = {n: np.full(self.steps + 1, np.nan) for n in names}

    def mark(self, name: str, step: int, t: float | None = None) -> None:
        """Mark ``name`` of ``step`` now (or at ``t``); the first mark of a step wins."""
        a = self.marks[name]
        if 0 <= step < a.size and a[step] != a[step]:  # NaN: not marked yet
            a[step] = time.perf_counter() if t is None else t

    def report(self) -> dict[str, Any]:
        """The marks as lists (JSON: NaN allowed), for the node's report."""
        return {n: a[: self.steps].tolist() for n, a in self.marks.items()}
