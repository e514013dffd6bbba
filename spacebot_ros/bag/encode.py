"""Build the bench's standard messages from numpy arrays and serialize them to CDR (rosbags).

Used wherever no rclpy is wanted (the in-process simulator, tests); the nodes publish the same
fields with rclpy messages, so both kinds of bag decode to the same values.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

TYPESTORE: Typestore = get_typestore(Stores.ROS2_JAZZY)


def _register_ours() -> None:
    """Our spacebot_msgs definitions (from msg_defs/, no ROS build needed) in the typestore."""
    from spacebot_ros import msg_schemas

    try:
        msg_schemas.register_types(TYPESTORE)
    except FileNotFoundError:  # no definitions anywhere: our topics fail when first used
        pass


_register_ours()
_T = TYPESTORE.types
MOMENTUM_FIELDS = ("p_x", "p_y", "l_com", "l_origin", "com_x", "com_y", "t")


def stamp(t_ns: int):
    """builtin_interfaces/Time from integer nanoseconds."""
    return _T["builtin_interfaces/msg/Time"](sec=t_ns // 1_000_000_000,
                                             nanosec=t_ns % 1_000_000_000)


def header(t_ns: int, frame_id: str = ""):
    return _T["std_msgs/msg/Header"](stamp=stamp(t_ns), frame_id=frame_id)


def joint_state(t_ns: int, names: Sequence[str], position: np.ndarray, velocity: np.ndarray,
                effort: np.ndarray) -> bytes:
    msg = _T["sensor_msgs/msg/JointState"](
        header=header(t_ns), name=list(names), position=np.asarray(position, float),
        velocity=np.asarray(velocity, float), effort=np.asarray(effort, float))
    return TYPESTORE.serialize_cdr(msg, "sensor_msgs/msg/JointState")


def base_twist(t_ns: int, twist: np.ndarray, frame_id: str = "world") -> bytes:
    vec = _T["geometry_msgs/msg/Vector3"]
    msg = _T["geometry_msgs/msg/TwistStamped"](
        header=header(t_ns, frame_id),
        twist=_T["geometry_msgs/msg/Twist"](linear=vec(x=float(twist[0]), y=float(twist[1]), z=0.0),
                                            angular=vec(x=0.0, y=0.0, z=float(twist[2]))))
    return TYPESTORE.serialize_cdr(msg, "geometry_msgs/msg/TwistStamped")


def base_pose(t_ns: int, pose: np.ndarray, frame_id: str = "world") -> bytes:
    half = 0.5 * float(pose[2])
    msg = _T["geometry_msgs/msg/PoseStamped"](
        header=header(t_ns, frame_id),
        pose=_T["geometry_msgs/msg/Pose"](
            position=_T["geometry_msgs/msg/Point"](x=float(pose[0]), y=float(pose[1]), z=0.0),
            orientation=_T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(half),
                                                           w=math.cos(half))))
    return TYPESTORE.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped")


def reference(t_ns: int, names: Sequence[str], q_d: np.ndarray, qd_d: np.ndarray,
              qdd_d: np.ndarray) -> bytes:
    point = _T["trajectory_msgs/msg/JointTrajectoryPoint"](
        positions=np.asarray(q_d, float), velocities=np.asarray(qd_d, float),
        accelerations=np.asarray(qdd_d, float), effort=np.zeros(0),
        time_from_start=_T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0))
    msg = _T["trajectory_msgs/msg/JointTrajectory"](header=header(t_ns), joint_names=list(names),
                                                    points=[point])
    return TYPESTORE.serialize_cdr(msg, "trajectory_msgs/msg/JointTrajectory")


def base_twist6(t_ns: int, twist: np.ndarray, frame_id: str = "world") -> bytes:
    """A URDF robot's base twist (vx, vy, vz, wx, wy, wz): the root frame origin's velocity and
    the angular velocity, world-aligned axes (dynamics/plant.py Measurement)."""
    vec = _T["geometry_msgs/msg/Vector3"]
    tw = [float(x) for x in twist]
    msg = _T["geometry_msgs/msg/TwistStamped"](
        header=header(t_ns, frame_id),
        twist=_T["geometry_msgs/msg/Twist"](linear=vec(x=tw[0], y=tw[1], z=tw[2]),
                                            angular=vec(x=tw[3], y=tw[4], z=tw[5])))
    return TYPESTORE.serialize_cdr(msg, "geometry_msgs/msg/TwistStamped")


def base_pose7(t_ns: int, pose: np.ndarray, frame_id: str = "world") -> bytes:
    """A URDF robot's base pose (x, y, z, qx, qy, qz, qw) of its root frame."""
    v = [float(x) for x in pose]
    msg = _T["geometry_msgs/msg/PoseStamped"](
        header=header(t_ns, frame_id),
        pose=_T["geometry_msgs/msg/Pose"](
            position=_T["geometry_msgs/msg/Point"](x=v[0], y=v[1], z=v[2]),
            orientation=_T["geometry_msgs/msg/Quaternion"](x=v[3], y=v[4], z=v[5], w=v[6])))
    return TYPESTORE.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped")


