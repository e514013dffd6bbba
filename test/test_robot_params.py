"""``robot.urdf`` / ``robot.base`` in the parameter table (issue 23): a URDF robot is validated
when the files load, before anything starts, and its joint count sets every per-joint array."""

from __future__ import annotations

from pathlib import Path

import pytest

from spacebot_ros.params import ConfigError, load_params

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "config" / "default.yaml"
CONFIG = ROOT / "config"
ROBOTS = CONFIG / "robots"
SHIPPED = {"spatial7": 7, "ets7": 6}


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_the_built_in_robot_stays_the_default():
    p = load_params([DEFAULT])
    assert p.shared["robot.urdf"] == ""
    assert p.shared["robot.base"] == "free_flyer"
    assert len(p.values["controller"]["pd.kp"]) == 4


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_each_shipped_robot_file_loads_over_the_default(name):
    p = load_params([DEFAULT, ROBOTS / f"{name}.yaml"])
    n = SHIPPED[name]
    assert Path(p.shared["robot.urdf"]) == (ROBOTS / f"{name}.urdf").resolve()
    for section, key in (("/**", "initial.theta"), ("controller", "pd.kp"),
                         ("controller", "torque_limit"), ("controller", "gains.K"),
                         ("planner", "xi_dot")):
        assert len(p.values[section][key]) == n, key


def test_a_per_joint_array_of_another_length_is_refused_where_the_robot_has_none(tmp_path):
    bare = write(tmp_path, "bare.yaml", "/**:\n  ros__parameters:\n    robot:\n"
                 f"      urdf: {ROBOTS / 'ets7.urdf'}\n    initial:\n      theta: [0.0, 0.0, "
                 "0.0, 0.0, 0.0, 0.0]\n      theta_dot: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n")
    over = write(tmp_path, "short.yaml",
                 "controller:\n  ros__parameters:\n    torque_limit: [1.0, 1.0, 1.0, 1.0]\n")
    with pytest.raises(ConfigError) as err:
        load_params([bare, over])
    text = str(err.value)
    assert "short.yaml: controller.torque_limit has 4 elements" in text
    assert "the joints of robot.urdf (6)" in text


def test_a_preset_for_the_papers_robot_takes_the_robot_files_per_joint_values():
    """The issue's command: the planar planner and S5 presets layered on spatial7.yaml. Their
    4-joint lists give way to the robot file's (Lambda: its for_scheme value for S5), each
    replacement named; everything else the presets set stays theirs."""
    files = [DEFAULT, ROBOTS / "spatial7.yaml", CONFIG / "planner_arns_payload.yaml",
             CONFIG / "schemes" / "s5_model_pso_elm_1khz.yaml"]
    p = load_params(files, {"/**": {"run.duration": 5.0}})
    robot = load_params([DEFAULT, ROBOTS / "spatial7.yaml"])
    ctrl = p.values["controller"]
    assert ctrl["scheme"] == "s5_model_pso_elm" and ctrl["adaptive.hidden_nodes"] == 60
    for key in ("gains.K", "robust.E_max", "torque_limit"):
        assert ctrl[key] == robot.values["controller"][key]
    assert ctrl["gains.Lambda"] == [80.0] * 7
    notes = "\n".join(p.notes)
    assert "controller.gains.Lambda: " in notes and "for_scheme.s5_model_pso_elm" in notes
    assert "s5_model_pso_elm_1khz.yaml's 4 values" in notes
    assert len(p.notes) == 4
    # S4's preset: the robot's own S0-S4 values, no for_scheme
    s4 = load_params([DEFAULT, ROBOTS / "spatial7.yaml",
                      CONFIG / "schemes" / "s4_pso_elm_1khz.yaml"])
    assert s4.values["controller"]["gains.Lambda"] == [2.0] * 7


