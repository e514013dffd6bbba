"""Sweep specifications: base files, presets and axes, expanded into validated cases.

A spec is one YAML file::

    sweep:
      name: payload_mc
      base: [config/default.yaml]            # parameter files every case starts from
      set: {run.duration: 40.0}              # overrides every case gets (SECTION:KEY or KEY)
      presets:                               # crossed with everything below
        - {name: s4, files: [config/planner_arns_payload.yaml,
                             config/schemes/s4_pso_elm_1khz.yaml]}
      grid:                                  # Cartesian product
        plant:payload.mass: {values: [10.0, 30.0]}
        plant:payload.offset: {linspace: [0.3, 0.8, 3]}
      monte_carlo:                           # 'samples' joint draws, seeded
        samples: 200
        seed: 13
        axes:
          plant:payload.mass: {uniform: [5.0, 50.0]}
          plant:payload.inertia: {uniform: [0.5, 1.5], relative: true}  # x the base value
          plant:disturbance.seed: {uniform: [1, 100000]}   # integer key: integer draws
          controller:seed: {choice: [0, 1, 2]}
          plant:payload.mode: {choice: [attached, none], weights: [0.9, 0.1]}
          plant:payload.inertia: {uniform: [0.01, 0.5], relative: plant:payload.mass}

``relative: true`` multiplies the drawn value by the preset's own value of the key;
``relative: SECTION:KEY`` by this case's value of another axis (an inertia as mass x k^2, k^2
drawn). ``weights`` (choice only) are the choice's probabilities, so a rare
category (no payload at all: ``payload.mode: none``) is drawn with the probability it should
have, not by repeating it in the list.

Cases = presets x grid x samples. Draws are made once, from the seed, before any case runs,
so the same spec always gives the same cases (and the same case hashes, for resuming). Every
case's parameters are validated by the bench's one schema (``load_params``) before anything
starts: a bad spec names the file, the key and what is allowed, and nothing runs.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from spacebot_ros.params import ConfigError, Params, load_params
from spacebot_ros.params.schema import DOUBLE, INTEGER, SCHEMA, SHARED
from spacebot_ros.params.spec import DOUBLE_ARRAY
from spacebot_ros.paths import share_dir
from spacebot_ros.sweep import vector_draws
from spacebot_ros.sweep.vector_draws import VECTOR_KINDS

GRID_KINDS = ("values", "linspace")
DRAW_KINDS = ("uniform", "normal", "choice", *VECTOR_KINDS)
TOP_KEYS = ("name", "base", "set", "presets", "grid", "monte_carlo")
MC_KEYS = ("samples", "seed", "axes")
AXIS_OPTIONS = ("relative", "weights")


@dataclass(frozen=True)
class Case:
    """One fully resolved run: files, overrides and the validated parameters they give."""

    index: int
    preset: str
    files: tuple[str, ...]
    overrides: dict[str, dict[str, Any]]  # section -> key -> value (the axes and 'set')
    axes: dict[str, Any]  # swept "section:key" -> this case's value
    params: Params = field(repr=False, compare=False)
    case_id: str = ""

    def set_arguments(self) -> list[str]:
        """``--set`` arguments reproducing ``overrides`` on a spacebot-sim command line."""
        out = []
        for section, entries in self.overrides.items():
            for key, value in entries.items():
                where = key if section == SHARED else f"{section}:{key}"
                out.append(f"{where}={yaml_scalar(value)}")
        return out


@dataclass
class SweepSpec:
    """A parsed spec and the cases it expands to."""

    path: Path
    text: str
    name: str
    axis_keys: list[str]
    cases: list[Case]

    def as_json(self) -> dict[str, Any]:
        return {"path": str(self.path), "name": self.name, "text": self.text,
                "axes": self.axis_keys, "cases": len(self.cases)}


def yaml_scalar(value: Any) -> str:
    """A value as text that ``yaml.safe_load`` reads back to the identical Python value.

    repr() of a float round-trips exactly, but PyYAML (YAML 1.1) reads '1e-05' as a string:
    the mantissa needs a decimal point.
    """
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = repr(value)
        if "e" in text and "." not in text.split("e")[0]:
            mant, exp = text.split("e")
            text = f"{mant}.0e{exp}"
        return text
    if isinstance(value, list):
        return "[" + ", ".join(yaml_scalar(v) for v in value) + "]"
    if isinstance(value, str):
        return json.dumps(value)
    return str(value)


def resolve_file(name: str, spec_dir: Path) -> Path:
    """A parameter file named in a spec: as given, else beside the spec, else in the share."""
    p = Path(name)
    if p.is_absolute() or p.exists():
        return p.resolve()
    for root in (spec_dir, share_dir()):
        if (root / p).exists():
            return (root / p).resolve()
    return p  # load_params reports "no such parameter file" with the name as written


def case_hash(params: Params) -> str:
    """Hash of the resolved parameter values (what the case computes), for resuming."""
    text = json.dumps(params.values, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _split_key(where: str, key: str, problems: list[str]) -> tuple[str, str] | None:
    section, name = key.split(":", 1) if ":" in key else (SHARED, key)
    if section not in SCHEMA:
        problems.append(f"{where}: {key!r}: section {section!r} is not one of "
                        + ", ".join(SCHEMA))
        return None
    if name not in SCHEMA[section]:
        problems.append(f"{where}: {key!r}: unknown key of section {section!r}; allowed keys: "
                        + ", ".join(sorted(SCHEMA[section])))
        return None
    return section, name


def _number_pair(where: str, value: Any, problems: list[str], n: int = 2) -> list[float] | None:
    ok = (isinstance(value, list) and len(value) == n
          and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value))
    if not ok:
        problems.append(f"{where}: expected a list of {n} numbers, got {value!r}")
        return None
    return [float(v) for v in value]


class _Axis:
    """One swept key: grid values, or a distribution to draw from."""

    def __init__(self, where: str, key: str, body: Any, kinds: Sequence[str],
                 problems: list[str]) -> None:
        self.key, self.where, self.ok = key, f"{where}.{key}", False
        target = _split_key(where, key, problems)
        if target is None:
            return
        self.section, self.name = target
        self.spec = SCHEMA[self.section][self.name]
        if not isinstance(body, Mapping):
            problems.append(f"{self.where}: expected a mapping with one of "
                            + ", ".join(kinds) + f", got {body!r}")
            return
        found = [k for k in body if k in kinds]
        extra = [k for k in body if k not in kinds and k not in AXIS_OPTIONS]
        if len(found) != 1 or extra:
            problems.append(f"{self.where}: {sorted(map(str, body))!r}: allowed: exactly one of "
                            + ", ".join(kinds) + " (plus optional relative: true)")
            return
        self.kind, self.arg = found[0], body[found[0]]
        rel = body.get("relative", False)
        if not isinstance(rel, bool | str):
            problems.append(f"{self.where}.relative = {rel!r}; allowed: true, false or the "
                            "SECTION:KEY of another axis")
            return
        # True: x the preset's value; "section:key": x that axis' value in the same case
        self.relative: bool | str = rel
        vector = self.kind in VECTOR_KINDS and self.spec.type == DOUBLE_ARRAY
        if self.relative and self.spec.type != DOUBLE and not vector:
            problems.append(f"{self.where}: relative needs a floating-point key; "
                            f"{key!r} is {self.spec.allowed()}")
            return
        self.weights: list[float] | None = None
        if "weights" in body and not self._weights(body["weights"], problems):
            return
        self.ok = self._check(problems)

    def _weights(self, weights: Any, problems: list[str]) -> bool:
        """Probabilities of a choice's values (normalized): a rare category at its rate."""
        n = len(self.arg) if isinstance(self.arg, list) else -1
        ok = (self.kind == "choice" and isinstance(weights, list) and len(weights) == n
              and all(isinstance(w, int | float) and not isinstance(w, bool) and w >= 0
                      and math.isfinite(w) for w in weights) and sum(weights) > 0)
        if not ok:
            problems.append(f"{self.where}.weights = {weights!r}; allowed: with choice only, "
                            f"one number >= 0 per value ({n}), not all zero")
            return False
        total = float(sum(weights))
        self.weights = [float(w) / total for w in weights]
        return True

    def _check(self, problems: list[str]) -> bool:
        if self.kind in ("values", "choice"):
            if not isinstance(self.arg, list) or not self.arg:
                problems.append(f"{self.where}.{self.kind}: expected a non-empty list, "
                                f"got {self.arg!r}")
                return False
            return True
        if self.kind in VECTOR_KINDS:
            return self._check_vector(problems)
        n = 3 if self.kind == "linspace" else 2
        pair = _number_pair(f"{self.where}.{self.kind}", self.arg, problems, n)
        if pair is None:
            return False
        if self.kind == "linspace" and (pair[2] < 1 or pair[2] != int(pair[2])):
            problems.append(f"{self.where}.linspace: [start, stop, count] needs a count >= 1")
            return False
        if self.spec.type not in (DOUBLE, INTEGER) or (
                self.kind == "normal" and self.spec.type != DOUBLE):
            problems.append(f"{self.where}.{self.kind}: needs a numeric key; {self.key!r} is "
                            f"{self.spec.allowed()}")
            return False
        if self.kind == "uniform" and not pair[0] <= pair[1]:
            problems.append(f"{self.where}.uniform: [low, high] needs low <= high")
            return False
        self.arg = pair
        return True

    def _check_vector(self, problems: list[str]) -> bool:
        """shell / box / rotation (sweep/vector_draws.py): a 3-vector key; [low, high] with
        0 <= low <= high (box: 0 < low), rotation: ``uniform``."""
        if self.spec.type != DOUBLE_ARRAY or self.spec.length != 3:
            problems.append(f"{self.where}.{self.kind}: draws a 3-vector; {self.key!r} is "
                            f"{self.spec.allowed()}")
            return False
        if self.kind == "rotation":
            if self.arg != "uniform":
                problems.append(f"{self.where}.rotation = {self.arg!r}; allowed: uniform")
                return False
            return True
        pair = _number_pair(f"{self.where}.{self.kind}", self.arg, problems, 2)
        if pair is None:
            return False
        if not (0.0 <= pair[0] <= pair[1]) or (self.kind == "box" and pair[0] <= 0.0):
            problems.append(f"{self.where}.{self.kind}: [low, high] needs "
                            f"{'0 < low' if self.kind == 'box' else '0 <= low'} <= high, "
                            f"got {self.arg!r}")
            return False
        self.arg = pair
        return True

    def _typed(self, x: Any) -> Any:
        if self.spec.type == INTEGER and isinstance(x, float | np.floating) and x == int(x):
            return int(x)
        if self.spec.type == DOUBLE and isinstance(x, int | np.integer) \
                and not isinstance(x, bool):
            return float(x)
        return x.item() if isinstance(x, np.generic) else x

    def grid(self) -> list[Any]:
        if self.kind == "values":
            return [self._typed(v) for v in self.arg]
        lo, hi, num = self.arg
        return [self._typed(float(x)) for x in np.linspace(lo, hi, int(num))]

    def draw(self, rng: np.random.Generator) -> Any:
        """One draw. Samples are drawn one after another (all axes of sample j before any of
        sample j + 1), so the first N samples do not depend on how many the spec asks for."""
        if self.kind == "choice":
            if self.weights is None:
                pick = int(rng.integers(0, len(self.arg)))
            else:  # one uniform draw per pick, inverted through the cumulative weights
                pick = min(int(np.searchsorted(np.cumsum(self.weights), rng.uniform(),
                                               side="right")), len(self.arg) - 1)
            return self._typed(copy.deepcopy(self.arg[pick]))
        if self.kind == "rotation":
            return vector_draws.rotation(rng)
        if self.kind in VECTOR_KINDS:
            return getattr(vector_draws, self.kind)(rng, *self.arg)
        a, b = self.arg
        if self.spec.type == INTEGER:  # inclusive integer draws
            return int(rng.integers(int(a), int(b) + 1))
        return float(rng.uniform(a, b) if self.kind == "uniform" else rng.normal(a, b))


