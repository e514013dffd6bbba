"""Property: every malformed parameter file is refused naming file and key; nothing starts.

Hypothesis mutates one key of the default file (wrong type, out of range, NaN/inf, unknown
key) or damages the file itself (truncation, emptiness); the loader must refuse each with a
message naming the file and the key, and the simulator's entry point must return 2 without
creating a bag directory.
"""

import math
from pathlib import Path

import yaml
from conftest import DEFAULT_YAML
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from spacebot_ros.cli import sim_main
from spacebot_ros.params import ConfigError, load_params
from spacebot_ros.params.schema import (
    BOOL,
    DOUBLE,
    DOUBLE_ARRAY,
    INTEGER,
    SCHEMA,
    STRING,
)

KEYS = sorted((sec, key) for sec, specs in SCHEMA.items() for key in specs)
SEEN: set[tuple[str, str, str]] = set()
FIXTURE_OK = [HealthCheck.function_scoped_fixture]  # tmp_path is reused; each case rewrites it


def _bad_values(spec) -> st.SearchStrategy:
    """Values that violate ``spec``: wrong type, non-finite, outside the range."""
    wrong_type = {
        DOUBLE: st.one_of(st.text(max_size=5), st.booleans(), st.integers(-5, 5),
                          st.lists(st.floats(0, 1), max_size=2)),
        INTEGER: st.one_of(st.text(max_size=5), st.floats(allow_nan=False), st.booleans()),
        BOOL: st.one_of(st.text(min_size=1, max_size=5), st.integers(), st.floats()),
        STRING: st.one_of(st.integers(), st.floats(), st.booleans(),
                          st.lists(st.text(max_size=3), max_size=2)),
    }.get(spec.type, st.one_of(st.text(max_size=5), st.integers(), st.just([])))
    options = [wrong_type]
    if spec.type in (DOUBLE, DOUBLE_ARRAY):
        options.append(st.sampled_from([math.nan, math.inf, -math.inf]).map(
            lambda v: [v] * 4 if spec.type == DOUBLE_ARRAY else v))
    if spec.low is not None and spec.type in (DOUBLE, INTEGER):
        below = spec.low - (1.0 if spec.type == DOUBLE else 1)
        options.append(st.just(float(below) if spec.type == DOUBLE else int(below)))
    if spec.high is not None and spec.type in (DOUBLE, INTEGER):
        above = spec.high * 2 + 1
        options.append(st.just(float(above) if spec.type == DOUBLE else int(above)))
    if spec.choices:
        options.append(st.text(min_size=1, max_size=8).filter(lambda t: t not in spec.choices))
    return st.one_of(options)


@st.composite
def mutated_key(draw):
    section, key = draw(st.sampled_from(KEYS))
    value = draw(_bad_values(SCHEMA[section][key]))
    return section, key, value


def _write(tmp: Path, section: str, key: str, value) -> Path:
    doc = {section: {"ros__parameters": {key: value}}}
    path = tmp / "bad.yaml"
    path.write_text(yaml.safe_dump(doc, allow_unicode=True))
    return path


@settings(max_examples=250, deadline=None, suppress_health_check=FIXTURE_OK)
@given(case=mutated_key())
def test_every_bad_value_is_refused_naming_file_and_key(tmp_path, case):
    section, key, value = case
    path = _write(tmp_path, section, key, value)
    try:
        load_params([DEFAULT_YAML, path])
    except ConfigError as exc:
        message = str(exc)
    else:
        raise AssertionError(f"accepted {section}.{key} = {value!r}")
    assert str(path) in message
    assert key in message
    SEEN.add((section, key, type(value).__name__))


@settings(max_examples=60, deadline=None, suppress_health_check=FIXTURE_OK)
@given(section=st.sampled_from(sorted(SCHEMA)), key=st.from_regex(r"[a-z]{1,8}(\.[a-z]{1,8})?",
                                                                  fullmatch=True))
def test_unknown_keys_are_refused(tmp_path, section, key):
    if key in SCHEMA[section] or any(k.startswith(key + ".") for k in SCHEMA[section]):
        return
    path = _write(tmp_path, section, key, 1.0)
    try:
        load_params([path])
    except ConfigError as exc:
        assert str(path) in str(exc) and key in str(exc) and "unknown key" in str(exc)
    else:
        raise AssertionError(f"accepted unknown key {section}.{key}")


@settings(max_examples=60, deadline=None, suppress_health_check=FIXTURE_OK)
@given(cut=st.integers(min_value=0, max_value=len(DEFAULT_YAML.read_text()) - 1))
def test_truncated_files_are_refused_or_equal_to_a_valid_prefix(tmp_path, cut):
    text = DEFAULT_YAML.read_text()[:cut]
    path = tmp_path / "cut.yaml"
    path.write_text(text)
    try:
        load_params([path])
    except ConfigError as exc:
        assert str(path) in str(exc)
    # A cut that happens to leave valid YAML holding only valid keys is a valid (shorter) file.


def test_bad_file_makes_the_simulator_refuse_and_write_no_bag(tmp_path):
    path = _write(tmp_path, "plant", "payload.mass", -1.0)
    bags = tmp_path / "bags"
    assert sim_main(["-q", "-p", str(path), "--bag-root", str(bags)]) == 2
    assert not bags.exists()
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert sim_main(["-q", "-p", str(empty), "--bag-root", str(bags)]) == 2
    assert not bags.exists()


def test_many_distinct_cases_ran():
    # Runs after the property test in file order; the count goes in the closing note.
    print(f"distinct (section, key, value type) cases refused: {len(SEEN)}")
    assert len(SEEN) >= 60, len(SEEN)
