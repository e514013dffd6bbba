"""Start-up checks before any process runs: interfaces importable, bag directory writable,
no other spacebot graph on this ROS_DOMAIN_ID."""

from __future__ import annotations

from typing import TYPE_CHECKING

from spacebot_ros.bringup.environment import child_env

if TYPE_CHECKING:
    from spacebot_ros.bringup.supervisor import Bringup

import os
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

# A participant already running answers a newcomer at its next periodic announcement: every
# 3 s in Fast DDS's default (measured here: found after 0.2-3.3 s). 3.5 s covers one period.
DOMAIN_PROBE_S = 3.5


def preflight(run: Bringup) -> list[str]:
    """Start-up checks before any process runs (docs/graph.md, Faults): the interface
    packages (tf2_msgs for a URDF robot's /tf), a writable bag directory, and no other
    spacebot graph on this domain."""
    import importlib

    problems: list[str] = []
    try:
        importlib.import_module("spacebot_msgs.msg")
    except ImportError as exc:
        problems.append(
            f"the interface package spacebot_msgs is not importable ({exc}); build and "
            "source the workspace that holds it (or pip install it) in this environment"
        )
    if run.params.shared.get("robot.urdf") and "viewer" in run.names:
        try:  # a URDF robot's viewer publishes /tf, which the recorder then takes too
            importlib.import_module("tf2_msgs.msg")
        except ImportError as exc:
            problems.append(
                f"tf2_msgs is not importable ({exc}): a URDF robot's viewer publishes /tf "
                "(tf2_msgs/TFMessage); scripts/build_interfaces.sh builds it into the venv "
                "(or run with --no-viewer)"
            )
    if run.record and "recorder" in run.names:
        why = bag_root_unwritable(Path(run.params.values["recorder"]["bag_root"]))
        if why:
            problems.append(why)
    if not problems and not run.args.no_domain_check:
        topics = [run.topic_names[k] for k in ("joint_states", "torque_cmd", "reference")]
        busy = domain_peers(run.names, topics, DOMAIN_PROBE_S)
        if busy:
            problems.append(
                f"ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID', '0')} already has a spacebot "
                f"graph or node: {'; '.join(busy)}. Pick another ROS_DOMAIN_ID, or stop "
                "it (--no-domain-check to start anyway)"
            )
    return problems


def bag_root_unwritable(root: Path) -> str | None:
    """Why a run directory cannot be created under ``root`` (None: it can)."""
    root = root.expanduser().absolute()
    probe = root
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        return f"bag directory {root}: {probe} is not a directory"
    try:  # what the recorder will do: create directories below the nearest existing one
        tempfile.TemporaryDirectory(dir=probe).cleanup()
    except OSError as exc:
        where = "" if probe == root else f" (no new directory can be made in {probe})"
        return f"bag directory {root} cannot be written: {exc.strerror}{where}"
    return None


def domain_peers(names: Sequence[str], topics: Sequence[str], seconds: float) -> list[str]:
    """What of another spacebot graph is already on this ROS_DOMAIN_ID: nodes named as ours
    (``names``) or endpoints on our topics (``topics``), looked for up to ``seconds`` with the
    nodes' discovery range and Fast DDS profile (quick announcements), returning at the first
    find. Node names travel on their own topic (ros_discovery_info) and can arrive after the
    endpoints, so both are looked at: a hand-started plant is found by either."""
    import rclpy

    keys = ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE")
    saved = {k: os.environ.get(k) for k in keys}
    found: set[str] = set()
    with tempfile.TemporaryDirectory(prefix="spacebot-probe-") as tmp:
        os.environ.update({k: v for k, v in child_env(Path(tmp)).items() if k in keys})
        context = rclpy.Context()
        try:
            rclpy.init(context=context)
            node = rclpy.create_node(f"spacebot_bringup_probe_{os.getpid()}", context=context)
            end = time.monotonic() + seconds
            while not found and time.monotonic() < end:
                time.sleep(0.05)
                found |= {
                    f"node {n}" for n, _ in node.get_node_names_and_namespaces() if n in names
                }
                for topic in topics:
                    pubs, subs = node.count_publishers(topic), node.count_subscribers(topic)
                    if pubs or subs:
                        found.add(f"{pubs} publisher(s) and {subs} subscriber(s) on {topic}")
            node.destroy_node()
        finally:
            context.try_shutdown()
            for k, v in saved.items():
                os.environ.pop(k, None) if v is None else os.environ.__setitem__(k, v)
    return sorted(found)