def _mapping(where: str, value: Any, problems: list[str]) -> Mapping[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        problems.append(f"{where}: expected a mapping, got {type(value).__name__}")
        return {}
    return value


def _overrides(where: str, entries: Mapping[str, Any], problems: list[str]
               ) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for key, value in entries.items():
        target = _split_key(where, str(key), problems)
        if target is not None:
            out.setdefault(target[0], {})[target[1]] = value
    return out


def _presets(name: str, doc: Any, spec_dir: Path, problems: list[str]
             ) -> list[tuple[str, list[str], dict[str, dict[str, Any]]]]:
    if doc is None:
        return [("base", [], {})]
    if not isinstance(doc, list) or not doc:
        problems.append(f"{name}: sweep.presets: expected a non-empty list of "
                        "{name: ..., files: [...], set: {...}}")
        return []
    out = []
    for i, item in enumerate(doc):
        where = f"{name}: sweep.presets[{i}]"
        if not isinstance(item, Mapping) or "name" not in item or not set(item) <= {
                "name", "files", "set"}:
            problems.append(f"{where}: expected a mapping with name and optional files, set; "
                            f"got {item!r}")
            continue
        files = item.get("files") or []
        if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
            problems.append(f"{where}.files: expected a list of parameter file names")
            continue
        over = _overrides(f"{where}.set", _mapping(f"{where}.set", item.get("set"), problems),
                          problems)
        out.append((str(item["name"]), [str(resolve_file(f, spec_dir)) for f in files], over))
    names = [p[0] for p in out]
    if len(set(names)) != len(names):
        problems.append(f"{name}: sweep.presets: names must be unique, got {names!r}")
    return out


def load_spec(path: str | Path) -> SweepSpec:
    """Parse, expand and validate a spec; ConfigError lists every problem (nothing runs)."""
    path = Path(path)
    name = str(path)
    try:
        text = path.read_text(encoding="utf-8")
        doc = yaml.safe_load(text)
    except OSError as exc:
        raise ConfigError([f"{name}: cannot be read ({exc.strerror or exc})"]) from None
    except yaml.YAMLError as exc:
        raise ConfigError([f"{name}: not valid YAML: {str(exc).splitlines()[0]}"]) from None
    if not isinstance(doc, Mapping) or set(doc) != {"sweep"} or not isinstance(
            doc["sweep"], Mapping):
        raise ConfigError([f"{name}: top level must be one mapping 'sweep:'; allowed keys under "
                           "it: " + ", ".join(TOP_KEYS)])
    body = doc["sweep"]
    problems: list[str] = []
    unknown = [k for k in body if k not in TOP_KEYS]
    if unknown:
        problems.append(f"{name}: sweep: unknown keys {unknown!r}; allowed: " + ", ".join(TOP_KEYS))
    spec_dir = path.resolve().parent
    base = body.get("base") or []
    if not isinstance(base, list) or not all(isinstance(f, str) for f in base):
        problems.append(f"{name}: sweep.base: expected a list of parameter file names")
        base = []
    base_files = [str(resolve_file(f, spec_dir)) for f in base] or [
        str(share_dir() / "config" / "default.yaml")]
    fixed = _overrides(f"{name}: sweep.set", _mapping(f"{name}: sweep.set", body.get("set"),
                                                         problems), problems)
    presets = _presets(name, body.get("presets"), spec_dir, problems)
    grid = [_Axis(f"{name}: sweep.grid", str(k), v, GRID_KINDS, problems)
            for k, v in _mapping(f"{name}: sweep.grid", body.get("grid"), problems).items()]
    mc = _mapping(f"{name}: sweep.monte_carlo", body.get("monte_carlo"), problems)
    bad_mc = [k for k in mc if k not in MC_KEYS]
    if bad_mc:
        problems.append(f"{name}: sweep.monte_carlo: unknown keys {bad_mc!r}; allowed: "
                        + ", ".join(MC_KEYS))
    draws = [_Axis(f"{name}: sweep.monte_carlo.axes", str(k), v, DRAW_KINDS, problems)
             for k, v in _mapping(f"{name}: sweep.monte_carlo.axes", mc.get("axes"),
                                  problems).items()]
    samples, seed = mc.get("samples", 1 if not draws else None), mc.get("seed", 0)
    if draws and (not isinstance(samples, int) or isinstance(samples, bool) or samples < 1):
        problems.append(f"{name}: sweep.monte_carlo.samples = {samples!r}; allowed: an integer "
                        ">= 1")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        problems.append(f"{name}: sweep.monte_carlo.seed = {seed!r}; allowed: an integer >= 0")
    keys = [a.key for a in grid + draws]
    if len(set(keys)) != len(keys):
        problems.append(f"{name}: a key is swept twice (grid and monte_carlo): {keys!r}")
    _check_references(grid + draws, problems)
    if problems or not all(a.ok for a in grid + draws):
        raise ConfigError(problems)
    cases = _expand(name, base_files, fixed, presets, grid, draws, samples if draws else 1,
                    seed)
    return SweepSpec(path, text, str(body.get("name", path.stem)), keys, cases)


def _check_references(axes: Sequence[_Axis], problems: list[str]) -> None:
    """``relative: SECTION:KEY`` must name another numeric axis that is not itself relative to
    an axis (one level: the order of the keys in the file does not matter)."""
    known = {a.key: a for a in axes if hasattr(a, "spec")}
    plain = [k for k, a in known.items() if not isinstance(getattr(a, "relative", False), str)
             and a.spec.type in (DOUBLE, INTEGER)]
    for axis in axes:
        ref = getattr(axis, "relative", False)
        if isinstance(ref, str) and ref not in plain:
            problems.append(f"{axis.where}.relative = {ref!r}: allowed: true, false or the "
                            "SECTION:KEY of a numeric axis of this spec not itself relative "
                            "to one: " + (", ".join(plain) or "none"))


def _merge(*layers: Mapping[str, Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for layer in layers:
        for section, entries in layer.items():
            out.setdefault(section, {}).update(copy.deepcopy(dict(entries)))
    return out


def _scaled(factor: Any, value: Any) -> Any:
    """``relative``: value x factor, element by element for a vector (a box's moments per unit
    mass x the mass; a vector x the preset's vector)."""
    if isinstance(value, list):
        f = factor if isinstance(factor, list) else [factor] * len(value)
        return [float(a) * float(b) for a, b in zip(f, value, strict=True)]
    return float(factor) * value


def _expand(name, base_files, fixed, presets, grid, draws, samples, seed) -> list[Case]:
    """Every case, validated; all problems of all cases are collected before raising.

    Order: grid point, then sample, then preset (innermost), so any prefix of the list holds
    every preset on the same draws (``--limit``).
    """
    rng = np.random.default_rng(seed)
    drawn = [[a.draw(rng) for a in draws] for _ in range(samples)]
    grid_points = list(itertools.product(*[a.grid() for a in grid])) if grid else [()]
    problems: list[str] = []
    cases: list[Case] = []
    seen: set[str] = set()
    bases: dict[str, Params] = {}
    for preset, files, preset_set in presets:
        try:  # the preset's own values, for relative axes and early errors
            bases[preset] = load_params(base_files + files, _merge(fixed, preset_set))
        except ConfigError as exc:
            problems += [f"{name}: preset {preset!r}: {p}" for p in exc.problems]
    if problems:
        raise ConfigError(problems)
    for point in grid_points:
        for sample in drawn:
            for preset, files, preset_set in presets:
                axes: dict[str, Any] = {}
                over: dict[str, dict[str, Any]] = {}
                pairs = [*zip(grid, point, strict=True), *zip(draws, sample, strict=True)]
                for axis, value in pairs:
                    if axis.relative is True:
                        value = _scaled(bases[preset].values[axis.section][axis.name], value)
                    axes[axis.key] = value
                for axis, value in pairs:  # x another axis' value in this case
                    if isinstance(axis.relative, str):
                        axes[axis.key] = _scaled(float(axes[axis.relative]), value)
                for axis, _ in pairs:
                    over.setdefault(axis.section, {})[axis.name] = axes[axis.key]
                over = _merge(fixed, preset_set, over)
                all_files = tuple(base_files + files)
                try:
                    params = load_params(all_files, over)
                except ConfigError as exc:
                    problems += [f"{name}: case {len(cases)} ({preset}, "
                                 f"{json.dumps(axes)}): {p}" for p in exc.problems]
                    continue
                cid = case_hash(params)
                if cid in seen:
                    continue  # identical parameters (e.g. a choice repeated): run once
                seen.add(cid)
                cases.append(Case(len(cases), preset, all_files, over, axes, params, cid))
    if problems:
        raise ConfigError(problems[:50] + ([f"... and {len(problems) - 50} more"]
                                           if len(problems) > 50 else []))
    if not cases:
        raise ConfigError([f"{name}: the spec expands to no case"])
    return cases
