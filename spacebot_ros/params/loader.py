"""Load and validate ROS 2 parameter YAML files before anything starts.

Files have the ROS 2 layout (``node_name: {ros__parameters: {...}}``, ``/**`` for parameters
every node reads) so they also load with ``--ros-args --params-file``. Later files override
earlier ones key by key. Every problem is collected and reported at once, each naming the file,
the key and what is allowed; nothing is run or written when any is found.
"""

from __future__ import annotations

import copy
import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from spacebot_ros.params import plugins
from spacebot_ros.params.schema import (
    BOOL,
    DOUBLE,
    DOUBLE_ARRAY,
    INTEGER,
    INTEGER_ARRAY,
    SCHEMA,
    SHARED,
    STRING,
    STRING_ARRAY,
    ParamSpec,
    key_label,
    sections_declaring,
)
from spacebot_ros.params.urdf_checks import URDF_REPLACES, check_urdf

ROS_PARAMETERS = "ros__parameters"


class ConfigError(ValueError):
    """A parameter file was refused; ``problems`` lists every 'file: key: what is wrong'."""

    def __init__(self, problems: Sequence[str]) -> None:
        self.problems = list(problems)
        super().__init__("invalid parameters:\n  " + "\n  ".join(self.problems))

    def __reduce__(self):
        # Survive pickling (process pools): rebuild from the list, not the joined message.
        return (ConfigError, (self.problems,))


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys instead of silently keeping the last."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False):
    seen: dict[Any, int] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        seen[key] = 1
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping
)


FOR_SCHEME = "for_scheme."
"""controller.for_scheme.<scheme>.<per-joint key>: a robot file's per-joint value for one
scheme (docs/robots.md, "Presets on a robot of your own")."""


@dataclass
class Layers:
    """How the per-joint values were layered, for a URDF robot's presets (``_fit_per_joint``):
    each per-joint key's values in the order files set them, and the robot file's
    ``for_scheme`` values; ``seq`` numbers the sources (files, then overrides) in order."""

    history: dict[tuple[str, str], list[tuple[int, str, Any]]] = field(default_factory=dict)
    for_scheme: dict[tuple[str, str], tuple[int, str, Any]] = field(default_factory=dict)
    seq: int = 0
    # the keys _fit_per_joint put a value in place for (kept through ``with_overrides``):
    # bringup hands their values in force to the nodes, which read the files themselves
    fitted: set[tuple[str, str]] = field(default_factory=set)


@dataclass
class Params:
    """Validated parameters, defaults filled, per section; plus where each value came from."""

    values: dict[str, dict[str, Any]]
    origin: dict[tuple[str, str], str] = field(default_factory=dict)
    files: dict[str, str] = field(default_factory=dict)  # path -> text, for run metadata
    layers: Layers = field(default_factory=Layers)
    # what the loader fitted to the robot (a preset's per-joint lists for another joint count)
    notes: list[str] = field(default_factory=list)

    @property
    def shared(self) -> dict[str, Any]:
        return self.values[SHARED]

    def node(self, name: str) -> dict[str, Any]:
        """What node ``name`` receives from the files: the shared keys plus its own section."""
        return {**self.values[SHARED], **self.values[name]}

    def get(self, section: str, key: str) -> Any:
        return self.values[section][key]

    def with_overrides(self, overrides: Mapping[str, Mapping[str, Any]],
                       source: str = "<command line>") -> Params:
        """A copy with ``{section: {key: value}}`` applied and re-validated."""
        problems: list[str] = []
        values = copy.deepcopy(self.values)
        origin = dict(self.origin)
        layers = copy.deepcopy(self.layers)
        for section, entries in overrides.items():
            _apply_section(source, section, entries, values, origin, problems, layers)
        notes = _cross_check(values, origin, problems, layers)
        if problems:
            raise ConfigError(problems)
        return Params(values, origin, dict(self.files), layers, [*self.notes, *notes])


def parse_override(text: str) -> tuple[str, str, Any]:
    """``SECTION:KEY=VALUE`` (or ``KEY=VALUE`` for a shared key) from a command line's --set;
    the value is read as YAML, so 2.0, true and [1.0, 2.0] get their types."""
    if "=" not in text:
        raise ConfigError([f"--set {text!r}: expected SECTION:KEY=VALUE"])
    left, raw = text.split("=", 1)
    section, key = left.split(":", 1) if ":" in left else (SHARED, left)
    if section not in SCHEMA:
        raise ConfigError([f"--set {text!r}: section {section!r} is not one of "
                           + ", ".join(SCHEMA)])
    return section, key, yaml.safe_load(raw)


