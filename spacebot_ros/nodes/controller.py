"""The controller node: the plant's state and the reference in, joint torques out.

For each state k (joint_states, base_twist, base_pose and the reference stamped k, paired by
stamp) it calls the core controller built by the factory and publishes /spacebot/torque_cmd
(std_msgs/Float64MultiArray, the ros2_control forward-command layout; the one dimension's
label names the state stamp it answers, which is how the plant matches torque k to state k)
and /spacebot/controller_terms (spacebot_msgs/ControllerTerms from ControlOutput.terms). A
controller that offers ``diagnostics()`` (PsoState fields, or None) also has it published on
/spacebot/pso_state.

The torque goes out first; then the controller's ``after_step()`` (S4's PSO scoring, spread
over steps) and the recorder-only terms. With ``run.pipeline_planner`` in realtime the
controller does not join the reference by stamp: it answers each state at once with the newest
reference it holds for that step or before, q_d advanced to the step, and counts the late ones
(``late_references``, ``late_by_steps``); lockstep always joins by stamp.

With ``graph.batch_steps`` > 0 the reference and the payload estimate come in one
/spacebot/loop_reference message, and the recorder's copy of the torque, the terms and the PSO
state go into the controller's RecordBatch (nodes/batch.py; published as themselves only while
someone else listens). With ``run.planner_every`` = M > 1 the controller keeps the references
by the step they first serve and carries the serving one forward to each state
(``interfaces.served_reference``); in lockstep a state waits for it.

A state or reference holding a NaN or infinite value is skipped (counted as
``nonfinite_inputs``): no torque answers it, so the plant's watchdog (realtime) or its stall
timeout (lockstep) takes over rather than a command computed from garbage.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from spacebot_ros.bag import encode
from spacebot_ros.nodes import diagnostics, runtime
from spacebot_ros.nodes.convert import estimate_from, reference_from, stamp_ns
from spacebot_ros.nodes.qos import loop_qos
from spacebot_ros.nodes.runtime import GraphNode, NodeContext
from spacebot_ros.nodes.state_input import AHEAD_DEPTH, PlantStateInput

DESCRIPTION = (
    "Controller node: plant state and reference in, /spacebot/torque_cmd "
    "(Float64MultiArray) out, from the controller named by the 'scheme' parameter."
)



class ControllerNode(GraphNode):
    def __init__(self, ctx: NodeContext) -> None:
        super().__init__(ctx)
        from spacebot_msgs.msg import ControllerTerms, PayloadEstimate, PsoState
        from std_msgs.msg import Float64MultiArray

        from spacebot_ros.factory import make_controller  # here: --help needs no Pinocchio
        from spacebot_ros.interfaces import after_step, first_step_serving, served_reference

        self.controller = make_controller(ctx.params)
        self.offers = callable(getattr(self.controller, "diagnostics", None))
        self.after_step = after_step
        self.served, self.first_step_serving = served_reference, first_step_serving
        self.tau_pub = ctx.publisher("torque_cmd", Float64MultiArray)
        self.terms_pub = ctx.publisher("controller_terms", ControllerTerms)
        self.pso_pub = ctx.publisher("pso_state", PsoState)
        self.diag_pub = ctx.publisher("diagnostics", diagnostics.diagnostics_type(), expect=False)
        # S5 takes the planner's payload estimate: in lockstep the one of the same state
        # (joined by stamp, so the graph equals the simulator bit for bit), in realtime the
        # newest. Every controller subscribes (the planner's publisher waits for it).
        self.uses_estimate = callable(getattr(self.controller, "set_payload_estimate", None))
        # With batches (graph.batch_steps) the estimate comes in loop_reference, with the
        # reference of the same step: no join of its own
        self.join_estimate = self.uses_estimate and ctx.mode == "lockstep" and not ctx.batched
        # Realtime with the planner one step ahead: the controller never waits for it. It
        # answers each state at once with the newest reference it holds for that step or
        # before, q_d advanced to the step (interfaces.served_reference); lockstep joins by
        # stamp. With run.planner_every = M > 1 an answer serves M steps: the controller
        # keeps the references by the step they first serve and carries them forward, in
        # lockstep waiting for exactly the one that serves the state (as the simulator).
        self.every = ctx.planner_every
        self.pipeline = bool(ctx.params["run.pipeline_planner"])
        self.newest_ref = ctx.mode == "realtime" and (self.pipeline or self.every > 1)
        self.lookup = self.newest_ref or self.every > 1
        self.state = PlantStateInput(ctx, self.on_state, with_reference=not self.lookup,
                                     extra_keys=("est",) if self.join_estimate else ())
        self.refs: dict[int, Any] = {}  # lookup: first step served -> values (last few)
        self.parked: tuple[int, dict[str, Any]] | None = None  # lockstep: waits for its ref
        self.late_references = 0  # newest_ref: states answered with an older step's reference
        self.no_reference = 0  # newest_ref: states before any reference (not answered)
        self.late_by = [0, 0, 0, 0]  # newest_ref: late by 1, 2, 3, >= 4 steps
        if self.lookup:
            from trajectory_msgs.msg import JointTrajectory

            from spacebot_ros.nodes.convert import LoopInput, loop_reference_input

            n = len(ctx.params["robot.joint_names"])
            key = "loop_reference" if ctx.batched else "reference"
            if ctx.batched:
                self.ref_in = loop_reference_input(self.state.codecs, n)
            else:
                self.ref_in = LoopInput(key, self.state.codecs.reference, JointTrajectory, n)
            ctx.subscription(key, self.ref_in.msg_type, self.on_reference,
                             qos=loop_qos(AHEAD_DEPTH), raw=True)
        if not ctx.batched:
            ctx.subscription("payload_estimate", PayloadEstimate, self.on_estimate,
                             qos=loop_qos(AHEAD_DEPTH))
        # graph.batch_steps: the recorder's torque copy, terms and PSO state in one batch
        from spacebot_ros.nodes.batch import RecordBatcher

        self.batch = RecordBatcher(ctx, "controller", {
            "torque_cmd": self.tau_pub, "controller_terms": self.terms_pub,
            "pso_state": self.pso_pub}, ctx.batch_steps)
        self.estimate_in_ref = ctx.batched and self.uses_estimate
        self.ref_size = self.state.codecs.reference_size
        self.tail: Any = None  # lookup: the estimate of the reference in use
        self.estimates = 0
        self.codecs = self.state.codecs
        self.saturations = 0
        self.nonfinite = 0  # state / reference sets with a NaN or inf value (skipped)
        self.err_deg = 0.0
        self.t_ns = 0
        self.last_progress = 0.0
        self.diag_timer = ctx.node.create_timer(1.0, self.publish_diagnostics)  # sim time

    def on_state(self, t_ns: int, got: dict[str, Any]) -> None:
        t0 = time.perf_counter()
        if not self.state.finite(got):
            self.nonfinite += 1
            return
        self.ctx.sim_time(t_ns)
        ref = self.reference_for(t_ns) if self.lookup else self.state.reference(t_ns, got)
        if ref is None:
            if self.newest_ref:
                self.no_reference += 1
            else:  # lockstep, multi-rate: answered once the reference serving it is in
                self.parked = (t_ns, got)
            return
        meas = self.state.measurement(t_ns, got)
        if self.join_estimate:
            self.controller.set_payload_estimate(estimate_from(got["est"]))
        elif self.estimate_in_ref:  # loop_reference's tail: the estimate of the same step
            tail = self.tail if self.lookup else got["ref"][self.ref_size:]
            self.controller.set_payload_estimate(estimate_from(tail))
        out = self.controller.step(meas, ref)
        raw = self.codecs.torque.encode(t_ns, out.tau)
        self.tau_pub.publish(raw)
        self.state.timed(time.perf_counter() - t0)
        self.state.mark_published(t_ns)
        # the loop's output is out: now what only the next steps and the recorder need
        self.after_step(self.controller)
        self.saturations += int(np.count_nonzero(out.saturated))
        self.batch.copy("torque_cmd", t_ns, raw)  # the recorder's (the plant had the topic)
        if self.batch.wants("controller_terms"):  # recorder-only, after the loop's output
            self.record_terms(t_ns, out)
        if self.offers:
            d = self.controller.diagnostics()
            if d and self.batch.wants("pso_state"):
                self.batch.record("pso_state", t_ns, encode.pso_state(t_ns, d))
        self.batch.end_step(self.ctx.time.step_of(t_ns))
        self.ctx.count_cpu()
        self.t_ns = t_ns
        self.err_deg = math.degrees(float(np.max(np.abs(meas.theta - ref.q_d))))
        now = time.perf_counter()
        if now - self.last_progress >= 1.0:
            self.last_progress = now
            self.ctx.control.send(
                "progress",
                {
                    "t": meas.t,
                    "err_deg": self.err_deg,
                    "saturated_joint_steps": self.saturations,
                    "nonfinite_inputs": self.nonfinite,
                },
            )

    def on_reference(self, raw: bytes) -> None:
        """lookup: keep the last few references by the step they first serve; a state
        parked for one of them is answered now."""
        got = self.ref_in(raw)
        if got is None or not np.all(np.isfinite(got[1][: self.ref_size])):
            return
        self.refs[self.ctx.time.step_of(got[0])] = got[1]
        if len(self.refs) > 4:
            del self.refs[min(self.refs)]
        if self.parked is not None:
            t_ns, state = self.parked
            self.parked = None
            self.on_state(t_ns, state)

    def reference_for(self, t_ns: int) -> Any:
        """lookup: step ``t_ns``'s reference from the answer serving it, carried forward
        (interfaces.served_reference). Lockstep: None until that answer's reference is in.
        Realtime: the newest held, counted late when older than the one due; None before
        any reference."""
        time_ = self.ctx.time
        k = time_.step_of(t_ns)
        want = self.first_step_serving(k, self.every, self.pipeline)
        if not self.newest_ref:
            if want not in self.refs:
                return None
            s = want
        else:
            have = [s for s in self.refs if s <= k]
            if not have:
                return None
            s = max(have)
            if s < want:
                self.late_references += 1
                self.late_by[min(want - s, len(self.late_by)) - 1] += 1
        values = self.refs[s]
        first = reference_from(time_, s * time_.dt_ns, values[: self.ref_size])
        self.tail = values[self.ref_size:]
        return self.served(first, s, k, time_.t_of(k), time_.dt)

    def on_estimate(self, msg: Any) -> None:
        """PayloadEstimate in: joined with its state (lockstep) or adopted as the newest."""
        self.estimates += 1
        if not self.uses_estimate:
            return
        values = np.array([msg.mass, *msg.first_moment, msg.inertia, float(msg.valid),
                           *msg.parameters])  # a URDF robot's ten parameters follow
        if not np.all(np.isfinite(values)):  # never stall the join on a bad estimate
            values = np.zeros(len(values))
        if self.join_estimate:
            self.state.join.add("est", stamp_ns(msg.header.stamp), values)
        else:
            self.controller.set_payload_estimate(estimate_from(values))

    def flush(self) -> None:
        self.batch.flush()

    def record_terms(self, t_ns: int, out: Any) -> None:
        """ControllerTerms from ControlOutput.terms (absent terms: empty arrays)."""
        self.batch.record("controller_terms", t_ns, encode.controller_terms(
            t_ns, out.terms, out.tau, out.saturated,
            int(out.terms.get("saturation_count", self.saturations))))

    def figures(self, interval: bool = False) -> dict[str, Any]:
        return {
            **self.state.figures(interval),
            "saturated_joint_steps": self.saturations,
            "nonfinite_inputs": self.nonfinite,
            **self.batch.figures(),
            **({"late_references": self.late_references, "no_reference": self.no_reference,
                "late_by_steps": list(self.late_by)} if self.newest_ref else {}),
        }

    def on_ready(self) -> None:
        self.publish_diagnostics()  # one-time costs of the first status now, not at 1 s

    def publish_diagnostics(self) -> None:
        values = {
            "steps_total": self.state.compute.count,
            "scheme": self.ctx.params["scheme"],
            "tracking_error_max_deg": self.err_deg,
            **self.figures(interval=True),
        }
        self.state.next_interval()
        self.diag_pub.publish(
            diagnostics.diagnostic_array(
                self.t_ns,
                "spacebot/controller",
                self.nonfinite == 0,
                f"{values['steps']} commands, {self.saturations} saturated joint-steps",
                values,
            )
        )

    def report(self) -> dict[str, Any]:
        return self.figures()


def main(argv: list[str] | None = None) -> int:
    return runtime.run_node("controller", ControllerNode, DESCRIPTION, argv)


def entry() -> None:
    runtime.entry(main)


if __name__ == "__main__":
    entry()
