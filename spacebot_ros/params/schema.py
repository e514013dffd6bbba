"""Every parameter of the bench: type, default, range and description, in one table.

The same table validates the YAML files before anything starts, fills defaults for the
in-process simulator, and declares the ROS 2 parameters (with descriptors) in the nodes, so a
file that passes here is accepted by every node and vice versa.
"""

from __future__ import annotations

import math

from spacebot_ros.params.controller_schema import CONTROLLER_PARAMS
from spacebot_ros.params.graph_schema import GRAPH_PARAMS, RECORDER_PARAMS
from spacebot_ros.params.planner_schema import PLANNER_PARAMS
from spacebot_ros.params.spec import (  # noqa: F401  (re-exported)
    BOOL,
    DOUBLE,
    DOUBLE_ARRAY,
    INTEGER,
    INTEGER_ARRAY,
    STRING,
    STRING_ARRAY,
    ParamSpec,
    _b,
    _d,
    _da,
    _i,
    _s,
)
from spacebot_ros.params.viewer_schema import VIEWER_PARAMS

SHARED = "/**"
"""Parameters every node reads (the nominal robot, the initial state, the run)."""

MASS_MAX = 1.0e6
LINKS = "robot.links.mass"

SHARED_PARAMS: dict[str, ParamSpec] = {
    # The robot: a URDF (issue 23) or, with robot.urdf = "", the paper's built-in robot below.
    "robot.urdf": _s("", "URDF of the robot: '' = the built-in planar robot of Table 1 "
                     "(robot.base.*, robot.links.*, robot.joint_names); a path (absolute, or "
                     "relative to the working directory, config/ or the package share) = that "
                     "robot, validated at load time; its moving joints set the length of every "
                     "per-joint array, its names the joint names; robot.base.*, robot.links.* "
                     "and robot.joint_names do not apply to it (docs/robots.md)"),
    "robot.base": _s("free_flyer", "Base joint of a URDF robot: free_flyer (position + "
                     "attitude, 6 DOF) or planar (x, y, yaw)", ("free_flyer", "planar")),
    # Table 1: the nominal (pre-capture) robot, known to every node.
    "robot.base.mass": _d(500.0, "Spacecraft base mass m0 (kg), Table 1", 0.0, MASS_MAX, True),
    "robot.base.inertia": _d(500.0, "Base inertia Iz0 about its CoM (kg m^2), Table 1",
                             0.0, MASS_MAX, True),
    "robot.base.joint1_offset": _d(0.4, "b0: base CoM to joint 1 along the base x-axis (m)",
                                   0.0, 100.0),
    "robot.links.mass": _da([10.0] * 4, "Link masses m1..mn (kg), Table 1", 0.0, MASS_MAX, True),
    "robot.links.inertia": _da([0.5] * 4, "Link inertias Iz about each link CoM (kg m^2)",
                               0.0, MASS_MAX, True, length_of=LINKS),
    "robot.links.a": _da([0.25] * 4, "a_i: joint i to the CoM of link i (m)", 0.0, 100.0,
                         length_of=LINKS),
    "robot.links.b": _da([0.25] * 4, "b_i: CoM of link i to joint i+1 (m)", 0.0, 100.0,
                         length_of=LINKS),
    "robot.joint_names": ParamSpec(STRING_ARRAY, ["j1", "j2", "j3", "j4"],
                                   "Joint names in JointState messages", length_of=LINKS),
    # Table 2: initial state.
    "initial.base_position": _da([0.0, 0.0], "Base CoM (x0, y0) in the inertial frame (m)",
                                 -1e6, 1e6, length=2),
    "initial.alpha": _d(0.0, "Base attitude alpha(0) (rad)", -math.pi, math.pi),
    "initial.base_velocity": _da([0.5, 0.2], "Base CoM velocity v0(0) (m/s), Table 2",
                                 -100.0, 100.0, length=2),
    "initial.omega0": _d(0.1, "Base angular velocity omega0(0) (rad/s), Table 2", -10.0, 10.0),
    "initial.theta": _da([0.0, math.pi / 2, 0.0, -math.pi / 2], "Joint angles theta(0) (rad)",
                         -2 * math.pi, 2 * math.pi, length_of=LINKS),
    "initial.theta_dot": _da([0.0] * 4, "Joint rates theta_dot(0) (rad/s)", -10.0, 10.0,
                             length_of=LINKS),
    # A URDF robot's base (robot.urdf set): the built-in robot's base_position, alpha,
    # base_velocity and omega0 above are its planar special case.
    "initial.base_pose6": _da([0.0] * 6, "URDF robot: root frame (x, y, z) in the inertial frame "
                              "(m) and its attitude as URDF roll, pitch, yaw (rad); a planar base "
                              "takes x, y, yaw (z, roll, pitch must be 0)", -1e6, 1e6, length=6),
    "initial.base_twist6": _da([0.0] * 6, "URDF robot: the root frame origin's velocity (m/s) "
                               "and the base angular velocity (rad/s), world-aligned axes (vx, "
                               "vy, vz, wx, wy, wz); a planar base takes vx, vy, wz (the others "
                               "must be 0)", -100.0, 100.0, length=6),
    # The run.
    "run.dt": _d(0.001, "Control step (s): the 1 kHz loop", 1e-5, 0.1, True),
    "run.duration": _d(40.0, "Simulated duration (s)", 0.0, 1e5, True),
    "run.mode": _s("lockstep", "Node-graph timing: lockstep (deterministic, /clock) or "
                   "realtime (1 ms wall timer, zero-order hold)", ("lockstep", "realtime")),
    "run.coupling": _s("zoh", "In-process simulator coupling: zoh (the 1 kHz digital loop the "
                       "node graph runs) or continuous (law and adaptive state evaluated at every "
                       "integrator stage, the paper's setting)", ("zoh", "continuous")),
    "run.pipeline_planner": _b(False, "The planner one step ahead: its answer to state k "
                               "(q_d advanced by dt qdot_d) is the reference of step k+1, so "
                               "the torque path is plant -> controller -> plant; the simulator "
                               "does the same (docs/graph.md, the critical path)"),
    "run.planner_every": _i(1, "Multi-rate: the planner (and its identification) runs on every "
                            "this-many-th state only, at run.dt times this, and its answer is "
                            "carried forward to the steps it serves as the pipelined reference "
                            "is (q_d advanced by dt qdot_d, qdot_d and qddot_d held); the "
                            "torque's loop stays at 1 / run.dt; the simulator does the same; "
                            "1: every step (docs/graph.md, multi-rate)", 1, 1000),
    "run.metrics_window": _da([5.0, 40.0], "Window [start, end] (s) of the paper's metrics",
                              0.0, 1e5, length=2),
    "run.name": _s("default", "Scenario name, used in the run id"),
    # Topic names (README, Recordings); every node reads the same table.
    "topics.joint_states": _s("/spacebot/joint_states", "sensor_msgs/JointState, plant out"),
    "topics.base_twist": _s("/spacebot/base_twist", "geometry_msgs/TwistStamped, plant out"),
    "topics.base_pose": _s("/spacebot/base_pose", "geometry_msgs/PoseStamped, plant out"),
    "topics.reference": _s("/spacebot/reference", "trajectory_msgs/JointTrajectory, planner out"),
    "topics.torque_cmd": _s("/spacebot/torque_cmd", "std_msgs/Float64MultiArray, controller out"),
    "topics.run_info": _s("/spacebot/run_info", "std_msgs/String (JSON run metadata), latched"),
}

