"""Node parameters from the one schema: declared with ROS descriptors (type, range,
description, read-only), checked again with the schema's own rules, every problem listed."""

from __future__ import annotations

import array
import sys
from typing import Any

from spacebot_ros.params.graph_schema import GRAPH_PARAMS
from spacebot_ros.params.loader import FOR_SCHEME, ConfigError, check_value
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
)
from spacebot_ros.params.urdf_checks import URDF_REPLACES, apply_urdf

# Parameters rclpy declares itself; an override of them in a file is not "unknown".
_ROS_OWN_PARAMS = {"use_sim_time", "start_type_description_service"}


def node_schema(section: str) -> dict[str, ParamSpec]:
    """Everything node ``section`` declares: shared keys, graph keys, its own section."""
    specs = dict(SCHEMA[SHARED])
    for key, spec in GRAPH_PARAMS.items():
        specs.setdefault(key, spec)
    specs.update(SCHEMA[section])
    return specs


def _descriptor(name: str, spec: ParamSpec):
    from rcl_interfaces.msg import (
        FloatingPointRange,
        IntegerRange,
        ParameterDescriptor,
        ParameterType,
    )

    types = {
        DOUBLE: ParameterType.PARAMETER_DOUBLE,
        INTEGER: ParameterType.PARAMETER_INTEGER,
        BOOL: ParameterType.PARAMETER_BOOL,
        STRING: ParameterType.PARAMETER_STRING,
        DOUBLE_ARRAY: ParameterType.PARAMETER_DOUBLE_ARRAY,
        INTEGER_ARRAY: ParameterType.PARAMETER_INTEGER_ARRAY,
        STRING_ARRAY: ParameterType.PARAMETER_STRING_ARRAY,
    }
    desc = ParameterDescriptor(
        name=name,
        type=types[spec.type],
        description=spec.description,
        additional_constraints="allowed: " + spec.allowed(),
        read_only=True,
    )
    # ROS ranges are inclusive and apply to scalars; open bounds and arrays are checked by
    # check_value below and stated in additional_constraints.
    if spec.type == DOUBLE and (spec.low is not None or spec.high is not None):
        big = sys.float_info.max
        desc.floating_point_range = [
            FloatingPointRange(
                from_value=float(-big if spec.low is None else spec.low),
                to_value=float(big if spec.high is None else spec.high),
                step=0.0,
            )
        ]
    elif spec.type == INTEGER and (spec.low is not None or spec.high is not None):
        desc.integer_range = [
            IntegerRange(
                from_value=int(-(2**63) if spec.low is None else spec.low),
                to_value=int(2**63 - 1 if spec.high is None else spec.high),
                step=0,
            )
        ]
    return desc


def declare_params(node: Any, section: str) -> dict[str, Any]:
    """Declare the node's parameters with descriptors; return their values as a plain dict.

    Raises ConfigError listing every problem: an override of the wrong type or out of range,
    a key no schema has for this node, an array of the wrong length.
    """
    specs = node_schema(section)
    problems: list[str] = []
    values: dict[str, Any] = {}
    for key, spec in specs.items():
        try:
            param = node.declare_parameter(key, spec.default, _descriptor(key, spec))
            values[key] = _plain(param.value)
        except Exception as exc:  # rclpy raises several types; each is a bad override
            problems.append(f"{section}.{key}: {exc}; allowed: {spec.allowed()}")
            values[key] = spec.default
    overrides = getattr(node, "_parameter_overrides", {})
    # a URDF robot: its joints set every per-joint array's length (as load_params does)
    urdf_n = apply_urdf(values, specs, set(overrides), problems)
    for key, value in values.items():
        problem = check_value(specs[key], value)
        if problem:
            problems.append(
                f"{section}.{key} = {value!r}: {problem}; allowed: {specs[key].allowed()}"
            )
        length_of = specs[key].length_of
        if not length_of:
            continue
        if urdf_n is not None:
            if not key.startswith(URDF_REPLACES) and len(value) != urdf_n:
                problems.append(f"{section}.{key} has {len(value)} elements; allowed: one per "
                                f"joint of robot.urdf ({urdf_n})")
        elif len(value) != len(values[length_of]):
            problems.append(
                f"{section}.{key} has {len(value)} elements; allowed: one per "
                f"joint, as many as {length_of} ({len(values[length_of])})"
            )
    for key in sorted(set(overrides) - set(specs) - _ROS_OWN_PARAMS):
        if not key.startswith(("qos_overrides.", FOR_SCHEME)):  # for_scheme: the loader's
            problems.append(f"{section}.{key}: unknown key for node {section!r}")
    if problems:
        raise ConfigError(problems)
    return values


def _plain(value: Any) -> Any:
    if isinstance(value, (array.array, tuple)):
        return list(value)
    return value
