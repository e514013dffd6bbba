"""plan-compare's planners and stand-in tracking controller (docs/method.md §3.7): the planner
of a case (only the oracle sees the payload) and computed torque written as a PD."""

from __future__ import annotations

from typing import Any

from spacebot_ros.params import Params

# The stand-in controller's gains: computed torque with the paper's K = 250 (the 1 kHz preset,
# docs/method.md §3.7) and Lambda = 2 written as a PD, kd = K + Lambda, kp = K Lambda.
CT_KP = 500.0
CT_KD = 252.0
DEFAULT_TORQUE_LIMIT = 1000.0



def build_planner(params: Params, oracle: bool) -> Any:
    """The planner of a case; only the oracle is handed the plant's payload (and capture time)."""
    from spacebot_ros.dynamics.model import PayloadParams
    from spacebot_ros.factory import make_planner
    from spacebot_ros.planning.rns import RnsPlanner

    node = params.node("planner")
    if not oracle:
        return make_planner(node)
    plant = params.node("plant")
    capture = plant["payload.capture_time"] if plant["payload.mode"] == "capture" else None
    return RnsPlanner(node, PayloadParams.from_params(plant), capture_time=capture)


def build_controller(params: Params, kp: float = CT_KP, kd: float = CT_KD) -> Any:
    from spacebot_ros.control.tracking import ComputedTorqueController

    return ComputedTorqueController(params.node("controller"), kp=kp, kd=kd)
