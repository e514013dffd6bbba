"""Synthesize spacebot bags with known signals, for the analysis tests (no simulator needed).

The bags are written exactly like the simulator's (RunBag, CDR from spacebot_ros.bag.encode),
with our own message types registered from msg_defs so Momentum and IdentifierState topics can
be added, and with options a node-graph recorder would produce: log times that lag the header
stamps, a reference that arrives before or after its joint state, joint names in another order.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.typesys import Stores, get_typestore

from spacebot_ros.bag import encode
from spacebot_ros.bag.topics import TOPICS, TopicSpec
from spacebot_ros.bag.writer import RunBag
from spacebot_ros.msg_schemas import register_types
from spacebot_ros.runinfo import run_summary_json

NAMES = ["j1", "j2", "j3", "j4"]
MOMENTUM = TopicSpec("/spacebot/momentum", "spacebot_msgs/msg/Momentum")
IDENTIFIER = TopicSpec("/spacebot/identifier_state", "spacebot_msgs/msg/IdentifierState")


def typestore():
    """ROS 2 Jazzy types plus spacebot_msgs, from the .msg text (as the simulator does)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    register_types(store)
    return store


ROBOT = {  # Table 1, as params/schema.py's defaults
    "robot.base.mass": 500.0,
    "robot.base.inertia": 500.0,
    "robot.base.joint1_offset": 0.4,
    "robot.links.mass": [10.0] * 4,
    "robot.links.inertia": [0.5] * 4,
    "robot.links.a": [0.25] * 4,
    "robot.links.b": [0.25] * 4,
}


def with_run(info: dict[str, Any], section: str = "/**", **values: Any) -> dict[str, Any]:
    """``info`` with parameter keys set in one section (dots as in the schema: ``run__dt``)."""
    sec = info["parameters"].setdefault(section, {})
    sec.update({k.replace("__", "."): v for k, v in values.items()})
    return info


def run_info(
    name: str = "synthetic",
    scheme: str = "pso_elm",
    identifier: str | None = None,
    kind: str = "sim",
    **extra: Any,
) -> dict[str, Any]:
    """Run metadata shaped like spacebot_ros.runinfo.run_info's."""
    # as params/planner_schema.py: identifier.kind is always there, used only by arns/theta
    planner: dict[str, Any] = (
        {"kind": "arns", "reading": "theta", "identifier.kind": identifier}
        if identifier
        else {"kind": "hold", "reading": "nominal", "identifier.kind": "sw_rls"}
    )
    info = {
        "kind": kind,
        "name": name,
        "mode": "lockstep",
        "git_revision": "abc1234",
        "created_utc": "2026-01-01T00:00:00+00:00",
        "spacebot_ros": "0.1.0",
        "seeds": {"disturbance": 7, "noise": 8},
        "parameter_files": {"config/synthetic.yaml": f"# {name}\n/**: {{}}\n"},
        "parameters": {
            "/**": {"run.name": name, "run.dt": 0.001, **ROBOT},
            "planner": planner,
            "controller": {"scheme": scheme, "seed": 3},
        },
    }
    info.update(extra)
    return info


@dataclass
class Signals:
    """Per-step signals of a synthetic run (radians, rad/s, as the bag carries them)."""

    t_ns: np.ndarray  # header stamps
    theta: np.ndarray  # k x n
    q_d: np.ndarray  # k x n
    qd_d: np.ndarray | None = None
    omega0: np.ndarray | None = None  # k
    alpha: np.ndarray | None = None  # k
    tau: np.ndarray | None = None  # k x n
    momentum: np.ndarray | None = None  # k x 4: p_x, p_y, l_com, l_origin
    theta_hat: np.ndarray | None = None  # k x m
    names: list[str] = field(default_factory=lambda: list(NAMES))


