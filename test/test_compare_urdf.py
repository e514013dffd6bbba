"""``spacebot compare`` and ``spacebot plan-compare`` with a robot's parameter file (issue 24,
docs/robots.md "Presets on a robot of your own"): the paper robot's scheme and planner presets
run on spatial7, their 4-joint lists fitted to the robot's; the tables have one row per joint,
|omega0| and the attitude change for the base, and no paper values (the paper's are for its
planar robot). In-process runs of a second or two; nothing here asserts speed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from spacebot_ros.compare import compare_schemes, plan_compare

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"
ROBOT = [CONFIG / "default.yaml", CONFIG / "robots" / "spatial7.yaml",
         CONFIG / "planner_arns_spatial.yaml"]


def test_compare_runs_the_scheme_presets_on_a_urdf_robot_without_paper_columns(tmp_path, capsys):
    argv = [a for f in ROBOT for a in ("--scenario", str(f))]
    rc = compare_schemes.main([*argv, "--schemes", "s3_robust_elm,s5_model_pso_elm",
                               "--duration", "1.0", "--set", "run.metrics_window=[0.2,1.0]",
                               "--no-bag", "--out", str(tmp_path), "-q", "--jobs", "1"])
    out = capsys.readouterr().out
    assert rc == 0
    assert "no paper values" in out and "paper's claims" not in out
    doc = json.loads((tmp_path / "compare.json").read_text())
    runs = {r["scheme"]: r for r in doc["runs"]}
    assert {r["setting"] for r in doc["runs"]} == {"1khz"}  # a URDF robot's default setting
    assert all(r["robot"].endswith("spatial7.urdf") and len(r["error_rms_deg"]) == 7
               for r in runs.values())
    table = doc["tables"]["1khz"]
    assert table["paper"] == {} and doc["claims"]["1khz"] == []
    assert set(table["attitude"]) == {"s3_robust_elm", "s5_model_pso_elm"}
    # S5 knows the 100 kg payload on the wrist (identified), S3 never does: j7 tells them apart
    assert runs["s5_model_pso_elm"]["error_rms_deg"][6] < 0.2 * runs["s3_robust_elm"][
        "error_rms_deg"][6]
    assert "attitude change deg" in (tmp_path / "tables.csv").read_text()


def test_compare_refuses_the_paper_setting_for_a_urdf_robot(capsys):
    argv = [a for f in ROBOT for a in ("--scenario", str(f))]
    rc = compare_schemes.main([*argv, "--schemes", "s4_pso_elm", "--settings", "paper",
                               "--duration", "1.0", "--no-bag", "-q"])
    assert rc == 2
    assert "run.coupling" in capsys.readouterr().err


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "plan.json"
    argv = [a for f in ROBOT for a in ("-p", str(f))]
    rc = plan_compare.main([*argv, "--duration", "2.5", "--json", str(out), "-q", "-j", "1",
                            "--set", "run.metrics_window=[0.5,2.5]"])
    return rc, json.loads(out.read_text()) if out.is_file() else None


def test_plan_compare_runs_the_cases_that_apply_to_a_urdf_robot(planned, capsys):
    rc, doc = planned
    assert rc == 0
    rows = {r["case"]: r for r in doc["rows"]}
    assert list(rows) == list(plan_compare.URDF_CASES)
    assert {r["scenario"] for r in rows.values()} == {"paper"}  # no robot capture file given
    assert all(r["robot"].endswith("spatial7.urdf") for r in rows.values())
    # the ARNS cases turn the base less than the held arm does; S5 tracks its reference best
    hold = rows["hold"]["omega0_mean_abs_deg_s"]
    assert all(rows[c]["omega0_mean_abs_deg_s"] < hold for c in plan_compare.URDF_CASES[1:])
    assert max(rows["payload_s5"]["tracking_rms_deg"]) < min(
        max(rows[c]["tracking_rms_deg"]) for c in ("payload_rls", "eq19_nominal"))


def test_plan_compare_asks_a_urdf_robot_for_its_own_capture_file(capsys):
    argv = [a for f in ROBOT for a in ("-p", str(f))]
    assert plan_compare.main([*argv, "--scenario", "capture", "--duration", "2.5"]) == 2
    assert "--capture-file" in capsys.readouterr().err
