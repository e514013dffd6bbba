"""QoS profiles of the graph: what publishers offer (written to metadata.yaml), what the loop
and the recorder subscribe with. rclpy is imported inside, so --help works without ROS."""

from __future__ import annotations

from spacebot_ros.bag.topics import TopicSpec, publisher_depth


def publisher_qos(spec: TopicSpec):
    """What a publisher offers (the profile bag_qos writes to metadata.yaml)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=publisher_depth(spec),
        reliability=ReliabilityPolicy.RELIABLE,
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local else DurabilityPolicy.VOLATILE
        ),
    )


def loop_qos(depth: int = 1):
    """Loop subscriptions: reliable, the latest sample only (zero-order hold, bags/topics.py).

    ``depth`` > 1 for what the planner publishes one step ahead (run.pipeline_planner): at
    state 0 it sends the references of steps 0 and 1 back to back, and the controller's join
    needs both."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )


def record_qos(spec: TopicSpec, depth: int):
    """Recorder subscriptions: reliable and deep enough to absorb any backlog."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=(
            DurabilityPolicy.TRANSIENT_LOCAL if spec.transient_local else DurabilityPolicy.VOLATILE
        ),
    )