def defaults() -> dict[str, dict[str, Any]]:
    return {sec: {k: copy.deepcopy(s.default) for k, s in specs.items()}
            for sec, specs in SCHEMA.items()}


def load_params(paths: Sequence[str | Path] = (),
                overrides: Mapping[str, Mapping[str, Any]] | None = None) -> Params:
    """Validate ``paths`` in order (later override earlier) over the schema defaults.

    Raises ConfigError listing every problem; returns Params otherwise.
    """
    problems: list[str] = []
    values = defaults()
    origin: dict[tuple[str, str], str] = {}
    files: dict[str, str] = {}
    layers = Layers()
    for path in paths:
        name = str(path)
        doc = _read_yaml(Path(path), problems)
        if doc is None:
            continue
        files[name] = Path(path).read_text(encoding="utf-8")
        for section, body in doc.items():
            section = str(section)
            if section not in SCHEMA:
                problems.append(
                    f"{name}: section {section!r} is not a node of this bench; allowed: "
                    + ", ".join(repr(s) for s in SCHEMA))
                continue
            if not isinstance(body, Mapping) or set(body) != {ROS_PARAMETERS}:
                problems.append(
                    f"{name}: section {section!r} must hold exactly one key "
                    f"{ROS_PARAMETERS!r} (ROS 2 parameter file layout)")
                continue
            entries = body[ROS_PARAMETERS]
            if entries is None:
                continue
            if not isinstance(entries, Mapping):
                problems.append(f"{name}: {section}.{ROS_PARAMETERS} must be a mapping of "
                                "parameter names to values")
                continue
            _apply_section(name, section, entries, values, origin, problems, layers)
    if overrides:
        for section, entries in overrides.items():
            _apply_section("<command line>", section, entries, values, origin, problems,
                           layers)
    notes = _cross_check(values, origin, problems, layers)
    if problems:
        raise ConfigError(problems)
    return Params(values, origin, files, layers, notes)


def _read_yaml(path: Path, problems: list[str]) -> Mapping[str, Any] | None:
    name = str(path)
    if not path.exists():
        problems.append(f"{name}: no such parameter file")
        return None
    if not path.is_file():
        problems.append(f"{name}: not a regular file")
        return None
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        problems.append(f"{name}: cannot be read ({exc})")
        return None
    try:
        doc = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        problems.append(f"{name}: not valid YAML{where}: {what}")
        return None
    if doc is None:
        problems.append(f"{name}: the file is empty; expected sections like "
                        f"'plant: {{{ROS_PARAMETERS}: ...}}'")
        return None
    if not isinstance(doc, Mapping):
        problems.append(f"{name}: top level must be a mapping of node names "
                        f"(allowed: {', '.join(SCHEMA)}), got {type(doc).__name__}")
        return None
    return doc


def _flatten(prefix: str, entries: Mapping[Any, Any], out: dict[str, Any]) -> None:
    for key, value in entries.items():
        full = f"{prefix}{key}"
        if isinstance(value, Mapping):
            _flatten(full + ".", value, out)
        else:
            out[full] = value


def _apply_section(name: str, section: str, entries: Mapping[str, Any],
                   values: dict[str, dict[str, Any]], origin: dict[tuple[str, str], str],
                   problems: list[str], layers: Layers) -> None:
    flat: dict[str, Any] = {}
    _flatten("", entries, flat)
    specs = SCHEMA[section]
    layers.seq += 1
    for key, value in flat.items():
        if section == "controller" and key.startswith(FOR_SCHEME):
            _apply_for_scheme(name, key, value, problems, layers)
            continue
        spec = specs.get(key)
        if spec is None:
            problems.append(f"{name}: {key_label(section, key)}: {_unknown_hint(section, key)}")
            continue
        problem = check_value(spec, value)
        if problem:
            problems.append(f"{name}: {key_label(section, key)} = {value!r}: {problem}; "
                            f"allowed: {spec.allowed()}")
            continue
        values[section][key] = copy.deepcopy(value)
        origin[(section, key)] = name
        if spec.length_of is not None:
            layers.history.setdefault((section, key), []).append(
                (layers.seq, name, copy.deepcopy(value)))


