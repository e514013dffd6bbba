"""``spacebot compare``'s tables: the paper's Tables 3-6 per setting, ours beside the paper's,
the paper's qualitative claims evaluated on our numbers, and the CSV / JSON outputs.

A URDF robot's runs (``robot`` set in a result: config/robots/<name>.yaml among the scenario
files, docs/robots.md) have no paper values: the paper's numbers are for its planar 4-joint
robot. Their tables hold one row per joint of the robot and, for the base, the mean and RMS of
|omega0| (the 3-D angular velocity's norm) and the attitude change over the run (a rotation
angle), with no paper column and no claims.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from spacebot_ros.analysis.paper_values import SCHEMES as PAPER_SCHEMES
from spacebot_ros.analysis.paper_values import WINDOW_S as PAPER_WINDOW_S

SCHEMES: tuple[str, ...] = (
    "s0_pd", "s1_rbf", "s2_elm", "s3_robust_elm", "s4_pso_elm", "s5_model_pso_elm"
)
LABELS = {
    "s0_pd": "S0 PD",
    "s1_rbf": "S1 RBF",
    "s2_elm": "S2 ELM",
    "s3_robust_elm": "S3 robust ELM",
    "s4_pso_elm": "S4 PSO-ELM",
    "s5_model_pso_elm": "S5 model PSO-ELM",
}
PAPER_KEY = {"s1_rbf": "S1", "s2_elm": "S2", "s3_robust_elm": "S3", "s4_pso_elm": "S4"}
SHORT_KEY = {"s0_pd": "S0", **PAPER_KEY, "s5_model_pso_elm": "S5"}
"""Scheme -> its short key; compare.json's ``schemes`` section is keyed by it (S0-S5)."""
SETTINGS: tuple[str, ...] = ("paper", "1khz")
SETTING_TITLES = {
    "paper": "paper setting: continuous-time law inside RK4, K = 500",
    "1khz": "1 kHz digital loop: zero-order hold, K of the 1 kHz preset",
}


def ordered(schemes: Sequence[str] | Mapping[str, Any]) -> list[str]:
    """S0-S5 in their order, then the others (plugins) in the order given."""
    return [s for s in SCHEMES if s in schemes] + [s for s in schemes if s not in SCHEMES]


def label(scheme: str) -> str:
    return LABELS.get(scheme, scheme)


