"""In-process simulator (docs/graph.md): plant, planner and controller stepped in one process.

Its loop is step for step the node graph's lockstep loop: the plant reports state k, the planner
and controller answer with the torque for step k, the plant integrates step k with it held.
With ``run.pipeline_planner`` step k takes the reference the planner made from state k-1
(``interfaces.lead_reference``), as the graph's planner then publishes it one step ahead. It
writes the same bag topics as the graph and computes the same metrics live.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spacebot_ros.bag import encode
from spacebot_ros.bag.topics import SPATIAL_TOPICS, TOPICS
from spacebot_ros.bag.writer import RunBag, new_run_dir
from spacebot_ros.dynamics.urdf_plant import (
    UrdfPlant,
    make_plant,
    momentum_drift3,
    rotation_angle,
)
from spacebot_ros.factory import make_controller, make_planner
from spacebot_ros.interfaces import (
    Controller,
    Planner,
    Reference,
    after_step_hook,
    first_served,
    lead_reference,
    planner_view,
    served_reference,
)
from spacebot_ros.metrics import ScalarWindowStats, WindowStats, window_fields
from spacebot_ros.params import Params
from spacebot_ros.runinfo import run_info_json, run_summary_json
from spacebot_ros.viz.geometry import Geometry
from spacebot_ros.viz.markers import decimation, marker_due, robot_markers
from spacebot_ros.viz.urdf_markers import UrdfDrawing

Progress = Callable[[float, float, float, float], None]  # t, duration, rtf, |omega0|


@dataclass
class SimResult:
    """What a run produced: where the bag is, how fast it ran, the paper's metrics."""

    bag: Path | None
    steps: int
    wall_time: float
    sim_time: float
    metrics: dict[str, Any]
    final_q: np.ndarray
    final_v: np.ndarray
    momentum_drift: dict[str, float] = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf


class Simulator:
    """Run one scenario in process; planner/controller default to those named in params."""

    def __init__(self, params: Params, planner: Planner | None = None,
                 controller: Controller | None = None) -> None:
        self.params = params
        # the built-in planar robot (Plant) or a URDF robot (UrdfPlant, robot.urdf set)
        self.plant = make_plant(params.node("plant"))
        self.spatial = isinstance(self.plant, UrdfPlant)
        # run.planner_every = M: the planner runs on every M-th state, so it steps M dt at a time
        self.planner_every = int(params.shared["run.planner_every"])
        self.planner = planner or make_planner(planner_view(params.node("planner")))
        self.controller = controller or make_controller(params.node("controller"))
        self.names = list(params.shared["robot.joint_names"])
        self.dt = float(params.shared["run.dt"])
        self.steps = int(round(params.shared["run.duration"] / self.dt))
        self.encoders = encode.StepEncoders(self.names, self.spatial)
        # The viewer node's markers, at its rate in simulated time (docs/visualization.md);
        # a URDF robot's from its <visual> geometry (viz/urdf_markers.py), with its tf tree
        # on /tf (viz/urdf_tf.py)
        self.geometry = None if self.spatial else Geometry.from_params(
            params.shared, params.values["plant"])
        self.drawing = UrdfDrawing.from_params(params.shared, params.values["plant"]) \
            if self.spatial else None
        self.topics = SPATIAL_TOPICS if self.spatial else TOPICS
        self.marker_every = decimation(params.values["viewer"]["rate"], self.dt)
        self.marker_encoder = encode.MarkerArrayEncoder()
        self.coupling = params.shared["run.coupling"]
        self.pipeline = bool(params.shared["run.pipeline_planner"])
        self.continuous = self.coupling == "continuous"
        # S5: the planner's payload estimate of each step reaches the controller before its
        # torque, as the PayloadEstimate message of the same stamp does in the lockstep graph
        self.estimate_link = (callable(getattr(self.planner, "payload_estimate", None))
                              and callable(getattr(self.controller, "set_payload_estimate",
                                                   None)))
        if self.continuous and not hasattr(self.controller, "begin_step"):
            raise ValueError(f"run.coupling = continuous needs a controller with begin_step/"
                             f"stage/end_step; {type(self.controller).__name__} has none")

    def run(self, bag_root: str | Path | None = "bags", progress: Progress | None = None,
            progress_every: float = 1.0) -> SimResult:
        """Run to the end; write ``<bag_root>/<run-id>/`` unless bag_root is None."""
        n = self.plant.n
        lo, hi = self.params.shared["run.metrics_window"]
        err_stats = WindowStats(lo, hi, n)
        spatial = self.spatial
        # (wx, wy, wz) | the planar omega0
        omega_stats = WindowStats(lo, hi, 3) if spatial else ScalarWindowStats(lo, hi)
        norm_stats = ScalarWindowStats(lo, hi)  # |omega0| of a URDF robot's base
        attitude0 = self.plant.attitude() if spatial else None
        bag = self._open_bag(bag_root) if bag_root is not None else None
        dt_ns = int(round(self.dt * 1e9))
        mom0 = self.plant.momentum()
        robot0 = self.plant.robot_momentum()
        saturations = 0
        start = time.perf_counter()
        last_report = start
        meas = self.plant.measure()
        # (s, reference of step s, estimate): the answer serving now, and one planned ahead
        serving: tuple[int, Reference, Any] | None = None
        ahead: tuple[int, Reference, Any] | None = None
        every = self.planner_every
        # the loop's bound methods and flags, looked up once (~30 attribute reads a step)
        planner_step, controller, plant_step = self.planner.step, self.controller, self.plant.step
        estimate = self.planner.payload_estimate if self.estimate_link else None
        set_estimate = controller.set_payload_estimate if self.estimate_link else None
        hook = after_step_hook(controller)  # interfaces.after_step, resolved once
        pipeline, continuous, dt = self.pipeline, self.continuous, self.dt
        err_add, omega_add = err_stats.add, omega_stats.add
        try:
            for k in range(self.steps):
                if ahead is not None and ahead[0] == k:  # planned from an earlier state
                    serving, ahead = ahead, None
                if k % every == 0:  # the planner's state (every one with planner_every 1)
                    answer = planner_step(meas)
                    est = estimate() if estimate is not None else None
                    if not pipeline:
                        serving = (k, answer, est)
                    else:  # one step ahead: serves from k + 1 (state 0's also step 0)
                        if k == 0:
                            serving = (0, answer, est)
                        ahead = (first_served(k, True),
                                 lead_reference(answer, (k + 1) * dt, dt), est)
                s_first, first, est = serving
                ref = served_reference(first, s_first, k, k * dt, dt)
                if set_estimate is not None:
                    set_estimate(est)
                err_add(meas.t, np.degrees(meas.theta - ref.q_d))
                if spatial:
                    w_deg = np.degrees(meas.angular_velocity)
                    omega_add(meas.t, w_deg)
                    norm_stats.add(meas.t, float(np.linalg.norm(w_deg)))
                else:
                    omega_add(meas.t, math.degrees(meas.omega0))
                mom = self.plant.momentum() if bag is not None else None  # state k
                if continuous:
                    out, new_meas = self._continuous_step(meas, ref)
                else:
                    out = controller.step(meas, ref)
                    new_meas = None
                if hook is not None:
                    hook()
                saturations += int(np.count_nonzero(out.saturated))
                if bag is not None:
                    self._record(bag, k * dt_ns, meas, ref, out.tau, mom)
                meas = new_meas if new_meas is not None else plant_step(out.tau)
                if progress is not None and (now := time.perf_counter()) - last_report > \
                        progress_every:
                    last_report = now
                    progress(meas.t, self.steps * self.dt, meas.t / (now - start),
                             float(np.linalg.norm(meas.angular_velocity)) if spatial
                             else abs(meas.omega0))
        finally:
            if bag is not None:
                bag.close()
        wall = time.perf_counter() - start
        mom1 = self.plant.momentum()
        at0 = self.plant.object_position(0.0)
        if at0 is not None:  # captured: the object's line is known, so is its start momentum
            mom0 = self.plant.total_momentum(robot0, at0)
        if spatial:
            metrics = {
                **window_fields(lo, hi, self.steps * self.dt),
                "tracking_error_deg": err_stats.result(),
                "omega0_deg_s": omega_stats.result(),  # wx, wy, wz (world axes)
                "omega0_norm_deg_s": norm_stats.result(),
                # the angle of the rotation from the initial to the final attitude
                "attitude_change_deg": math.degrees(rotation_angle(attitude0,
                                                                   self.plant.attitude())),
                "saturated_joint_steps": saturations,
            }
            return SimResult(bag.path if bag else None, self.steps, wall, self.steps * self.dt,
                             metrics, self.plant.state.q.copy(), self.plant.state.v.copy(),
                             momentum_drift3(mom0, mom1))
        metrics = {
            **window_fields(lo, hi, self.steps * self.dt),
            "tracking_error_deg": err_stats.result(),
            "omega0_deg_s": omega_stats.result(),
            "final_alpha_deg": math.degrees(float(self.plant.state.q[2])),
            "alpha_drift_deg": math.degrees(
                float(self.plant.state.q[2]) - self.params.shared["initial.alpha"]),
            "saturated_joint_steps": saturations,
        }
        drift = {
            "linear": float(np.linalg.norm(mom1.linear - mom0.linear)
                            / max(np.linalg.norm(mom0.linear), 1e-300)),
            "angular_cm": abs(mom1.angular_cm - mom0.angular_cm) / max(abs(mom0.angular_cm),
                                                                         1e-300),
            "angular_origin": abs(mom1.angular_origin - mom0.angular_origin)
            / max(abs(mom0.angular_origin), 1e-300),
        }
        return SimResult(bag.path if bag else None, self.steps, wall, self.steps * self.dt,
                         metrics, self.plant.state.q.copy(), self.plant.state.v.copy(), drift)

    def _continuous_step(self, meas, ref):
        """One step with the joint law and its adaptive state inside every RK4 stage."""
        ctrl = self.controller
        ctx = ctrl.begin_step(meas, ref)
        shape = ctrl.beta.shape

        def law(s, theta, theta_dot, aux):
            tau, beta_dot = ctrl.stage(ctx, s, theta, theta_dot, aux.reshape(shape))
            return tau, beta_dot.ravel()

        new_meas, aux = self.plant.step_coupled(law, ctrl.beta.ravel().copy())
        return ctrl.end_step(ctx, aux.reshape(shape)), new_meas

    def _open_bag(self, bag_root: str | Path) -> RunBag:
        path = new_run_dir(bag_root, self.params.shared["run.name"], "sim")
        bag = RunBag(path, encode.TYPESTORE)
        for spec in self.topics.values():
            bag.add_topic(spec)
        info = run_info_json(self.params, "sim", {"coupling": self.coupling, "steps": self.steps})
        bag.set_run_info(run_summary_json(info))
        bag.write(TOPICS["run_info"].name, 0, encode.string(info))
        if self.spatial:
            urdf = Path(self.params.shared["robot.urdf"]).read_text(encoding="utf-8")
            bag.write(SPATIAL_TOPICS["robot_description"].name, 0, encode.string(urdf))
        return bag

    def _record(self, bag: RunBag, t_ns: int, meas, ref, tau: np.ndarray, mom) -> None:
        enc = self.encoders
        bag.write(TOPICS["joint_states"].name, t_ns,
                  enc.joint_state(t_ns, meas.theta, meas.theta_dot, meas.effort))
        if self.spatial:
            bag.write(TOPICS["base_twist"].name, t_ns, enc.base_twist6(t_ns, meas.base_twist))
            bag.write(TOPICS["base_pose"].name, t_ns, enc.base_pose7(t_ns, meas.base_pose))
            bag.write(TOPICS["reference"].name, t_ns,
                      enc.reference(t_ns, ref.q_d, ref.qd_d, ref.qdd_d))
            bag.write(TOPICS["torque_cmd"].name, t_ns, enc.torque(tau))
            bag.write(SPATIAL_TOPICS["momentum_spatial"].name, t_ns, enc.momentum3(t_ns, mom))
            if marker_due(meas.step, self.marker_every):  # the viewer's markers and /tf
                markers, transforms = self.drawing.scene(
                    meas.base_pose, meas.theta, meas.t,
                    float(np.linalg.norm(meas.angular_velocity)))
                bag.write(TOPICS["robot_markers"].name, t_ns, self.marker_encoder(t_ns, markers))
                bag.write(SPATIAL_TOPICS["tf"].name, t_ns, encode.tf_message(t_ns, transforms))
            return
        bag.write(TOPICS["base_twist"].name, t_ns, enc.base_twist(t_ns, meas.base_twist))
        bag.write(TOPICS["base_pose"].name, t_ns, enc.base_pose(t_ns, meas.base_pose))
        bag.write(TOPICS["reference"].name, t_ns, enc.reference(t_ns, ref.q_d, ref.qd_d, ref.qdd_d))
        bag.write(TOPICS["torque_cmd"].name, t_ns, enc.torque(tau))
        bag.write(TOPICS["momentum"].name, t_ns, enc.momentum(t_ns, mom))
        if marker_due(meas.step, self.marker_every):
            q = np.concatenate((meas.base_pose, meas.theta))
            bag.write(TOPICS["robot_markers"].name, t_ns, self.marker_encoder(
                t_ns, robot_markers(self.geometry, q, meas.t, meas.omega0)))