def test_for_scheme_gives_way_to_a_later_file_for_this_robot_and_never_to_a_bad_override(
        tmp_path):
    files = [DEFAULT, ROBOTS / "spatial7.yaml",
             CONFIG / "schemes" / "s5_model_pso_elm_1khz.yaml"]
    mine = write(tmp_path, "mine.yaml", "controller:\n  ros__parameters:\n    gains:\n"
                 "      Lambda: [30.0, 30.0, 30.0, 30.0, 30.0, 30.0, 30.0]\n")
    over = {"/**": {"run.duration": 5.0}, "planner": {"kind": "arns"}}
    assert load_params([*files, mine], over).values["controller"]["gains.Lambda"] == [30.0] * 7
    with pytest.raises(ConfigError, match=r"<command line>: controller.gains.Lambda has 4"):
        load_params(files, {**over, "controller": {"gains.Lambda": [1.0] * 4}})


def test_for_scheme_refuses_an_unknown_scheme_or_a_key_that_is_not_per_joint(tmp_path):
    bad = write(tmp_path, "bad.yaml", "controller:\n  ros__parameters:\n    for_scheme:\n"
                "      s9_magic:\n        gains:\n          K: [1.0]\n"
                "      s4_pso_elm:\n        pso:\n          particles: 3\n")
    with pytest.raises(ConfigError) as err:
        load_params([DEFAULT, ROBOTS / "spatial7.yaml", bad])
    text = str(err.value)
    assert "bad.yaml: controller.for_scheme.s9_magic.gains.K: unknown scheme 's9_magic'" in text
    assert "s5_model_pso_elm" in text  # the allowed names
    assert "'pso.particles' is not a per-joint controller parameter" in text
    assert "gains.Lambda" in text


def test_a_uniform_default_follows_the_robots_joint_count(tmp_path):
    # a per-joint key no file sets (a plugin's gains): the same value for every joint
    bare = write(tmp_path, "bare.yaml", "/**:\n  ros__parameters:\n    robot:\n"
                 f"      urdf: {ROBOTS / 'ets7.urdf'}\n    initial:\n      theta: [0.0, 0.0, "
                 "0.0, 0.0, 0.0, 0.0]\n      theta_dot: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\n")
    p = load_params([bare])
    assert p.values["controller"]["robust.E_max"] == [2.0] * 6
    assert p.values["controller"]["torque_limit"] == [200.0] * 6


def test_a_bad_urdf_is_refused_at_load_naming_file_element_and_reason(tmp_path):
    bad = (ROBOTS / "ets7.urdf").read_text().replace('<mass value="35.01"/>',
                                                      '<mass value="-1.0"/>', 1)
    assert bad != (ROBOTS / "ets7.urdf").read_text()
    urdf = write(tmp_path, "bad.urdf", bad)
    over = write(tmp_path, "bad.yaml", f"/**:\n  ros__parameters:\n    robot:\n"
                 f"      urdf: {urdf}\n")
    with pytest.raises(ConfigError) as err:
        load_params([DEFAULT, ROBOTS / "ets7.yaml", over])
    (problem,) = [p for p in err.value.problems if "robot.urdf" in p]
    assert str(over) in problem and str(urdf) in problem
    assert "link 'link1'" in problem and "mass must be positive" in problem


def test_a_missing_urdf_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load_params([DEFAULT, ROBOTS / "ets7.yaml"],
                    {"/**": {"robot.urdf": str(tmp_path / "nowhere.urdf")}})


def test_a_urdf_beside_its_parameter_file_is_found(tmp_path):
    write(tmp_path, "mine.urdf", (ROBOTS / "ets7.urdf").read_text())
    over = write(tmp_path, "mine.yaml", "/**:\n  ros__parameters:\n    robot:\n"
                 "      urdf: mine.urdf\n")
    p = load_params([DEFAULT, ROBOTS / "ets7.yaml", over])
    assert p.shared["robot.urdf"] == str((tmp_path / "mine.urdf").resolve())


def test_a_planar_base_refuses_out_of_plane_initial_motion():
    with pytest.raises(ConfigError, match="planar base"):
        load_params([DEFAULT, ROBOTS / "ets7.yaml"],
                    {"/**": {"robot.base": "planar",
                             "initial.base_twist6": [0.0, 0.0, 0.0, 0.1, 0.0, 0.0]}})


