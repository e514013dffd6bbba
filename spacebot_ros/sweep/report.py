"""Pictures, binned tables and worst cases of a finished (or interrupted) sweep.

Per scheme (preset): the joint tracking RMS (worst joint, deg; paper Tables 3/5) and the
spacecraft's mean |omega0| (deg/s; Tables 4/6) against every swept axis, on a log scale (the
spread over unknown payloads spans decades). The payload's mass is read from the case
(``payload_mass_kg``: 0 when the case has no payload), so a spec that draws
``payload.mode: none`` puts those cases at 0 kg, in a bin of their own, and hides them on the
axes that only mean something with a payload (offset, inertia). Categorical draws (strings,
per-joint lists) get categorical axes. The tables give median / p90 / max per bin of the
first axis (the mass when there is one), the same bins for every scheme, so the schemes are
compared on the same payloads; the worst cases come with the ``spacebot-sim`` command that
reruns each alone.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from spacebot_ros.sweep.case import PAYLOAD_MASS, STATUS_OK, rerun_command
from spacebot_ros.sweep.results import read_rows

RMS = "err_rms_max"
OMEGA = "omega0_mean_abs"
METRICS = (RMS, OMEGA)
LABELS = {RMS: "joint RMS error, worst joint (deg)", OMEGA: "mean |omega0| (deg/s)"}
MASS_KEYS = ("p:plant:payload.mass", "p:plant:payload.mode")
# meaningful only with a payload: hidden on these axes for the cases without one
PAYLOAD_SHAPE = re.compile(r"^p:plant:payload\.(?!mode$)")
NONE_BIN = "0 (none)"
UNIT = re.compile(r"^[A-Za-z]{1,3}(?:[ /*^.]+[A-Za-z0-9^]{1,3})*$")
SEED = re.compile(r"seed$")  # random-number seeds: in the tables, not in the figures
# a URDF robot's 3-D payload axes (sweep/vector_draws.py), drawn by one number each: the CoM's
# distance from the tip frame's origin and the largest principal moment; the orientation of
# the principal axes has no trend to see (like a seed)
VECTOR_SUMMARY = {"p:plant:payload.com": ("|payload.com|", "m", np.linalg.norm),
                  "p:plant:payload.inertia_xyz": ("max payload.inertia_xyz", "kg m^2", max)}
NO_FIGURE = re.compile(r"seed$|^p:plant:payload\.rpy$")


def _good(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def axis_columns(rows: Sequence[dict[str, Any]]) -> list[str]:
    """Swept axes, first-seen order; the case's payload mass first when the mass or the mode
    is swept (it replaces the drawn ``payload.mass``, which means nothing without a payload)."""
    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k.startswith("p:") and k not in cols]
    cols = [c for c in cols if any(r.get(c) is not None for r in rows)]
    if any(c in cols for c in MASS_KEYS) and any(_good(r.get(PAYLOAD_MASS)) for r in rows):
        cols = [PAYLOAD_MASS] + [c for c in cols if c != MASS_KEYS[0]]
    return cols


def figure_axes(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The axes drawn: every swept one but random-number seeds and a payload's orientation
    (no trend to see there)."""
    return [c for c in axis_columns(rows) if not NO_FIGURE.search(c)] or ["index"]


def categorical(rows: Sequence[dict[str, Any]], col: str) -> bool:
    """An axis whose values are not all numbers (a choice of strings or of lists)."""
    vals = [axis_value(r, col) for r in rows if axis_value(r, col) is not None]
    return bool(vals) and not all(_good(v) for v in vals)


def axis_value(row: dict[str, Any], col: str) -> Any:
    """The row's value on an axis; None where it means nothing (shape without a payload)."""
    if PAYLOAD_SHAPE.match(col) and row.get(PAYLOAD_MASS) == 0.0:
        return None
    value = row.get(col)
    if col in VECTOR_SUMMARY:
        vec = json.loads(value) if isinstance(value, str) else value  # the table holds JSON
        if isinstance(vec, list) and vec and all(map(_good, vec)):
            return float(VECTOR_SUMMARY[col][2](np.asarray(vec, float)))
    return value


def _unit(key: str) -> str:
    """The unit a parameter's schema description gives in parentheses, if any."""
    from spacebot_ros.params.schema import SCHEMA, SHARED

    section, name = key.split(":", 1) if ":" in key else (SHARED, key)
    spec = SCHEMA.get(section, {}).get(name)
    for group in re.findall(r"\(([^()]*)\)", spec.description if spec else ""):
        if UNIT.match(group):  # "kg", "m", "kg m^2", "rad/s"; not "(the paper)"
            return group
    return ""


