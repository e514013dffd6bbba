"""The paper's figures (Section 6, Figs. 6-9) and two more, as PNG, from analysed runs.

Figures are built on ``matplotlib.figure.Figure`` with the Agg canvas, never through pyplot:
no display, no global figure state, usable from any process (headless CI, a ROS node). Every
function returns the Figure (or None with the reason it was skipped), so a test can check the
plotted arrays instead of pixels. Lines are labelled with the run's name; each run keeps its
colour across figures.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless; harmless if pyplot was never imported

from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from spacebot_ros.analysis.bagread import IDENTIFIER_KINDS, RunData, identifier_kind  # noqa: E402

COLORS = (
    "tab:blue",
    "tab:orange",
    "tab:green",
    "tab:red",
    "tab:purple",
    "tab:brown",
    "tab:pink",
    "tab:gray",
    "tab:olive",
    "tab:cyan",
)


@dataclass
class FigureResult:
    """A built figure, or why there is none."""

    name: str
    figure: Figure | None
    notes: list[str]


def _new(rows: int, title: str) -> tuple[Figure, list]:
    fig = Figure(figsize=(9.0, 1.2 + 2.1 * rows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(rows, 1, i + 1) for i in range(rows)]
    for ax in axes[1:]:
        ax.sharex(axes[0])
    fig.suptitle(title)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    axes[-1].set_xlabel("time t [s]")
    return fig, axes


def _color(runs: Sequence[RunData], run: RunData) -> str:
    return COLORS[[id(r) for r in runs].index(id(run)) % len(COLORS)]


def _window(ax, run: RunData) -> None:
    lo, hi = run.window
    ax.axvspan(lo, hi, color="0.95", zorder=0, label="_nolegend_")
    ax.set_title(f"shaded: metrics window {lo:g}–{hi:g} s", fontsize="small", loc="right")


def _per_joint(
    runs: Sequence[RunData],
    key: str,
    title: str,
    ylabel: str,
    name: str,
    shade: bool,
    what: str,
    label: Callable[[RunData], str] = lambda r: r.label,
    palette: Sequence[RunData] | None = None,
) -> FigureResult:
    """One subplot per joint, one line per run, for series ``key`` (channels = joints)."""
    have = [r for r in runs if key in r.series]
    notes = [f"no {what} in {r.path}" for r in runs if key not in r.series]
    if not have:
        return FigureResult(name, None, notes)
    n = max(r.series[key][1].shape[1] for r in have)
    names = next(r.joint_names for r in have if len(r.joint_names) == n)
    fig, axes = _new(n, title)
    for j, ax in enumerate(axes):
        if shade:
            _window(ax, have[0])
        for run in have:
            t, x = run.series[key]
            if j < x.shape[1]:
                ax.plot(t, x[:, j], color=_color(palette or runs, run), lw=0.8, label=label(run))
        ax.set_ylabel(ylabel.format(i=j + 1, name=names[j] if j < len(names) else j + 1))
    axes[0].legend(loc="best", fontsize="small")
    return FigureResult(name, fig, notes)


def fig6_momentum(runs: Sequence[RunData]) -> FigureResult:
    """Fig. 6: total linear and angular momentum (Eq. 10), from the bag's momentum topic."""
    name = "fig6_momentum"
    have = [r for r in runs if "momentum" in r.series]
    notes = [f"no momentum data in {r.path}" for r in runs if "momentum" not in r.series]
    if not have:
        return FigureResult(name, None, notes)
    fig, (ax_p, ax_l) = _new(2, "Fig. 6  Total linear / angular momentum of the system")
    for run in have:
        t, x = run.series["momentum"]
        c = _color(runs, run)
        ax_p.plot(t, x[:, 0], color=c, lw=1.0, label=f"{run.label}: $P_x$")
        ax_p.plot(t, x[:, 1], color=c, lw=1.0, ls="--", label=f"{run.label}: $P_y$")
        ax_l.plot(t, x[:, 2], color=c, lw=1.0, label=f"{run.label}: $L$ about CoM")
        ax_l.plot(t, x[:, 3], color=c, lw=1.0, ls="--", label=f"{run.label}: $L$ about origin")
    ax_p.set_ylabel("linear momentum P [kg·m/s]")
    ax_l.set_ylabel("angular momentum L [kg·m²/s]")
    ax_p.legend(loc="best", fontsize="small")
    ax_l.legend(loc="best", fontsize="small")
    return FigureResult(name, fig, notes)


def _planner_identifier(run: RunData) -> str | None:
    """The run's identifier: its run_info's planner section decides; else the topic's kind."""
    if run.planner:
        return identifier_kind(run.info)
    meta = str(run.metrics.get("identifier", {}).get("kind", "")).lower()
    return meta if meta in IDENTIFIER_KINDS else None


