"""What a run ran, how it compares with the paper, and what the base did against the baseline.

``spacebot-sim`` and ``spacebot-bringup`` print these under sim.summary's table.

The lines ``make run`` and ``make sim`` print under the result table (simulator and node graph
alike, from the same metrics):

* **the method**: scenario, planner (and its identifier), controller scheme, coupling;
* **beside the paper**: the paper's Tables 3-6 for its proposed scheme (S4, PSO-ELM; for the
  paper's S1-S3 their own column) next to ours with the ratio |paper| / |ours| (how many times
  smaller our figure is). The paper's columns are over 5-40 s; ours over the run's metrics
  window clipped to what the run covered, and a window that is not the paper's is marked;
* **the base**: attitude change over the run and mean |ω0| in the window, against the baseline
  (the same files with the arm held, ``planner.kind: hold``, and the PD controller) run in
  process without a bag (~2 s for 40 s), so "reactionless" is a number, not a word.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from spacebot_ros.analysis.paper_values import SCHEMES, WINDOW_S, scheme_key
from spacebot_ros.metrics import base_turn
from spacebot_ros.params import Params

SCHEME_TITLES = {
    "pd": "PD hold (baseline)",
    "s0_pd": "S0 PD",
    "s1_rbf": "S1 RBF adaptive",
    "s2_elm": "S2 ELM adaptive",
    "s3_robust_elm": "S3 robust ELM",
    "s4_pso_elm": "S4 PSO-ELM (the paper's proposed scheme)",
    "s5_model_pso_elm": "S5 identified-model PSO-ELM (S4's networks on the model rebuilt "
                        "from the payload estimate)",
}
BASELINE_OVERRIDES: dict[str, dict[str, Any]] = {
    "planner": {"kind": "hold"},
    "controller": {"scheme": "pd"},
}
"""What turns a run's parameters into its baseline: the arm held, PD (config/default.yaml's)."""


def describe_method(params: Params) -> list[str]:
    """Scenario, planner, identifier, controller: what the run is, in words a reader checks."""
    shared, plant = params.shared, params.values["plant"]
    planner, ctrl = params.values["planner"], params.values["controller"]
    payload = plant["payload.mode"]
    if payload == "none":
        obj = "no payload"
    elif shared.get("robot.urdf"):  # a URDF robot: its payload's CoM and moments, tip frame
        obj = (f"payload {payload} {plant['payload.mass']:g} kg, CoM {plant['payload.com']} m "
               f"and moments {plant['payload.inertia_xyz']} kg m^2 in the tip link's frame")
        if payload == "capture":
            obj += f", captured at {plant['payload.capture_time']:g} s"
    else:
        obj = (f"payload {payload} {plant['payload.mass']:g} kg, J {plant['payload.inertia']:g}"
               f" kg m^2, offset {plant['payload.offset']:g} m")
        if payload == "capture":
            obj += f", captured at {plant['payload.capture_time']:g} s"
    kind = planner["kind"]
    if kind == "arns":
        ident = planner["identifier.kind"]
        if ident == "sw_rls":
            ident += f" (window {planner['identifier.window']} steps)"
        plan = f"arns (Eq. 19), {planner['reading']} reading"
        if planner["reading"] != "nominal":
            plan += f", identifier {ident}"
            if planner["reading"] == "payload" and planner["estimate.identifier"] != "planner":
                plan += f"; estimate for the controller: {planner['estimate.identifier']}"
    elif kind == "hold":
        plan = "hold (the arm held at its initial angles: the baseline)"
    elif kind == "rns_open_loop":
        plan = f"{kind} (Eq. 13, nominal model)"
    else:
        plan = f"{kind} = {_plugin_title('planner', kind)}"
    scheme = ctrl["scheme"]
    coupling = shared["run.coupling"]
    loop = ("continuous (the law inside RK4, the paper's setting)" if coupling == "continuous"
            else f"{1.0 / shared['run.dt']:g} Hz zero-order hold")
    if shared["run.pipeline_planner"]:
        loop += ", planner one step ahead"
    if int(shared.get("run.planner_every", 1)) > 1:
        every = int(shared["run.planner_every"])
        loop += f", planner at {1.0 / (every * shared['run.dt']):g} Hz (every {every} states)"
    robot = ([f"robot      : {shared['robot.urdf']} ({shared['robot.base']} base, "
              f"{len(shared['robot.joint_names'])} joints)"] if shared.get("robot.urdf") else [])
    return robot + [
        f"scenario   : {obj}, disturbance {'on' if plant['disturbance.enabled'] else 'off'}, "
        f"{shared['run.duration']:g} s (run.name {shared['run.name']!r})",
        f"planner    : {plan}",
        f"controller : {scheme} = "
        f"{SCHEME_TITLES.get(scheme) or _plugin_title('controller', scheme)}; {loop}",
    ]


def _plugin_title(section: str, name: str) -> str:
    """A user plugin named in a report: its class and distribution (params/plugins.py)."""
    from spacebot_ros.params import plugins

    plugin = plugins.discover()[section].get(name)
    if plugin is None:
        return name
    return f"plugin {plugin.target} (distribution {plugin.distribution})"


def covered_window(metrics: Mapping[str, Any], sim_time: float) -> tuple[float, float]:
    """The metrics window clipped to the simulated time the run covered."""
    lo, hi = (float(x) for x in metrics["window_s"])
    return lo, min(hi, float(sim_time))


def _ratio(paper: float, ours: float) -> str:
    if not (math.isfinite(paper) and math.isfinite(ours)) or ours == 0.0:
        return "-"
    r = abs(paper) / abs(ours)
    if r > 9999:  # a signed mean next to zero: the ratio says only "far smaller"
        return ">9999x"
    return f"{r:.0f}x" if r >= 10 else f"{r:.2f}x"


def paper_comparison(metrics: Mapping[str, Any], params: Params, sim_time: float) -> list[str]:
    """Ours beside the paper's Tables 3-6 (its proposed S4, or the paper's scheme run)."""
    err, om = metrics["tracking_error_deg"], metrics["omega0_deg_s"]
    if not err.get("count") or params.shared.get("robot.urdf"):
        return []  # the paper's tables are its planar robot's
    key = scheme_key(params.values["controller"]["scheme"]) or "S4"
    paper = SCHEMES[key]
    lo, hi = covered_window(metrics, sim_time)
    note = "" if (lo, hi) == WINDOW_S else (
        f"  [ours is NOT the paper's window {WINDOW_S[0]:g}-{WINDOW_S[1]:g} s: "
        "read the ratios with care]")
    n = len(err["mean"])
    head = "  " + " " * 24 + "".join(f"{f'j{i + 1}':>9}" for i in range(n))

    def row(label: str, values: Sequence[float], fmt: str = "9.4f") -> str:
        return f"  {label:<24}" + "".join(f"{v:{fmt}}" for v in values)

    def ratios(label: str, paper_v: Sequence[float], ours_v: Sequence[float]) -> str:
        pairs = zip(paper_v, ours_v, strict=True)
        return f"  {label:<24}" + "".join(f"{_ratio(p, o):>9}" for p, o in pairs)

    om_mean, om_rms = float(om["mean"][0]), float(om["rms"][0])
    return [
        f"beside the paper: {key} '{paper.title}' (its Tables 3-6 over "
        f"{WINDOW_S[0]:g}-{WINDOW_S[1]:g} s), ours over {lo:g}-{hi:g} s; "
        "ratio = |paper| / |ours|" + note,
        head,
        row("T3 mean error, ours", err["mean"]),
        row("T3 mean error, paper", paper.mean_error_deg),
        ratios("T3 ratio", paper.mean_error_deg, err["mean"]),
        row("T4 rms error, ours", err["rms"]),
        row("T4 rms error, paper", paper.ms_error_deg),
        ratios("T4 ratio", paper.ms_error_deg, err["rms"]),
        f"  T5 mean omega0 (deg/s)  ours {om_mean:.5f}  paper {paper.mean_omega_deg_s:.3f}  "
        f"ratio {_ratio(paper.mean_omega_deg_s, om_mean)}",
        f"  T6 rms omega0 (deg/s)   ours {om_rms:.5f}  paper {paper.ms_omega_deg_s:.3f}  "
        f"ratio {_ratio(paper.ms_omega_deg_s, om_rms)}",
    ]


def baseline_params(params: Params) -> Params:
    """The run's files with the arm held and the PD controller: its baseline."""
    return params.with_overrides(BASELINE_OVERRIDES, source="<baseline>")


