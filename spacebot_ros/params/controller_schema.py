"""Parameters of the controller node (its ``ros__parameters`` section)."""

from __future__ import annotations

from spacebot_ros.params.spec import ParamSpec, _b, _d, _da, _i, _s  # noqa: F401

LINKS = "robot.links.mass"

CONTROLLER_PARAMS: dict[str, ParamSpec] = {
    "scheme": _s("pd", "Joint controller scheme", ("pd",)),
    "pd.kp": _da([400.0] * 4, "PD stiffness per joint (N m/rad)", 0.0, 1e7, True, length_of=LINKS),
    "pd.kd": _da([80.0] * 4, "PD damping per joint (N m s/rad)", 0.0, 1e6, True, length_of=LINKS),
    "torque_limit": _da(
        [200.0] * 4, "Joint torque saturation (N m)", 0.0, 1e6, True, length_of=LINKS
    ),
}
