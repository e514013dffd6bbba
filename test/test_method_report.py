"""make run's report: what ran, the paper's Tables 3-6 beside ours with the ratio, the base
against the baseline (sim.method_report); no ROS."""

import math

from spacebot_ros.analysis.method_report import (
    baseline_params,
    covered_window,
    describe_method,
    method_lines,
    paper_comparison,
)
from spacebot_ros.analysis.paper_values import SCHEMES
from spacebot_ros.params import load_params

METHOD = ["config/default.yaml", "config/planner_arns_payload.yaml",
          "config/schemes/s5_model_pso_elm_1khz.yaml"]


def metrics(window=(5.0, 40.0), rms=(0.004, 0.003, 0.0037, 0.002), om_rms=0.004):
    return {
        "window_s": list(window),
        "tracking_error_deg": {"mean": [0.001, -0.002, 0.0, 0.0005], "rms": list(rms),
                               "count": 100},
        "omega0_deg_s": {"mean": [0.001], "mean_abs": [0.002], "rms": [om_rms], "count": 100},
        "alpha_drift_deg": 0.05,
    }


def test_method_names_planner_identifier_and_scheme():
    text = "\n".join(describe_method(load_params(METHOD)))
    assert "arns (Eq. 19), payload reading, identifier sw_rls (window 2000 steps)" in text
    assert "s5_model_pso_elm" in text and "payload attached 20 kg" in text
    assert "planner one step ahead" in text


def test_paper_columns_and_ratios_are_the_papers_s4_over_ours():
    lines = paper_comparison(metrics(), load_params(METHOD), 40.0)
    s4 = SCHEMES["S4"]
    t4_paper = next(x for x in lines if x.strip().startswith("T4 rms error, paper"))
    assert [float(v) for v in t4_paper.split()[-4:]] == list(s4.ms_error_deg)
    t4_ratio = next(x for x in lines if x.strip().startswith("T4 ratio")).split()[-4:]
    assert t4_ratio[0] == f"{s4.ms_error_deg[0] / 0.004:.0f}x"  # 0.374 / 0.004 = 94x
    assert "NOT the paper's window" not in lines[0]
    t6 = next(x for x in lines if "T6" in x)
    assert f"ratio {s4.ms_omega_deg_s / 0.004:.0f}x" in t6


def test_a_window_the_run_does_not_cover_is_clipped_and_marked():
    m = metrics()
    assert covered_window(m, 10.0) == (5.0, 10.0)
    head = paper_comparison(m, load_params(METHOD), 10.0)[0]
    assert "ours over 5-10 s" in head and "NOT the paper's window" in head


def test_the_papers_own_scheme_is_its_column():
    params = load_params(["config/default.yaml", "config/schemes/s2_elm_1khz.yaml"])
    assert "S2 'Adaptive control via ELM'" in paper_comparison(metrics(), params, 40.0)[0]


def test_baseline_is_the_same_scenario_with_the_arm_held_and_pd():
    params = load_params(METHOD)
    base = baseline_params(params)
    assert base.values["planner"]["kind"] == "hold"
    assert base.values["controller"]["scheme"] == "pd"
    assert base.values["plant"] == params.values["plant"]


def test_base_line_compares_with_the_baseline():
    lines = method_lines(metrics(), load_params(METHOD), 40.0,
                         {"alpha_drift_deg": -5.0, "omega0_mean_abs_deg_s": 2.0})
    assert any("100x less" in x and "1000x lower" in x for x in lines)


def test_a_run_without_samples_prints_only_what_ran():
    m = metrics()
    m["tracking_error_deg"]["count"] = 0
    m["tracking_error_deg"]["rms"] = [math.nan] * 4
    lines = method_lines(m, load_params(METHOD), 2.0)
    assert len(lines) == 3 and lines[1].startswith("planner")
