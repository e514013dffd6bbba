"""Parameters of the planner node (its ``ros__parameters`` section)."""

from __future__ import annotations

from spacebot_ros.params.spec import ParamSpec, _b, _d, _da, _i, _s  # noqa: F401

LINKS = "robot.links.mass"

PLANNER_PARAMS: dict[str, ParamSpec] = {
    "kind": _s("hold", "Reference source: hold keeps the initial joint angles", ("hold",)),
}
