"""What every node of the graph shares: parameters, QoS, message conversion, the run loop.

The nodes are thin shells (spec section 6): they declare their parameters from the one schema,
turn messages into the core's ``Measurement`` / ``Reference`` / ``ControlOutput`` and back, and
call the plant, planner or controller built by the core's factory. Nothing here computes
anything a run's result depends on; every conversion is lossless (float64 in, float64 out).

rclpy is imported lazily, inside functions, so that ``--help`` of every executable works
without a ROS environment.

Launcher protocol (``--control stdin``, used by bringup): a node writes single lines
``@spacebot <event> <json>`` on stdout (``ready``, ``progress``, ``finished``, ``done``,
``error``) and
reads commands on stdin (``go``, ``stop``, ``drain <steps>``). End of stdin means the launcher
is gone: the node stops as on ``stop``, so no node outlives its launcher.
"""

from __future__ import annotations

import argparse
import array
import faulthandler
import json
import math
import os
import queue
import resource
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from spacebot_ros.bag.topics import GRAPH_TOPICS, TopicSpec, publisher_depth
from spacebot_ros.params.graph_schema import GRAPH_PARAMS
from spacebot_ros.params.loader import ConfigError, check_value
from spacebot_ros.params.schema import (
    BOOL,
    DOUBLE,
    DOUBLE_ARRAY,
    INTEGER,
    INTEGER_ARRAY,
    SCHEMA,
    SHARED,
    STRING,
    STRING_ARRAY,
    ParamSpec,
)

PROTOCOL = "@spacebot"
LOOP_NODES = ("plant", "planner", "controller")
NODES = (*LOOP_NODES, "recorder")
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
# Parameters rclpy declares itself; an override of them in a file is not "unknown".
_ROS_OWN_PARAMS = {"use_sim_time", "start_type_description_service"}

# Who publishes each topic and who takes it (spec section 6 table, plus the interface
# package's topics). A node is ready when each of its publishers has matched every subscriber
# node listed here and each of its subscriptions has matched a publisher.
WIRING: dict[str, tuple[str, tuple[str, ...]]] = {
    "joint_states": ("plant", ("planner", "controller", "recorder")),
    # The spec's table sends twist to the planner and pose to the recorder only; the core's
    # planners and controllers read both (Measurement), so both go to both (docs/graph.md).
    "base_twist": ("plant", ("planner", "controller", "recorder")),
    "base_pose": ("plant", ("planner", "controller", "recorder")),
    "momentum": ("plant", ("recorder",)),
    "clock": ("plant", ("recorder",)),  # sim-time subscribers are best-effort, not waited for
    "reference": ("planner", ("controller", "recorder")),
    "identifier_state": ("planner", ("recorder",)),
    "torque_cmd": ("controller", ("plant", "recorder")),
    "controller_terms": ("controller", ("recorder",)),
    "pso_state": ("controller", ("recorder",)),
    "run_info": ("recorder", ()),
}


def expected_subscribers(topic_key: str, with_recorder: bool) -> int:
    """How many of our nodes subscribe to ``topic_key`` (the recorder only if there is one)."""
    _, subs = WIRING[topic_key]
    return sum(1 for s in subs if with_recorder or s != "recorder")


# ------------------------------------------------------------------------------- parameters


def node_schema(section: str) -> dict[str, ParamSpec]:
    """Everything node ``section`` declares: shared keys, graph keys, its own section."""
    specs = dict(SCHEMA[SHARED])
    for key, spec in GRAPH_PARAMS.items():
        specs.setdefault(key, spec)
    specs.update(SCHEMA[section])
    return specs


def topic_name(params: Mapping[str, Any], key: str) -> str:
    """The actual name of topic ``key``: its ``topics.<key>`` parameter, else the default."""
    if key == "clock":
        return "/clock"  # fixed: rclpy's sim time listens on /clock
    return str(params.get(f"topics.{key}", GRAPH_TOPICS[key].name))