def test_planners_that_need_the_planar_model_are_refused_for_a_urdf_robot():
    with pytest.raises(ConfigError,
                       match="planner.kind = 'rns_open_loop': not available for a URDF"):
        load_params([DEFAULT, ROBOTS / "ets7.yaml"], {"planner": {"kind": "rns_open_loop"}})
    with pytest.raises(ConfigError, match="planner.reading = 'theta': not available for a URDF"):
        load_params([DEFAULT, ROBOTS / "ets7.yaml"],
                    {"planner": {"kind": "arns", "reading": "theta"}})
    with pytest.raises(ConfigError, match="needs a free-flyer base"):
        load_params([DEFAULT, ROBOTS / "ets7.yaml"],
                    {"/**": {"robot.base": "planar", "initial.base_twist6": [0.0] * 6},
                     "planner": {"kind": "arns"}})


def test_arns_runs_a_urdf_robot_with_the_nominal_and_the_payload_reading():
    for reading in ("nominal", "payload"):
        p = load_params([DEFAULT, ROBOTS / "spatial7.yaml"],
                        {"planner": {"kind": "arns", "reading": reading}})
        assert p.values["planner"]["kind"] == "arns"


def test_an_impossible_payload_inertia_is_refused():
    with pytest.raises(ConfigError, match="principal moments"):
        load_params([DEFAULT, ROBOTS / "ets7.yaml"],
                    {"plant": {"payload.inertia_xyz": [1.0, 1.0, 3.0]}})


def test_a_node_widens_its_own_parameters_for_a_urdf_robot_as_load_params_does():
    """A node started by hand reads the raw files (nodes/parameters.py): ``apply_urdf``
    resolves robot.urdf, takes the URDF's joint names, widens uniform per-joint defaults no
    file set, and leaves what a file set for the length check to refuse."""
    from spacebot_ros.nodes.parameters import node_schema
    from spacebot_ros.params.urdf_checks import apply_urdf

    specs = node_schema("controller")
    values = {k: s.default for k, s in specs.items()}
    values["robot.urdf"] = "robots/spatial7.urdf"  # as config/robots/spatial7.yaml writes it
    values["pd.kp"] = [1.0, 2.0]  # "set by a file": kept as it is
    problems: list[str] = []
    n = apply_urdf(values, specs, {"pd.kp"}, problems)
    assert n == 7 and not problems
    assert Path(values["robot.urdf"]) == (ROBOTS / "spatial7.urdf").resolve()
    assert values["robot.joint_names"] == load_params(
        [DEFAULT, ROBOTS / "spatial7.yaml"]).shared["robot.joint_names"]
    uniform = [k for k, s in specs.items() if s.length_of and k not in ("pd.kp",)
               and not k.startswith(("robot.", "initial."))
               and len(set(s.default)) == 1]
    assert uniform and all(len(values[k]) == 7 for k in uniform)
    assert values["pd.kp"] == [1.0, 2.0]
    bad: list[str] = []
    assert apply_urdf({"robot.urdf": "nowhere.urdf"}, {}, set(), bad) is None and bad


def test_bringups_overrides_file_is_nested_as_the_parameter_files_are():
    """rcl (Jazzy) does not reliably let a dotted name in a later parameter file override the
    same name written nested in earlier ones (two files with ``gains: {K: ...}``, then
    ``gains.K: ...``, kept the first): bringup's overrides file (the command line's --set and
    the values fitted to a URDF robot) nests its names; a name that collides stays dotted."""
    from spacebot_ros.bringup.processes import nested

    got = nested({"gains.K": [1.0], "gains.Lambda": [2.0], "torque_limit": [3.0],
                  "robot.base": "planar", "robot.base.mass": 2.0})
    assert got == {"gains": {"K": [1.0], "Lambda": [2.0]}, "torque_limit": [3.0],
                   "robot": {"base": "planar"}, "robot.base.mass": 2.0}
