"""Messages <-> the algorithms' types (Measurement, Reference), losslessly (float64 in and out).

The loop's messages are decoded by byte templates (``codec``) and, for another publisher's
bytes, by full deserialization; ``StampJoin`` pairs the plant's three state topics by stamp.
"""

from __future__ import annotations

import array
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


def stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def set_stamp(stamp: Any, t_ns: int) -> None:
    stamp.sec = t_ns // 1_000_000_000
    stamp.nanosec = t_ns % 1_000_000_000


def f64(values: Iterable[float]) -> array.array:
    """A float64[] field value, bit for bit (rclpy takes array('d') without a copy loop)."""
    return array.array("d", np.asarray(values, dtype=np.float64).tobytes())


@dataclass
class StepTime:
    """Sim time of step k: ``t_ns = k * dt_ns`` in stamps, ``t = k * dt`` as the core has it."""

    dt: float

    @property
    def dt_ns(self) -> int:
        return int(round(self.dt * 1e9))

    def step_of(self, t_ns: int) -> int:
        return t_ns // self.dt_ns

    def t_of(self, step: int) -> float:
        return step * self.dt  # the plant's expression, so t is bit-identical


def measurement_from(
    time_: StepTime, t_ns: int, js: np.ndarray, twist: np.ndarray, pose: np.ndarray
):
    """The core's Measurement from the joint state values (position, velocity, effort), the
    base twist (v0x, v0y, omega0; a URDF robot's 6 values) and the base pose (x0, y0, alpha;
    a URDF robot's 7): the planner and the controller see what the simulator hands them
    (lockstep = simulator, docs/graph.md)."""
    from spacebot_ros.dynamics.plant import Measurement

    n = len(js) // 3
    step = time_.step_of(t_ns)
    return Measurement(
        time_.t_of(step),
        step,
        js[:n].copy(),
        js[n : 2 * n].copy(),
        np.array(pose),
        np.array(twist),
        js[2 * n :].copy(),
    )


class PoseInput:
    """base_pose values (x0, y0, qz, qw) -> (x0, y0, alpha), alpha recovered exactly where
    the quaternion allows (codec.AlphaDecoder)."""

    def __init__(self) -> None:
        from spacebot_ros.nodes.codec import AlphaDecoder

        self.alpha = AlphaDecoder()

    def __call__(self, v: np.ndarray) -> np.ndarray:
        return np.array([v[0], v[1], self.alpha(float(v[2]), float(v[3]))])


def reference_from(time_: StepTime, t_ns: int, values: np.ndarray):
    from spacebot_ros.interfaces import Reference

    n = len(values) // 3
    return Reference(
        time_.t_of(time_.step_of(t_ns)),
        values[:n].copy(),
        values[n : 2 * n].copy(),
        values[2 * n :].copy(),
    )


# Full deserialization, for loop messages whose bytes are not our template's (another
# publisher): each returns (stamp ns, float64 values in the codec's order), or None.
def _js_values(msg: Any, n: int) -> tuple[int, np.ndarray] | None:
    if not len(msg.position) == len(msg.velocity) == len(msg.effort) == n:
        return None
    return stamp_ns(msg.header.stamp), np.concatenate(
        [
            np.asarray(msg.position, float),
            np.asarray(msg.velocity, float),
            np.asarray(msg.effort, float),
        ]
    )


def _twist_values(msg: Any, n: int) -> tuple[int, np.ndarray] | None:
    tw = msg.twist
    return stamp_ns(msg.header.stamp), np.array([tw.linear.x, tw.linear.y, tw.angular.z])


def _pose_values(msg: Any, n: int) -> tuple[int, np.ndarray] | None:
    p = msg.pose
    return stamp_ns(msg.header.stamp), np.array(
        [p.position.x, p.position.y, p.orientation.z, p.orientation.w]
    )


def _twist6_values(msg: Any, n: int) -> tuple[int, np.ndarray] | None:
    tw = msg.twist
    return stamp_ns(msg.header.stamp), np.array(
        [tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z])


def _pose7_values(msg: Any, n: int) -> tuple[int, np.ndarray] | None:
    p, q = msg.pose.position, msg.pose.orientation
    return stamp_ns(msg.header.stamp), np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w])


def _reference_values(msg: Any, n: int) -> tuple[int, np.ndarray] | None:
    if len(msg.points) != 1:
        return None
    p = msg.points[0]
    if not len(p.positions) == len(p.velocities) == len(p.accelerations) == n:
        return None
    return stamp_ns(msg.header.stamp), np.concatenate(
        [
            np.asarray(p.positions, float),
            np.asarray(p.velocities, float),
            np.asarray(p.accelerations, float),
        ]
    )


def _labelled_values(msg: Any, length: int) -> tuple[int, np.ndarray] | None:
    """A Float64MultiArray whose one dimension's label names the state stamp (torque_cmd,
    loop_state): (stamp, data) if it holds ``length`` values."""
    from spacebot_ros.nodes.codec import label_stamp

    t_ns = label_stamp(msg.layout.dim[0].label) if msg.layout.dim else None
    if t_ns is None or len(msg.data) != length:
        return None
    return t_ns, np.asarray(msg.data, float)


def _torque_values(msg: Any, n: int) -> tuple[int, np.ndarray] | None:
    return _labelled_values(msg, n)


def _loop_state_values(msg: Any, n: int) -> tuple[int, np.ndarray] | None:
    return _labelled_values(msg, 3 * n + 7)


FALLBACKS = {
    "loop_state": _loop_state_values,
    "joint_states": _js_values,
    "base_twist": _twist_values,
    "base_pose": _pose_values,
    "reference": _reference_values,
    "torque_cmd": _torque_values,
}


