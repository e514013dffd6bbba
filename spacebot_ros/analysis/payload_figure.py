"""The planner's payload estimate against the truth (issue 11): ``payload_estimate.png``.

From any bag holding /spacebot/payload_estimate (the node graph's recorder writes it; the S5
controller uses it) and a run_info whose ``plant`` section holds the true payload (mass,
inertia at its CoM, offset beyond the tip of link n, lateral offset): three panels, m, the
first moment m c (x and y, about joint n in link n's frame) and J (the z-inertia about joint
n's axis, the linear parameter the momentum is linear in), estimate and truth. Invalid samples
(warm-up, unphysical) are drawn grey. In the capture scenario the truth is zero before
``payload.capture_time``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.highlevel import AnyReader

from spacebot_ros.analysis.bagread import SHARED_SECTION, RunData, section

TOPIC = "/spacebot/payload_estimate"
MSGTYPE = "spacebot_msgs/msg/PayloadEstimate"
NAME = "payload_estimate"


def read_estimates(bag: Path, max_points: int = 4000) -> np.ndarray | None:
    """(t, m, m c_x, m c_y, J, valid) rows, decimated to about ``max_points``; None if absent."""
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == TOPIC and c.msgtype == MSGTYPE]
        if not conns:
            return None
        step = max(1, sum(c.msgcount for c in conns) // max_points)
        rows = []
        for k, (conn, t_ns, raw) in enumerate(reader.messages(connections=conns)):
            if k % step:
                continue
            m = reader.deserialize(raw, conn.msgtype)
            rows.append((t_ns * 1e-9, m.mass, *m.first_moment, m.inertia, float(m.valid)))
    return np.array(rows) if rows else None


def truth(info: dict[str, Any] | None) -> tuple[np.ndarray, float] | None:
    """((m, m c_x, m c_y, J) of the true payload, capture time or 0); None if not in run_info."""
    plant, shared = section(info, "plant"), section(info, SHARED_SECTION)
    try:
        m = float(plant["payload.mass"])
        i_cm = float(plant["payload.inertia"])
        cx = float(shared["robot.links.a"][-1]) + float(shared["robot.links.b"][-1]) + float(
            plant["payload.offset"])
        cy = float(plant.get("payload.lateral_offset", 0.0))
        mode = str(plant.get("payload.mode", "attached"))
    except (KeyError, TypeError, ValueError, IndexError):
        return None
    if mode == "none":
        return np.zeros(4), 0.0
    t_cap = float(plant.get("payload.capture_time", 0.0)) if mode == "capture" else 0.0
    return np.array([m, m * cx, m * cy, i_cm + m * (cx * cx + cy * cy)]), t_cap


def write_payload_figure(
    runs: Sequence[RunData], out_dir: Path, dpi: int = 120
) -> tuple[Path | None, list[str]]:
    """``<out_dir>/payload_estimate.png`` for the runs that carry the topic and the truth."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    data = []
    notes: list[str] = []
    for run in runs:
        est = read_estimates(run.path)
        if est is None:
            continue
        tr = truth(run.info)
        if tr is None:
            notes.append(f"{run.label}: {NAME} figure skipped, run_info holds no true payload")
            continue
        data.append((run.label, est, tr))
    if not data:
        return None, notes
    fig = Figure(figsize=(9, 8))
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    titles = ("mass m (kg)", "first moment m c (kg m), about joint n", "J about joint n (kg m²)")
    for label, est, (pi, t_cap) in data:
        t, valid = est[:, 0], est[:, 5] > 0.5
        for ax, cols, title in zip(axes, ((1,), (2, 3), (4,)), titles, strict=True):
            for c in cols:
                y = np.where(valid, est[:, c], np.nan)
                ax.plot(t, y, lw=1.0, label=f"{label}: estimate" + (" x y"[c - 1] if
                                                                    len(cols) > 1 else ""))
                ax.plot(t, np.where(t >= t_cap, pi[c - 1], 0.0), "k--", lw=0.8)
                ax.plot(t[~valid], est[~valid, c], ".", color="0.7", ms=1)
            ax.set_ylabel(title)
    axes[0].legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle("Payload estimate (planner → S5) vs truth (dashed); grey: invalid")
    path = Path(out_dir) / f"{NAME}.png"
    fig.savefig(path, dpi=dpi)
    return path, notes
