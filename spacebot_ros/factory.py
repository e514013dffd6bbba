"""Planner and controller by name, from the validated parameters (one registry for the
simulator and the nodes). A user-defined class can be registered here or passed directly."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from spacebot_ros.control.adaptive import SCHEME_KINDS, AdaptiveController
from spacebot_ros.control.model_based import ModelBasedController
from spacebot_ros.control.pd import PdController
from spacebot_ros.interfaces import Controller, Planner
from spacebot_ros.planning.arns import ArnsPlanner
from spacebot_ros.planning.hold import HoldPlanner
from spacebot_ros.planning.rns import RnsPlanner

PLANNERS: dict[str, Callable[[Mapping[str, Any]], Planner]] = {
    "hold": HoldPlanner,
    "rns_open_loop": RnsPlanner,
    "arns": ArnsPlanner,
}
CONTROLLERS: dict[str, Callable[[Mapping[str, Any]], Controller]] = {
    "pd": PdController,
    **{name: AdaptiveController for name in SCHEME_KINDS},
    "s5_model_pso_elm": ModelBasedController,
}


def make_planner(params: Mapping[str, Any]) -> Planner:
    """``params``: the planner node's view (shared keys plus the planner section)."""
    return PLANNERS[params["kind"]](params)


def make_controller(params: Mapping[str, Any]) -> Controller:
    """``params``: the controller node's view (shared keys plus the controller section)."""
    return CONTROLLERS[params["scheme"]](params)
