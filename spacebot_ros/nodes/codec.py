"""Fixed-layout CDR for the loop topics: publish pre-serialized bytes, read floats in place.

Within one run every loop message has one layout (joint names, frame ids and array lengths
never change), so its CDR differs from step to step only in the stamp and the float64 slots.
The publishers send bytes made by ``spacebot_ros.bag.encode.TemplateEncoder`` (the in-process
simulator's encoder: the graph's messages are the simulator's, byte for byte), and the loop
subscribers take raw bytes and read the floats at their offsets after checking that every
other byte is the template's. Anything else (another publisher's padding, other names, other
lengths) falls back to rclpy's full deserialization, so a foreign but valid message is still
understood. On this bench this halves the CPU a loop message costs, which is what lets
lockstep run at real time and above on two cores (docs/graph.md).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from spacebot_ros.bag import encode
from spacebot_ros.bag.encode import TemplateEncoder
from spacebot_ros.nodes.convert import ESTIMATE_SIZE, SPATIAL_ESTIMATE_SIZE  # the tail's layout

LABEL_PREFIX = "state_stamp_ns="
LABEL_DIGITS = 19  # int64 nanoseconds, zero padded: one layout for every step
_LABEL_SENTINEL = LABEL_PREFIX + "#" * LABEL_DIGITS


def _ns(sec: int, nsec: int) -> int:
    return sec * 1_000_000_000 + nsec


def torque_label(t_ns: int) -> str:
    """Label of the torque command's one dimension: the stamp of the state it answers."""
    return f"{LABEL_PREFIX}{t_ns:0{LABEL_DIGITS}d}"


def label_stamp(label: str) -> int | None:
    if not label.startswith(LABEL_PREFIX):
        return None
    try:
        return int(label[len(LABEL_PREFIX) :])
    except ValueError:
        return None


class Codec:
    """Encode / decode one fixed-layout message type (stamp + float64 slots [+ label])."""

    def __init__(self, template: TemplateEncoder, label_at: int | None = None) -> None:
        self.t = template
        self.n = template.n
        self.label_at = label_at
        size = len(template.template)
        variable = np.zeros(size, dtype=bool)
        slots = [np.arange(at, at + 8) for at in template.offsets]
        self.float_idx = np.concatenate(slots) if slots else np.zeros(0, dtype=np.intp)
        variable[self.float_idx] = True
        if template.stamped:
            variable[template.sec_at : template.sec_at + 4] = True
            variable[template.nsec_at : template.nsec_at + 4] = True
        if label_at is not None:
            variable[label_at : label_at + LABEL_DIGITS] = True
        self.fixed_idx = np.flatnonzero(~variable)
        tmpl = np.frombuffer(template.template, dtype=np.uint8)
        self.fixed = tmpl[self.fixed_idx].copy()
        self.size = size

    def encode(self, t_ns: int, values: Sequence[float] | np.ndarray) -> bytes:
        data = self.t(t_ns, values)
        if self.label_at is None:
            return data
        buf = bytearray(data)
        buf[self.label_at : self.label_at + LABEL_DIGITS] = b"%0*d" % (LABEL_DIGITS, t_ns)
        return bytes(buf)

    def decode(self, raw: bytes) -> tuple[int, np.ndarray] | None:
        """(stamp in ns, float64 values) if ``raw`` has this layout, else None."""
        if len(raw) != self.size:
            return None
        b = np.frombuffer(raw, dtype=np.uint8)
        if not np.array_equal(b[self.fixed_idx], self.fixed):
            return None
        values = b[self.float_idx].view("<f8").astype(np.float64)
        if self.label_at is not None:
            digits = bytes(raw[self.label_at : self.label_at + LABEL_DIGITS])
            if not digits.isdigit():
                return None
            return int(digits), values
        if self.t.stamped:
            sec = int.from_bytes(raw[self.t.sec_at : self.t.sec_at + 4], "little", signed=True)
            nsec = int.from_bytes(raw[self.t.nsec_at : self.t.nsec_at + 4], "little")
            return _ns(sec, nsec), values
        return 0, values


def _types() -> Any:
    return encode.TYPESTORE.types