PLANT_PARAMS: dict[str, ParamSpec] = {
    # The truth about the captured object lives only here (docs/method.md §1).
    "payload.mode": _s("attached", "attached: payload on link n from t = 0 (the paper); "
                       "capture: merged at payload.capture_time; none: no payload",
                       ("attached", "capture", "none")),
    "payload.mass": _d(20.0, "Captured object mass (kg), Table 1", 0.0, MASS_MAX, True),
    "payload.inertia": _d(5.0, "Captured object inertia Iz about its CoM (kg m^2), Table 1",
                          0.0, MASS_MAX, True),
    "payload.offset": _d(0.5, "Payload CoM beyond the tip of link n, along link n (m)",
                         -100.0, 100.0),
    "payload.lateral_offset": _d(0.0, "Payload CoM offset perpendicular to link n (m)",
                                 -100.0, 100.0),
    "payload.capture_time": _d(10.0, "Capture instant (s) when payload.mode is capture",
                               0.0, 1e5),
    "payload.velocity": _da([0.0, 0.0], "Free payload CoM velocity before capture (m/s)",
                            -100.0, 100.0, length=2),
    "payload.spin": _d(0.25, "Free payload angular velocity before capture (rad/s)",
                       -100.0, 100.0),
    # A URDF robot's payload (robot.urdf set): mass is payload.mass; the planar offsets, inertia,
    # velocity and spin above are the built-in robot's.
    "payload.com": _da([0.1, 0.0, 0.0], "URDF robot: payload CoM in the tip link's frame (m)",
                       -100.0, 100.0, length=3),
    "payload.inertia_xyz": _da([0.1, 0.1, 0.1], "URDF robot: payload principal moments about "
                               "its CoM, along the tip link's axes (kg m^2)", 0.0, MASS_MAX, True,
                               length=3),
    "payload.rpy": _da([0.0, 0.0, 0.0], "URDF robot: the orientation of the payload's principal "
                       "axes in the tip link's frame, URDF roll-pitch-yaw (rad): its inertia "
                       "about the CoM is R diag(inertia_xyz) R^T", -10.0, 10.0, length=3),
    "payload.twist6": _da([0.0] * 6, "URDF robot, capture: the free payload's CoM velocity "
                          "(m/s) and angular velocity (rad/s) before the capture, world axes",
                          -100.0, 100.0, length=6),
    # Section 6: d_i = coulomb*sign(thdot_i) + sine_amplitude*sin(sine_frequency*t)
    #                  + random_amplitude*rand(0,1)
    "disturbance.enabled": _b(True, "Apply the joint disturbance d_i of Section 6"),
    "disturbance.coulomb": _d(0.8, "Coulomb term coefficient (N m)", 0.0, 1e4),
    "disturbance.sine_amplitude": _d(5.0, "Sine term amplitude (N m)", 0.0, 1e4),
    "disturbance.sine_frequency": _d(10.0, "Sine term angular frequency (rad/s)", 0.0, 1e4),
    "disturbance.random_amplitude": _d(2.0, "Uniform(0,1) term amplitude (N m)", 0.0, 1e4),
    "disturbance.seed": _i(1, "Seed of the disturbance generator", 0, 2**31 - 1),
    "integrator.substeps": _i(1, "RK4 substeps per control step", 1, 1000),
    "noise.enabled": _b(False, "Add seeded Gaussian noise to the sensor outputs"),
    "noise.position_std": _d(0.0, "Std of angle/position noise (rad or m)", 0.0, 1.0),
    "noise.velocity_std": _d(0.0, "Std of rate noise (rad/s or m/s)", 0.0, 1.0),
    "noise.seed": _i(2, "Seed of the sensor-noise generator", 0, 2**31 - 1),
}

# The node graph's own shared keys (extra topic names, timing, priority) are read by every node.
SHARED_PARAMS.update(GRAPH_PARAMS)

SCHEMA: dict[str, dict[str, ParamSpec]] = {
    SHARED: SHARED_PARAMS,
    "plant": PLANT_PARAMS,
    "planner": PLANNER_PARAMS,
    "controller": CONTROLLER_PARAMS,
    "recorder": RECORDER_PARAMS,
    "viewer": VIEWER_PARAMS,
}
SECTIONS: tuple[str, ...] = tuple(SCHEMA)


def sections_declaring(key: str) -> list[str]:
    """Sections whose schema declares ``key`` (for 'this key belongs in ...' hints)."""
    return [section for section, specs in SCHEMA.items() if key in specs]


def key_label(section: str, key: str) -> str:
    """How messages name a key: ``section.key``, or ``/**.key`` for a shared one."""
    return f"{section}.{key}" if section != SHARED else f"/**.{key}"
