"""What a URDF robot (``robot.urdf``) needs of the other parameters, checked once by
``loader.load_params`` (``check_urdf``) and by a node started by hand (``apply_urdf``); and the
planar URDF of the paper's form read into the built-in model (``_read_table``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from spacebot_ros import paths
from spacebot_ros.description import UrdfError, parse_urdf, planar_table
from spacebot_ros.params.schema import SHARED, key_label

__all__ = ["URDF_REPLACES", "apply_urdf", "check_urdf"]

URDF_REPLACES = ("robot.links.", "robot.joint_names", "robot.base.")
"""Shared keys of the built-in robot that a URDF robot (robot.urdf set) takes from its file
(robot.joint_names is set to the URDF's names, in the chain's order)."""
URDF_SCHEMES = ("pd", "s0_pd", "s1_rbf", "s2_elm", "s3_robust_elm", "s4_pso_elm",
                "s5_model_pso_elm")
URDF_PLANNERS = ("hold", "arns")
"""What runs a general URDF robot: the per-joint laws (S1-S4 read only the nominal M_ii), S5 on
the spatial joint-space dynamics (a free-flyer base; the ten payload parameters reach it in
process and, over PayloadEstimate / loop_reference, in the node graph), the
hold planner and ARNS in its 3-D form (``planning.spatial_arns``: a free-flyer base, the
``nominal`` or ``payload`` reading). The open-loop RNS, ARNS's ``theta`` reading and the
continuous coupling are written for the paper's planar model; they run the built-in robot and
a planar URDF of the paper's form, which the loader reads into that model (``_read_table``)."""
URDF_ARNS_READINGS = ("nominal", "payload")


def check_urdf(values: dict[str, dict[str, Any]], origin: dict[tuple[str, str], str],
                where: str, problems: list[str]) -> int | None:
    """Validate ``robot.urdf`` (resolved to an absolute path in ``values``) and what a URDF
    robot needs from the other keys; its joint count, or None (built-in robot, or refused)."""
    shared = values[SHARED]
    name = shared["robot.urdf"]
    if not name:
        return None
    path = paths.resolve_data_file(name, where if where != "<defaults>" else None)
    try:
        desc = parse_urdf(path)
    except UrdfError as exc:
        problems.append(f"{where}: /**.robot.urdf = {name!r}: the robot description is refused: "
                        f"{exc}")
        return None
    if shared["robot.base"] == "planar" and _read_table(values, origin, desc, problems):
        return None  # the paper's planar robot, from its URDF: the built-in model runs it
    names = [j.name for j in desc.chain]
    n = len(names)
    # every consumer (nodes, recorder, report) reads the robot from these two keys
    shared["robot.urdf"] = str(path)
    shared["robot.joint_names"] = names
    if n == 0:
        problems.append(f"{where}: /**.robot.urdf = {name!r}: {path}: file: the robot has no "
                        "moving joint")
        return None
    if shared["run.coupling"] != "zoh":
        problems.append("/**.run.coupling = 'continuous': a URDF robot runs the 1 kHz digital loop "
                        "only; allowed: zoh")
    if shared["robot.base"] == "planar":
        pose, twist = shared["initial.base_pose6"], shared["initial.base_twist6"]
        capture = values["plant"]["payload.mode"] == "capture"
        obj = values["plant"]["payload.twist6"] if capture else [0.0] * 6
        if any(pose[2:5]) or any(twist[2:5]) or any(obj[2:5]):
            problems.append(
                "/**.initial.base_pose6 / base_twist6 (plant.payload.twist6 for a capture): a "
                "planar base (robot.base = planar) moves in x, y and yaw only; z, roll, pitch "
                f"and vz, wx, wy must be 0, got {pose!r}, {twist!r}"
                + (f", {obj!r}" if capture else ""))
    moments = sorted(values["plant"]["payload.inertia_xyz"])
    if moments[2] > moments[0] + moments[1]:
        problems.append(f"plant.payload.inertia_xyz = {values['plant']['payload.inertia_xyz']!r}"
                        ": no rigid body has these principal moments (one exceeds the sum of the "
                        "other two)")
    planner = values["planner"]
    if planner["kind"] == "arns" and shared["robot.base"] != "free_flyer":
        problems.append(
            f"planner.kind = 'arns': the 3-D reactionless planner needs a free-flyer base "
            f"(robot.base = free_flyer), got robot.base = {shared['robot.base']!r} with a planar "
            "URDF not of the paper's form (docs/robots.md); allowed for it: hold")
    elif planner["kind"] == "arns" and planner["reading"] not in URDF_ARNS_READINGS:
        problems.append(
            f"planner.reading = {planner['reading']!r}: not available for a URDF robot "
            f"(robot.urdf = {name!r}) yet: the theta reading identifies the planar model's "
            f"a; allowed: {', '.join(URDF_ARNS_READINGS)}")
    if values["controller"]["scheme"] == "s5_model_pso_elm" and shared["robot.base"] != \
            "free_flyer":
        problems.append(
            f"controller.scheme = 's5_model_pso_elm': S5 on a URDF robot needs a free-flyer base "
            f"(robot.base = free_flyer), got robot.base = {shared['robot.base']!r} with a planar "
            "URDF not of the paper's form (docs/robots.md)")
    for section, selector, allowed in (("controller", "scheme", URDF_SCHEMES),
                                       ("planner", "kind", URDF_PLANNERS)):
        if values[section][selector] not in allowed:
            problems.append(
                f"{section}.{selector} = {values[section][selector]!r}: not available for a "
                f"URDF robot (robot.urdf = {name!r}) yet: it needs the paper's planar model "
                "(the built-in robot, or a planar URDF of the paper's form, docs/robots.md); "
                f"allowed: {', '.join(allowed)}")
    return n


