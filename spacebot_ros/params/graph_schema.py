"""Parameters of the recorder node and of the node graph's timing."""

from __future__ import annotations

from spacebot_ros.params.spec import ParamSpec, _b, _d, _da, _i, _s  # noqa: F401

LINKS = "robot.links.mass"

RECORDER_PARAMS: dict[str, ParamSpec] = {
    "bag_root": _s("bags", "Directory under which run directories are created"),
}