def _pose(t_ns: int, v: np.ndarray) -> bytes:
    """PoseStamped, position (v0, v1, 0), orientation (0, 0, v2, v3): encode.base_pose's
    layout with the quaternion as given (so the template can carry it)."""
    t = _types()
    msg = t["geometry_msgs/msg/PoseStamped"](
        header=encode.header(t_ns, "world"),
        pose=t["geometry_msgs/msg/Pose"](
            position=t["geometry_msgs/msg/Point"](x=float(v[0]), y=float(v[1]), z=0.0),
            orientation=t["geometry_msgs/msg/Quaternion"](
                x=0.0, y=0.0, z=float(v[2]), w=float(v[3])
            ),
        ),
    )
    return encode.TYPESTORE.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped")


def _clock(t_ns: int) -> bytes:
    msg = _types()["rosgraph_msgs/msg/Clock"](clock=encode.stamp(t_ns))
    return encode.TYPESTORE.serialize_cdr(msg, "rosgraph_msgs/msg/Clock")



class LoopCodecs:
    """The codecs of one run's loop topics (joint names fixed).

    ``spatial``: a URDF robot's (docs/robots.md): base_twist carries (vx, vy, vz, wx, wy, wz)
    and base_pose (x, y, z, qx, qy, qz, qw) as the simulator encodes them
    (``encode.base_twist6`` / ``base_pose7``), and loop_state 3n + 6 + 7 values; the pose's
    quaternion travels as the plant has it, so nothing is decoded back from it."""

    def __init__(self, names: Sequence[str], spatial: bool = False) -> None:
        names = list(names)
        n = len(names)
        self.n = n
        self.spatial = spatial
        self.joint_states = Codec(
            TemplateEncoder(
                lambda s, ns, v: encode.joint_state(
                    _ns(s, ns), names, v[:n], v[n : 2 * n], v[2 * n :]
                ),
                3 * n,
            )
        )
        if spatial:
            twist_n, pose_n = 6, 7
            self.base_twist = Codec(
                TemplateEncoder(lambda s, ns, v: encode.base_twist6(_ns(s, ns), v), 6))
            self.base_pose = Codec(
                TemplateEncoder(lambda s, ns, v: encode.base_pose7(_ns(s, ns), v), 7))
        else:
            twist_n, pose_n = 3, 4
            self.base_twist = Codec(
                TemplateEncoder(lambda s, ns, v: encode.base_twist(_ns(s, ns), v), 3)
            )
            self.base_pose = Codec(TemplateEncoder(lambda s, ns, v: _pose(_ns(s, ns), v), 4))
        self.reference = Codec(
            TemplateEncoder(
                lambda s, ns, v: encode.reference(
                    _ns(s, ns), names, v[:n], v[n : 2 * n], v[2 * n :]
                ),
                3 * n,
            )
        )
        torque = TemplateEncoder(
            lambda s, ns, v: encode.float64_array(v, _LABEL_SENTINEL), n, stamped=False
        )
        at = torque.template.find(b"#" * LABEL_DIGITS)
        self.torque = Codec(torque, label_at=at)
        # loop_state: joint_states' 3n values, base_twist's, base_pose's, in that order
        self.state_sizes = (3 * n, twist_n, pose_n)
        self.state_size = 3 * n + twist_n + pose_n
        state = TemplateEncoder(
            lambda s, ns, v: encode.float64_array(v, _LABEL_SENTINEL), self.state_size,
            stamped=False,
        )
        self.loop_state = Codec(state, label_at=state.template.find(b"#" * LABEL_DIGITS))
        # loop_reference (graph.batch_steps > 0): q_d, qdot_d, qddot_d and the payload
        # estimate (m, m c_x, m c_y, J, valid; a URDF robot's also its ten parameters) of the
        # step it serves, one message
        self.reference_size = 3 * n
        self.estimate_size = SPATIAL_ESTIMATE_SIZE if spatial else ESTIMATE_SIZE
        ref = TemplateEncoder(
            lambda s, ns, v: encode.float64_array(v, _LABEL_SENTINEL),
            3 * n + self.estimate_size, stamped=False,
        )
        self.loop_reference = Codec(ref, label_at=ref.template.find(b"#" * LABEL_DIGITS))
        self.clock = Codec(TemplateEncoder(lambda s, ns, v: _clock(_ns(s, ns)), 0))

    def pose_values(self, pose: np.ndarray) -> Any:
        """base_pose's slots: a URDF robot's pose as it is, the built-in robot's alpha as a
        z-rotation quaternion (x, y, qz, qw)."""
        return pose if self.spatial else pose_values(pose)

    def pose_bytes(self, t_ns: int, pose: np.ndarray) -> bytes:
        """base_pose as the simulator encodes it (built-in robot: alpha as a quaternion)."""
        return self.base_pose.encode(t_ns, self.pose_values(pose))

    def state_bytes(self, t_ns: int, js: np.ndarray, twist: np.ndarray, pose: np.ndarray) -> bytes:
        """loop_state: the values of joint_states, base_twist and base_pose in one message."""
        return self.loop_state.encode(t_ns, np.concatenate((js, twist, self.pose_values(pose))))

    def split_state(self, values: np.ndarray) -> dict[str, np.ndarray]:
        """loop_state's values as the three topics' (join keys js, twist, pose)."""
        a, b, _ = self.state_sizes
        return {"js": values[:a], "twist": values[a : a + b], "pose": values[a + b :]}

    def state_topic_bytes(self, key: str, t_ns: int, values: np.ndarray) -> bytes:
        """One of split_state's parts (key js, twist or pose) as the plant sends its topic."""
        codec = {"js": self.joint_states, "twist": self.base_twist, "pose": self.base_pose}[key]
        return codec.encode(t_ns, values)


