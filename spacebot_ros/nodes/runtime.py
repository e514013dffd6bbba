"""The run loop every node shares, and the launcher protocol with bringup.

rclpy is imported lazily, inside functions, so that ``--help`` of every executable works
without a ROS environment.

Launcher protocol (``--control stdin``, used by bringup): a node writes single lines
``@spacebot <event> <json>`` on stdout (``ready``, ``progress``, ``finished``, ``done``,
``error``) and reads commands on stdin (``go``, ``stop``, ``drain <steps>``). End of stdin
means the launcher is gone: the node stops as on ``stop``, so no node outlives its launcher.
"""

from __future__ import annotations

import argparse
import faulthandler
import json
import os
import queue
import signal
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from spacebot_ros.bag.topics import GRAPH_TOPICS
from spacebot_ros.nodes.convert import StepTime
from spacebot_ros.nodes.diagnostics import cpu_seconds, warm_up
from spacebot_ros.nodes.parameters import declare_params
from spacebot_ros.nodes.priority import drop_realtime_priority, set_realtime_priority, thread_ids
from spacebot_ros.nodes.qos import loop_qos, publisher_qos
from spacebot_ros.nodes.wiring import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_OK,
    LOOP_NODES,
    PROTOCOL,
    expected_subscribers,
    topic_name,
    wiring_problems,
)
from spacebot_ros.params.loader import ConfigError

TEARDOWN_S = 5.0  # after the final report (bound_teardown); bringup reaps after 10 s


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


