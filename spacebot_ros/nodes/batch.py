"""Batches for the recorder: what only the recorder needs, many steps in one delivery.

Why: a DDS delivery costs ~30 µs to publish per matched reader and ~60 µs to receive in
rclpy here, against ~0.2 ms for the algorithms of a whole step (docs/graph.md, "The critical
path at 1 kHz"). A step of the proposed method used to carry 13 deliveries, 7 of them to the
recorder alone (momentum, /clock, reference, torque, controller terms, identifier state,
payload estimate): on two cores the processes then need more CPU than a 1 ms step has. With
``graph.batch_steps`` = N each producer (plant, planner, controller) collects the CDR bytes of
its recorder-only messages and sends them as one ``spacebot_msgs/RecordBatch`` every N steps;
the recorder writes every part out under its own topic and stamp, so the bag holds the same
bytes as with one delivery per message (rosbag2's rule: never decode what you only store).

The per-step topics are still published as themselves while anyone else listens
(``ros2 topic echo``, a node of yours): ``RecordBatcher.watched`` checks the subscription
count, which then no longer includes the recorder.

The last, partial batch goes out when the producer handles the run's last step, on bringup's
``flush`` (before the recorder drains), and when the node stops for any reason (stop, SIGINT,
SIGTERM, a peer that died): ``runtime.run_node`` calls ``GraphNode.flush`` before it waits for
its samples to be acknowledged. Only a producer killed outright (SIGKILL) loses its pending
batch, at most N - 1 steps of its recorder-only copies; the recorder names the steps.
"""

from __future__ import annotations

import array
from collections.abc import Iterator
from typing import Any

from spacebot_ros.nodes.wiring import topic_name

BATCH_TOPIC = {"plant": "batch_plant", "planner": "batch_planner",
               "controller": "batch_controller"}
"""Each producer's batch topic key (bag.topics.GRAPH_TOPICS)."""


class RecordBatcher:
    """One producer's recorder-only messages: one RecordBatch every ``every`` steps.

    ``record(key, t_ns, raw)`` takes one message of topic ``key`` (its CDR bytes): into the
    batch when batching (``graph.batch_steps`` > 0 and a recorder in the graph), and on the
    topic itself while a subscriber beyond ``floors[key]`` (the loop's own, always there:
    the plant on torque_cmd) is matched. With batches that subscriber is someone watching
    (``ros2 topic echo``) or a node of yours, never the recorder; without (``every`` = 0) it
    is the recorder too, the wiring before batches, kept for comparison."""

    def __init__(self, ctx: Any, producer: str, live: dict[str, Any], every: int,
                 floors: dict[str, int] | None = None) -> None:
        self.every = int(every)
        self.batching = self.every > 0 and ctx.with_recorder
        self.steps = int(round(float(ctx.params["run.duration"]) / float(ctx.params["run.dt"])))
        self.live = live  # key -> publisher of the topic itself
        self.floors = floors or {}
        keys = list(live)
        self.index = {k: i for i, k in enumerate(keys)}
        self.pub = None
        if self.batching:
            from spacebot_msgs.msg import RecordBatch

            self.msg = RecordBatch()
            self.msg.producer = producer
            self.msg.topics = [topic_name(ctx.params, k) for k in keys]
            self.pub = ctx.publisher(BATCH_TOPIC[producer], RecordBatch)
            ctx.batch_publishers.append(self.pub)
        self.sequence = 0
        self.first_step: int | None = None  # the first step of the batch being collected
        self.parts: list[bytes] = []
        self.keys = array.array("B")
        self.stamps = array.array("q")
        self.sent_parts = 0

    def watched(self, key: str) -> bool:
        """Someone beyond the loop (and, with batches, beyond the recorder) takes ``key``."""
        return self.live[key].get_subscription_count() > self.floors.get(key, 0)

    def wants(self, key: str) -> bool:
        """Whether a message of ``key`` is worth building this step (someone takes it)."""
        return self.batching or self.watched(key)

    def record(self, key: str, t_ns: int, raw: bytes) -> None:
        """One message of ``key`` stamped ``t_ns``: into the batch, and live if watched."""
        self.copy(key, t_ns, raw)
        if self.watched(key):
            self.live[key].publish(raw)

    def copy(self, key: str, t_ns: int, raw: bytes) -> None:
        """The recorder's copy of a message the loop already got on its own topic (the
        torque): into the batch only (without batches the recorder subscribes to it)."""
        if self.batching:
            self.parts.append(raw)
            self.keys.append(self.index[key])
            self.stamps.append(t_ns)

    def end_step(self, step: int) -> None:
        """Messages up to step ``step`` are all in: send the batch once it spans ``every``
        steps or the run's last step is done (a realtime controller may skip steps, a
        multi-rate planner adds several at once)."""
        if not self.batching:
            return
        if self.first_step is None:
            self.first_step = step
        if step - self.first_step + 1 >= self.every or step >= self.steps - 1:
            self.flush()

    def flush(self) -> None:
        """Send what has been collected (nothing when empty)."""
        self.first_step = None
        if not self.parts or self.pub is None:
            return
        msg = self.msg
        ends = array.array("I")
        end = 0
        for part in self.parts:
            end += len(part)
            ends.append(end)
        msg.sequence = self.sequence
        msg.keys = self.keys
        msg.stamps_ns = self.stamps
        msg.ends = ends
        msg.data = array.array("B", b"".join(self.parts))
        self.pub.publish(msg)
        self.sequence += 1
        self.sent_parts += len(self.parts)
        self.parts = []
        self.keys = array.array("B")
        self.stamps = array.array("q")

    def figures(self) -> dict[str, Any]:
        return {"batches_sent": self.sequence, "batched_messages": self.sent_parts}


def unbatch(msg: Any) -> Iterator[tuple[str, int, bytes]]:
    """The parts of a RecordBatch: (topic name, log time ns, CDR bytes), in the order sent."""
    data = memoryview(msg.data.tobytes() if hasattr(msg.data, "tobytes") else bytes(msg.data))
    topics = list(msg.topics)
    start = 0
    for key, t_ns, end in zip(msg.keys, msg.stamps_ns, msg.ends, strict=True):
        yield topics[key], int(t_ns), bytes(data[start:end])
        start = end