def _descriptor(name: str, spec: ParamSpec):
    from rcl_interfaces.msg import (
        FloatingPointRange,
        IntegerRange,
        ParameterDescriptor,
        ParameterType,
    )

    types = {
        DOUBLE: ParameterType.PARAMETER_DOUBLE,
        INTEGER: ParameterType.PARAMETER_INTEGER,
        BOOL: ParameterType.PARAMETER_BOOL,
        STRING: ParameterType.PARAMETER_STRING,
        DOUBLE_ARRAY: ParameterType.PARAMETER_DOUBLE_ARRAY,
        INTEGER_ARRAY: ParameterType.PARAMETER_INTEGER_ARRAY,
        STRING_ARRAY: ParameterType.PARAMETER_STRING_ARRAY,
    }
    desc = ParameterDescriptor(
        name=name,
        type=types[spec.type],
        description=spec.description,
        additional_constraints="allowed: " + spec.allowed(),
        read_only=True,
    )
    # ROS ranges are inclusive and apply to scalars; open bounds and arrays are checked by
    # check_value below and stated in additional_constraints.
    if spec.type == DOUBLE and (spec.low is not None or spec.high is not None):
        big = sys.float_info.max
        desc.floating_point_range = [
            FloatingPointRange(
                from_value=float(-big if spec.low is None else spec.low),
                to_value=float(big if spec.high is None else spec.high),
                step=0.0,
            )
        ]
    elif spec.type == INTEGER and (spec.low is not None or spec.high is not None):
        desc.integer_range = [
            IntegerRange(
                from_value=int(-(2**63) if spec.low is None else spec.low),
                to_value=int(2**63 - 1 if spec.high is None else spec.high),
                step=0,
            )
        ]
    return desc


def declare_params(node: Any, section: str) -> dict[str, Any]:
    """Declare the node's parameters with descriptors; return their values as a plain dict.

    Raises ConfigError listing every problem: an override of the wrong type or out of range,
    a key no schema has for this node, an array of the wrong length.
    """
    specs = node_schema(section)
    problems: list[str] = []
    values: dict[str, Any] = {}
    for key, spec in specs.items():
        try:
            param = node.declare_parameter(key, spec.default, _descriptor(key, spec))
            values[key] = _plain(param.value)
        except Exception as exc:  # rclpy raises several types; each is a bad override
            problems.append(f"{section}.{key}: {exc}; allowed: {spec.allowed()}")
            values[key] = spec.default
    for key, value in values.items():
        problem = check_value(specs[key], value)
        if problem:
            problems.append(
                f"{section}.{key} = {value!r}: {problem}; allowed: {specs[key].allowed()}"
            )
        length_of = specs[key].length_of
        if length_of and len(value) != len(values[length_of]):
            problems.append(
                f"{section}.{key} has {len(value)} elements; allowed: one per "
                f"joint, as many as {length_of} ({len(values[length_of])})"
            )
    overrides = getattr(node, "_parameter_overrides", {})
    for key in sorted(set(overrides) - set(specs) - _ROS_OWN_PARAMS):
        if not key.startswith("qos_overrides."):
            problems.append(f"{section}.{key}: unknown key for node {section!r}")
    if problems:
        raise ConfigError(problems)
    return values


def _plain(value: Any) -> Any:
    if isinstance(value, (array.array, tuple)):
        return list(value)
    return value


# ------------------------------------------------------------------------------------- QoS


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