# ---------------------------------------------------------------------- tables, claims
def tables(results: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per setting: Tables 3-6 with our value per scheme and the paper's where it has one (a
    URDF robot's: none; ``robot`` its URDF, ``attitude`` the attitude change per scheme)."""
    out: dict[str, dict[str, Any]] = {}
    for r in results:
        t = out.setdefault(
            r["setting"], {"table3": {}, "table4": {}, "table5": {}, "table6": {}, "paper": {}}
        )
        s = r["scheme"]
        t["table3"][s] = list(r["error_mean_deg"])
        t["table4"][s] = list(r["error_rms_deg"])
        t["table5"][s] = r["omega_mean_deg_s"]
        t["table6"][s] = r["omega_rms_deg_s"]
        if r.get("robot"):
            t["robot"] = r["robot"]
            t.setdefault("attitude", {})[s] = r["attitude_change_deg"]
        elif s in PAPER_KEY:
            p = PAPER_SCHEMES[PAPER_KEY[s]]
            t["paper"][s] = {
                "table3": list(p.mean_error_deg),
                "table4": list(p.ms_error_deg),
                "table5": p.mean_omega_deg_s,
                "table6": p.ms_omega_deg_s,
            }
    return out


def tracking_score(rms: Sequence[float]) -> float:
    """One number per scheme for the tracking claims: the mean over joints of Table 4's RMS."""
    return float(np.mean(rms))


def claims(table: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The paper's qualitative claims, evaluated on one setting's numbers.

    Tracking: S4 <= S3 < S1 and S3 < S2, on the mean over joints of the RMS error (and joint by
    joint, reported). Spacecraft: S4 has the smallest |mean| and the smallest RMS of omega0
    among S1-S4 (Tables 5 and 6).
    """
    t4, t5, t6 = table["table4"], table["table5"], table["table6"]
    need = ("s1_rbf", "s2_elm", "s3_robust_elm", "s4_pso_elm")
    if table.get("robot") or not all(s in t4 for s in need):
        return []  # the claims are the paper's, about its robot
    sc = {s: tracking_score(t4[s]) for s in need}
    s1, s2, s3, s4 = (sc[s] for s in need)

    def per_joint(a: str, b: str, strict: bool) -> str:
        x, y = np.asarray(t4[a]), np.asarray(t4[b])
        k = int(np.sum(x < y if strict else x <= y))
        return f"{k}/{len(x)} joints"

    out = [
        {
            "claim": "S4 <= S3 in tracking error",
            "holds": s4 <= s3,
            "numbers": f"mean RMS over joints: S4 {s4:.4f} vs S3 {s3:.4f} deg "
            f"({per_joint('s4_pso_elm', 's3_robust_elm', False)})",
        },
        {
            "claim": "S3 < S1 in tracking error",
            "holds": s3 < s1,
            "numbers": f"S3 {s3:.4f} vs S1 {s1:.4f} deg "
            f"({per_joint('s3_robust_elm', 's1_rbf', True)})",
        },
        {
            "claim": "S3 < S2 in tracking error",
            "holds": s3 < s2,
            "numbers": f"S3 {s3:.4f} vs S2 {s2:.4f} deg "
            f"({per_joint('s3_robust_elm', 's2_elm', True)})",
        },
    ]
    mean_abs = {s: abs(t5[s]) for s in need}
    rms = {s: t6[s] for s in need}
    best_mean = min(mean_abs, key=mean_abs.get)
    best_rms = min(rms, key=rms.get)
    out += [
        {
            "claim": "S4 gives the smallest |mean| spacecraft angular velocity (Table 5)",
            "holds": best_mean == "s4_pso_elm",
            "numbers": ", ".join(f"{PAPER_KEY[s]} {t5[s]:+.4f}" for s in need) + " deg/s",
        },
        {
            "claim": "S4 gives the smallest mean-square spacecraft angular velocity (Table 6)",
            "holds": best_rms == "s4_pso_elm",
            "numbers": ", ".join(f"{PAPER_KEY[s]} {rms[s]:.4f}" for s in need) + " deg/s",
        },
    ]
    return out


def _cell(ours: float, paper: float | None) -> str:
    p = f"{paper:8.3f}" if paper is not None else f"{'-':>8s}"
    return f"{ours:9.4f} {p}"


def format_setting(
    setting: str,
    table: Mapping[str, Any],
    rows: Sequence[Mapping[str, Any]],
    window: Sequence[float],
) -> str:
    """Tables 3-6 of one setting, ours beside the paper's, then the claims (a URDF robot's:
    ``robot_tables``)."""
    if table.get("robot"):
        return robot_tables(setting, table, rows, window)
    schemes = ordered(table["table4"])
    paper = table["paper"]
    head = "".join(f"{label(s)[:18]:>19s}" for s in schemes)
    sub = "".join(f"{'ours':>10s}{'paper':>9s}" for _ in schemes)
    lo, hi = window
    lines = [
        f"== {setting}: {SETTING_TITLES.get(setting, setting)} (metrics over {lo:g}-{hi:g} s) ==",
        "",
    ]
    if (lo, hi) != tuple(PAPER_WINDOW_S):
        lines[-1:-1] = [f"   [ours over {lo:g}-{hi:g} s, NOT the paper's {PAPER_WINDOW_S[0]:g}-"
                        f"{PAPER_WINDOW_S[1]:g} s: the paper columns are not like for like]"]
    for key, title in (
        ("table3", "Table 3: mean tracking error (deg)"),
        ("table4", "Table 4: mean-square (RMS) tracking error (deg)"),
    ):
        lines += [title, f"{'':10s}{head}", f"{'':10s}{sub}"]
        for j in range(len(table[key][schemes[0]])):
            cells = "".join(
                _cell(table[key][s][j], paper[s][key][j] if s in paper else None) for s in schemes
            )
            lines.append(f"{'joint ' + str(j + 1):10s}{cells}")
        lines.append("")
    for key, title in (
        ("table5", "Table 5: mean spacecraft angular velocity (deg/s)"),
        ("table6", "Table 6: mean-square (RMS) spacecraft angular velocity (deg/s)"),
    ):
        cells = "".join(
            _cell(table[key][s], paper[s][key] if s in paper else None) for s in schemes
        )
        lines += [title, f"{'':10s}{head}", f"{'':10s}{sub}", f"{'omega0':10s}{cells}", ""]
    lines.append("runs:")
    for r in rows:
        lines.append(
            f"  {r['label']:14s} coupling {r['coupling']:10s} "
            f"K {format(r['K'][0], 'g') if r['scheme'] in SCHEMES else '-'} substeps "
            f"{r['substeps']}  saturated joint-steps {r['saturated_joint_steps']:6d}  max|e| "
            f"{max(r['error_max_deg']):7.3f} deg  wall {r['wall_time_s']:6.1f} s "
            f"({r['real_time_factor']:.1f}x real time){'' if r['finite'] else '  NOT FINITE'}"
        )
    cl = claims(table)
    if cl:
        lines += ["", "the paper's claims, from these numbers:"]
        for c in cl:
            lines.append(f"  [{'holds' if c['holds'] else 'FAILS'}] {c['claim']}: {c['numbers']}")
    return "\n".join(lines)


def robot_tables(setting: str, table: Mapping[str, Any], rows: Sequence[Mapping[str, Any]],
                 window: Sequence[float]) -> str:
    """A URDF robot's tables: the joints' mean and RMS error, |omega0|'s mean and RMS and the
    attitude change, per scheme; no paper column (its numbers are its own robot's)."""
    schemes = ordered(table["table4"])
    head = "".join(f"{label(s)[:18]:>19s}" for s in schemes)
    lo, hi = window
    lines = [f"== {setting}: {SETTING_TITLES.get(setting, setting)} (metrics over {lo:g}-{hi:g} "
             f"s) ==", f"   robot {table['robot']}: no paper values (the paper's robot is planar, "
             "4 joints)", ""]
    for key, title in (("table3", "mean tracking error (deg)"),
                       ("table4", "RMS tracking error (deg)")):
        lines += [title, f"{'':10s}{head}"]
        for j in range(len(table[key][schemes[0]])):
            lines.append(f"{'joint ' + str(j + 1):10s}"
                         + "".join(f"{table[key][s][j]:19.5f}" for s in schemes))
        lines.append("")
    lines += ["base", f"{'':10s}{head}"]
    for key, name in (("table5", "mean |w0|"), ("table6", "RMS |w0|"), ("attitude", "attitude")):
        lines.append(f"{name:10s}" + "".join(f"{table[key][s]:19.6f}" for s in schemes))
    lines += ["  (|w0| in deg/s; attitude: the base's rotation angle over the run, deg)", "",
              "runs:"]
    for r in rows:
        lines.append(f"  {r['label']:14s} saturated joint-steps {r['saturated_joint_steps']:6d}"
                     f"  max|e| {max(r['error_max_deg']):7.3f} deg  wall {r['wall_time_s']:6.1f} s"
                     f" ({r['real_time_factor']:.1f}x real time)"
                     f"{'' if r['finite'] else '  NOT FINITE'}")
    return "\n".join(lines)


def write_outputs(
    out_dir: Path,
    results: Sequence[Mapping[str, Any]],
    tabs: Mapping[str, Any],
    meta: Mapping[str, Any],
) -> tuple[Path, Path]:
    """``tables.csv`` (one row per setting, scheme, quantity; ours and the paper's) and
    ``compare.json`` (runs, tables, claims, metadata)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path, json_path = out_dir / "tables.csv", out_dir / "compare.json"
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["setting", "scheme", "table", "quantity", "ours", "paper"])
        for setting, t in tabs.items():
            for s in ordered(t["table4"]):
                p = t["paper"].get(s)
                for key, q in (("table3", "mean error deg"), ("table4", "rms error deg")):
                    for j, v in enumerate(t[key][s]):
                        w.writerow(
                            [
                                setting,
                                s,
                                key,
                                f"{q} joint {j + 1}",
                                f"{v:.6g}",
                                "" if p is None else p[key][j],
                            ]
                        )
                urdf = bool(t.get("robot"))
                base = (("table5", "mean |omega0| deg/s"), ("table6", "rms |omega0| deg/s"),
                        ("attitude", "attitude change deg")) if urdf else (
                    ("table5", "mean omega0 deg/s"), ("table6", "rms omega0 deg/s"))
                for key, q in base:
                    w.writerow(
                        [setting, s, key, q, f"{t[key][s]:.6g}", "" if p is None else p[key]]
                    )
    doc = {
        "meta": dict(meta),
        "runs": list(results),
        "tables": tabs,
        "claims": {s: claims(t) for s, t in tabs.items()},
        # the same numbers keyed S0..S5, per setting: {"S5": {"paper": {"table3": ...}}}
        "schemes": {
            SHORT_KEY.get(s, s): {
                setting: {k: t[k][s] for k in ("table3", "table4", "table5", "table6")}
                for setting, t in tabs.items()
                if s in t["table4"]
            }
            for s in ordered([s for t in tabs.values() for s in t["table4"]])
        },
    }
    json_path.write_text(json.dumps(doc, indent=2, default=_json_default))
    return csv_path, json_path


def _json_default(o: Any) -> Any:
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, Path):
        return str(o)
    raise TypeError(type(o).__name__)
