"""The planner node: the plant's state in, the joint reference out.

For each state k (joint_states, base_twist and base_pose paired by stamp) it calls the core
planner built by the factory and publishes /spacebot/reference (trajectory_msgs/JointTrajectory,
one point: positions q_d, velocities qdot_d, accelerations qddot_d, stamped with state k's
time). A planner that offers ``diagnostics()`` (a mapping of IdentifierState fields, or None
when its identifier did not update) also has its identifier state published on
/spacebot/identifier_state.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from spacebot_ros.nodes import common
from spacebot_ros.nodes.common import GraphNode, NodeContext, StampJoin, f64, set_stamp

DESCRIPTION = (
    "Planner node: joint states, base twist and pose in, /spacebot/reference "
    "(q_d, qdot_d, qddot_d) out, from the planner named by the 'kind' parameter."
)


def identifier_state_msg(msg_type: Any, t_ns: int, d: Any) -> Any:
    """IdentifierState from a planner's diagnostics mapping (field names as in the .msg)."""
    msg = msg_type()
    set_stamp(msg.header.stamp, t_ns)
    msg.kind = str(d.get("kind", ""))
    msg.reading = str(d.get("reading", ""))
    theta = np.atleast_2d(np.asarray(d.get("theta_hat", []), dtype=float))
    msg.rows, msg.cols = (int(theta.shape[0]), int(theta.shape[1])) if theta.size else (0, 0)
    msg.theta_hat = f64(theta.ravel())
    msg.eps1 = f64(np.ravel(d.get("eps1", [])))
    msg.eps2 = f64(np.ravel(d.get("eps2", [])))
    msg.trace_pn = float(d.get("trace_pn", 0.0))
    msg.n_samples = int(d.get("n_samples", 0))
    return msg


class PlannerNode(GraphNode):
    def __init__(self, ctx: NodeContext) -> None:
        super().__init__(ctx)
        from geometry_msgs.msg import PoseStamped, TwistStamped
        from sensor_msgs.msg import JointState
        from spacebot_msgs.msg import IdentifierState
        from trajectory_msgs.msg import JointTrajectory

        from spacebot_ros.factory import make_planner  # here: --help needs no Pinocchio
        from spacebot_ros.nodes.codec import LoopCodecs

        self.planner = make_planner(ctx.params)
        self.offers = callable(getattr(self.planner, "diagnostics", None))
        self.ref_pub = ctx.publisher("reference", JointTrajectory)
        self.ident_type = IdentifierState
        self.ident_pub = ctx.publisher("identifier_state", IdentifierState)
        self.diag_pub = ctx.publisher("diagnostics", common.diagnostics_type(), expect=False)
        names = ctx.params["robot.joint_names"]
        self.codecs = c = LoopCodecs(names)
        n = len(names)
        self.inputs = common.plant_inputs(c, n)
        self.pose = common.PoseInput()
        self.join = StampJoin(("js", "twist", "pose"), self.on_state)
        for key, topic, msg_type in (
            ("js", "joint_states", JointState),
            ("twist", "base_twist", TwistStamped),
            ("pose", "base_pose", PoseStamped),
        ):
            ctx.subscription(topic, msg_type, self.join.feed(key, self.inputs[key]), raw=True)
        self.compute: list[float] = []
        self.identifier_updates = 0
        self.t_ns = 0
        self.last_diag = 0
        self.diag_timer = ctx.node.create_timer(1.0, self.publish_diagnostics)  # sim time

    def on_state(self, t_ns: int, got: dict[str, Any]) -> None:
        t0 = time.perf_counter()
        self.ctx.sim_time(t_ns)
        meas = common.measurement_from(
            self.ctx.time, t_ns, got["js"], got["twist"], self.pose(got["pose"])
        )
        ref = self.planner.step(meas)
        self.ref_pub.publish(
            self.codecs.reference.encode(t_ns, np.concatenate((ref.q_d, ref.qd_d, ref.qdd_d)))
        )
        self.compute.append(time.perf_counter() - t0)
        self.t_ns = t_ns
        self.ctx.count_cpu()
        if self.offers:
            d = self.planner.diagnostics()
            if d:
                self.ident_pub.publish(identifier_state_msg(self.ident_type, t_ns, d))
                self.identifier_updates += 1

    def figures(self, lo: int = 0) -> dict[str, Any]:
        c = common.percentiles_ms(self.compute[lo:])
        return {
            "steps": len(self.compute) - lo,
            "compute_p50_ms": c["p50_ms"],
            "compute_p99_ms": c["p99_ms"],
            "compute_max_ms": c["max_ms"],
            "dropped_states": self.join.dropped,
            "identifier_updates": self.identifier_updates,
            "foreign_inputs": sum(i.foreign for i in self.inputs.values()),
            "refused_inputs": sum(i.refused for i in self.inputs.values()),
        }

    def publish_diagnostics(self) -> None:
        values = {
            "steps_total": len(self.compute),
            "kind": self.ctx.params["kind"],
            **self.figures(self.last_diag),
        }
        self.last_diag = len(self.compute)
        self.diag_pub.publish(
            common.diagnostic_array(
                self.t_ns, "spacebot/planner", True, f"{values['steps']} states", values
            )
        )

    def report(self) -> dict[str, Any]:
        return self.figures()


def main(argv: list[str] | None = None) -> int:
    return common.run_node("planner", PlannerNode, DESCRIPTION, argv)


def entry() -> None:
    common.entry(main)


if __name__ == "__main__":
    entry()