@dataclass
class NodeContext:
    """What a node implementation gets: its rclpy node, parameters, and the run's plumbing."""

    name: str
    node: Any
    params: dict[str, Any]
    control: Control
    time: StepTime
    publishers: list[tuple[Any, int]] = field(default_factory=list)  # (pub, expected subs)
    batch_publishers: list[Any] = field(default_factory=list)  # RecordBatch (nodes/batch.py)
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
    trace: Any = None  # nodes.trace.StepTrace with graph.trace, reported at the end

    def make_trace(self, names: tuple[str, ...]) -> Any:
        """A StepTrace of ``names`` when graph.trace is on (else None); reported at the end."""
        if not self.params.get("graph.trace"):
            return None
        from spacebot_ros.nodes.trace import StepTrace

        steps = int(round(float(self.params["run.duration"]) / float(self.params["run.dt"])))
        self.trace = StepTrace(steps, names)
        return self.trace

    @property
    def mode(self) -> str:
        return str(self.params["run.mode"])

    @property
    def with_recorder(self) -> bool:
        return bool(self.params["graph.recorder"])

    @property
    def loop_state(self) -> bool:
        """The planner and controller take the state from loop_state (graph.loop_state)."""
        return bool(self.params.get("graph.loop_state", True))

    @property
    def batch_steps(self) -> int:
        """graph.batch_steps: steps per RecordBatch (0: one delivery per message and step)."""
        return int(self.params.get("graph.batch_steps", 0))

    @property
    def planner_every(self) -> int:
        """run.planner_every: the planner's states are every this-many-th (multi-rate)."""
        return int(self.params.get("run.planner_every", 1))

    @property
    def batched(self) -> bool:
        return self.batch_steps > 0

    @property
    def with_viewer(self) -> bool:
        return bool(self.params["graph.viewer"])

    def publisher(self, key: str, msg_type: Any, expect: bool = True):
        """A publisher on topic ``key`` with the table's QoS, waited for at start-up."""
        spec = GRAPH_TOPICS[key]
        pub = self.node.create_publisher(
            msg_type, topic_name(self.params, key), publisher_qos(spec)
        )
        self.publishers.append(
            (pub, expected_subscribers(key, self.with_recorder, self.with_viewer,
                                       self.loop_state, self.batched, self.planner_every)
             if expect else 0)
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

    def flush(self) -> None:
        """Send what is pending for the recorder (the last, partial RecordBatch): at bringup's
        ``flush`` and once more when the node stops, whatever stopped it (nodes/batch.py)."""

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


def freeze_parameters(node: Any) -> None:
    """Refuse every parameter change once the node runs, ``use_sim_time`` included (rclpy
    declares it writable; switching a running loop node's clock would silently change which
    time its stamps and timers follow). Our own parameters are read-only by descriptor."""
    from rcl_interfaces.msg import SetParametersResult

    def refuse(changed: list[Any]) -> Any:
        names = ", ".join(p.name for p in changed)
        return SetParametersResult(
            successful=False,
            reason=f"{names}: parameters are fixed for the run (restart the node to change them)",
        )

    node.add_on_set_parameters_callback(refuse)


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
    problems = wiring_problems(params)
    if problems:
        message = "invalid parameters:\n  " + "\n  ".join(problems)
        node.get_logger().error(message)
        control.send("error", {"message": message})
        node.destroy_node()
        context.try_shutdown()
        return EXIT_BAD_INPUT
    ctx = NodeContext(section, node, params, control, StepTime(float(params["run.dt"])))
    if params["run.mode"] == "lockstep":
        if params["graph.sim_time"] == "clock":
            node.set_parameters([Parameter("use_sim_time", value=True)])
        else:
            ctx.drive_clock()
    freeze_parameters(node)
    impl = build(ctx)
    warm_up()  # numpy's lazy first calls now, not in the loop's first status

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
    stopping = [False]
    timeout = float(params["graph.ready_timeout"])

    def poll() -> None:
        if not ready[0]:
            if ctx.matched():
                ready[0] = True
                take_priority(ctx, section)  # only now: never during imports or discovery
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
            if words[0] == "flush":  # before the recorder drains: nothing left pending
                impl.flush()
                for pub in ctx.batch_publishers:  # in the recorder's reader, not in flight
                    pub.wait_for_all_acked(Duration(seconds=2.0))
                control.send("flushed", {"node": section})
            elif words[0] in ("stop", "eof"):
                # Ctrl-C reaches a node twice (its own SIGINT, then bringup's "stop"): once is
                # the node's answer, so its warning is printed once
                if not stopping[0]:
                    stopping[0] = True
                    impl.on_stop()
            else:
                impl.on_command(words)

    poll_timer = ctx.steady_timer(0.02, poll)
    control.start(wake)
    try:
        while not ctx.finished.is_set() and context.ok():
            executor.spin_until_future_complete(stop_future, timeout_sec=0.25)
    finally:
        # The loop is over: back to the normal scheduler before the flush, the report and the
        # interpreter's exit. Their teardown (DDS, the compiled kernels' LLVM) computes for
        # hundreds of ms without blocking; under SCHED_FIFO that ran out the RLIMIT_RTTIME
        # budget after Python had already restored SIGXCPU's default action, and the node died
        # of it (exit -24) after a complete run.
        drop_realtime_priority(thread_ids())
        poll_timer.cancel()
        # Every sample delivered before the node leaves. Under bringup the recorder has
        # drained already; /clock is skipped: rclpy's own best-effort sim-time reader in the
        # same process never acknowledges.
        ack_timeout = Duration(seconds=0.5 if control.enabled else 2.0)
        try:
            impl.flush()  # the last partial batch, whatever ended the run
        except Exception as exc:  # a shut-down context: say so, go on reporting
            ctx.warn(f"could not send the last batch: {exc}")
        for pub, _ in ctx.publishers:
            if pub.topic_name == "/clock":
                continue
            try:
                pub.wait_for_all_acked(ack_timeout)
            except Exception:  # a shut-down context: nothing left to flush
                pass
        impl.close()
        report = impl.report()
        if ctx.trace is not None:
            report["trace"] = ctx.trace.report()
        report.update(
            node=section,
            exit_code=ctx.exit_code,
            cpu_s=cpu_seconds(),
            package_dir=str(Path(__file__).resolve().parents[1]),
            **ctx.loop_cpu(),
        )
        control.send("done", report)
        bound_teardown(TEARDOWN_S, ctx.exit_code)
        executor.shutdown()
        node.destroy_node()
        context.try_shutdown()
    return ctx.exit_code


def bound_teardown(seconds: float, code: int) -> None:
    """Leave with ``code`` should the teardown after the final report (executor, node, DDS
    context, the interpreter's exit) take longer than ``seconds``: everything the run produced
    is delivered and acknowledged by then, so waiting loses nothing but bringup's time, which
    would end the node by SIGKILL 15 s later (one such hang, of a realtime run's controller on
    a loaded machine, was seen once and not reproduced). Python stacks go to stderr first, to
    show where it hung; ``faulthandler``'s own watchdog exits (status 1) should the interpreter
    never get to run the timer."""

    def leave() -> None:
        sys.stderr.write(f"teardown did not finish within {seconds:g} s after the final report; "
                         "leaving without it (stacks below)\n")
        faulthandler.dump_traceback(all_threads=True)
        sys.stderr.flush()
        os._exit(code)

    timer = threading.Timer(seconds, leave)
    timer.daemon = True
    timer.start()
    faulthandler.dump_traceback_later(seconds + 3.0, exit=True)


def take_priority(ctx: NodeContext, section: str) -> None:
    """graph.rt_priority for the nodes graph.rt_nodes names (realtime only; nodes/priority.py):
    the loop thread (this one: the executor's) or every thread of the node."""
    p = ctx.params
    wanted = ("plant", "controller") if p["graph.rt_nodes"] == "torque_path" else LOOP_NODES
    if p["run.mode"] != "realtime" or section not in wanted or int(p["graph.rt_priority"]) <= 0:
        return
    priority = int(p["graph.rt_priority"])
    if section == "planner":  # below the torque's path: it may lag, never preempt it
        priority = max(1, priority - 1)
    why_not = set_realtime_priority(priority, ctx.warn,
                                    all_threads=p["graph.rt_threads"] == "all")
    if why_not:
        ctx.warn(f"running without real-time priority: {why_not}")


def entry(main: Callable[[], int]) -> None:
    sys.exit(main())