def axis_label(col: str) -> str:
    if col == PAYLOAD_MASS:
        return "payload mass (kg; 0 = no payload)"
    if col in VECTOR_SUMMARY:
        name, unit, _ = VECTOR_SUMMARY[col]
        return f"{name} ({unit})"
    key = col.removeprefix("p:")
    unit = _unit(key)
    return key + (f" ({unit})" if unit else "")


def _nice_step(span: float, bins: int) -> float:
    raw = span / max(bins, 1)
    mag = 10.0 ** math.floor(math.log10(raw)) if raw > 0 else 1.0
    return next(m * mag for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * mag >= raw * 0.999)


def bin_edges(rows: Sequence[dict[str, Any]], axis: str, bins: int = 3
              ) -> list[tuple[str, float, float]]:
    """(label, low, high) bins of ``axis``: for the payload mass a bin of its own for the
    cases without one, then round equal-width bins (10 kg over 0-50 kg); else quantiles."""
    xs = np.array([axis_value(r, axis) for r in rows if _good(axis_value(r, axis))])
    if not len(xs):
        return []
    if axis == PAYLOAD_MASS:
        out = [(NONE_BIN, 0.0, 0.0)] if (xs == 0).any() else []
        pos = xs[xs > 0]
        if len(pos):
            step = _nice_step(float(pos.max()), 5)
            top = step * math.ceil(float(pos.max()) / step - 1e-9)
            edges = np.arange(0.0, top + step / 2, step)
            out += [(f"{lo:g}-{hi:g}", lo, hi) for lo, hi in zip(edges[:-1], edges[1:],
                                                                  strict=True)]
        return out
    q = np.quantile(xs, np.linspace(0.0, 1.0, bins + 1))
    return [(f"{lo:.3g}-{hi:.3g}", float(lo), float(hi)) for lo, hi in zip(q[:-1], q[1:],
                                                                          strict=True)]


def _in_bin(x: float, lo: float, hi: float, last: bool, label: str) -> bool:
    if label == NONE_BIN:
        return x == 0.0
    if lo == 0.0 and x == 0.0 and label != NONE_BIN:
        return False  # the none bin holds the zeros
    return lo <= x and (x < hi or (last and x <= hi))


def spread_by_axis(rows: Sequence[dict[str, Any]], axis: str, metric: str = RMS,
                   bins: int = 3) -> list[tuple[str, str, int, float, float, float]]:
    """(preset, bin, n, median, p90, max) of ``metric`` per bin of ``axis`` (``bin_edges``)."""
    edges = bin_edges(rows, axis, bins)
    out = []
    for preset in sorted({r["preset"] for r in rows}):
        pts = [(axis_value(r, axis), r[metric]) for r in rows if r["preset"] == preset
               and r["status"] == STATUS_OK and _good(axis_value(r, axis))
               and _good(r.get(metric))]
        for k, (label, lo, hi) in enumerate(edges):
            y = np.array([m for x, m in pts if _in_bin(x, lo, hi, k == len(edges) - 1, label)])
            if len(y):
                out.append((preset, label, len(y), float(np.median(y)),
                            float(np.percentile(y, 90)), float(y.max())))
    return out


