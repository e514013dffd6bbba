"""Bad parameter files are refused before anything runs, naming file, key and what is allowed."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import DEFAULT_YAML

from spacebot_ros.params import ConfigError, load_params
from spacebot_ros.params.schema import SCHEMA


def _write(tmp_path: Path, doc) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(doc if isinstance(doc, str) else yaml.safe_dump(doc))
    return path


def _default_doc():
    return yaml.safe_load(DEFAULT_YAML.read_text())


def _refused(path: Path) -> str:
    with pytest.raises(ConfigError) as info:
        load_params([DEFAULT_YAML, path])
    return str(info.value)


def test_default_file_is_valid_and_covers_the_paper_tables():
    params = load_params([DEFAULT_YAML])
    assert params.shared["robot.base.mass"] == 500.0
    assert params.get("plant", "payload.mass") == 20.0
    assert params.shared["run.duration"] == 40.0 and params.shared["run.dt"] == 0.001
    assert params.get("plant", "disturbance.seed") == 1


def test_every_parameter_has_a_type_a_description_and_a_valid_default():
    from spacebot_ros.params.loader import check_value

    for section, specs in SCHEMA.items():
        for key, spec in specs.items():
            assert spec.description, (section, key)
            assert check_value(spec, spec.default) is None, (section, key)


CASES = {
    "unknown key": (("plant", "payload", "colour"), "red", ["plant.payload.colour",
                                                            "unknown key"]),
    "wrong type": (("plant", "payload", "mass"), "heavy", ["plant.payload.mass",
                                                           "expected a float"]),
    "integer for a double": (("plant", "payload", "mass"), 20, ["plant.payload.mass",
                                                                 "write 20.0"]),
    "negative mass": (("plant", "payload", "mass"), -20.0, ["plant.payload.mass",
                                                             "out of range", "(0, 1e+06]"]),
    "NaN": (("/**", "robot", "base", "inertia"), float("nan"), ["robot.base.inertia",
                                                                  "not a finite number"]),
    "infinite": (("/**", "run", "duration"), float("inf"), ["run.duration", "finite"]),
    "zero inertia": (("plant", "payload", "inertia"), 0.0, ["plant.payload.inertia",
                                                             "out of range"]),
    "negative link inertia": (("/**", "robot", "links", "inertia"), [0.5, -0.5, 0.5, 0.5],
                              ["robot.links.inertia", "out of range"]),
    "wrong array length": (("/**", "initial", "theta"), [0.0, 1.0], ["initial.theta",
                                                                     "one per joint"]),
    "bad choice": (("plant", "payload", "mode"), "glued", ["plant.payload.mode",
                                                           "'attached', 'capture', 'none'"]),
    "bool as string": (("plant", "disturbance", "enabled"), "yes please",
                       ["plant.disturbance.enabled", "true or false"]),
    "zero step": (("/**", "run", "dt"), 0.0, ["run.dt", "out of range"]),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_value_is_refused_naming_file_key_and_allowed_values(tmp_path, case):
    path_keys, value, expected = CASES[case]
    doc = _default_doc()
    node = doc[path_keys[0]]["ros__parameters"]
    for key in path_keys[1:-1]:
        node = node.setdefault(key, {})
    node[path_keys[-1]] = value
    path = _write(tmp_path, doc)
    message = _refused(path)
    assert str(path) in message
    for fragment in expected:
        assert fragment in message, (fragment, message)


@pytest.mark.parametrize("text,fragment", [
    ("", "empty"),
    ("plant: {ros__parameters: {payload: {mass: 2", "not valid YAML"),
    ("- 1\n- 2\n", "top level must be a mapping"),
    ("plant:\n  payload: {mass: 1.0}\n", "ros__parameters"),
    ("wheel: {ros__parameters: {x: 1.0}}", "not a node of this bench"),
    ("plant: {ros__parameters: {payload: {mass: 1.0, mass: 2.0}}}", "duplicate key"),
])
def test_malformed_file_is_refused(tmp_path, text, fragment):
    path = _write(tmp_path, text)
    message = _refused(path)
    assert str(path) in message and fragment in message, message


def test_missing_file_is_refused(tmp_path):
    missing = tmp_path / "nope.yaml"
    message = _refused(missing)
    assert str(missing) in message and "no such parameter file" in message


def test_key_in_the_wrong_section_says_where_it_belongs(tmp_path):
    path = _write(tmp_path, {"planner": {"ros__parameters": {"payload": {"mass": 1.0}}}})
    assert "belongs in section 'plant'" in _refused(path)


def test_all_problems_are_reported_at_once(tmp_path):
    path = _write(tmp_path, {"plant": {"ros__parameters": {"payload": {"mass": -1.0,
                                                                       "inertia": "x"}}}})
    with pytest.raises(ConfigError) as info:
        load_params([path])
    assert len(info.value.problems) == 2


def test_capture_outside_the_run_is_refused(tmp_path):
    path = _write(tmp_path, {"plant": {"ros__parameters": {
        "payload": {"mode": "capture", "capture_time": 50.0}}}})
    assert "plant.payload.capture_time" in _refused(path)


def test_later_files_override_earlier_ones(tmp_path):
    path = _write(tmp_path, {"/**": {"ros__parameters": {"run": {"duration": 2.0}}}})
    params = load_params([DEFAULT_YAML, path])
    assert params.shared["run.duration"] == 2.0
    assert params.origin[("/**", "run.duration")] == str(path)


def test_simulator_refuses_a_bad_file_and_writes_nothing(tmp_path):
    bad = _write(tmp_path, {"plant": {"ros__parameters": {"payload": {"mass": -3.0}}}})
    bags = tmp_path / "bags"
    proc = subprocess.run([sys.executable, "-m", "spacebot_ros.cli", "sim", "-p", str(bad),
                           "--bag-root", str(bags)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert str(bad) in proc.stderr and "plant.payload.mass" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not bags.exists()


def test_a_window_longer_than_the_run_is_refused(tmp_path):
    path = _write(tmp_path, {"/**": {"ros__parameters": {"run": {"duration": 0.1}}},
                             "planner": {"ros__parameters": {
                                 "kind": "arns", "reading": "theta",
                                 "identifier": {"kind": "sw_rls", "window": 5000}}}})
    message = _refused(path)
    assert "planner.identifier.window" in message and "longer than the run" in message


def test_config_error_survives_pickling():
    import pickle

    err = pickle.loads(pickle.dumps(ConfigError(["a.yaml: x: bad", "b.yaml: y: bad"])))
    assert err.problems == ["a.yaml: x: bad", "b.yaml: y: bad"]