def fig7_planned_joint_rates(runs: Sequence[RunData]) -> FigureResult:
    """Fig. 7: planned joint rates q̇_d of the reactionless planner under RLS vs SW-RLS."""
    name = "fig7_planned_joint_rates"
    chosen = [r for r in runs if _planner_identifier(r) is not None]
    if not chosen:
        return FigureResult(
            name,
            None,
            [
                "Fig. 7 skipped: no run's planner uses an RLS-family "
                "identifier (rls, sw_rls) by its run_info"
            ],
        )
    return _per_joint(
        chosen,
        "qd_d_rad_s",
        "Fig. 7  Adaptive reactionless path planning: planned joint rates",
        "$\\dot q_{{d,{i}}}$ [rad/s]",
        name,
        False,
        "reference (q̇_d)",
        label=lambda r: f"{r.label} [{_planner_identifier(r)}]",
        palette=runs,
    )


def fig7_theta_hat(runs: Sequence[RunData]) -> FigureResult:
    """Fig. 7 (companion): the identifier's estimate Θ̂ (Eq. 16), when the bag carries it."""
    name = "fig7_theta_hat"
    have = [r for r in runs if "theta_hat" in r.series]
    if not have:
        return FigureResult(name, None, [])
    fig, (ax,) = _new(1, "Fig. 7  Identified coefficients $\\hat\\Theta$ (Eq. 16)")
    styles = ("-", "--", ":", "-.")
    for run in have:
        t, x = run.series["theta_hat"]
        meta = run.metrics.get("identifier", {})
        cols = int(meta.get("cols") or 1)
        for k in range(x.shape[1]):
            ax.plot(
                t,
                x[:, k],
                color=_color(runs, run),
                lw=0.8,
                ls=styles[k % len(styles)],
                label=f"{run.label}: $\\hat\\Theta_{{{k // cols + 1},{k % cols + 1}}}$",
            )
    ax.set_ylabel("$\\hat\\Theta$ [regression units]")
    ax.legend(loc="best", fontsize="x-small", ncols=2)
    return FigureResult(name, fig, [])


def fig8_tracking_error(runs: Sequence[RunData]) -> FigureResult:
    """Fig. 8: position tracking error e = θ − q_d of each joint, one line per scheme."""
    return _per_joint(
        runs,
        "tracking_error_deg",
        "Fig. 8  Position tracking error of each joint controller",
        "$e_{i}$ ({name}) [deg]",
        "fig8_tracking_error",
        True,
        "tracking error (joint_states + reference)",
    )


def fig9_spacecraft_angular_velocity(runs: Sequence[RunData]) -> FigureResult:
    """Fig. 9: spacecraft angular velocity ω0, one line per scheme."""
    name = "fig9_spacecraft_angular_velocity"
    have = [r for r in runs if "omega0_deg_s" in r.series]
    notes = [f"no base_twist in {r.path}" for r in runs if "omega0_deg_s" not in r.series]
    if not have:
        return FigureResult(name, None, notes)
    fig, (ax,) = _new(1, "Fig. 9  Angular velocity of the spacecraft")
    _window(ax, have[0])
    for run in have:
        t, x = run.series["omega0_deg_s"]
        ax.plot(t, x[:, 0], color=_color(runs, run), lw=0.8, label=run.label)
    ax.set_ylabel("$\\omega_0$ [deg/s]")
    ax.legend(loc="best", fontsize="small")
    return FigureResult(name, fig, notes)


def base_attitude(runs: Sequence[RunData]) -> FigureResult:
    """Base attitude α(t) (unwrapped), what the reactionless planner tries to hold."""
    name = "base_attitude"
    have = [r for r in runs if "alpha_deg" in r.series]
    notes = [f"no base_pose in {r.path}" for r in runs if "alpha_deg" not in r.series]
    if not have:
        return FigureResult(name, None, notes)
    fig, (ax,) = _new(1, "Spacecraft attitude")
    for run in have:
        t, x = run.series["alpha_deg"]
        ax.plot(t, x[:, 0], color=_color(runs, run), lw=1.0, label=run.label)
    ax.set_ylabel("attitude $\\alpha$ [deg]")
    ax.legend(loc="best", fontsize="small")
    return FigureResult(name, fig, notes)


def joint_torques(runs: Sequence[RunData]) -> FigureResult:
    """Commanded joint torques (torque_cmd; applied effort when there is no command topic)."""
    return _per_joint(
        runs,
        "torque_nm",
        "Joint torques",
        "$\\tau_{i}$ ({name}) [N·m]",
        "joint_torques",
        False,
        "torques",
    )


FIGURES: tuple[Callable[[Sequence[RunData]], FigureResult], ...] = (
    fig6_momentum,
    fig7_planned_joint_rates,
    fig7_theta_hat,
    fig8_tracking_error,
    fig9_spacecraft_angular_velocity,
    base_attitude,
    joint_torques,
)


def build_figures(runs: Sequence[RunData]) -> list[FigureResult]:
    """Every figure that the given runs have data for (and notes for those they lack)."""
    return [make(runs) for make in FIGURES]


def write_figures(
    runs: Sequence[RunData], out_dir: str | Path, dpi: int = 120
) -> tuple[dict[str, Path], list[str]]:
    """Write ``<out_dir>/<figure>.png``; returns the files written and the skip notes."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    notes: list[str] = []
    for res in build_figures(runs):
        notes.extend(res.notes)
        if res.figure is None:
            continue
        path = out / f"{res.name}.png"
        res.figure.savefig(path, dpi=dpi)
        paths[res.name] = path
    return paths, notes
