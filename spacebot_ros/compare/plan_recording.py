"""plan-compare's bags: the simulator's topics plus the planner's identifier state (Fig. 7),
written only with --bags."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from spacebot_ros.bag import encode
from spacebot_ros.params import Params

# --------------------------------------------------------------------------- Fig. 7 recording
IDENTIFIER_TOPIC = "/spacebot/identifier_state"
IDENTIFIER_TYPE = "spacebot_msgs/msg/IdentifierState"


# The template encoder and its layout live with the other CDR encoders (bag/encode.py); the
# planner node uses them too.
IdentifierStateEncoder = encode.IdentifierStateEncoder


def layout_key(diag: dict[str, Any]) -> tuple[Any, ...]:
    return encode.identifier_layout(diag)


def recording_simulator(params: Params, planner: Any, controller: Any, diag_every: int) -> Any:
    """A Simulator that also records the planner's ``diagnostics()`` as IdentifierState.

    Until the simulator records planner internals itself (then this adds nothing): it is the
    in-process counterpart of what the planner node will publish.
    """
    from spacebot_ros import msg_schemas
    from spacebot_ros.bag import topics
    from spacebot_ros.sim.simulator import Simulator

    already = any(spec.msgtype == IDENTIFIER_TYPE for spec in topics.TOPICS.values())
    spec = getattr(topics, "GRAPH_TOPICS", {}).get("identifier_state") or topics.TopicSpec(
        IDENTIFIER_TOPIC, IDENTIFIER_TYPE
    )
    if already or diag_every <= 0 or not hasattr(planner, "diagnostics"):
        return Simulator(params, planner, controller)
    if IDENTIFIER_TYPE not in encode.TYPESTORE.types:
        msg_schemas.register_types(encode.TYPESTORE)

    class _Recording(Simulator):
        def _open_bag(self, bag_root: str | Path):  # noqa: ANN202 - base class signature
            bag = super()._open_bag(bag_root)
            bag.add_topic(spec)
            self._id_states = encode.IdentifierStates()
            self._id_count = 0
            return bag

        def _record(self, bag, t_ns, meas, ref, tau, mom) -> None:  # noqa: ANN001
            super()._record(bag, t_ns, meas, ref, tau, mom)
            self._id_count += 1
            if (self._id_count - 1) % diag_every:
                return
            diag = self.planner.diagnostics()
            bag.write(spec.name, t_ns, self._id_states(t_ns, diag))

    return _Recording(params, planner, controller)