def loop_qos():
    """Loop subscriptions: reliable, the latest sample only (zero-order hold, bags/topics.py)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=1,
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


# ------------------------------------------------------------------------- message <-> core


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
    base twist (v0x, v0y, omega0) and the base pose (x0, y0, alpha): the planner and the
    controller see what the simulator hands them (spec section 7)."""
    from spacebot_ros.dynamics.plant import Measurement

    n = len(js) // 3
    step = time_.step_of(t_ns)
    return Measurement(
        time_.t_of(step),
        step,
        js[:n].copy(),
        js[n : 2 * n].copy(),
        np.array(pose[:3]),
        np.array(twist[:3]),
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


def _torque_values(msg: Any, n: int) -> tuple[int, np.ndarray] | None:
    from spacebot_ros.nodes.codec import label_stamp

    t_ns = label_stamp(msg.layout.dim[0].label) if msg.layout.dim else None
    if t_ns is None or len(msg.data) != n:
        return None
    return t_ns, np.asarray(msg.data, float)


FALLBACKS = {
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

    def __init__(self, key: str, codec: Any, msg_type: Any, n_joints: int) -> None:
        self.key = key
        self.codec = codec
        self.msg_type = msg_type
        self.n = n_joints
        self.fallback = FALLBACKS[key]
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
    """Decoders of the plant's three state topics (join keys js, twist, pose)."""
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from sensor_msgs.msg import JointState

    return {
        "js": LoopInput("joint_states", codecs.joint_states, JointState, n),
        "twist": LoopInput("base_twist", codecs.base_twist, TwistStamped, n),
        "pose": LoopInput("base_pose", codecs.base_pose, PoseStamped, n),
    }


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

    def feed(self, key: str, decode: LoopInput) -> Callable[[bytes], None]:
        """A raw-subscription callback adding topic ``key``'s decoded messages."""

        def callback(raw: bytes) -> None:
            got = decode(raw)
            if got is not None:
                self.add(key, got[0], got[1])

        return callback

    def add(self, key: str, t_ns: int, msg: Any) -> None:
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


# --------------------------------------------------------------------------- diagnostics


def diagnostic_array(t_ns: int, name: str, level_ok: bool, message: str, values: Mapping[str, Any]):
    """A DiagnosticArray with one status; values formatted as strings (diagnostic_msgs)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    arr = DiagnosticArray()
    set_stamp(arr.header.stamp, t_ns)
    status = DiagnosticStatus(
        level=DiagnosticStatus.OK if level_ok else DiagnosticStatus.WARN,
        name=name,
        message=message,
        hardware_id="spacebot",
    )
    status.values = [KeyValue(key=k, value=_fmt(v)) for k, v in values.items()]
    arr.status = [status]
    return arr


def diagnostics_type() -> Any:
    from diagnostic_msgs.msg import DiagnosticArray

    return DiagnosticArray


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple, dict)):
        return json.dumps(v)
    return str(v)


def percentiles_ms(seconds: Sequence[float] | np.ndarray) -> dict[str, float]:
    """p50 / p99 / max in milliseconds (NaN when empty)."""
    a = np.asarray(seconds, dtype=float)
    a = a[np.isfinite(a)]
    if not len(a):
        return {"p50_ms": math.nan, "p99_ms": math.nan, "max_ms": math.nan, "count": 0}
    return {
        "p50_ms": float(np.percentile(a, 50) * 1e3),
        "p99_ms": float(np.percentile(a, 99) * 1e3),
        "max_ms": float(a.max() * 1e3),
        "count": int(len(a)),
    }


def cpu_seconds() -> float:
    """CPU time (user + system) of this process so far."""
    ru = resource.getrusage(resource.RUSAGE_SELF)
    return ru.ru_utime + ru.ru_stime


# ---------------------------------------------------------------------- real-time priority


def set_realtime_priority(priority: int) -> str | None:
    """SCHED_FIFO at ``priority`` for every thread of this process (DDS threads included);
    the threads it creates later inherit it. Returns None on success, else why not."""
    if priority <= 0:
        return "not requested"
    try:
        param = os.sched_param(priority)
        for tid in os.listdir("/proc/self/task"):
            os.sched_setscheduler(int(tid), os.SCHED_FIFO, param)
    except (OSError, AttributeError) as exc:
        return f"SCHED_FIFO {priority} refused ({exc})"
    return None


# ----------------------------------------------------------------------- launcher protocol


class Control:
    """The line protocol with bringup (module docstring); inert without ``--control stdin``."""

    def __init__(self, enabled: bool) -> None:
        self.enabled = enabled
        self.commands: queue.SimpleQueue[list[str]] = queue.SimpleQueue()
        self._lock = threading.Lock()

    def send(self, event: str, payload: Mapping[str, Any] | None = None) -> None:
        if not self.enabled:
            return
        line = f"{PROTOCOL} {event} {json.dumps(payload or {}, allow_nan=True)}\n"
        with self._lock:
            sys.stdout.write(line)
            sys.stdout.flush()

    def start(self, wake: Callable[[], None]) -> None:
        if not self.enabled:
            return

        def read() -> None:
            for line in sys.stdin:
                words = line.split()
                if words:
                    self.commands.put(words)
                    wake()
            self.commands.put(["eof"])
            wake()

        threading.Thread(target=read, name="spacebot-control", daemon=True).start()


# --------------------------------------------------------------------------- the run loop


@dataclass
class NodeContext:
    """What a node implementation gets: its rclpy node, parameters, and the run's plumbing."""

    name: str
    node: Any
    params: dict[str, Any]
    control: Control
    time: StepTime
    publishers: list[tuple[Any, int]] = field(default_factory=list)  # (pub, expected subs)
    subscriptions: list[Any] = field(default_factory=list)
    finished: threading.Event = field(default_factory=threading.Event)
    exit_code: int = EXIT_OK
    _wake: Callable[[], None] | None = None
    _done: Any = None  # rclpy Future completed by finish()
    _clock: Any = None
    _clock_ns: int = -1
    cpu_first: float | None = None  # CPU time when the first loop message was processed
    cpu_last: float = 0.0  # ... and after the latest one
    loop_events: int = 0
    _time_cls: Any = None

    @property
    def mode(self) -> str:
        return str(self.params["run.mode"])

    @property
    def with_recorder(self) -> bool:
        return bool(self.params["graph.recorder"])

    def publisher(self, key: str, msg_type: Any, expect: bool = True):
        """A publisher on topic ``key`` with the table's QoS, waited for at start-up."""
        spec = GRAPH_TOPICS[key]
        pub = self.node.create_publisher(
            msg_type, topic_name(self.params, key), publisher_qos(spec)
        )
        self.publishers.append(
            (pub, expected_subscribers(key, self.with_recorder) if expect else 0)
        )
        return pub

    def subscription(
        self,
        key: str,
        msg_type: Any,
        callback: Callable[[Any], None],
        qos: Any = None,
        raw: bool = False,
        expect: bool = True,
    ):
        sub = self.node.create_subscription(
            msg_type,
            topic_name(self.params, key),
            callback,
            qos if qos is not None else loop_qos(),
            raw=raw,
        )
        if expect:
            self.subscriptions.append(sub)
        return sub

    def steady_timer(self, period: float, callback: Callable[[], None]):
        """A wall-clock (steady) timer: realtime stepping and the launcher's command poll."""
        from rclpy.clock import Clock, ClockType

        steady = Clock(clock_type=ClockType.STEADY_TIME)
        return self.node.create_timer(period, callback, clock=steady)

    def count_cpu(self) -> None:
        """After each loop message: the CPU the loop itself costs, start-up excluded."""
        now = time.process_time()
        if self.cpu_first is None:
            self.cpu_first = now
        self.cpu_last = now
        self.loop_events += 1

    def loop_cpu(self) -> dict[str, Any]:
        cpu = self.cpu_last - self.cpu_first if self.cpu_first is not None else 0.0
        return {"cpu_loop_s": cpu, "loop_events": self.loop_events}

    def drive_clock(self) -> None:
        """Put the node's ROS clock on simulated time, set by sim_time() (graph.sim_time)."""
        from rclpy.time import Time

        self._time_cls = Time
        clock = self.node.get_clock()
        clock.set_ros_time_override(Time(nanoseconds=0))
        clock._set_ros_time_is_active(True)  # what rclpy's TimeSource does for use_sim_time
        self._clock = clock

    def sim_time(self, t_ns: int) -> None:
        """The simulated time of the state being processed (lockstep, graph.sim_time=stamps)."""
        if self._clock is not None and t_ns > self._clock_ns:
            self._clock_ns = t_ns
            self._clock.set_ros_time_override(self._time_cls(nanoseconds=t_ns))

    def matched(self) -> bool:
        return all(p.get_subscription_count() >= n for p, n in self.publishers) and all(
            s.get_publisher_count() >= 1 for s in self.subscriptions
        )

    def finish(self, exit_code: int = EXIT_OK) -> None:
        """End the node's run (the main loop then reports and exits)."""
        self.exit_code = max(self.exit_code, exit_code)
        self.finished.set()
        if self._done is not None and not self._done.done():
            self._done.set_result(True)  # spin_until_future_complete returns at once
        if self._wake is not None:
            self._wake()

    def unmatched(self) -> list[str]:
        """The endpoints still waiting for a peer (named in the ready-timeout message)."""
        out = [
            f"pub {p.topic_name} {p.get_subscription_count()}/{n}"
            for p, n in self.publishers
            if p.get_subscription_count() < n
        ]
        out += [f"sub {s.topic_name}" for s in self.subscriptions if s.get_publisher_count() < 1]
        return out

    def log(self, text: str) -> None:
        self.node.get_logger().info(text)

    def warn(self, text: str) -> None:
        self.node.get_logger().warning(text)


class GraphNode:
    """Base of the four node implementations: hooks the run loop calls, all optional."""

    def __init__(self, ctx: NodeContext) -> None:
        self.ctx = ctx

    def on_ready(self) -> None:
        """All endpoints matched."""

    def on_command(self, words: list[str]) -> None:
        """A launcher command other than stop/eof (``go``, ``drain N``)."""

    def on_stop(self) -> None:
        """stop / end of stdin / SIGINT / SIGTERM: the default ends the node."""
        self.ctx.finish()

    def report(self) -> dict[str, Any]:
        """Final figures, sent as ``@spacebot done`` and logged."""
        return {}

    def close(self) -> None:
        """Last words after spinning ended (the recorder closes its bag here)."""


def parse_node_args(
    prog: str, description: str, argv: Sequence[str] | None
) -> tuple[argparse.Namespace, list[str]]:
    """Our own options (before ``--ros-args``) and the ROS arguments, kept for rclpy."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--ros-args" in argv:
        at = argv.index("--ros-args")
        own, ros = argv[:at], argv[at:]
    else:
        own, ros = argv, []
    parser = argparse.ArgumentParser(
        prog=prog,
        description=description,
        epilog="ROS arguments follow --ros-args, e.g. --ros-args --params-file "
        "config/default.yaml -p run.mode:=realtime (docs/graph.md).",
    )
    parser.add_argument(
        "--control",
        choices=("none", "stdin"),
        default="none",
        help="stdin: take commands from the launcher on stdin and report on "
        "stdout (bringup uses it); none: run standalone",
    )
    return parser.parse_args(own), ros


def run_node(
    section: str,
    build: Callable[[NodeContext], GraphNode],
    description: str,
    argv: Sequence[str] | None = None,
) -> int:
    """Parse arguments, start rclpy, declare parameters, build the node, spin, report."""
    args, ros_args = parse_node_args(f"spacebot-{section}", description, argv)
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # kill -USR1: Python stacks
    import rclpy
    from rclpy.duration import Duration
    from rclpy.experimental import EventsExecutor
    from rclpy.parameter import Parameter
    from rclpy.task import Future

    control = Control(args.control == "stdin")
    context = rclpy.Context()
    rclpy.init(args=["spacebot", *ros_args], context=context)
    node = rclpy.create_node(section, context=context)
    try:
        params = declare_params(node, section)
    except ConfigError as exc:
        node.get_logger().error(str(exc))
        control.send("error", {"message": str(exc)})
        node.destroy_node()
        context.try_shutdown()
        return EXIT_BAD_INPUT
    ctx = NodeContext(section, node, params, control, StepTime(float(params["run.dt"])))
    if params["run.mode"] == "lockstep":
        if params["graph.sim_time"] == "clock":
            node.set_parameters([Parameter("use_sim_time", value=True)])
        else:
            ctx.drive_clock()
    if section in LOOP_NODES:
        why_not = set_realtime_priority(int(params["graph.rt_priority"]))
        if why_not and params["graph.rt_priority"] > 0:
            ctx.warn(f"running without real-time priority: {why_not}")
    impl = build(ctx)

    executor = EventsExecutor(context=context)
    executor.add_node(node)
    stop_future = Future()

    def wake() -> None:
        executor.wake()

    ctx._wake = wake
    ctx._done = stop_future
    stop_requested = threading.Event()

    def on_signal(signum: int, _frame: Any) -> None:
        stop_requested.set()
        control.commands.put(["stop"])
        wake()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    start = time.monotonic()
    ready = [False]
    timeout = float(params["graph.ready_timeout"])

    def poll() -> None:
        if not ready[0]:
            if ctx.matched():
                ready[0] = True
                control.send("ready", {"node": section})
                impl.on_ready()
            elif time.monotonic() - start > timeout:
                ctx.warn(
                    f"peers did not match within graph.ready_timeout = {timeout:g} s: "
                    + ", ".join(ctx.unmatched())
                )
                control.send("error", {"message": "peers did not match"})
                ctx.finish(EXIT_FAILED)
        while True:
            try:
                words = control.commands.get_nowait()
            except queue.Empty:
                break
            if words[0] in ("stop", "eof"):
                impl.on_stop()
            else:
                impl.on_command(words)

    poll_timer = ctx.steady_timer(0.02, poll)
    control.start(wake)
    try:
        while not ctx.finished.is_set() and context.ok():
            executor.spin_until_future_complete(stop_future, timeout_sec=0.25)
    finally:
        poll_timer.cancel()
        # Every sample delivered before the node leaves. Under bringup the recorder has
        # drained already; /clock is skipped: rclpy's own best-effort sim-time reader in the
        # same process never acknowledges.
        ack_timeout = Duration(seconds=0.5 if control.enabled else 2.0)
        for pub, _ in ctx.publishers:
            if pub.topic_name == "/clock":
                continue
            try:
                pub.wait_for_all_acked(ack_timeout)
            except Exception:  # a shut-down context: nothing left to flush
                pass
        impl.close()
        report = impl.report()
        report.update(
            node=section,
            exit_code=ctx.exit_code,
            cpu_s=cpu_seconds(),
            package_dir=str(Path(__file__).resolve().parents[1]),
            **ctx.loop_cpu(),
        )
        control.send("done", report)
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    return ctx.exit_code


def entry(main: Callable[[], int]) -> None:
    sys.exit(main())
