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

DOMAIN_PROBE_S = 1.0


def preflight(run: Bringup) -> list[str]:
    """Start-up checks before any process runs (docs/graph.md, Faults): the interface
    package, a writable bag directory, and no other spacebot graph on this domain."""
    import importlib

    problems = []
    try:
        importlib.import_module("spacebot_msgs.msg")
    except ImportError as exc:
        problems.append(
            f"the interface package spacebot_msgs is not importable ({exc}); build and "
            "source the workspace that holds it (or pip install it) in this environment"
        )
    if run.record and "recorder" in run.names:
        why = bag_root_unwritable(Path(run.params.values["recorder"]["bag_root"]))
        if why:
            problems.append(why)
    if not problems and not run.args.no_domain_check:
        busy = domain_peers(run.names, DOMAIN_PROBE_S)
        if busy:
            problems.append(
                f"ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID', '0')} already has spacebot "
                f"node(s) {', '.join(busy)} (another graph is running there): pick another "
                "ROS_DOMAIN_ID, or stop that graph (--no-domain-check to start anyway)"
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
    try:
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as exc:
        return f"bag directory {root} is not writable ({probe}: {exc.strerror})"
    return None


def domain_peers(names: Sequence[str], seconds: float) -> list[str]:
    """Nodes named as ours (``names``) already on this ROS_DOMAIN_ID, looked for for
    ``seconds`` with the nodes' discovery range (LOCALHOST unless set)."""
    import rclpy

    saved = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = child_env()["ROS_AUTOMATIC_DISCOVERY_RANGE"]
    context = rclpy.Context()
    try:
        rclpy.init(context=context)
        node = rclpy.create_node(f"spacebot_bringup_probe_{os.getpid()}", context=context)
        found: set[str] = set()
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            time.sleep(0.1)
            found |= {n for n, _ in node.get_node_names_and_namespaces() if n in names}
        node.destroy_node()
    finally:
        context.try_shutdown()
        if saved is None:
            os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
        else:
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = saved
    return sorted(found)