def _apply_for_scheme(name: str, key: str, value: Any, problems: list[str],
                      layers: Layers) -> None:
    """``controller.for_scheme.<scheme>.<key>``: checked like ``<key>`` itself, kept aside
    for ``_fit_per_joint``; only per-joint keys and known scheme names."""
    scheme, _, inner = key[len(FOR_SCHEME):].partition(".")
    spec = SCHEMA["controller"].get(inner)
    selector = SCHEMA["controller"][plugins.SELECTORS["controller"]]  # built-ins and plugins
    if check_value(selector, scheme):
        problems.append(f"{name}: controller.{key}: unknown scheme {scheme!r}; allowed: "
                        + selector.allowed())
        return
    if spec is None or spec.length_of is None:
        per_joint = sorted(k for k, s in SCHEMA["controller"].items() if s.length_of)
        problems.append(f"{name}: controller.{key}: {inner!r} is not a per-joint controller "
                        "parameter; allowed: " + ", ".join(per_joint))
        return
    problem = check_value(spec, value)
    if problem:
        problems.append(f"{name}: controller.{key} = {value!r}: {problem}; allowed: "
                        f"{spec.allowed()}")
        return
    layers.for_scheme[(scheme, inner)] = (layers.seq, name, copy.deepcopy(value))


def _fit_per_joint(section: str, key: str, want: int, values: dict[str, dict[str, Any]],
                   origin: dict[tuple[str, str], str], layers: Layers) -> str | None:
    """A URDF robot's per-joint value when presets for another robot are layered on its file
    (docs/robots.md, "Presets on a robot of your own"): the robot file's
    ``for_scheme.<scheme>.<key>`` for the scheme that runs, unless a later source set ``key``
    with one entry per joint; else, where the value in force has another length and came from
    a file (a preset written for the built-in robot's four joints), the last value with one
    entry per joint that an earlier file set. Replaces the value; returns a note saying so
    (None: nothing replaced; a wrong length left is refused by the caller)."""
    value = values[section][key]
    src = origin.get((section, key), "<defaults>")
    history = layers.history.get((section, key), [])
    last_seq = history[-1][0] if history else 0
    alt = None
    if src == "<command line>" and len(value) != want:
        return None  # what the user typed for this run: refused, never replaced
    if section == "controller":
        hit = layers.for_scheme.get((values["controller"]["scheme"], key))
        if hit is not None and (len(value) != want or hit[0] >= last_seq):
            alt = hit
            label = f"{hit[1]}'s for_scheme.{values['controller']['scheme']}.{key}"
    if alt is None and len(value) != want:
        fits = [h for h in history if len(h[2]) == want]
        if fits:
            alt = fits[-1]
            label = f"{alt[1]}'s {key}"
    if alt is None or alt[2] == value:
        return None
    values[section][key] = copy.deepcopy(alt[2])
    origin[(section, key)] = alt[1]
    layers.fitted.add((section, key))
    was = f"{src}'s {len(value)} values" if len(value) != want else f"{src}'s value"
    return f"{key_label(section, key)}: {label} ({want} joints) in place of {was}"


def _unknown_hint(section: str, key: str) -> str:
    elsewhere = [s for s in sections_declaring(key) if s != section]
    if elsewhere:
        return f"unknown key here; it belongs in section {elsewhere[0]!r}"
    close = difflib.get_close_matches(key, list(SCHEMA[section]), n=3)
    hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
    return f"unknown key{hint} (keys of {section!r}: {', '.join(sorted(SCHEMA[section]))})"


def _is_number(value: Any, integer: bool) -> bool:
    if isinstance(value, bool):
        return False
    return isinstance(value, int) if integer else isinstance(value, float)


def check_value(spec: ParamSpec, value: Any) -> str | None:
    """The problem with ``value`` under ``spec``, or None if it is allowed."""
    scalar = spec.type in (DOUBLE, INTEGER, BOOL, STRING)
    if scalar:
        items = [value]
    else:
        if not isinstance(value, list):
            return f"expected a list, got {type(value).__name__}"
        if not value:
            return "empty list"
        items = value
    elem = {DOUBLE_ARRAY: DOUBLE, INTEGER_ARRAY: INTEGER, STRING_ARRAY: STRING}.get(
        spec.type, spec.type)
    for item in items:
        if elem in (DOUBLE, INTEGER):
            if not _is_number(item, elem == INTEGER):
                got = type(item).__name__
                if elem == DOUBLE and _is_number(item, True):
                    return ("expected a floating-point number, got the integer "
                            f"{item} (ROS 2 parameters are typed: write {item}.0)")
                return f"expected {'an integer' if elem == INTEGER else 'a float'}, got {got}"
            if elem == DOUBLE and not math.isfinite(item):
                return "not a finite number"
            if spec.low is not None and (item <= spec.low if spec.low_open else item < spec.low):
                return "out of range"
            if spec.high is not None and item > spec.high:
                return "out of range"
        elif elem == BOOL:
            if not isinstance(item, bool):
                return f"expected true or false, got {type(item).__name__}"
        elif elem == STRING:
            if not isinstance(item, str):
                return f"expected a string, got {type(item).__name__}"
            if spec.choices and item not in spec.choices:
                return "not an allowed choice"
    if spec.length is not None and len(items) != spec.length:
        return f"expected {spec.length} elements, got {len(items)}"
    return None


