"""Pictures and worst cases of a finished (or interrupted) sweep, from its results directory.

Per scheme (preset): the joint tracking RMS (worst joint, deg; paper Tables 3/5) and the
spacecraft's mean |omega0| (deg/s; Tables 4/6) against every swept axis, as scatter plots on a
log scale (the spread over unknown payloads spans decades). The worst cases are listed with the
``spacebot-sim`` command that reruns each alone (its -p files and --set overrides).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from spacebot_ros.sweep.case import STATUS_OK, rerun_command
from spacebot_ros.sweep.results import read_rows

RMS = "err_rms_max"
OMEGA = "omega0_mean_abs"
LABELS = {RMS: "joint RMS error, worst joint (deg)", OMEGA: "mean |omega0| (deg/s)"}


def axis_columns(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Swept-parameter columns (``p:<key>``) that hold numbers, in first-seen order."""
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k.startswith("p:") and k not in cols]
    return [c for c in cols if any(isinstance(r.get(c), int | float) and not isinstance(
        r.get(c), bool) for r in rows)]


def _good(value: Any) -> bool:
    return isinstance(value, int | float) and math.isfinite(value)


def scheme_figures(rows: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """One PNG per preset: rows = (RMS, mean |omega0|), columns = swept axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = axis_columns(rows) or ["index"]
    paths = []
    for preset in sorted({r["preset"] for r in rows}):
        sel = [r for r in rows if r["preset"] == preset and r["status"] == STATUS_OK]
        fig, grid = plt.subplots(2, len(axes), figsize=(3.2 * len(axes) + 0.8, 6.0),
                                 squeeze=False, constrained_layout=True)
        for j, col in enumerate(axes):
            for i, metric in enumerate((RMS, OMEGA)):
                ax = grid[i][j]
                pts = [(r[col], r[metric]) for r in sel if _good(r.get(col))
                       and _good(r.get(metric)) and r[metric] > 0]
                if pts:
                    x, y = np.array(pts).T
                    ax.scatter(x, y, s=10, alpha=0.7)
                    ax.set_yscale("log")
                ax.set_xlabel(col.removeprefix("p:"))
                if j == 0:
                    ax.set_ylabel(LABELS[metric])
                ax.grid(True, which="both", alpha=0.3)
        bad = sum(1 for r in rows if r["preset"] == preset and r["status"] != STATUS_OK)
        fig.suptitle(f"{preset}: {len(sel)} cases ok, {bad} not ok")
        path = out / f"sweep_{preset}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def combined_figure(rows: Sequence[dict[str, Any]], out: Path) -> Path:
    """Every preset in one PNG, one colour each: how the schemes compare along each axis."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = axis_columns(rows) or ["index"]
    fig, grid = plt.subplots(2, len(axes), figsize=(3.2 * len(axes) + 0.8, 6.0), squeeze=False,
                             constrained_layout=True)
    for preset in sorted({r["preset"] for r in rows}):
        sel = [r for r in rows if r["preset"] == preset and r["status"] == STATUS_OK]
        for j, col in enumerate(axes):
            for i, metric in enumerate((RMS, OMEGA)):
                pts = [(r[col], r[metric]) for r in sel if _good(r.get(col))
                       and _good(r.get(metric)) and r[metric] > 0]
                if pts:
                    x, y = np.array(pts).T
                    grid[i][j].scatter(x, y, s=10, alpha=0.6, label=preset)
                    grid[i][j].set_yscale("log")
                grid[i][j].set_xlabel(col.removeprefix("p:"))
                grid[i][j].set_ylabel(LABELS[metric] if j == 0 else "")
                grid[i][j].grid(True, which="both", alpha=0.3)
    grid[0][0].legend(fontsize=8)
    path = out / "sweep_schemes.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def worst_cases(rows: Sequence[dict[str, Any]], per_preset: int = 3) -> list[dict[str, Any]]:
    """Per preset: every case not ok, then the ``per_preset`` largest joint RMS."""
    out = []
    for preset in sorted({r["preset"] for r in rows}):
        sel = [r for r in rows if r["preset"] == preset]
        bad = [r for r in sel if r["status"] != STATUS_OK]
        ok = sorted((r for r in sel if r["status"] == STATUS_OK and _good(r.get(RMS))),
                    key=lambda r: -r[RMS])
        out += bad + ok[:per_preset]
    return out


def spread_by_axis(rows: Sequence[dict[str, Any]], axis: str, metric: str = RMS,
                   bins: int = 3) -> list[tuple[str, str, int, float, float, float]]:
    """(preset, bin, n, median, p90, max) of ``metric`` per bin of ``axis``.

    The bin edges are the axis' quantiles over all rows, the same for every preset, so the
    presets are compared on the same payloads.
    """
    xs = [r[axis] for r in rows if _good(r.get(axis))]
    if not xs:
        return []
    edges = np.quantile(xs, np.linspace(0.0, 1.0, bins + 1))
    out = []
    for preset in sorted({r["preset"] for r in rows}):
        pts = [(r[axis], r[metric]) for r in rows if r["preset"] == preset
               and r["status"] == STATUS_OK and _good(r.get(axis)) and _good(r.get(metric))]
        for k in range(bins):
            lo, hi = edges[k], edges[k + 1]
            y = np.array([m for x, m in pts if lo <= x and (x < hi or k == bins - 1)])
            if not len(y):
                continue
            out.append((preset, f"{lo:.3g}-{hi:.3g}", len(y), float(np.median(y)),
                        float(np.percentile(y, 90)), float(y.max())))
    return out


def report(out: str | Path, print_fn=print, per_preset: int = 3) -> list[Path]:
    """Write the PNGs into ``out`` and print the worst cases with their rerun commands."""
    out = Path(out)
    rows = read_rows(out)
    if not rows:
        print_fn(f"spacebot sweep: no finished case in {out}")
        return []
    paths = scheme_figures(rows, out) + [combined_figure(rows, out)]
    print_fn(f"figures: {', '.join(str(p) for p in paths)}")
    axes = axis_columns(rows)
    for axis in axes[:1]:  # the spread along the first swept axis (e.g. payload mass)
        for metric in (RMS, OMEGA):
            print_fn(f"{LABELS[metric]} by {axis.removeprefix('p:')} (same bins for all):")
            print_fn(f"  {'preset':16} {'bin':>14} {'n':>4} {'median':>10} {'p90':>10} "
                     f"{'max':>10}")
            for preset, label, n, med, p90, mx in spread_by_axis(rows, axis, metric):
                print_fn(f"  {preset:16} {label:>14} {n:4d} {med:10.4g} {p90:10.4g} {mx:10.4g}")
    print_fn("worst cases (rerun one alone with the command below it):")
    for r in worst_cases(rows, per_preset):
        what = (f"{r['status']}: {r['message']}" if r["status"] != STATUS_OK else
                f"RMS {r[RMS]:.4g} deg, mean|omega0| {r[OMEGA]:.4g} deg/s, "
                f"sat {r.get('saturated_joint_steps')}")
        axes_txt = ", ".join(f"{a.removeprefix('p:')}={r[a]:.4g}" for a in axes if _good(r.get(a)))
        print_fn(f"  [{r['preset']}] case {r['index']} ({axes_txt}): {what}")
        print_fn(f"    {rerun_command(json.loads(r['files']), json.loads(r['set_args']))}")
    return paths