def _log_axis(ax: Any, values: np.ndarray) -> None:
    """Log y with plain-number labels: 1-2-5 ticks over <= 1.5 decades, 1-3 over <= 3.5,
    decades beyond (about 8 labels at most; unlabelled minor ticks at every integer)."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    ax.set_yscale("log")
    lo, hi = float(values.min()), float(values.max())
    decades = math.log10(hi / lo) if lo > 0 else 9.0
    subs = (1.0, 2.0, 5.0) if decades <= 1.5 else (1.0, 3.0) if decades <= 3.5 else (1.0,)
    ax.yaxis.set_major_locator(LogLocator(base=10.0, subs=subs))
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_locator(LogLocator(base=10.0, subs=np.arange(2, 10) * 1.0))
    ax.yaxis.set_minor_formatter(NullFormatter())


def _points(rows: Sequence[dict[str, Any]], col: str, metric: str) -> list[tuple[Any, float]]:
    return [(axis_value(r, col), r[metric]) for r in rows if r["status"] == STATUS_OK
            and axis_value(r, col) is not None and _good(r.get(metric)) and r[metric] > 0]


def _draw(fig: Any, rows: Sequence[dict[str, Any]], presets: Sequence[str], title: str) -> None:
    """The grid of panels: rows = the two metrics, columns = the swept axes (mass wider)."""
    axes = figure_axes(rows)
    colours = {p: f"C{i}" for i, p in enumerate(presets)}
    cats = {c: sorted({json.dumps(axis_value(r, c)) if not isinstance(axis_value(r, c), str)
                       else axis_value(r, c) for r in rows if axis_value(r, c) is not None})
            for c in axes if categorical(rows, c)}
    ratios = [2.2 if c == PAYLOAD_MASS else 1.0 for c in axes]
    grid = fig.subplots(2, len(axes), squeeze=False, sharey="row",
                        gridspec_kw={"width_ratios": ratios})
    rng = np.random.default_rng(0)  # jitter on categorical axes, the same every report
    for i, metric in enumerate(METRICS):
        every = np.array([y for _, y in _points(rows, axes[0], metric)] or [1.0])
        for j, col in enumerate(axes):
            ax = grid[i][j]
            for k, preset in enumerate(presets):
                pts = _points([r for r in rows if r["preset"] == preset], col, metric)
                if not pts:
                    continue
                xs, ys = [p[0] for p in pts], np.array([p[1] for p in pts])
                if col in cats:
                    where = {c: n for n, c in enumerate(cats[col])}
                    dodge = (k - (len(presets) - 1) / 2) * 0.8 / max(len(presets), 1)
                    x = np.array([where[v if isinstance(v, str) else json.dumps(v)]
                                  for v in xs], float) + dodge + rng.uniform(
                                      -0.08, 0.08, len(xs))
                else:
                    x = np.array(xs, float)
                ax.scatter(x, ys, s=9, alpha=0.55, color=colours[preset], label=preset,
                           linewidths=0)
                if col == PAYLOAD_MASS:  # the binned median, the tables' middle column
                    stats = [(lo, hi, med) for p, lab, _, med, _, _ in
                             spread_by_axis(rows, col, metric) if p == preset
                             for b_lab, lo, hi in bin_edges(rows, col) if b_lab == lab]
                    for lo, hi, med in stats:
                        ax.plot([lo - 0.6, hi + 0.6] if lo == hi else [lo, hi], [med, med],
                                color=colours[preset], lw=2.2, alpha=0.9)
            _log_axis(ax, every)
            if col in cats:
                ax.set_xticks(range(len(cats[col])), cats[col])
                ax.set_xlim(-0.6, len(cats[col]) - 0.4)
            ax.set_xlabel(axis_label(col) if col != "index" else "case")
            ax.set_ylabel(LABELS[metric] if j == 0 else "")
            ax.grid(True, which="major", alpha=0.35)
            ax.grid(True, which="minor", alpha=0.12)
    handles = [grid[0][0].scatter([], [], s=30, color=colours[p], label=p) for p in presets]
    if any(c == PAYLOAD_MASS for c in axes):
        from matplotlib.lines import Line2D

        handles.append(Line2D([], [], color="0.3", lw=2.2, label="bin median"))
    fig.legend(handles=handles, loc="outside lower center", ncol=len(handles), frameon=False)
    fig.suptitle(title)


def _title(rows: Sequence[dict[str, Any]], presets: Sequence[str]) -> str:
    ok = sum(1 for r in rows if r["status"] == STATUS_OK and r["preset"] in presets)
    bad = sum(1 for r in rows if r["status"] != STATUS_OK and r["preset"] in presets)
    return (f"{', '.join(presets)}: worst-joint RMS tracking error and mean |omega0| per case "
            f"({ok} cases ok, {bad} not ok)")


def _figure(rows: Sequence[dict[str, Any]], presets: Sequence[str], path: Path,
            title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n_axes = len(figure_axes(rows))
    fig = plt.figure(figsize=(3.0 * n_axes + 4.5, 7.0), layout="constrained")
    _draw(fig, [r for r in rows if r["preset"] in presets], presets, title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def scheme_figures(rows: Sequence[dict[str, Any]], out: Path) -> list[Path]:
    """One PNG per preset: rows = (RMS, mean |omega0|), columns = swept axes."""
    return [_figure(rows, [p], out / f"sweep_{p}.png", _title(rows, [p]))
            for p in sorted({r["preset"] for r in rows})]


def combined_figure(rows: Sequence[dict[str, Any]], out: Path, name: str = "") -> Path:
    """Every preset in one PNG, one colour each: how the schemes compare along each axis."""
    presets = sorted({r["preset"] for r in rows})
    title = f"sweep {name}: " if name else "sweep: "
    return _figure(rows, presets, out / "sweep_schemes.png", title + _title(rows, presets))


def worst_cases(rows: Sequence[dict[str, Any]], per_preset: int = 3) -> list[dict[str, Any]]:
    """Per preset: every case not ok, then the ``per_preset`` largest joint RMS and the
    ``per_preset`` largest mean |omega0| (a case worst on both listed once): a scheme can
    track well and still turn the base (S5 without a payload)."""
    out = []
    for preset in sorted({r["preset"] for r in rows}):
        sel = [r for r in rows if r["preset"] == preset]
        out += [r for r in sel if r["status"] != STATUS_OK]
        seen: set[str] = set()
        for metric in METRICS:
            ok = sorted((r for r in sel if r["status"] == STATUS_OK and _good(r.get(metric))),
                        key=lambda r, m=metric: -r[m])
            for r in ok[:per_preset]:
                if r["case_id"] not in seen:
                    seen.add(r["case_id"])
                    out.append(r)
    return out


def spread_table(rows: Sequence[dict[str, Any]], axis: str, metric: str) -> list[str]:
    """Markdown: one line per preset, one column per bin, cells median / p90 / max (n)."""
    edges = [b[0] for b in bin_edges(rows, axis)]
    cells = {(p, b): f"{med:.3g} / {p90:.3g} / {mx:.3g} ({n})"
             for p, b, n, med, p90, mx in spread_by_axis(rows, axis, metric)}
    presets = sorted({r["preset"] for r in rows})
    lines = [f"{LABELS[metric]} by {axis_label(axis)}: median / p90 / max (n)",
             "| scheme | " + " | ".join(edges) + " |", "|---" * (len(edges) + 1) + "|"]
    lines += [f"| {p} | " + " | ".join(cells.get((p, b), "-") for b in edges) + " |"
              for p in presets]
    return lines


def _case_text(r: dict[str, Any], axes: Sequence[str]) -> str:
    parts = []
    for a in axes:
        v = axis_value(r, a)
        name = "mass" if a == PAYLOAD_MASS else VECTOR_SUMMARY[a][0] if a in VECTOR_SUMMARY \
            else a.removeprefix("p:").split(":", 1)[-1]
        if isinstance(v, int) and not isinstance(v, bool):
            parts.append(f"{name}={v}")
        elif _good(v):
            parts.append(f"{name}={v:.4g}")
        elif isinstance(v, str):
            parts.append(f"{name}={v}")
    return ", ".join(parts)


def report(out: str | Path, print_fn: Callable[[str], Any] = print,
           per_preset: int = 3) -> list[Path]:
    """Write the PNGs into ``out``; print the binned tables and the worst cases with their
    rerun commands."""
    from spacebot_ros.sweep.results import read_info

    out = Path(out)
    rows = read_rows(out)
    if not rows:
        print_fn(f"spacebot sweep: no finished case in {out}")
        return []
    name = str(read_info(out).get("spec", {}).get("name", ""))
    paths = scheme_figures(rows, out) + [combined_figure(rows, out, name)]
    print_fn(f"figures: {', '.join(str(p) for p in paths)}")
    axes = axis_columns(rows)
    numeric = [a for a in axes if not categorical(rows, a)]
    for axis in numeric[:1]:  # the first numeric axis: the payload mass when it is swept
        for metric in METRICS:
            for line in spread_table(rows, axis, metric):
                print_fn(line)
            print_fn("")
    print_fn("worst cases (rerun one alone with the command below it):")
    for r in worst_cases(rows, per_preset):
        what = (f"{r['status']}: {r['message']}" if r["status"] != STATUS_OK else
                f"RMS {r[RMS]:.4g} deg, mean|omega0| {r[OMEGA]:.4g} deg/s, "
                f"sat {r.get('saturated_joint_steps')}")
        print_fn(f"  [{r['preset']}] case {r['index']} ({_case_text(r, axes)}): {what}")
        print_fn(f"    {rerun_command(json.loads(r['files']), json.loads(r['set_args']))}")
    return paths