def write_bag(
    path: Path,
    sig: Signals,
    info: dict[str, Any] | None = None,
    js_delay_ns: int = 0,
    ref_delay_ns: int = 0,
    reversed_ref_names: bool = False,
    full_info: bool = True,
    custom: dict[str, str] | None = None,
) -> Path:
    """Write ``sig`` as a spacebot run directory at ``path`` and return it.

    ``*_delay_ns`` shift the bag (log) time of joint_states / reference behind their header
    stamps, as a recorder receiving over DDS would see them.
    """
    store = typestore()
    ty = store.types
    k_steps, n = sig.theta.shape
    bag = RunBag(path, store)
    specs = [TOPICS["joint_states"], TOPICS["reference"]]
    for key, arr in (("base_twist", sig.omega0), ("base_pose", sig.alpha), ("torque_cmd", sig.tau)):
        if arr is not None:
            specs.append(TOPICS[key])
    if info is not None:
        specs.append(TOPICS["run_info"])
    if sig.momentum is not None:
        specs.append(MOMENTUM)
    if sig.theta_hat is not None:
        specs.append(IDENTIFIER)
    for spec in specs:
        bag.add_topic(spec)
    if info is not None:
        text = json.dumps(info, sort_keys=True)
        bag.set_run_info(run_summary_json(text))
        if full_info:
            bag.write(TOPICS["run_info"].name, 0, encode.string(text))
    for key, text in (custom or {}).items():  # metadata.yaml custom_data, as a recorder sets
        bag.set_custom(key, text)
    ref_names = list(reversed(sig.names)) if reversed_ref_names else sig.names
    zeros = np.zeros(n)
    for k in range(k_steps):
        t = int(sig.t_ns[k])
        bag.write(
            TOPICS["joint_states"].name,
            t + js_delay_ns,
            encode.joint_state(
                t, sig.names, sig.theta[k], zeros, sig.tau[k] if sig.tau is not None else zeros
            ),
        )
        qd = sig.qd_d[k] if sig.qd_d is not None else zeros
        q_d = sig.q_d[k]
        if reversed_ref_names:
            q_d, qd = q_d[::-1].copy(), qd[::-1].copy()
        bag.write(
            TOPICS["reference"].name,
            t + ref_delay_ns,
            encode.reference(t, ref_names, q_d, qd, zeros),
        )
        if sig.omega0 is not None:
            bag.write(
                TOPICS["base_twist"].name,
                t,
                encode.base_twist(t, np.array([0.0, 0.0, sig.omega0[k]])),
            )
        if sig.alpha is not None:
            bag.write(
                TOPICS["base_pose"].name, t, encode.base_pose(t, np.array([0.0, 0.0, sig.alpha[k]]))
            )
        if sig.tau is not None:
            bag.write(TOPICS["torque_cmd"].name, t, encode.float64_array(sig.tau[k]))
        if sig.momentum is not None:
            p = sig.momentum[k]
            msg = ty["spacebot_msgs/msg/Momentum"](
                header=encode.header(t),
                p_x=float(p[0]),
                p_y=float(p[1]),
                l_com=float(p[2]),
                l_origin=float(p[3]),
                com_x=0.0,
                com_y=0.0,
                t=t / 1e9,
            )
            bag.write(MOMENTUM.name, t, store.serialize_cdr(msg, MOMENTUM.msgtype))
        if sig.theta_hat is not None:
            th = np.asarray(sig.theta_hat[k], float)
            msg = ty["spacebot_msgs/msg/IdentifierState"](
                header=encode.header(t),
                kind="sw_rls",
                reading="theta",
                theta_hat=th,
                rows=1,
                cols=len(th),
                eps1=np.zeros(1),
                eps2=np.zeros(0),
                trace_pn=1.0,
                n_samples=k + 1,
            )
            bag.write(IDENTIFIER.name, t, store.serialize_cdr(msg, IDENTIFIER.msgtype))
    bag.close()
    return path


def write_foreign_bag(path: Path) -> Path:
    """A valid rosbag2 bag that is not a spacebot run (one /chatter String topic)."""
    bag = RunBag(path, typestore())
    spec = TopicSpec("/chatter", "std_msgs/msg/String")
    bag.add_topic(spec)
    for k in range(10):
        bag.write(spec.name, k * 1000, encode.string(f"hello {k}"))
    bag.close()
    return path


def dirichlet_sums(a: float, d: float, k0: int, n: int) -> tuple[float, float]:
    """Closed forms of sum sin(a + k d) and sum sin^2(a + k d) over k = k0 .. k0 + n - 1."""
    s1 = math.sin(n * d / 2) / math.sin(d / 2) * math.sin(a + (k0 + (n - 1) / 2) * d)
    s2 = n / 2 - 0.5 * math.sin(n * d) / math.sin(d) * math.cos(2 * a + (2 * k0 + n - 1) * d)
    return s1, s2


def sine_stats(c: float, amp: float, a: float, d: float, k0: int, n: int) -> tuple[float, float]:
    """Mean and RMS of x_k = c + amp sin(a + k d) over n samples from k0, in closed form."""
    s1, s2 = dirichlet_sums(a, d, k0, n)
    mean = c + amp * s1 / n
    ms = c * c + 2 * c * amp * s1 / n + amp * amp * s2 / n
    return mean, math.sqrt(ms)