class LoopInput:
    """Raw loop message -> (stamp ns, values): the template codec, else full deserialization.

    ``foreign`` counts messages that took the slow path, ``refused`` those that did not fit
    this run's layout at all (wrong lengths, no state stamp): they are dropped.
    """

    def __init__(self, key: str, codec: Any, msg_type: Any, n_joints: int,
                 fallback: Callable[[Any, int], tuple[int, np.ndarray] | None] | None = None
                 ) -> None:
        self.key = key
        self.codec = codec
        self.msg_type = msg_type
        self.n = n_joints
        self.fallback = fallback or FALLBACKS[key]
        self.foreign = 0
        self.refused = 0

    def __call__(self, raw: bytes) -> tuple[int, np.ndarray] | None:
        got = self.codec.decode(raw)
        if got is not None:
            return got
        from rclpy.serialization import deserialize_message

        self.foreign += 1
        try:
            got = self.fallback(deserialize_message(raw, self.msg_type), self.n)
        except Exception:  # not even a valid message of the type
            got = None
        if got is None:
            self.refused += 1
        return got


def plant_inputs(codecs: Any, n: int) -> dict[str, LoopInput]:
    """Decoders of the plant's three state topics (join keys js, twist, pose); a URDF robot's
    base (``codecs.spatial``) with all six twist and seven pose values."""
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from sensor_msgs.msg import JointState

    spatial = bool(getattr(codecs, "spatial", False))
    return {
        "js": LoopInput("joint_states", codecs.joint_states, JointState, n),
        "twist": LoopInput("base_twist", codecs.base_twist, TwistStamped, n,
                           _twist6_values if spatial else None),
        "pose": LoopInput("base_pose", codecs.base_pose, PoseStamped, n,
                          _pose7_values if spatial else None),
    }


def loop_state_input(codecs: Any, n: int) -> LoopInput:
    """The decoder of loop_state, of the codecs' layout (a URDF robot's: 3n + 6 + 7 values)."""
    from std_msgs.msg import Float64MultiArray

    size = codecs.state_size
    return LoopInput("loop_state", codecs.loop_state, Float64MultiArray, n,
                     lambda msg, _n: _labelled_values(msg, size))


def loop_reference_input(codecs: Any, n: int) -> LoopInput:
    """The decoder of loop_reference, of the codecs' layout (3n reference values, then the
    estimate: ``codecs.estimate_size``)."""
    from std_msgs.msg import Float64MultiArray

    size = codecs.reference_size + codecs.estimate_size
    return LoopInput("loop_reference", codecs.loop_reference, Float64MultiArray, n,
                     lambda msg, _n: _labelled_values(msg, size))


ESTIMATE_SIZE = 5
"""loop_reference's tail: the payload estimate (m, m c_x, m c_y, J, valid as 0 or 1)."""
SPATIAL_ESTIMATE_SIZE = ESTIMATE_SIZE + 10
"""A URDF robot's tail: the five above, then all ten inertial parameters (PayloadEstimate's
``parameters``), which S5 on the spatial model needs (docs/method.md §7.7)."""


def estimate_values(est: Mapping[str, Any] | None, size: int) -> np.ndarray:
    """A planner's ``payload_estimate()`` as the loop carries it: (m, m c_x, m c_y, J, valid
    as 0 or 1), then, ``size`` SPATIAL_ESTIMATE_SIZE (a URDF robot), its ten parameters
    (``pi10``; zeros where the planner has none). None (no reading): zeros."""
    out = np.zeros(size)
    if est is not None:
        out[:ESTIMATE_SIZE] = (est["mass"], *est["first_moment"], est["inertia"],
                               float(bool(est["valid"])))
        if size == SPATIAL_ESTIMATE_SIZE and est.get("pi10") is not None:
            out[ESTIMATE_SIZE:] = est["pi10"]
    return out


def estimate_from(values: np.ndarray) -> dict[str, Any]:
    """The controller's estimate mapping from ``estimate_values``' layout (the planar four and
    validity; ``pi10`` when the ten parameters follow, as S5 on a URDF robot reads them)."""
    est = {"mass": values[0], "first_moment": values[1:3], "inertia": values[3],
           "valid": bool(values[4])}
    if len(values) == SPATIAL_ESTIMATE_SIZE:
        est["pi10"] = values[ESTIMATE_SIZE:]
    return est


class StampJoin:
    """Pairs decoded messages of several topics by stamp; the newest complete set wins.

    Older incomplete sets are dropped once a newer one completes (realtime: a late message
    answers a state that is no longer current).
    """

    def __init__(self, keys: Sequence[str], on_complete: Callable[[int, dict[str, Any]], None]):
        self.keys = tuple(keys)
        self.pending: dict[int, dict[str, Any]] = {}
        self.on_complete = on_complete
        self.last_done = -1
        self.dropped = 0
        self.on_arrival: Callable[[int], None] | None = None  # graph.trace: each message's stamp

    def feed(self, key: str, decode: LoopInput) -> Callable[[bytes], None]:
        """A raw-subscription callback adding topic ``key``'s decoded messages."""

        def callback(raw: bytes) -> None:
            got = decode(raw)
            if got is not None:
                self.add(key, got[0], got[1])

        return callback

    def add(self, key: str, t_ns: int, msg: Any) -> None:
        if self.on_arrival is not None:
            self.on_arrival(t_ns)
        if t_ns <= self.last_done:
            self.dropped += 1
            return
        got = self.pending.setdefault(t_ns, {})
        got[key] = msg
        if len(got) == len(self.keys):
            del self.pending[t_ns]
            for old in [t for t in self.pending if t < t_ns]:
                del self.pending[old]
                self.dropped += 1
            self.last_done = t_ns
            self.on_complete(t_ns, got)