MOMENTUM3_LABEL = ("momentum world: p_x p_y p_z l_com_x l_com_y l_com_z l_origin_x l_origin_y "
                   "l_origin_z com_x com_y com_z t")
"""The layout label of a URDF robot's momentum (``/spacebot/momentum_spatial``): the 13 values
in order - P (kg m/s), L about the system CoM and about the inertial origin (kg m^2/s), the
CoM (m), all world axes, and the time t (s). spacebot_msgs/Momentum holds the planar z
components only, and a new message version would need the interfaces rebuilt wherever a
bag is read by ROS tools; a labelled standard message needs nothing."""
MOMENTUM3_SIZE = 13


def float64_array(values: np.ndarray, label: str = "") -> bytes:
    """std_msgs/Float64MultiArray, one dimension (the ros2_control forward-command layout)."""
    values = np.asarray(values, float)
    dim = _T["std_msgs/msg/MultiArrayDimension"](label=label, size=len(values), stride=len(values))
    msg = _T["std_msgs/msg/Float64MultiArray"](
        layout=_T["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0), data=values)
    return TYPESTORE.serialize_cdr(msg, "std_msgs/msg/Float64MultiArray")


def momentum(t_ns: int, values: Sequence[float]) -> bytes:
    """spacebot_msgs/Momentum, frame 'world': P (x, y), L about the CoM and the origin, CoM, t."""
    msg = _T["spacebot_msgs/msg/Momentum"](
        header=header(t_ns, "world"),
        **{k: float(x) for k, x in zip(MOMENTUM_FIELDS, values, strict=True)})
    return TYPESTORE.serialize_cdr(msg, "spacebot_msgs/msg/Momentum")


def string(text: str) -> bytes:
    return TYPESTORE.serialize_cdr(_T["std_msgs/msg/String"](data=text), "std_msgs/msg/String")


class TemplateEncoder:
    """Fast CDR for a message whose layout never changes (fixed names, frame ids, lengths).

    The bytes of such a message differ only in the stamp and the float64 fields, at fixed
    offsets. We serialize once with distinct sentinel values (rosbags does the real work), find
    where each sentinel landed, and thereafter patch those offsets in a copy of the template:
    ~1 us instead of ~9 us per message, which is what keeps the simulator far above real time.
    ``test_encode`` checks it against rosbags byte for byte.
    """

    _SEC = 0x5E6F7081
    _NSEC = 0x1A2B3C4D

    def __init__(self, build: Callable[[int, int, np.ndarray], bytes], n_values: int,
                 stamped: bool = True) -> None:
        """``build(sec, nanosec, values)`` returns rosbags-serialized CDR of the message."""
        rng = np.random.default_rng(12345)
        sentinels = rng.uniform(1.0, 2.0, n_values) * 10.0 ** rng.integers(-200, 200, n_values)
        template = build(self._SEC, self._NSEC, sentinels)
        self.template = bytes(template)
        self.offsets = [self._find(struct.pack("<d", s)) for s in sentinels]
        self.stamped = stamped
        if stamped:
            self.sec_at = self._find(struct.pack("<I", self._SEC))
            self.nsec_at = self._find(struct.pack("<I", self._NSEC))
        self.fmt = "<" + "d" * n_values
        self.n = n_values
        # Consecutive values that sit back to back in the message are patched in one slice.
        self.runs: list[tuple[int, int, int]] = []  # (byte offset, first value, count)
        for i, at in enumerate(self.offsets):
            last = self.runs[-1] if self.runs else None
            if last is not None and last[0] + 8 * last[2] == at and last[1] + last[2] == i:
                self.runs[-1] = (last[0], last[1], last[2] + 1)
            else:
                self.runs.append((at, i, 1))

    def _find(self, needle: bytes) -> int:
        at = self.template.find(needle)
        if at < 0 or self.template.find(needle, at + 1) >= 0:
            raise ValueError("sentinel not unique in template; cannot build a fast encoder")
        return at

    def __call__(self, t_ns: int, values: np.ndarray) -> bytes:
        buf = bytearray(self.template)
        if self.stamped:
            struct.pack_into("<I", buf, self.sec_at, t_ns // 1_000_000_000)
            struct.pack_into("<I", buf, self.nsec_at, t_ns % 1_000_000_000)
        raw = np.asarray(values, "<f8").tobytes()
        if len(raw) != 8 * self.n:
            raise ValueError(f"expected {self.n} values, got {len(raw) // 8}")
        for at, first, count in self.runs:
            buf[at:at + 8 * count] = raw[8 * first:8 * (first + count)]
        return bytes(buf)


def _at(sec: int, nsec: int) -> int:
    return sec * 1_000_000_000 + nsec


class StepEncoders:
    """Fast encoders for the per-step topics of one run (joint names fixed). ``spatial``: a
    URDF robot's base (7-entry pose, 6-entry twist) and 3-D momentum (module functions
    ``base_pose7``, ``base_twist6``, ``MOMENTUM3_LABEL``)."""

    def __init__(self, names: Sequence[str], spatial: bool = False) -> None:
        n = len(names)
        self.n = n
        self.spatial = spatial
        if spatial:
            self._twist6 = TemplateEncoder(lambda s, ns, v: base_twist6(_at(s, ns), v), 6)
            self._pose7 = TemplateEncoder(lambda s, ns, v: base_pose7(_at(s, ns), v), 7)
            self._momentum3 = TemplateEncoder(
                lambda s, ns, v: float64_array(v, MOMENTUM3_LABEL), MOMENTUM3_SIZE,
                stamped=False)
        self._js = TemplateEncoder(
            lambda s, ns, v: joint_state(_at(s, ns), names, v[:n], v[n:2 * n], v[2 * n:]), 3 * n)
        self._ref = TemplateEncoder(
            lambda s, ns, v: reference(_at(s, ns), names, v[:n], v[n:2 * n], v[2 * n:]), 3 * n)
        self._twist = TemplateEncoder(lambda s, ns, v: base_twist(_at(s, ns), v), 3)
        self._pose = TemplateEncoder(lambda s, ns, v: _pose_from_quat(_at(s, ns), v), 4)
        self._torque = TemplateEncoder(lambda s, ns, v: float64_array(v), n, stamped=False)
        self._momentum = TemplateEncoder(lambda s, ns, v: momentum(_at(s, ns), v),
                                         len(MOMENTUM_FIELDS))

    def momentum3(self, t_ns: int, mom) -> bytes:
        """From a SpatialMomentum (3-vectors P, L_cm, L_origin, CoM) at sim time t_ns."""
        return self._momentum3(0, np.concatenate((mom.linear, mom.angular_com,
                                                  mom.angular_origin, mom.com, [t_ns * 1e-9])))

    def base_twist6(self, t_ns: int, twist: np.ndarray) -> bytes:
        return self._twist6(t_ns, twist)

    def base_pose7(self, t_ns: int, pose: np.ndarray) -> bytes:
        return self._pose7(t_ns, pose)

    def momentum(self, t_ns: int, mom) -> bytes:
        """From a core Momentum (P, L_cm, L_origin, CoM) at sim time t_ns."""
        return self._momentum(t_ns, (mom.linear[0], mom.linear[1], mom.angular_cm,
                                     mom.angular_origin, mom.com[0], mom.com[1], t_ns * 1e-9))

    def torque(self, tau: np.ndarray) -> bytes:
        return self._torque(0, tau)

    def joint_state(self, t_ns: int, pos: np.ndarray, vel: np.ndarray, eff: np.ndarray) -> bytes:
        return self._js(t_ns, np.concatenate((pos, vel, eff)))

    def reference(self, t_ns: int, q_d: np.ndarray, qd_d: np.ndarray, qdd_d: np.ndarray) -> bytes:
        return self._ref(t_ns, np.concatenate((q_d, qd_d, qdd_d)))

    def base_twist(self, t_ns: int, twist: np.ndarray) -> bytes:
        return self._twist(t_ns, twist)

    def base_pose(self, t_ns: int, pose: np.ndarray) -> bytes:
        half = 0.5 * float(pose[2])
        return self._pose(t_ns, (pose[0], pose[1], math.sin(half), math.cos(half)))


def _pose_from_quat(t_ns: int, v: np.ndarray) -> bytes:
    """PoseStamped with position (v0, v1) and quaternion (0, 0, v2, v3): the template's layout."""
    msg = _T["geometry_msgs/msg/PoseStamped"](
        header=header(t_ns, "world"),
        pose=_T["geometry_msgs/msg/Pose"](
            position=_T["geometry_msgs/msg/Point"](x=float(v[0]), y=float(v[1]), z=0.0),
            orientation=_T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=float(v[2]),
                                                           w=float(v[3]))))
    return TYPESTORE.serialize_cdr(msg, "geometry_msgs/msg/PoseStamped")


def marker_array(t_ns: int, markers: Sequence[dict], frame_id: str = "world") -> bytes:
    """visualization_msgs/MarkerArray from marker dicts (spacebot_ros.viz.markers), all stamped
    ``t_ns`` in ``frame_id``; ADD, no lifetime, not frame-locked, no points; a mesh marker's
    file under the dict's optional ``mesh`` (mesh_resource)."""
    t = _T
    zero = t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0)
    head = header(t_ns, frame_id)
    out = []
    for m in markers:
        x, y, z = m["position"]
        qx, qy, qz, qw = m["orientation"]
        sx, sy, sz = m["scale"]
        r, g, b, a = m["color"]
        out.append(t["visualization_msgs/msg/Marker"](
            header=head, ns=m["ns"], id=int(m["id"]), type=int(m["type"]),
            action=int(m["action"]),
            pose=t["geometry_msgs/msg/Pose"](
                position=t["geometry_msgs/msg/Point"](x=x, y=y, z=z),
                orientation=t["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw)),
            scale=t["geometry_msgs/msg/Vector3"](x=sx, y=sy, z=sz),
            color=t["std_msgs/msg/ColorRGBA"](r=r, g=g, b=b, a=a),
            lifetime=zero, frame_locked=False, points=[], colors=[], texture_resource="",
            texture=t["sensor_msgs/msg/CompressedImage"](
                header=header(0), format="", data=np.zeros(0, np.uint8)),
            uv_coordinates=[], text=m["text"], mesh_resource=m.get("mesh", ""),
            mesh_file=t["visualization_msgs/msg/MeshFile"](filename="",
                                                           data=np.zeros(0, np.uint8)),
            mesh_use_embedded_materials=False))
    msg = t["visualization_msgs/msg/MarkerArray"](markers=out)
    return TYPESTORE.serialize_cdr(msg, "visualization_msgs/msg/MarkerArray")


class MarkerArrayEncoder:
    """Fast CDR for the robot's MarkerArray: the layout (namespaces, ids, types, colours, text
    lengths) is fixed within a run, only the stamps, the float64 pose/scale slots and the
    text's bytes change. Like TemplateEncoder, but the stamp recurs once per marker header.
    A new layout (e.g. the payload's colour once it is held) builds one more template.
    ``test_viz`` checks the bytes against ``marker_array`` (rosbags)."""

    _SEC = 0x5E6F7081
    _NSEC = 0x1A2B3C4D

    def __init__(self, frame_id: str = "world") -> None:
        self.frame_id = frame_id
        self._templates: dict[tuple, tuple[bytes, np.ndarray, np.ndarray, list[int]]] = {}

    @staticmethod
    def _layout(markers: Sequence[dict]) -> tuple:
        return tuple((m["ns"], m["id"], m["type"], m["action"], tuple(m["color"]),
                      len(m["text"].encode()), m.get("mesh", "")) for m in markers)

    def _build(self, markers: Sequence[dict]) -> tuple[bytes, np.ndarray, np.ndarray, list[int]]:
        n = 10 * len(markers)
        rng = np.random.default_rng(54321)
        sent = rng.uniform(1.0, 2.0, n) * 10.0 ** rng.integers(-200, 200, n)
        fake = []
        for i, m in enumerate(markers):
            v = sent[10 * i:10 * i + 10]
            length = len(m["text"].encode())
            text = "".join(chr(0x41 + (7 * i + 3 * j) % 26) for j in range(length))
            fake.append({**m, "position": tuple(v[0:3]), "orientation": tuple(v[3:7]),
                         "scale": tuple(v[7:10]), "text": text})
        t_ns = self._SEC * 1_000_000_000 + self._NSEC
        template = bytes(marker_array(t_ns, fake, self.frame_id))
        offsets = [_unique(template, struct.pack("<d", s)) for s in sent]
        value_idx = (np.asarray(offsets, np.intp)[:, None] + np.arange(8)).ravel()
        stamps = _all(template, struct.pack("<II", self._SEC, self._NSEC), len(markers))
        stamp_idx = (np.asarray(stamps, np.intp)[:, None] + np.arange(8)).ravel()
        texts = [_unique(template, f["text"].encode()) if f["text"] else -1 for f in fake]
        return template, value_idx, stamp_idx, texts

    def __call__(self, t_ns: int, markers: Sequence[dict]) -> bytes:
        key = self._layout(markers)
        entry = self._templates.get(key)
        if entry is None:
            entry = self._templates[key] = self._build(markers)
        template, value_idx, stamp_idx, texts = entry
        buf = np.frombuffer(bytearray(template), np.uint8)
        values = np.fromiter((x for m in markers for x in (*m["position"], *m["orientation"],
                                                         *m["scale"])), "<f8", len(value_idx) // 8)
        buf[value_idx] = values.view(np.uint8)
        stamp_bytes = np.frombuffer(struct.pack("<II", t_ns // 1_000_000_000,
                                                t_ns % 1_000_000_000), np.uint8)
        buf[stamp_idx] = np.tile(stamp_bytes, len(stamp_idx) // 8)
        out = buf.tobytes()
        if any(at >= 0 for at in texts):
            raw = bytearray(out)
            for at, m in zip(texts, markers, strict=True):
                if at >= 0:
                    text = m["text"].encode()
                    raw[at:at + len(text)] = text
            out = bytes(raw)
        return out


def tf_message(t_ns: int, transforms: Sequence[Sequence[Any]]) -> bytes:
    """tf2_msgs/TFMessage (``/tf``) from (parent, child, (x, y, z), (qx, qy, qz, qw)) tuples
    (viz.urdf_tf.Transform), each stamped ``t_ns``: the viewer node publishes these bytes and
    the simulator writes them, so the two bags hold the same messages (rosbags' built-in
    tf2_msgs definition, the one the venv's tf2_msgs is built from: msg_defs_tf2/)."""
    t = _T
    head = header(t_ns)
    out = []
    for parent, child, (x, y, z), (qx, qy, qz, qw) in transforms:
        out.append(t["geometry_msgs/msg/TransformStamped"](
            header=t["std_msgs/msg/Header"](stamp=head.stamp, frame_id=parent),
            child_frame_id=child,
            transform=t["geometry_msgs/msg/Transform"](
                translation=t["geometry_msgs/msg/Vector3"](x=x, y=y, z=z),
                rotation=t["geometry_msgs/msg/Quaternion"](x=qx, y=qy, z=qz, w=qw))))
    msg = t["tf2_msgs/msg/TFMessage"](transforms=out)
    return bytes(TYPESTORE.serialize_cdr(msg, "tf2_msgs/msg/TFMessage"))


def _unique(buf: bytes, needle: bytes) -> int:
    at = buf.find(needle)
    if at < 0 or buf.find(needle, at + 1) >= 0:
        raise ValueError("sentinel not unique in template; cannot build a fast encoder")
    return at


def _all(buf: bytes, needle: bytes, count: int) -> list[int]:
    found, at = [], buf.find(needle)
    while at >= 0:
        found.append(at)
        at = buf.find(needle, at + 1)
    if len(found) != count:
        raise ValueError(f"stamp found {len(found)} times in the template, expected {count}")
    return found


# ---------------------------------------------------------------- recorder-only messages
# The graph's own per-step messages (nodes/batch.py puts their bytes into RecordBatches).
# rosbags writes them: exact lengths and zeroed padding (rclpy's serialize_message returns
# Fast DDS's size estimate, with bytes past the message's end, which rosbags refuses).
TERM_FIELDS = ("e", "r", "tau_pd", "tau_a", "tau_r", "beta_norm")


def _f64(values: Any) -> np.ndarray:
    return np.ascontiguousarray(np.ravel(values), dtype=np.float64)


def controller_terms(t_ns: int, terms: Mapping[str, Any], tau: np.ndarray,
                     saturated: np.ndarray, saturation_count: int) -> bytes:
    """spacebot_msgs/ControllerTerms from ControlOutput.terms (absent terms: empty arrays)."""
    msg = _T["spacebot_msgs/msg/ControllerTerms"](
        header=header(t_ns), **{k: _f64(terms.get(k, ())) for k in TERM_FIELDS},
        tau_cmd=_f64(tau), saturated=np.asarray(np.ravel(saturated), dtype=bool),
        saturation_count=int(saturation_count))
    return bytes(TYPESTORE.serialize_cdr(msg, "spacebot_msgs/msg/ControllerTerms"))


def identifier_state(t_ns: int, d: Mapping[str, Any]) -> bytes:
    """spacebot_msgs/IdentifierState from a planner's ``diagnostics()`` mapping."""
    theta = np.atleast_2d(np.asarray(d.get("theta_hat", []), dtype=float))
    _, _, _, rows, cols, _, _ = identifier_layout(d)
    msg = _T["spacebot_msgs/msg/IdentifierState"](
        header=header(t_ns), kind=str(d.get("kind", "")), reading=str(d.get("reading", "")),
        theta_hat=_f64(theta), rows=rows, cols=cols, eps1=_f64(d.get("eps1", [])),
        eps2=_f64(d.get("eps2", [])), trace_pn=float(d.get("trace_pn", 0.0)),
        n_samples=int(d.get("n_samples", 0)))
    return bytes(TYPESTORE.serialize_cdr(msg, "spacebot_msgs/msg/IdentifierState"))


def identifier_layout(d: Mapping[str, Any]) -> tuple[Any, ...]:
    """What fixes an IdentifierState's bytes but its values: kind, reading, the sizes of
    theta_hat (and its rows, cols: a mapping's own, else theta_hat's 2-D shape), eps1, eps2."""
    theta = np.atleast_2d(np.asarray(d.get("theta_hat", []), dtype=float))
    rows, cols = (int(theta.shape[0]), int(theta.shape[1])) if theta.size else (0, 0)
    return (str(d.get("kind", "")), str(d.get("reading", "")), int(theta.size),
            int(d.get("rows", rows)), int(d.get("cols", cols)),
            int(np.size(d.get("eps1", []))), int(np.size(d.get("eps2", []))))


class IdentifierStateEncoder:
    """Fast CDR of spacebot_msgs/IdentifierState for one layout (``identifier_layout``), ~2 us
    a message against ~25 us for ``identifier_state`` through rosbags: as TemplateEncoder
    does for the standard topics, serialize once with sentinels and patch the float64 fields,
    the stamp and n_samples (a uint64) at their offsets (``test_arns`` checks it byte for
    byte against rosbags)."""

    _N_SENTINEL = 0x0123456789ABCDEF

    def __init__(
        self, kind: str, reading: str, n_theta: int, rows: int, cols: int, n_eps1: int, n_eps2: int
    ) -> None:
        self.sizes = (n_theta, n_eps1, n_eps2)

        def build(sec: int, nsec: int, v: np.ndarray) -> bytes:
            a, b = n_theta, n_theta + n_eps1
            return identifier_state(_at(sec, nsec), {
                "kind": kind, "reading": reading, "theta_hat": v[:a], "rows": rows,
                "cols": cols, "eps1": v[a:b], "eps2": v[b:-1], "trace_pn": float(v[-1]),
                "n_samples": self._N_SENTINEL})

        self.template = TemplateEncoder(build, n_theta + n_eps1 + n_eps2 + 1)
        self.n_at = self.template.template.find(struct.pack("<Q", self._N_SENTINEL))
        if self.n_at < 0:
            raise ValueError("n_samples sentinel not found in the IdentifierState template")

    def __call__(self, t_ns: int, diag: Mapping[str, Any]) -> bytes:
        values = np.concatenate((np.ravel(diag["theta_hat"]), np.ravel(diag["eps1"]),
                                 np.ravel(diag["eps2"]), [float(diag["trace_pn"])]))
        buf = bytearray(self.template(t_ns, values))
        struct.pack_into("<Q", buf, self.n_at, int(diag["n_samples"]))
        return bytes(buf)


class IdentifierStates:
    """IdentifierState bytes of any layout, through one IdentifierStateEncoder per layout met
    (a planner's layout is fixed within a run: built once, ~2 us a message after)."""

    def __init__(self) -> None:
        self.encoders: dict[tuple[Any, ...], IdentifierStateEncoder] = {}

    def __call__(self, t_ns: int, diag: Mapping[str, Any]) -> bytes:
        key = identifier_layout(diag)
        enc = self.encoders.get(key)
        if enc is None:
            enc = self.encoders[key] = IdentifierStateEncoder(*key)
        return enc(t_ns, diag)


def pso_state(t_ns: int, d: Mapping[str, Any]) -> bytes:
    """spacebot_msgs/PsoState from a controller's ``diagnostics()`` mapping."""
    msg = _T["spacebot_msgs/msg/PsoState"](
        header=header(t_ns), best_fitness=_f64(d.get("best_fitness", [])),
        fitness_in_use=_f64(d.get("fitness_in_use", [])),
        adopted_count=np.asarray(np.ravel(d.get("adopted_count", [])), dtype=np.uint64),
        iteration=int(d.get("iteration", 0)))
    return bytes(TYPESTORE.serialize_cdr(msg, "spacebot_msgs/msg/PsoState"))


def payload_estimate(t_ns: int, est: Mapping[str, Any] | None) -> bytes:
    """spacebot_msgs/PayloadEstimate from a planner's ``payload_estimate()`` (None: invalid,
    zeros). A URDF robot's planner adds ``pi10``, the message's ``parameters``, and the caller
    ``com`` / ``inertia_cm`` (``SpatialArnsPlanner.payload_body``: this layer knows no
    dynamics); absent keys are empty arrays."""
    cls = _T["spacebot_msgs/msg/PayloadEstimate"]
    empty = np.zeros(0)
    if est is None:
        msg = cls(header=header(t_ns), mass=0.0, first_moment=np.zeros(2), inertia=0.0,
                  valid=False, trace_pn=0.0, parameters=empty, com=empty, inertia_cm=empty)
    else:
        params, com, i_cm = (empty if est.get(k) is None else _f64(est[k])
                             for k in ("pi10", "com", "inertia_cm"))
        msg = cls(header=header(t_ns), mass=float(est["mass"]),
                  first_moment=_f64(est["first_moment"]), inertia=float(est["inertia"]),
                  valid=bool(est["valid"]), trace_pn=float(est["trace_pn"]),
                  parameters=params, com=com, inertia_cm=i_cm)
    return bytes(TYPESTORE.serialize_cdr(msg, "spacebot_msgs/msg/PayloadEstimate"))
