"""One sweep case in the in-process simulator, turned into one flat result row.

The simulator is step for step the node graph's lockstep loop, so a sweep needs no DDS. A
case never fails the sweep: a diverging run (non-finite state or metrics, or |omega0| past
``DIVERGED_OMEGA``) or a raising one becomes a row with its status and message. The row holds
every metric of the paper's Tables 3-6 (per-joint mean and RMS tracking error, the spacecraft's
omega0 statistics), the saturation count, the momentum drift (Eq. 10's conservation check),
wall time and real-time factor, plus the full metrics as JSON for exact comparison. A URDF
robot's case (docs/robots.md) has |omega0| in the omega0 columns, each world axis in
``omega0_<stat>_x/y/z``, and the attitude's rotation angle as ``attitude_change_deg`` (also
``alpha_drift_deg``, the column the report reads for the base's drift).
"""

from __future__ import annotations

import json
import math
import os
import shlex
import socket
import time
import traceback
from pathlib import Path
from typing import Any

from spacebot_ros.metrics import base_turn
from spacebot_ros.sweep.spec import Case

STATUS_OK = "ok"
STATUS_DIVERGED = "diverged"
STATUS_ERROR = "error"
DIVERGED_OMEGA = 10.0  # rad/s: a spacecraft spinning this fast has left the paper's regime
STATS = ("mean", "mean_abs", "rms", "max_abs")
PAYLOAD_MASS = "payload_mass_kg"  # the object's mass in the case, 0 without one


class Diverged(RuntimeError):
    """Raised from the progress hook to stop a run that has left any physical regime."""


def _watch(t: float, duration: float, rtf: float, omega: float) -> None:
    del duration, rtf
    if not math.isfinite(omega) or abs(omega) > DIVERGED_OMEGA:
        raise Diverged(f"|omega0| = {omega!r} rad/s at t = {t:.3f} s")


def metric_columns(metrics: dict[str, Any], drift: dict[str, float]) -> dict[str, Any]:
    """The metrics flattened into scalar columns (err_rms_j1 ..., omega0_mean_abs, ...)."""
    out: dict[str, Any] = {}
    err = metrics["tracking_error_deg"]
    for stat in STATS:
        for i, x in enumerate(err[stat]):
            out[f"err_{stat}_j{i + 1}"] = float(x)
        out[f"err_{stat}_max"] = float(max(err[stat])) if err["count"] else math.nan
    spatial = "attitude_change_deg" in metrics  # a URDF robot: a 3-D base (docs/robots.md)
    # the report's omega0 columns: omega0 of the planar base, |omega0| of a 3-D one
    om, _turn = base_turn(metrics)
    for stat in STATS:
        out[f"omega0_{stat}"] = float(om[stat][0])
    out["window_samples"] = int(err["count"])
    if spatial:  # per world axis, and the attitude's rotation angle as its drift
        for stat in STATS:
            for axis, x in zip("xyz", metrics["omega0_deg_s"][stat], strict=True):
                out[f"omega0_{stat}_{axis}"] = float(x)
        out["attitude_change_deg"] = float(metrics["attitude_change_deg"])
        out["alpha_drift_deg"] = out["attitude_change_deg"]
    else:
        out["final_alpha_deg"] = float(metrics["final_alpha_deg"])
        out["alpha_drift_deg"] = float(metrics["alpha_drift_deg"])
    out["saturated_joint_steps"] = int(metrics["saturated_joint_steps"])
    for key, value in drift.items():
        out[f"momentum_drift_{key}"] = float(value)
    return out


def _finite(cols: dict[str, Any]) -> bool:
    return all(math.isfinite(v) for v in cols.values() if isinstance(v, float))


def rerun_command(files: list[str], set_args: list[str]) -> str:
    """The ``spacebot-sim`` command line that runs one case alone."""
    parts = ["spacebot-sim"] + [a for f in files for a in ("-p", f)]
    parts += [a for s in set_args for a in ("--set", s)]
    return " ".join(shlex.quote(p) for p in parts)


def payload_mass(case: Case) -> float:
    """The captured object's mass in this case (kg); 0 with ``payload.mode: none``.

    The report bins on this, not on the drawn ``payload.mass``, so the no-payload cases of a
    spec that draws the mode sit at 0 kg whatever mass was drawn beside them (unused there).
    """
    plant = case.params.values.get("plant", {})
    return 0.0 if plant.get("payload.mode") == "none" else float(plant.get("payload.mass", 0.0))


def _base_row(case: Case) -> dict[str, Any]:
    return {
        "case_id": case.case_id, "index": case.index, "preset": case.preset,
        PAYLOAD_MASS: payload_mass(case),
        # list values (per-joint gains) as JSON text: one scalar per cell, CSV-safe
        **{f"p:{k}": json.dumps(v) if isinstance(v, list) else v for k, v in case.axes.items()},
        "host": socket.gethostname(), "pid": os.getpid(),
        "files": json.dumps(list(case.files)), "set_args": json.dumps(case.set_arguments()),
    }


def failed_row(case: Case, message: str) -> dict[str, Any]:
    """The row of a case whose task itself failed (its workers kept dying on it)."""
    return {**_base_row(case), "status": STATUS_ERROR, "message": message}


def run_case(case: Case, bag_root: str | None = None) -> dict[str, Any]:
    """Run ``case`` to the end; return its row (never raises for a failing run)."""
    from spacebot_ros.sim.simulator import Simulator

    row = _base_row(case)
    start = time.perf_counter()
    cpu0 = time.thread_time()  # the case's own CPU: wall / cpu tells how loaded the host was
    try:
        sim = Simulator(case.params)
        duration = sim.steps * sim.dt
        # One directory per case: two workers starting the same scenario in the same second
        # would otherwise race for one run id.
        root = None if bag_root is None else str(Path(bag_root) / case.case_id)
        result = sim.run(root, progress=_watch, progress_every=0.25)
    except Diverged as exc:
        row.update(status=STATUS_DIVERGED, message=str(exc))
    except Exception as exc:  # noqa: BLE001 - a raising case is a row, never a sweep failure
        last = traceback.extract_tb(exc.__traceback__)[-1]
        row.update(status=STATUS_ERROR, message=f"{type(exc).__name__}: {exc} "
                   f"({Path(last.filename).name}:{last.lineno})")
    else:
        cols = metric_columns(result.metrics, result.momentum_drift)
        finite = _finite(cols) or cols["window_samples"] == 0
        row.update(cols)
        row.update(
            status=STATUS_OK if finite else STATUS_DIVERGED,
            message="" if finite else "non-finite metrics",
            metrics_json=json.dumps({"metrics": result.metrics,
                                     "momentum_drift": result.momentum_drift}),
            sim_time_s=duration, bag=str(result.bag) if result.bag else "",
            sim_wall_time_s=result.wall_time,
            rtf=result.real_time_factor)
    row["wall_time_s"] = time.perf_counter() - start
    row["cpu_time_s"] = time.thread_time() - cpu0
    row.setdefault("message", "")
    return row
