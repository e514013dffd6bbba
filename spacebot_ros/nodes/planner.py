"""The planner node: the plant's state in, the joint reference out.

For each state k (joint_states, base_twist and base_pose paired by stamp) it calls the core
planner built by the factory and publishes /spacebot/reference (trajectory_msgs/JointTrajectory,
one point: positions q_d, velocities qdot_d, accelerations qddot_d, stamped with state k's
time). With ``run.pipeline_planner`` it is one step ahead: the answer to state k is published
as the reference of step k+1 (``interfaces.lead_reference``; state 0's answer also as step 0's),
so the controller answers state k+1 as soon as it arrives and the planner works meanwhile.
A planner that offers ``diagnostics()`` (a mapping of IdentifierState fields, or None when
its identifier did not update) also has its identifier state published on
/spacebot/identifier_state.

With ``graph.batch_steps`` > 0 (docs/graph.md, "Batches") the controller gets the reference and
the payload estimate in one /spacebot/loop_reference message, and the recorder gets the
reference, the estimate and the identifier state in the planner's RecordBatch (nodes/batch.py);
those topics are then published as themselves only while someone else listens. With
``run.planner_every`` = M it answers every M-th state (on /spacebot/plan_state) and records
one reference per step it serves, carried forward as the controller and the simulator carry it
(``interfaces.served_reference``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from spacebot_ros.bag import encode
from spacebot_ros.nodes import diagnostics, runtime
from spacebot_ros.nodes.convert import estimate_values
from spacebot_ros.nodes.runtime import GraphNode, NodeContext
from spacebot_ros.nodes.state_input import PlantStateInput

DESCRIPTION = (
    "Planner node: joint states, base twist and pose in, /spacebot/reference "
    "(q_d, qdot_d, qddot_d) out, from the planner named by the 'kind' parameter."
)


class PlannerNode(GraphNode):
    def __init__(self, ctx: NodeContext) -> None:
        super().__init__(ctx)
        from spacebot_msgs.msg import IdentifierState, PayloadEstimate
        from trajectory_msgs.msg import JointTrajectory

        from spacebot_ros.factory import make_planner  # here: --help needs no Pinocchio
        from spacebot_ros.interfaces import lead_reference, planner_view, served_reference

        # run.planner_every = M: this planner sees every M-th state, at M run.dt a step
        self.planner = make_planner(planner_view(ctx.params))
        self.offers = callable(getattr(self.planner, "diagnostics", None))
        self.ref_pub = ctx.publisher("reference", JointTrajectory)
        self.ident_pub = ctx.publisher("identifier_state", IdentifierState)
        # every step from a planner that offers it (arns): an S5 controller pairs it with the
        # state in lockstep. Others publish none (no load on runs that do not use it).
        self.estimate = getattr(self.planner, "payload_estimate", None)
        # a URDF robot's planner: the CoM and I_cm of its ten parameters, for the recording
        self.payload_body = getattr(self.planner, "payload_body", None)
        self.est_pub = ctx.publisher("payload_estimate", PayloadEstimate)
        self.diag_pub = ctx.publisher("diagnostics", diagnostics.diagnostics_type(), expect=False)
        self.state = PlantStateInput(
            ctx, self.on_state, state_key="plan_state" if ctx.planner_every > 1 else "loop_state")
        self.codecs = self.state.codecs
        # graph.batch_steps: the controller gets the reference and the estimate as one
        # loop_reference message; the recorder its reference, estimate and identifier state
        # in the planner's batch (nodes/batch.py)
        from spacebot_ros.nodes.batch import RecordBatcher

        self.batch = RecordBatcher(ctx, "planner", {
            "reference": self.ref_pub, "identifier_state": self.ident_pub,
            "payload_estimate": self.est_pub}, ctx.batch_steps)
        self.loop_ref_pub = None
        if ctx.batched:
            from std_msgs.msg import Float64MultiArray

            self.loop_ref_pub = ctx.publisher("loop_reference", Float64MultiArray)
        self.ident_bytes = encode.IdentifierStates()  # template CDR, ~2 us (rosbags: ~25)
        self.identifier_updates = 0
        # run.pipeline_planner: the answer to state k serves step k+1 (state 0's also step 0)
        self.pipeline = bool(ctx.params["run.pipeline_planner"])
        self.lead = lead_reference
        self.dt = float(ctx.params["run.dt"])
        self.steps = int(round(float(ctx.params["run.duration"]) / self.dt))
        self.every = ctx.planner_every  # run.planner_every: the answers carried forward
        self.served = served_reference
        self.last_served = 0
        self.t_ns = 0
        self.diag_timer = ctx.node.create_timer(1.0, self.publish_diagnostics)  # sim time

    def on_state(self, t_ns: int, got: dict[str, Any]) -> None:
        t0 = time.perf_counter()
        self.ctx.sim_time(t_ns)
        meas = self.state.measurement(t_ns, got)
        ref = self.planner.step(meas)
        est = self.estimate() if self.estimate is not None else None
        k = self.ctx.time.step_of(t_ns)
        # the reference of the first step the answer serves (interfaces.first_served): step
        # k, or one step ahead k + 1 (state 0's answer also serves step 0 itself)
        if not self.pipeline or k == 0:
            self.publish(k, ref, est)
        if self.pipeline and k + 1 < self.steps:
            self.publish(k + 1, self.lead(ref, self.ctx.time.t_of(k + 1), self.dt), est)
        self.state.timed(time.perf_counter() - t0)
        self.state.mark_published(t_ns)
        self.t_ns = t_ns
        self.ctx.count_cpu()
        if self.offers:
            d = self.planner.diagnostics()
            if d:
                if self.batch.wants("identifier_state"):
                    self.batch.record("identifier_state", t_ns, self.ident_bytes(t_ns, d))
                self.identifier_updates += 1
        self.batch.end_step(self.last_served)

    def publish(self, s: int, ref: Any, est: Any) -> None:
        """The reference (and payload estimate) of step ``s``, the first step this answer
        serves: to the controller first (loop_reference with batches, else reference and
        payload_estimate), then the recorder's copies into the batch: one reference per step
        the answer serves (run.planner_every > 1: carried forward, interfaces.served_reference,
        as the controller and the simulator carry it)."""
        t_ns = s * self.ctx.time.dt_ns
        values = np.concatenate((ref.q_d, ref.qd_d, ref.qdd_d))
        if self.loop_ref_pub is not None:
            tail = estimate_values(est, self.codecs.estimate_size)
            self.loop_ref_pub.publish(
                self.codecs.loop_reference.encode(t_ns, np.concatenate((values, tail))))
        end = s + 1 if (self.pipeline and s == 0) else min(s + self.every, self.steps)
        record_est = self.estimate is not None and self.batch.wants("payload_estimate")
        if record_est and self.payload_body is not None and est is not None:
            est = {**est, **self.payload_body(est)}  # once per answer, not per step served
        for i in range(s, end):
            if i == s:
                step_ns, step_values = t_ns, values
            else:
                led = self.served(ref, s, i, self.ctx.time.t_of(i), self.dt)
                step_ns = i * self.ctx.time.dt_ns
                step_values = np.concatenate((led.q_d, led.qd_d, led.qdd_d))
            if self.batch.wants("reference"):
                self.batch.record("reference", step_ns,
                                  self.codecs.reference.encode(step_ns, step_values))
            if record_est:
                self.batch.record("payload_estimate", step_ns,
                                  encode.payload_estimate(step_ns, est))
        self.last_served = max(self.last_served, end - 1)

    def flush(self) -> None:
        self.batch.flush()

    def figures(self, interval: bool = False) -> dict[str, Any]:
        return {**self.state.figures(interval), "identifier_updates": self.identifier_updates,
                **self.batch.figures()}

    def on_ready(self) -> None:
        self.publish_diagnostics()  # one-time costs of the first status now, not at 1 s

    def publish_diagnostics(self) -> None:
        values = {
            "steps_total": self.state.compute.count,
            "kind": self.ctx.params["kind"],
            **self.figures(interval=True),
        }
        self.state.next_interval()
        self.diag_pub.publish(
            diagnostics.diagnostic_array(
                self.t_ns, "spacebot/planner", True, f"{values['steps']} states", values
            )
        )

    def report(self) -> dict[str, Any]:
        return self.figures()


def main(argv: list[str] | None = None) -> int:
    return runtime.run_node("planner", PlannerNode, DESCRIPTION, argv)


def entry() -> None:
    runtime.entry(main)


if __name__ == "__main__":
    entry()
