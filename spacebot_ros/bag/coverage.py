"""Which steps a per-step topic holds, so that a short bag says exactly what it is missing.

A realtime run on a busy machine can lose messages on the way to the recorder (DDS history
overwritten while the recorder was descheduled). The recorder marks the step of every per-step
message it writes; at the end each topic's missing steps, as a count and as ranges, go into
metadata.yaml (custom_data ``spacebot.missing``) and into bringup's summary.
"""

from __future__ import annotations

import json

import numpy as np

MISSING_KEY = "spacebot.missing"
MAX_RANGES = 20  # listed per topic; the count is always exact


class StepCoverage:
    """Steps seen on one topic (a growable bit set: one byte per step)."""

    def __init__(self, expected_steps: int = 0) -> None:
        self.seen = np.zeros(max(expected_steps, 1024), dtype=bool)

    def mark(self, step: int) -> None:
        if step < 0:
            return
        if step >= len(self.seen):
            grown = np.zeros(max(2 * len(self.seen), step + 1), dtype=bool)
            grown[: len(self.seen)] = self.seen
            self.seen = grown
        self.seen[step] = True

    def missing(self, steps: int) -> dict[str, object]:
        """Steps 0..steps-1 not seen: their count and up to MAX_RANGES [first, last] ranges."""
        seen = np.zeros(steps, dtype=bool)
        n = min(steps, len(self.seen))
        seen[:n] = self.seen[:n]
        gaps = np.flatnonzero(~seen)
        if not len(gaps):
            return {"missing": 0, "ranges": []}
        breaks = np.flatnonzero(np.diff(gaps) > 1)
        starts = np.r_[gaps[0], gaps[breaks + 1]]
        ends = np.r_[gaps[breaks], gaps[-1]]
        ranges = [[int(a), int(b)] for a, b in zip(starts[:MAX_RANGES], ends[:MAX_RANGES],
                                                   strict=True)]
        return {"missing": int(len(gaps)), "ranges": ranges, "range_count": int(len(starts))}


def missing_json(report: dict[str, dict[str, object]]) -> str:
    return json.dumps(report, sort_keys=True)


def describe_missing(report: dict[str, dict[str, object]], steps: int) -> list[str]:
    """One line per topic with missing steps, e.g. '/spacebot/base_pose: 291 of 3000 steps
    missing in 14 ranges (first 120-134, ...)'."""
    lines = []
    for topic, m in sorted(report.items()):
        if not m.get("missing"):
            continue
        shown = ", ".join(f"{a}-{b}" if a != b else f"{a}" for a, b in m["ranges"][:5])
        more = int(m.get("range_count", len(m["ranges"]))) - min(5, len(m["ranges"]))
        lines.append(
            f"{topic}: {m['missing']} of {steps} steps missing in "
            f"{m.get('range_count', len(m['ranges']))} range(s) (steps {shown}"
            f"{f', +{more} more' if more > 0 else ''})"
        )
    return lines
