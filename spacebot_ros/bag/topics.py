"""Topic names, types and QoS of the bench (spec section 6): one table for nodes and bags.

QoS: the 1 kHz loop topics are RELIABLE / KEEP_LAST(depth) / VOLATILE. Reliable, because
lockstep waits for every message and the recorder must lose none; volatile, because a late
joiner has no use for old samples. ``run_info`` is TRANSIENT_LOCAL so a recorder that starts
after the planner still receives the run's configuration.
"""

from __future__ import annotations

from dataclasses import dataclass

from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)


@dataclass(frozen=True)
class TopicSpec:
    name: str
    msgtype: str
    per_step: bool = True  # one message per control step
    transient_local: bool = False


LOOP_DEPTH = 1000

TOPICS: dict[str, TopicSpec] = {
    "joint_states": TopicSpec("/spacebot/joint_states", "sensor_msgs/msg/JointState"),
    "base_twist": TopicSpec("/spacebot/base_twist", "geometry_msgs/msg/TwistStamped"),
    "base_pose": TopicSpec("/spacebot/base_pose", "geometry_msgs/msg/PoseStamped"),
    "reference": TopicSpec("/spacebot/reference", "trajectory_msgs/msg/JointTrajectory"),
    "torque_cmd": TopicSpec("/spacebot/torque_cmd", "std_msgs/msg/Float64MultiArray"),
    "run_info": TopicSpec("/spacebot/run_info", "std_msgs/msg/String", per_step=False,
                          transient_local=True),
}

RUN_INFO_KEY = "spacebot.run_info"
"""metadata.yaml custom_data key holding the run's JSON metadata (also on /spacebot/run_info)."""


def bag_qos(spec: TopicSpec) -> Qos:
    """The QoS profile recorded in metadata.yaml for a topic (what the publisher offers)."""
    zero = QosTime(0, 0)
    return Qos(
        QosHistory.KEEP_LAST,
        1 if spec.transient_local else LOOP_DEPTH,
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL if spec.transient_local else QosDurability.VOLATILE,
        zero,
        zero,
        QosLiveliness.AUTOMATIC,
        zero,
        False,
    )
