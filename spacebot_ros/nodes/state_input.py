"""The plant's state as the planner, controller and any other consumer take it.

The state arrives as one /spacebot/loop_state message a step (``graph.loop_state``, the
default: one message on the torque's path) or as joint_states, base_twist and base_pose; with
the reference stamped with the same state (the controller) and any extra keys, on raw
subscriptions, decoded by the loop codecs and paired by stamp (``convert.StampJoin``); a
complete set becomes the algorithms' ``Measurement``. A URDF robot's state (``robot.urdf``
set) has the full base: its pose's quaternion is used as sent (``codec.LoopCodecs`` spatial),
never turned into a planar attitude.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from spacebot_ros.nodes import convert
from spacebot_ros.nodes.diagnostics import ComputeTimes
from spacebot_ros.nodes.runtime import NodeContext

AHEAD_DEPTH = 4  # reader depth of what the planner may send ahead of the state (nodes/qos.py)
STATE_TOPICS = (("js", "joint_states"), ("twist", "base_twist"), ("pose", "base_pose"))


class PlantStateInput:
    """Subscribes to the plant's state (plus ``with_reference``) and calls ``on_state(t_ns, got)``
    once per complete set; keeps the counts every consumer reports (dropped, foreign, refused)
    and its per-step compute times."""

    def __init__(
        self,
        ctx: NodeContext,
        on_state: Callable[[int, dict[str, Any]], None],
        with_reference: bool = False,
        extra_keys: tuple[str, ...] = (),
        state_key: str = "loop_state",
    ) -> None:
        from geometry_msgs.msg import PoseStamped, TwistStamped
        from sensor_msgs.msg import JointState
        from trajectory_msgs.msg import JointTrajectory

        from spacebot_ros.nodes.codec import LoopCodecs

        self.ctx = ctx
        names = ctx.params["robot.joint_names"]
        self.spatial = bool(ctx.params.get("robot.urdf"))
        self.codecs = c = LoopCodecs(names, self.spatial)
        n = len(names)
        from std_msgs.msg import Float64MultiArray

        self.one_message = ctx.loop_state  # graph.loop_state: the state from loop_state
        if self.one_message:
            self.inputs = {"state": convert.loop_state_input(c, n)}
            types: dict[str, Any] = {"state": Float64MultiArray}
            topics = [("state", state_key)]
        else:
            self.inputs = convert.plant_inputs(c, n)
            types = {"js": JointState, "twist": TwistStamped, "pose": PoseStamped}
            topics = list(STATE_TOPICS)
        if with_reference and ctx.batched:  # the reference and the estimate in one message
            self.inputs["ref"] = convert.loop_reference_input(c, n)
            types["ref"] = Float64MultiArray
            topics.append(("ref", "loop_reference"))
        elif with_reference:
            self.inputs["ref"] = convert.LoopInput("reference", c.reference, JointTrajectory, n)
            types["ref"] = JointTrajectory
            topics.append(("ref", "reference"))
        # the built-in robot's alpha from its quaternion; a URDF robot's pose as it came
        self.pose = (lambda v: v) if self.spatial else convert.PoseInput()
        # extra_keys: joined too, fed by the owner through ``self.join.add(key, t_ns, value)``
        self.on_state = on_state
        from spacebot_ros.nodes.trace import NODE_MARKS

        self.trace = ctx.make_trace(NODE_MARKS)  # graph.trace: per-step marks, else None
        self.join = convert.StampJoin(
            [k for k, _ in topics] + list(extra_keys),
            self._traced if self.trace is not None or self.one_message else on_state,
        )
        if self.trace is not None:
            self.join.on_arrival = lambda t_ns: self.trace.mark(
                "first_input", ctx.time.step_of(t_ns)
            )
        from spacebot_ros.nodes.qos import loop_qos

        # Lockstep with the planner one step ahead: the controller answers state k+1 before
        # the planner has taken state k, so the plant's next state may come while one waits:
        # keep both (realtime: the newest only, a late state is not worth answering)
        behind = ctx.mode == "lockstep" and bool(ctx.params["run.pipeline_planner"])
        for key, topic in topics:
            depth = AHEAD_DEPTH if key == "ref" or behind else 1
            ctx.subscription(topic, types[key], self.join.feed(key, self.inputs[key]),
                             qos=loop_qos(depth), raw=True)
        self.compute = ComputeTimes()  # whole run
        self.interval = ComputeTimes()  # since the last /diagnostics message

    def _traced(self, t_ns: int, got: dict[str, Any]) -> None:
        """A complete set: loop_state split into the three topics' values; trace marks."""
        if self.one_message:
            got.update(self.codecs.split_state(got.pop("state")))
        if self.trace is None:
            self.on_state(t_ns, got)
            return
        k = self.ctx.time.step_of(t_ns)
        self.trace.mark("ready", k)
        self.on_state(t_ns, got)
        self.trace.mark("done", k)

    def mark_published(self, t_ns: int) -> None:
        """graph.trace: the loop output answering state ``t_ns`` is out."""
        if self.trace is not None:
            self.trace.mark("published", self.ctx.time.step_of(t_ns))

    def measurement(self, t_ns: int, got: dict[str, Any]) -> Any:
        """The Measurement of state ``t_ns`` from its decoded set."""
        return convert.measurement_from(
            self.ctx.time, t_ns, got["js"], got["twist"], self.pose(got["pose"])
        )

    def reference(self, t_ns: int, got: dict[str, Any]) -> Any:
        return convert.reference_from(self.ctx.time, t_ns,
                                      got["ref"][: self.codecs.reference_size])

    def timed(self, seconds: float) -> None:
        """Count one step's compute time."""
        self.compute.add(seconds)
        self.interval.add(seconds)

    def figures(self, interval: bool = False) -> dict[str, Any]:
        """Steps, compute p50 / p99 / max and the input counts (over the run or the interval)."""
        c = (self.interval if interval else self.compute).percentiles_ms()
        return {
            "steps": c["count"],
            "compute_p50_ms": c["p50_ms"],
            "compute_p99_ms": c["p99_ms"],
            "compute_max_ms": c["max_ms"],
            "dropped_states": self.join.dropped,
            "foreign_inputs": sum(i.foreign for i in self.inputs.values()),
            "refused_inputs": sum(i.refused for i in self.inputs.values()),
        }

    def next_interval(self) -> None:
        self.interval = ComputeTimes()

    @staticmethod
    def finite(got: dict[str, Any]) -> bool:
        return all(np.all(np.isfinite(v)) for v in got.values())