URDF_ONLY = ((SHARED, "initial.base_pose6"), (SHARED, "initial.base_twist6"),
             ("plant", "payload.com"), ("plant", "payload.inertia_xyz"),
             ("plant", "payload.rpy"), ("plant", "payload.twist6"))
"""Keys of a URDF robot's base and payload that the built-in model's keys replace for a planar
URDF of the paper's form (``_read_table``)."""


def _read_table(values: dict[str, Any], origin: Mapping[tuple[str, str], str], desc: Any,
                problems: list[str]) -> bool:
    """A planar URDF of the paper's form (``description.planar_table``) becomes the built-in
    robot: its table written into ``robot.base.*`` / ``robot.links.*`` / ``robot.joint_names``
    and ``robot.urdf`` cleared, so the planners, S5, the continuous coupling, the planar
    messages and bags all run it as the paper's robot (docs/robots.md). True if it did; a
    file that also sets a URDF-only key is refused (those keys would be silently unused)."""
    table, _why = planar_table(desc)
    if table is None:
        return False
    given = [f"{origin[(sec, key)]}: {key_label(sec, key)}" for sec, key in URDF_ONLY
             if (sec, key) in origin]
    if given:
        problems.append(
            f"{desc.path}: a planar URDF of the paper's form runs the built-in planar model, "
            "whose base state and payload are initial.base_position/alpha/base_velocity/"
            "omega0 and payload.offset/lateral_offset/inertia/velocity/spin; not used: "
            + "; ".join(given))
    values[SHARED].update(table)
    values[SHARED]["robot.urdf"] = ""
    return True


def apply_urdf(values: dict[str, Any], specs: Mapping[str, Any], explicit: set[str],
               problems: list[str]) -> int | None:
    """One node's flat parameters (nodes/parameters.py) for a URDF robot, as ``load_params``
    makes them for bringup and the simulator: ``robot.urdf`` resolved, ``robot.joint_names``
    the URDF's, each per-joint key no file set whose value is uniform (a plugin's gains)
    widened to one entry per joint. The joint count, or None (built-in robot, or refused)."""
    name = values.get("robot.urdf")
    if not name:
        return None
    path = paths.resolve_data_file(name)
    try:
        desc = parse_urdf(path)
    except UrdfError as exc:
        problems.append(f"robot.urdf = {name!r}: the robot description is refused: {exc}")
        return None
    table = planar_table(desc)[0] if values.get("robot.base") == "planar" else None
    if table is not None:  # the paper's form: the built-in model, as load_params makes it
        values.update(table, **{"robot.urdf": ""})
        return None
    names = [j.name for j in desc.chain]
    values["robot.urdf"] = str(path)
    values["robot.joint_names"] = names
    n = len(names)
    for key, spec in specs.items():
        if spec.length_of is None or key.startswith(URDF_REPLACES):
            continue
        value = values[key]
        if key not in explicit and len(value) != n and len(set(value)) == 1:
            values[key] = [value[0]] * n
    return n