def run_baseline(params: Params) -> dict[str, Any]:
    """The baseline of ``params`` in the in-process simulator, no bag: its base figures."""
    from spacebot_ros.sim.simulator import Simulator  # heavy: only when asked for

    result = Simulator(baseline_params(params)).run(None)
    m = result.metrics
    om, turn = base_turn(m)  # a URDF robot: |omega0|, the rotation angle
    return {
        "params": "the run's files with planner.kind=hold, controller.scheme=pd",
        "alpha_drift_deg": turn,
        "omega0_mean_abs_deg_s": float(om["mean_abs"][0]),
        "omega0_rms_deg_s": float(om["rms"][0]),
        "tracking_rms_deg": [float(x) for x in m["tracking_error_deg"]["rms"]],
        "window_s": list(m["window_s"]),
        "sim_time_s": result.sim_time,
    }


def base_line(metrics: Mapping[str, Any], baseline: Mapping[str, Any] | None) -> list[str]:
    """What the base did, and against the baseline when it was run."""
    om, drift = base_turn(metrics)  # a URDF robot: rotation angle, |omega0|
    mean_abs = float(om["mean_abs"][0])
    lines = [f"base       : attitude changed {abs(drift):.4f} deg over the run, mean |omega0| "
             f"{mean_abs:.5f} deg/s in the window"]
    if baseline:
        b_drift, b_om = abs(baseline["alpha_drift_deg"]), baseline["omega0_mean_abs_deg_s"]
        lines.append(
            f"baseline   : arm held + PD, same scenario (in process): {b_drift:.3f} deg, "
            f"{b_om:.4f} deg/s; this run's base turned {_ratio(b_drift, drift)} less, "
            f"mean |omega0| {_ratio(b_om, mean_abs)} lower")
    return lines


def report(result: Any, params: Params, baseline: Mapping[str, Any] | None = None) -> str:
    """sim.summary's table of ``result`` (a SimResult or the graph's), then method_lines."""
    from spacebot_ros.sim.summary import format_summary

    return "\n".join([format_summary(result),
                      *method_lines(result.metrics, params, result.sim_time, baseline)])


def method_lines(metrics: Mapping[str, Any], params: Params, sim_time: float,
                 baseline: Mapping[str, Any] | None = None) -> list[str]:
    """Everything above, in the order a reader asks: what ran, against the paper, the base."""
    lines = describe_method(params)
    if metrics["tracking_error_deg"].get("count"):
        lines += paper_comparison(metrics, params, sim_time) + base_line(metrics, baseline)
    return lines
