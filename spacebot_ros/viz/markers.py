"""The robot as visualization_msgs/MarkerArray content, for one state (no ROS, no rosbags here).

``robot_markers`` returns plain dicts with the fields of visualization_msgs/msg/Marker (what
``spacebot_ros.bag.encode.marker_array`` serializes), in the inertial frame ``world``:

* ``base``: a CUBE at the base CoM, turned by alpha (geometry.Geometry.base_half);
* ``links``: one CYLINDER per link, from joint i to joint i+1 (the tip for link n);
* ``joints``: one SPHERE per joint, where forward kinematics puts it;
* ``payload``: a CUBE at the payload CoM: orange when held, translucent grey while free (a live
  viewer draws a free payload at the grasp point: its true path is known only after the capture);
* ``com``: a small SPHERE at the system CoM (with the payload once it is held), Eq. 10's r_g;
* ``text``: TEXT_VIEW_FACING with t and omega0, fixed width (one byte layout per run).

Marker ids are stable from message to message, so Foxglove and RViz replace each marker in place.
The rate is decided by the caller (``marker_due``): the viewer node and the simulator both draw
the states whose step index is a multiple of ``decimation``, so a lockstep graph's bag and the
simulator's hold the same marker messages.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from spacebot_ros.viz.geometry import Geometry, Pose, forward_kinematics, system_com

FRAME = "world"
# visualization_msgs/msg/Marker type constants
CUBE, SPHERE, CYLINDER, TEXT_VIEW_FACING = 1, 2, 3, 9
ADD = 0
COLORS = {
    "base": (0.55, 0.62, 0.75, 1.0),
    "links": (0.85, 0.85, 0.88, 1.0),
    "joints": (0.20, 0.35, 0.85, 1.0),
    "payload_held": (0.95, 0.55, 0.10, 1.0),
    "payload_free": (0.70, 0.70, 0.70, 0.45),
    "com": (0.90, 0.15, 0.15, 1.0),
    "text": (1.0, 1.0, 1.0, 1.0),
}
NAMESPACES = ("base", "links", "joints", "payload", "com", "text")


def decimation(rate_hz: float, dt: float) -> int:
    """Steps between two marker messages at ``rate_hz`` (at least every step)."""
    return max(1, int(round(1.0 / (rate_hz * dt))))


def marker_due(step: int, every: int) -> bool:
    return step % every == 0


def marker_count(geom: Geometry) -> int:
    """How many markers one MarkerArray holds: base, n links, n joints, payload, CoM, text."""
    return 2 * geom.n + 3 + (1 if geom.payload is not None else 0)


def text_line(t: float, omega0: float) -> str:
    """The text marker: t (s) and omega0 (deg/s), fixed width for any value a run reaches."""
    return f"t = {t:9.3f} s   omega0 = {math.degrees(omega0):+11.5f} deg/s"


def _quat_z(angle: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(0.5 * angle), math.cos(0.5 * angle))


def _quat_cylinder(angle: float) -> tuple[float, float, float, float]:
    """Rz(angle) * Ry(pi/2): a cylinder's z-axis along (cos angle, sin angle, 0)."""
    sz, cz = math.sin(0.5 * angle), math.cos(0.5 * angle)
    h = math.sqrt(0.5)
    return (-sz * h, cz * h, sz * h, cz * h)


def _marker(ns: str, mid: int, kind: int, x: float, y: float, quat, scale, color,
            text: str = "") -> dict:
    return {"ns": ns, "id": mid, "type": kind, "action": ADD, "position": (x, y, 0.0),
            "orientation": quat, "scale": scale, "color": color, "text": text}


def robot_markers(geom: Geometry, q: np.ndarray, t: float, omega0: float,
                  free_pose: tuple[np.ndarray, float] | None = None,
                  pose: Pose | None = None) -> list[dict[str, Any]]:
    """The markers of state q = [x0, y0, alpha, theta_1..n] at time t (see the module doc).

    ``free_pose``: (position, angle) of a free payload when known (the animation knows it from
    the capture onwards, geometry.free_payload); else a free payload is drawn at the grasp point.
    """
    pose = pose or forward_kinematics(geom, q)
    # plain floats from here on: a dozen markers of numpy scalars cost several times more
    w = geom.link_width
    half = geom.base_half
    bx, by = pose.base.tolist()
    out = [_marker("base", 0, CUBE, bx, by, _quat_z(float(pose.alpha)),
                   (2 * half, 2 * half, half), COLORS["base"])]
    joints = pose.joints.tolist()
    ends = [*joints[1:], pose.tip.tolist()]
    angles = pose.link_angles.tolist()
    for i, ((ax, ay), (ex, ey)) in enumerate(zip(joints, ends, strict=True)):
        out.append(_marker("links", i, CYLINDER, 0.5 * (ax + ex), 0.5 * (ay + ey),
                           _quat_cylinder(angles[i]), (w, w, math.hypot(ex - ax, ey - ay)),
                           COLORS["links"]))
    ball = (1.6 * w,) * 3
    for i, (jx, jy) in enumerate(joints):
        out.append(_marker("joints", i, SPHERE, jx, jy, (0.0, 0.0, 0.0, 1.0), ball,
                           COLORS["joints"]))
    held = geom.held(t)
    if geom.payload is not None:
        at, angle = pose.payload, float(pose.payload_angle)
        if not held and free_pose is not None:
            at, angle = free_pose
        side = 2.0 * geom.payload_half
        px, py = (float(v) for v in at[:2])
        out.append(_marker("payload", 0, CUBE, px, py, _quat_z(angle), (side, side, side),
                           COLORS["payload_held" if held else "payload_free"]))
    cx, cy = system_com(geom, pose, held).tolist()
    out.append(_marker("com", 0, SPHERE, cx, cy, (0.0, 0.0, 0.0, 1.0), (1.2 * w,) * 3,
                       COLORS["com"]))
    out.append(_marker("text", 0, TEXT_VIEW_FACING, bx, by + geom.reach, (0.0, 0.0, 0.0, 1.0),
                       (0.0, 0.0, 0.25 * half), COLORS["text"], text_line(t, omega0)))
    return out