def _cross_check(values: dict[str, dict[str, Any]], origin: dict[tuple[str, str], str],
                 problems: list[str], layers: Layers) -> list[str]:
    """Relations between keys: array lengths, windows, capture inside the run. Returns the
    notes of what was fitted to a URDF robot (``_fit_per_joint``)."""
    notes: list[str] = []

    def src(section: str, key: str) -> str:
        return origin.get((section, key), "<defaults>")

    urdf_n = check_urdf(values, origin, src(SHARED, "robot.urdf"), problems)
    urdf = bool(values[SHARED]["robot.urdf"])
    for section, specs in SCHEMA.items():
        for key, spec in specs.items():
            if spec.length_of is None:
                continue
            if urdf and section == SHARED and key.startswith(URDF_REPLACES):
                continue  # the built-in robot's table: a URDF robot carries its own
            if urdf and urdf_n is None:
                continue  # the URDF was refused: its n is unknown
            want = urdf_n if urdf else len(values[SHARED][spec.length_of])
            of = f"the joints of robot.urdf ({want})" if urdf else (
                f"as many as {spec.length_of} ({want})")
            if urdf:
                note = _fit_per_joint(section, key, want, values, origin, layers)
                if note:
                    notes.append(note)
            value = values[section][key]
            if urdf and (section, key) not in origin and len(set(value)) == 1:
                # a uniform default (a plugin's gains the robot's file cannot know about)
                # means "the same for every joint": one entry per joint of this robot
                values[section][key] = [value[0]] * want
            got = len(values[section][key])
            if got != want:
                problems.append(
                    f"{src(section, key)}: {key_label(section, key)} has {got} elements; allowed: "
                    f"one per joint, {of}")
    shared = values[SHARED]
    lo, hi = shared["run.metrics_window"]
    if not lo < hi:
        problems.append(f"{src(SHARED, 'run.metrics_window')}: /**.run.metrics_window = "
                        f"{[lo, hi]!r}: start must be before end")
    planner = values["planner"]
    window_s = planner["identifier.window"] * shared["run.dt"]
    identifies = planner["kind"] == "arns" and planner["reading"] in ("theta", "payload")
    if identifies and planner["identifier.kind"] == "sw_rls" and window_s > shared["run.duration"]:
        problems.append(
            f"{src('planner', 'identifier.window')}: planner.identifier.window = "
            f"{planner['identifier.window']!r} samples ({window_s:g} s) is longer than the run; "
            f"allowed: at most run.duration / run.dt = "
            f"{int(shared['run.duration'] / shared['run.dt'])}")
    ctrl = values["controller"]
    if ctrl["scheme"] == "s4_pso_elm" and ctrl["pso.window"] <= ctrl["adaptive.hidden_nodes"]:
        problems.append(
            f"{src('controller', 'pso.window')}: controller.pso.window = {ctrl['pso.window']!r}:"
            f" must exceed adaptive.hidden_nodes ({ctrl['adaptive.hidden_nodes']}), or every "
            "candidate fits the window exactly; allowed: an integer > hidden_nodes")
    for section in ("controller", "planner"):
        selector = plugins.SELECTORS[section]
        problem = plugins.problems_of(section, values[section][selector])
        if problem:
            problems.append(f"{src(section, selector)}: {section}.{selector} = "
                            f"{values[section][selector]!r}: {problem}")
    if ctrl["scheme"] == "s5_model_pso_elm" and values["planner"]["kind"] != "arns":
        # the controller node waits for the planner's PayloadEstimate of each state (lockstep)
        problems.append(
            f"{src('controller', 'scheme')}: controller.scheme = 's5_model_pso_elm' takes the "
            f"planner's payload estimate, but planner.kind = {values['planner']['kind']!r} "
            "publishes none; allowed: planner.kind 'arns' (reading 'payload' to identify it)")
    plant = values["plant"]
    if plant["payload.mode"] == "capture" and plant["payload.capture_time"] >= shared[
            "run.duration"]:
        problems.append(
            f"{src('plant', 'payload.capture_time')}: plant.payload.capture_time = "
            f"{plant['payload.capture_time']!r}: must fall inside the run; allowed: "
            f"[0, run.duration = {shared['run.duration']!r})")
    return notes


def files_read(params: Params) -> str:
    """The parameter files a run read, resolved (what every run prints first)."""
    return ", ".join(str(Path(f).resolve()) for f in params.files) or "(none)"
