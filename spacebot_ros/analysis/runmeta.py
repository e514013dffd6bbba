"""What a run's metadata (run_info) says about it: labels, choices, and its own plan.

A run knows its own metrics window (``run.metrics_window``: 5-40 s for the paper's scenario,
10-40 s for the capture one), how long it was meant to run (``run.duration``), its step and its
capture instant; the analysis uses these rather than one window for every bag, and compares
what the bag holds with what was planned, so a run cut short says so. Plain dicts, no ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from spacebot_ros.bag.topics import TOPICS

SHARED_SECTION = "/**"  # the shared section of the parameter files (params.schema.SHARED)


@dataclass(frozen=True)
class RunPlan:
    """What a run was set up to do, from its run_info (None where the bag does not say)."""

    window: tuple[float, float] | None  # run.metrics_window (s)
    duration_s: float | None  # run.duration (s)
    dt_s: float | None  # run.dt (s)
    capture_s: float | None  # plant.payload.capture_time when payload.mode is capture


def _number(x: Any) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def run_plan(info: dict[str, Any] | None) -> RunPlan:
    """The run's own window, planned duration, step and capture time from its parameters."""
    shared = section(info, SHARED_SECTION)
    win = shared.get("run.metrics_window")
    window = None
    if isinstance(win, list | tuple) and len(win) == 2:
        lo, hi = _number(win[0]), _number(win[1])
        if lo is not None and hi is not None and lo <= hi:
            window = (lo, hi)
    plant = section(info, "plant")
    capture = (
        _number(plant.get("payload.capture_time"))
        if plant.get("payload.mode") == "capture"
        else None
    )
    return RunPlan(
        window, _number(shared.get("run.duration")), _number(shared.get("run.dt")), capture
    )


def section(info: dict[str, Any] | None, name: str) -> dict[str, Any]:
    """One parameter section of a run's metadata ({} when the bag carries none)."""
    if not info:
        return {}
    params = info.get("parameters") or {}
    sec = params.get(name)
    return sec if isinstance(sec, dict) else {}


def topic_names(info: dict[str, Any] | None) -> dict[str, str]:
    """Topic names of a run: those its parameters name (``topics.*``), else the defaults."""
    shared = section(info, SHARED_SECTION)
    return {key: str(shared.get(f"topics.{key}", spec.name)) for key, spec in TOPICS.items()}


def default_label(info: dict[str, Any] | None, path: Path) -> str:
    """run.name plus planner/controller choices, or the directory name without metadata."""
    if not info:
        return path.name
    name = info.get("name") or section(info, SHARED_SECTION).get("run.name") or path.name
    choices = [c for c in (planner_choice(info), section(info, "controller").get("scheme")) if c]
    return f"{name} ({', '.join(str(c) for c in choices)})" if choices else str(name)


IDENTIFIER_KINDS = ("sw_rls", "forgetting", "rls_forgetting", "rls")
IDENTIFYING_READINGS = ("theta", "payload")


def identifier_kind(info: dict[str, Any] | None) -> str | None:
    """Which online identifier the planner ran (rls, forgetting, sw_rls), from run_info.

    The planner schema (params/planner_schema.py) always carries ``identifier.kind``, but only
    ``kind: arns`` with ``reading: theta|payload`` identifies anything; other planners report
    None. Without those keys (another schema), any identifier-named value is taken.
    """
    planner = section(info, "planner")
    ident = planner.get("identifier.kind", planner.get("identifier"))
    if "kind" in planner or "reading" in planner:
        if planner.get("kind") != "arns" or planner.get("reading") not in IDENTIFYING_READINGS:
            return None
        return str(ident).lower() if ident else None
    if isinstance(ident, str) and ident.lower() in IDENTIFIER_KINDS:
        return ident.lower()
    for value in planner.values():
        if isinstance(value, str) and value.lower() in IDENTIFIER_KINDS:
            return value.lower()
    return None


def planner_choice(info: dict[str, Any] | None) -> str | None:
    """The planner's kind, with its reading and identifier (e.g. ``arns/theta/sw_rls``)."""
    planner = section(info, "planner")
    parts = [planner.get("kind")]
    if planner.get("kind") == "arns":
        parts.append(planner.get("reading"))
    parts.append(identifier_kind(info))
    parts = [str(p) for p in dict.fromkeys(parts) if p]
    return "/".join(parts) or None