def pose_values(pose: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, qz, qw) of base pose (x, y, alpha): alpha as a z-rotation quaternion."""
    half = 0.5 * float(pose[2])
    return (pose[0], pose[1], math.sin(half), math.cos(half))


def momentum_codec() -> Codec:
    """spacebot_msgs/Momentum (frame 'world'; p_x, p_y, l_com, l_origin, com_x, com_y, t)."""
    from rosbags.typesys import Stores, get_typestore

    from spacebot_ros import msg_schemas

    store = get_typestore(Stores.ROS2_JAZZY)
    msg_schemas.register_types(store)
    cls = store.types["spacebot_msgs/msg/Momentum"]
    names = ("p_x", "p_y", "l_com", "l_origin", "com_x", "com_y", "t")

    def build(sec: int, nsec: int, v: np.ndarray) -> bytes:
        msg = cls(
            header=store.types["std_msgs/msg/Header"](
                stamp=store.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec),
                frame_id="world",
            ),
            **{k: float(x) for k, x in zip(names, v, strict=True)},
        )
        return store.serialize_cdr(msg, "spacebot_msgs/msg/Momentum")

    return Codec(TemplateEncoder(build, len(names)))


class AlphaDecoder:
    """The base attitude alpha back from its z-rotation quaternion, exactly.

    The plant sends (z, w) = (sin(alpha/2), cos(alpha/2)). 2 atan2(z, w) is alpha only to an
    ulp (about one value in ten differs) and only modulo 4 pi, so it is refined: the candidate
    nearest the previous alpha (unwrapping), then its neighbours an ulp or two away, until one
    reproduces (z, w) bit for bit - the value the plant had, because sin and cos of the halved
    candidate are exactly what the plant computed. If none does (a foreign publisher), the
    unwrapped 2 atan2(z, w) is returned.
    """

    def __init__(self) -> None:
        self.prev: float | None = None

    def __call__(self, z: float, w: float) -> float:
        a0 = 2.0 * math.atan2(z, w)
        if self.prev is not None:
            a0 += 4.0 * math.pi * round((self.prev - a0) / (4.0 * math.pi))
        alpha = a0
        for cand in _ulp_neighbours(a0):
            if math.sin(0.5 * cand) == z and math.cos(0.5 * cand) == w:
                alpha = cand
                break
        self.prev = alpha
        return alpha


def _ulp_neighbours(x: float, reach: int = 4) -> list[float]:
    out, up, down = [x], x, x
    for _ in range(reach):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        out += [up, down]
    return out
