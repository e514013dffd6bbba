"""bringup: start the node graph (plant, planner, controller, recorder), run it, report.

``spacebot-bringup`` for pip users, ``ros2 run spacebot_ros bringup`` on a ROS install. The
parameter files are validated before any process starts (exit 2 naming file and key); each
node then gets the same files with ``--ros-args --params-file`` (plus one file of the command
line's overrides). Every node runs in its own process from this Python (``sys.executable``),
under a line protocol on its stdin/stdout (``spacebot_ros.nodes.common``): bringup waits until
each node reports that all its publisher/subscriber pairs matched, starts the loop, shows
progress, stops the nodes in order (loop first, the recorder last, once it holds every step),
checks the bag and prints the result table. Exit 0 only when all of that went well.

DDS stays on this host unless ROS_AUTOMATIC_DISCOVERY_RANGE is set otherwise (docs/graph.md
shows how to spread the nodes over machines).
"""

from __future__ import annotations

import argparse
import faulthandler
import json
import math
import os
import queue
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml

import spacebot_ros
from spacebot_ros.bag.topics import GRAPH_TOPICS, topics_for_mode
from spacebot_ros.nodes.common import LOOP_NODES, NODES, PROTOCOL, topic_name
from spacebot_ros.params import ConfigError, Params, load_params
from spacebot_ros.params.graph_schema import GRAPH_PARAMS
from spacebot_ros.params.loader import check_value, parse_override
from spacebot_ros.params.schema import SCHEMA, SHARED
from spacebot_ros.paths import default_params_file

PROG = "spacebot-bringup"
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
DEFAULT_PRIORITY = 80


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Run the ROS 2 node graph (plant, planner, controller, recorder), one "
        "process each, in lockstep or realtime; record bags/<run-id>/ (rosbag2, "
        "MCAP) and print the result table.",
        epilog="DDS stays on this host (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) unless that "
        "variable is set; pick a ROS_DOMAIN_ID of your own. docs/graph.md explains the "
        "timing modes, QoS, and how to run nodes on other machines (--only).",
    )
    parser.add_argument(
        "--params",
        "-p",
        action="append",
        metavar="FILE",
        default=None,
        help="ROS 2 parameter YAML file; repeat to layer files (later wins). "
        f"Default: {default_params_file()}",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION:KEY=VALUE",
        help="override one parameter, e.g. plant:disturbance.enabled=false or "
        "run.duration=2.0 (shared keys need no section)",
    )
    parser.add_argument("--duration", type=float, help="simulated seconds (run.duration)")
    parser.add_argument(
        "--mode",
        choices=("lockstep", "realtime"),
        help="timing mode (run.mode): lockstep (deterministic, /clock) or "
        "realtime (1 ms wall timer, zero-order hold)",
    )
    parser.add_argument("--scheme", help="controller scheme (controller.scheme)")
    parser.add_argument(
        "--bag-root", help="where run directories are created (recorder.bag_root, default bags)"
    )
    parser.add_argument(
        "--no-record",
        action="store_true",
        help="run without the recorder (no bag; timing figures only)",
    )
    parser.add_argument(
        "--priority",
        type=int,
        default=DEFAULT_PRIORITY,
        metavar="N",
        help="SCHED_FIFO priority of the loop nodes (plant, planner, controller), when "
        f"allowed (default {DEFAULT_PRIORITY}; 0: none); the recorder never gets one. "
        "Realtime: freshness and latency; lockstep: speed on a busy machine",
    )
    parser.add_argument(
        "--only",
        metavar="NODES",
        help="start only these nodes (comma separated); the others run "
        "elsewhere (docs/graph.md, several machines)",
    )
    parser.add_argument(
        "--no-domain-check",
        action="store_true",
        help="do not look for another spacebot graph on this ROS_DOMAIN_ID before starting",
    )
    parser.add_argument("--json", metavar="FILE", help="also write the result as JSON")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress lines")
    return parser


# -------------------------------------------------------------------------- configuration


@dataclass
class Config:
    """The validated run: parameters, the overrides to hand to the nodes, graph settings."""

    params: Params
    files: list[str]
    overrides: dict[str, dict[str, Any]]
    graph: dict[str, Any]  # GRAPH_PARAMS values (shared section for every node)


def configure(args: argparse.Namespace) -> Config:
    """Validate everything the command line names; raise ConfigError before anything runs."""
    files = [str(Path(f).resolve()) for f in (args.params or [str(default_params_file())])]
    overrides: dict[str, dict[str, Any]] = {}
    graph_over: dict[str, Any] = {}
    problems: list[str] = []
    for text in args.set:
        section, key, value = parse_override(text)
        if section == SHARED and key in GRAPH_PARAMS and key not in SCHEMA[SHARED]:
            problem = check_value(GRAPH_PARAMS[key], value)
            if problem:
                problems.append(
                    f"--set {text!r}: {problem}; allowed: {GRAPH_PARAMS[key].allowed()}"
                )
            graph_over[key] = value
            continue
        overrides.setdefault(section, {})[key] = value
    if problems:
        raise ConfigError(problems)
    if args.duration is not None:
        overrides.setdefault(SHARED, {})["run.duration"] = float(args.duration)
    if args.mode is not None:
        overrides.setdefault(SHARED, {})["run.mode"] = args.mode
    if args.scheme is not None:
        overrides.setdefault("controller", {})["scheme"] = args.scheme
    if args.bag_root is not None:
        overrides.setdefault("recorder", {})["bag_root"] = args.bag_root
    params = load_params(files, overrides)
    graph = {k: params.shared.get(k, spec.default) for k, spec in GRAPH_PARAMS.items()}
    # the plant's last line of saturation is the controller's limit (docs/graph.md, Faults)
    graph["graph.torque_limit"] = [float(x) for x in params.values["controller"]["torque_limit"]]
    graph.update(graph_over)
    graph["graph.recorder"] = not args.no_record
    return Config(params, files, overrides, graph)


def realtime_priority_allowed(priority: int) -> str | None:
    """None if this process may use SCHED_FIFO ``priority`` (tried on itself and undone)."""
    if priority <= 0:
        return "not requested (--priority 0)"
    if not hasattr(os, "sched_setscheduler"):
        return "not supported on this platform"
    try:
        old = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        os.sched_setscheduler(0, old[0], old[1])
    except OSError as exc:
        return (
            f"SCHED_FIFO {priority} not permitted ({exc.strerror}; run as root, or grant "
            "CAP_SYS_NICE / an rtprio limit)"
        )
    return None


# Two changes from Fast DDS's defaults, nothing else (docs/graph.md, "Fast DDS profile"):
# - a new participant is announced 5 times, 0.1 s apart, then every 3 s: nodes that start a
#   second apart (imports) often saw each other only 3 s later. 40 announcements cover the
#   start-up of the whole graph.
# - a reliable writer sends a heartbeat every 3 s, and only then does a reader ask again for a
#   sample it missed; a loop writer keeps 1 s of samples (topics.LOOP_DEPTH), so a sample lost
#   on the way to a busy recorder could be gone for good. Every 0.1 s, it is repaired in time.
FASTDDS_PROFILE = """<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <participant profile_name="spacebot_bringup" is_default_profile="true">
    <rtps><builtin><discovery_config>
      <initialAnnouncements><count>40</count><period><nanosec>100000000</nanosec></period>
      </initialAnnouncements>
    </discovery_config></builtin></rtps>
  </participant>
  <data_writer profile_name="spacebot_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
"""
_PROFILE_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def child_env(workdir: Path | None = None) -> dict[str, str]:
    """The nodes' environment: this one, DDS on this host unless the user chose otherwise,
    this checkout first on the path so every node runs the code bringup runs, and (unless
    the user has a Fast DDS profile of their own) quicker participant discovery."""
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    root = str(Path(spacebot_ros.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(
        [root, *[p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]]
    )
    env["PYTHONUNBUFFERED"] = "1"
    fast = env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") == "rmw_fastrtps_cpp"
    if workdir is not None and fast and not any(env.get(v) for v in _PROFILE_VARS):
        profile = workdir / "fastdds_profile.xml"
        profile.write_text(FASTDDS_PROFILE, encoding="utf-8")
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(profile)
    return env


# ---------------------------------------------------------------------------- processes


@dataclass
class Child:
    name: str
    proc: Any
    lines: list[str] = field(default_factory=list)  # non-protocol output, for error reports
    ready: bool = False
    finished: dict[str, Any] | None = None  # the plant's report when its steps are done
    done: dict[str, Any] | None = None
    progress: dict[str, Any] = field(default_factory=dict)

    def send(self, command: str) -> None:
        try:
            self.proc.stdin.write(command + "\n")
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError, ValueError):
            pass

    def tail(self, n: int = 15) -> str:
        return "\n".join(f"    [{self.name}] {line}" for line in self.lines[-n:])


def _pump(child: Child, events: queue.SimpleQueue, out: IO[str], echo: bool) -> None:
    """Read one child's output: protocol lines become events, the rest is shown."""
    for line in child.proc.stdout:
        line = line.rstrip("\n")
        if line.startswith(PROTOCOL + " "):
            _, event, payload = (line.split(" ", 2) + ["{}"])[:3]
            try:
                data = json.loads(payload)
            except json.JSONDecodeError:
                data = {"raw": payload}
            events.put((child.name, event, data))
            continue
        child.lines.append(line)
        if echo:
            print(f"[{child.name}] {line}", file=out, flush=True)
    events.put((child.name, "exit", {}))


def node_command(name: str, files: Sequence[str], extra_file: str) -> list[str]:
    # -P: the working directory is not put on sys.path, so a checkout there cannot shadow
    # the package bringup itself runs (child_env puts that one first on PYTHONPATH).
    cmd = [
        sys.executable,
        "-P",
        "-m",
        f"spacebot_ros.nodes.{name}",
        "--control",
        "stdin",
        "--ros-args",
    ]
    for f in [*files, extra_file]:
        cmd += ["--params-file", f]
    return cmd


def overrides_yaml(cfg: Config, extra: Mapping[str, Mapping[str, Any]]) -> str:
    """The command line's overrides as one more ROS 2 parameter file (types preserved)."""
    doc: dict[str, Any] = {}
    for section in (SHARED, *NODES):
        values = {**cfg.overrides.get(section, {}), **extra.get(section, {})}
        if values:
            doc[section] = {"ros__parameters": values}
    return yaml.safe_dump(doc, default_flow_style=None, sort_keys=True)


# ------------------------------------------------------------------------------ results


@dataclass
class GraphResult:
    """What a graph run gave, shaped like SimResult so sim.summary.format_summary prints it."""

    bag: Path | None
    steps: int
    wall_time: float
    sim_time: float
    metrics: dict[str, Any]
    momentum_drift: dict[str, float]
    reports: dict[str, dict[str, Any]]
    problems: list[str]

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf


def bag_metrics(bag: Path, params: Params, names: Mapping[str, str]) -> dict[str, Any]:
    """The paper's metrics from the bag (one analysis path for simulator and graph)."""
    import numpy as np
    from rosbags.highlevel import AnyReader

    from spacebot_ros.metrics import WindowStats

    lo, hi = params.shared["run.metrics_window"]
    n = len(params.shared["robot.joint_names"])
    theta: dict[int, Any] = {}
    q_d: dict[int, Any] = {}
    omega: list[tuple[float, float]] = []
    wanted = {names["joint_states"], names["reference"], names["base_twist"]}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic in wanted]
        for conn, t_ns, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == names["joint_states"]:
                theta[t_ns] = np.asarray(msg.position, float)
            elif conn.topic == names["reference"]:
                q_d[t_ns] = np.asarray(msg.points[0].positions, float)
            else:
                omega.append((t_ns * 1e-9, msg.twist.angular.z))
    err = WindowStats(lo, hi, n)
    for t_ns in sorted(set(theta) & set(q_d)):
        err.add(t_ns * 1e-9, np.degrees(theta[t_ns] - q_d[t_ns]))
    om = WindowStats(lo, hi, 1)
    for t, w in omega:
        om.add(t, [math.degrees(w)])
    return {"window_s": [lo, hi], "tracking_error_deg": err.result(), "omega0_deg_s": om.result()}


def _fmt_ms(v: Any) -> str:
    return "   n/a" if v is None or not math.isfinite(v) else f"{v:7.3f}"


def format_timing(result: GraphResult, mode: str) -> str:
    """Loop figures: realtime rate/latency/staleness, lockstep real-time factor, CPU."""
    lines = []
    plant = result.reports.get("plant", {})
    tm = plant.get("timing", {})
    if mode == "realtime":
        lines.append(
            f"realtime loop: {tm.get('rate_hz', math.nan):.1f} Hz achieved, "
            f"stale steps {tm.get('stale_steps', 0)} of {tm.get('steps', 0)} "
            f"({100 * tm.get('stale_fraction', math.nan):.2f} %), jitter "
            f"{tm.get('jitter_ms', math.nan):.3f} ms"
        )
        lines.append(
            f"  state->torque latency (ms): p50 {_fmt_ms(tm.get('latency_p50_ms'))} "
            f"p99 {_fmt_ms(tm.get('latency_p99_ms'))} "
            f"max {_fmt_ms(tm.get('latency_max_ms'))}"
        )
    else:
        lines.append(
            f"lockstep: real-time factor {result.real_time_factor:.2f}, torques not "
            f"matching their state: {plant.get('mismatched_torques', 'n/a')}"
        )
    lines.append(format_faults(result.reports))
    wall = max(result.wall_time, 1e-9)
    steps = max(result.steps, 1)
    cpu = ", ".join(
        f"{name} {1e3 * rep.get('cpu_loop_s', math.nan) / steps:.3f} ms/step "
        f"({100 * rep.get('cpu_loop_s', math.nan) / wall:.0f} % of a core)"
        for name, rep in result.reports.items()
    )
    lines.append(f"CPU per process during the loop ({wall:.2f} s): {cpu}")
    rec = result.reports.get("recorder")
    if rec:
        lines.append(
            f"recorded: {sum(rec.get('counts', {}).values())} messages on "
            f"{len(rec.get('counts', {}))} topics"
        )
    return "\n".join(lines)


def format_faults(reports: Mapping[str, Mapping[str, Any]]) -> str:
    """The fault counters (docs/graph.md, Faults) of the plant and the controller."""
    f = reports.get("plant", {}).get("faults", {})
    ctrl = reports.get("controller", {})
    first = f.get("watchdog_first_step", -1)
    wd = (
        f"watchdog engaged {f.get('watchdog_trips', 0)}x ({f.get('watchdog_steps', 0)} steps "
        f"at zero torque, first at step {first} after "
        f"{f.get('watchdog_silence_ms', math.nan):.1f} ms without torque)"
        if f.get("watchdog_trips")
        else "watchdog never engaged"
    )
    return (
        f"faults: {wd}; non-finite torques refused {f.get('rejected_torques', 'n/a')}; "
        f"torques clipped by the plant {f.get('clipped_joint_steps', 'n/a')} joint-steps; "
        f"controller: non-finite inputs skipped {ctrl.get('nonfinite_inputs', 'n/a')}, "
        f"saturated joint-steps {ctrl.get('saturated_joint_steps', 'n/a')}"
    )


def check_counts(
    counts: Mapping[str, int], names: Mapping[str, str], steps: int, mode: str
) -> list[str]:
    """Every topic present; per-step topics one message per step (realtime: the plant's)."""
    problems = []
    for key, spec in topics_for_mode(mode).items():
        got = counts.get(names[key])
        if got is None:
            problems.append(f"bag: topic {names[key]} missing")
        elif key == "run_info" and got != 1:
            problems.append(f"bag: {names[key]} has {got} messages, expected 1")
        elif key == "diagnostics" and got < 1:
            problems.append(f"bag: {names[key]} is empty")
        elif spec.per_step:
            strict = mode == "lockstep" or key in (
                "joint_states",
                "base_twist",
                "base_pose",
                "momentum",
                "clock",
            )
            if (got != steps) if strict else (got > steps):
                problems.append(
                    f"bag: {names[key]} has {got} messages, expected "
                    f"{'' if strict else 'at most '}{steps}"
                )
    return problems


# ---------------------------------------------------------------------------------- run


class Bringup:
    def __init__(self, cfg: Config, args: argparse.Namespace) -> None:
        self.cfg = cfg
        self.args = args
        self.params = cfg.params
        self.mode = str(self.params.shared["run.mode"])
        self.steps = int(round(self.params.shared["run.duration"] / self.params.shared["run.dt"]))
        self.record = not args.no_record
        names = [n for n in NODES if self.record or n != "recorder"]
        if args.only:
            only = [n.strip() for n in args.only.split(",") if n.strip()]
            unknown = [n for n in only if n not in NODES]
            if unknown:
                raise ConfigError([f"--only: unknown node(s) {unknown}; allowed: {NODES}"])
            names = [n for n in names if n in only]
        self.names = names
        self.children: dict[str, Child] = {}
        self.events: queue.SimpleQueue = queue.SimpleQueue()
        self.interrupted = False
        self.problems: list[str] = []
        self.out = sys.stderr
        self.loop_wall = 0.0
        self.watchdog_since: float | None = None
        self.faulted = False
        shared = {**self.params.shared, **cfg.graph}
        self.topic_names = {k: topic_name(shared, k) for k in GRAPH_TOPICS}

    def say(self, text: str) -> None:
        print(f"{PROG}: {text}", file=self.out, flush=True)

    # ..................................................................... start
    def start(self, workdir: Path, bag_dir: Path | None) -> None:
        from spacebot_ros.runinfo import run_info_json

        priority = 0
        if self.args.priority > 0:
            why_not = realtime_priority_allowed(self.args.priority)
            if why_not:
                self.say(f"loop nodes run without real-time priority: {why_not}")
            else:
                priority = self.args.priority
        self.priority = priority
        info = run_info_json(
            self.params,
            "graph",
            {
                "steps": self.steps,
                "nodes": self.names,
                "rt_priority": priority,
                "discovery_range": child_env()["ROS_AUTOMATIC_DISCOVERY_RANGE"],
                "ros_domain_id": os.environ.get("ROS_DOMAIN_ID", "0"),
            },
        )
        info_file = workdir / "run_info.json"
        info_file.write_text(info, encoding="utf-8")
        extra: dict[str, dict[str, Any]] = {
            SHARED: {**self.cfg.graph, "graph.rt_priority": priority}
        }
        if bag_dir is not None:
            extra["recorder"] = {"bag_dir": str(bag_dir), "run_info_file": str(info_file)}
        overrides = workdir / "overrides.yaml"
        overrides.write_text(overrides_yaml(self.cfg, extra), encoding="utf-8")
        env = child_env(workdir)
        for name in self.names:
            proc = _popen(node_command(name, self.cfg.files, str(overrides)), env)
            child = Child(name, proc)
            self.children[name] = child
            threading.Thread(
                target=_pump, args=(child, self.events, self.out, True), daemon=True
            ).start()

    # ..................................................................... events
    def next_event(self, timeout: float) -> tuple[str, str, dict[str, Any]] | None:
        try:
            name, event, data = self.events.get(timeout=timeout)
        except queue.Empty:
            return None
        child = self.children[name]
        if event == "ready":
            child.ready = True
        elif event == "finished":
            child.finished = data
        elif event == "done":
            child.done = data
        elif event == "progress":
            child.progress = data
        elif event == "error":
            self.problems.append(f"{name}: {data.get('message', data)}")
        return name, event, data

    def alive(self, name: str) -> bool:
        return self.children[name].proc.poll() is None

    def wait_ready(self, timeout: float) -> bool:
        t0 = time.monotonic()
        while not all(c.ready for c in self.children.values()):
            if self.interrupted:
                return False
            ev = self.next_event(0.1)
            if ev and ev[1] in ("exit", "error") and not self.children[ev[0]].ready:
                self.problems.append(
                    f"{ev[0]} stopped before its peers matched:\n" + self.children[ev[0]].tail()
                )
                return False
            if time.monotonic() - t0 > timeout:
                late = [n for n, c in self.children.items() if not c.ready]
                self.problems.append(f"not matched within {timeout:g} s: {', '.join(late)}")
                return False
        self.say(
            f"{len(self.children)} nodes matched every publisher/subscriber pair in "
            f"{time.monotonic() - t0:.2f} s; starting {self.mode} run of "
            f"{self.steps} steps"
        )
        return True

    def run_loop(self) -> bool:
        """From 'go' until the plant has done its steps (or something failed)."""
        plant = self.children.get("plant")
        if plant is None:  # the plant runs elsewhere: wait for the recorder to see the end
            self.say("plant runs elsewhere; waiting for Ctrl-C")
            while not self.interrupted:
                self.next_event(0.2)
            return False
        time.sleep(float(self.cfg.graph["graph.start_delay"]) if self.args.only else 0.05)
        plant.send("go")
        t0 = time.monotonic()
        last_print = 0.0
        while plant.finished is None:
            if self.interrupted:
                return False
            ev = self.next_event(0.2)
            if ev is None:
                continue
            name, event, _ = ev
            if event == "progress" and name == "plant":
                now = time.monotonic()
                if not self.args.quiet and now - last_print >= 0.9:
                    last_print = now
                    self.print_progress()
                if self.torque_silent(plant.progress, now):
                    return False
            if event == "exit":
                self.problems.append(
                    f"{name} exited during the run with {exit_status(self.children[name].proc)}"
                    ":\n" + self.children[name].tail()
                )
                self.faulted = True  # the others' codes are the consequence, not the cause
                self.fault_grace()
                return False
        self.loop_wall = time.monotonic() - t0
        if not plant.finished.get("complete"):
            self.problems.append(
                f"plant stopped at step {plant.finished.get('steps')} of "
                f"{self.steps}:\n{plant.tail()}"
            )
            return False
        return True

    def torque_silent(self, progress: Mapping[str, Any], now: float) -> bool:
        """A controller alive but silent: the plant's watchdog held zero torque too long."""
        if not progress.get("watchdog_active"):
            self.watchdog_since = None
            return False
        if self.watchdog_since is None:
            self.watchdog_since = now
        limit = max(2.0, 20 * float(self.cfg.graph["graph.torque_timeout"]))
        if now - self.watchdog_since < limit:
            return False
        self.problems.append(
            f"controller: no torque for more than {limit:g} s (alive but silent; the plant's "
            f"watchdog holds zero torque since step {progress.get('watchdog_first_step')})"
        )
        self.faulted = True
        ctrl = self.children.get("controller")
        if ctrl is not None and self.alive("controller"):  # hung: it would not answer 'stop'
            ctrl.proc.kill()
        return True

    def fault_grace(self) -> None:
        """A node died: the others run on a moment, so the bag shows what the plant did
        about it (its watchdog engages within graph.torque_timeout), then all stop."""
        grace = max(0.2, 4 * float(self.cfg.graph["graph.torque_timeout"]))
        end = time.monotonic() + grace
        while time.monotonic() < end and not self.interrupted:
            ev = self.next_event(0.05)
            if ev is not None and ev[1] == "exit":
                code = exit_status(self.children[ev[0]].proc)
                self.problems.append(f"{ev[0]} exited too, with {code}")

    def print_progress(self) -> None:
        p = self.children["plant"].progress
        ctrl = self.children.get("controller")
        err = ctrl.progress.get("err_deg") if ctrl else None
        err_s = f"{err:8.4f} deg" if err is not None else "     n/a"
        print(
            f"  t = {p.get('t', 0):7.2f} / {p.get('duration', 0):.2f} s   "
            f"{p.get('rtf', math.nan):5.2f}x real time   |omega0| = "
            f"{p.get('omega0_deg_s', math.nan):8.4f} deg/s   max|e| = {err_s}   "
            f"stale steps {p.get('stale_steps', 0)}",
            file=self.out,
            flush=True,
        )

    def stop(self, steps: int, complete: bool) -> None:
        """After a complete run the recorder drains first, while every publisher is still
        alive; then the loop nodes stop. Otherwise everything stops at once (the recorder
        closes the bag with what it has)."""
        loop = [n for n in LOOP_NODES if n in self.children]
        rec = self.children.get("recorder")
        if rec is not None and complete and not self.interrupted:
            rec.send(f"drain {steps}")
            self._wait_done(
                ["recorder"], float(self.params.values["recorder"]["drain_timeout"]) + 30.0
            )
            for name in loop:
                self.children[name].send("stop")
            self._wait_done([*loop, *(["recorder"] if rec is not None else [])], 15.0)
        else:  # loop nodes first (their last samples reach the bag), then the recorder
            for name in loop:
                self.children[name].send("stop")
            self._wait_done(loop, 1.0 if self.interrupted else 5.0)
            if rec is not None:
                rec.send("stop")
                self._wait_done(["recorder"], 15.0)
        for child in self.children.values():
            try:
                child.proc.stdin.close()
            except OSError:
                pass
        for child in self.children.values():
            _reap(child.proc, 1.5 if self.interrupted else 10.0)

    def _wait_done(self, names: list[str], timeout: float) -> None:
        """Until each of ``names`` has reported (or exited); ``timeout`` counts from the last
        sign of life of any of them (a draining recorder reports progress)."""
        last = time.monotonic()
        stopped = False
        while any(self.children[n].done is None and self.alive(n) for n in names):
            if self.interrupted and not stopped:  # Ctrl-C while waiting: stop them now
                stopped = True
                for n in names:
                    self.children[n].send("stop")
                last = time.monotonic()
                timeout = min(timeout, 15.0)
            ev = self.next_event(0.1)
            if ev is not None and ev[0] in names and not stopped:
                last = time.monotonic()
            if time.monotonic() - last > timeout:
                late = [n for n in names if self.children[n].done is None]
                self.problems.append(f"no final report from {', '.join(late)} within {timeout:g} s")
                return
        # a node that exits right after its report: collect the report line
        while True:
            ev = self.next_event(0.05)
            if ev is None:
                break


def _popen(cmd: list[str], env: dict[str, str]) -> Any:
    import subprocess

    # A session of its own: a terminal's Ctrl-C reaches bringup only, which then stops the
    # nodes in order; a node whose launcher vanishes sees end-of-stdin and stops too.
    return subprocess.Popen(
        cmd,
        env=env,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        bufsize=1,
        start_new_session=True,
    )


def exit_status(proc: Any, wait: float = 2.0) -> str:
    """'exit status 1' / 'signal SIGKILL' of a child whose output just ended."""
    try:
        code = proc.wait(timeout=wait)
    except Exception:
        return "its output closed (still running)"
    if code < 0:
        try:
            return f"signal {signal.Signals(-code).name}"
        except ValueError:
            return f"signal {-code}"
    return f"exit status {code}"


def _reap(proc: Any, grace: float = 10.0) -> None:
    try:
        proc.wait(timeout=grace)
    except Exception:
        proc.terminate()
        try:
            proc.wait(timeout=5.0)
        except Exception:
            proc.kill()
            proc.wait(timeout=5.0)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the node graph; 0 only when every node ran, the bag is complete and checked."""
    args = build_parser().parse_args(argv)
    faulthandler.register(signal.SIGUSR1, all_threads=True)  # kill -USR1: Python stacks
    try:
        cfg = configure(args)
        run = Bringup(cfg, args)
    except ConfigError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    problems = preflight(run)
    if problems:
        for p in problems:
            print(f"{PROG}: cannot start: {p}", file=sys.stderr)
        print(f"{PROG}: nothing was started", file=sys.stderr)
        return EXIT_BAD_INPUT
    return execute(run)


DOMAIN_PROBE_S = 1.0


def preflight(run: Bringup) -> list[str]:
    """Start-up checks before any process runs (docs/graph.md, Faults): the interface
    package, a writable bag directory, and no other spacebot graph on this domain."""
    import importlib

    problems = []
    try:
        importlib.import_module("spacebot_msgs.msg")
    except ImportError as exc:
        problems.append(
            f"the interface package spacebot_msgs is not importable ({exc}); build and "
            "source the workspace that holds it (or pip install it) in this environment"
        )
    if run.record and "recorder" in run.names:
        why = bag_root_unwritable(Path(run.params.values["recorder"]["bag_root"]))
        if why:
            problems.append(why)
    if not problems and not run.args.no_domain_check:
        busy = domain_peers(run.names, DOMAIN_PROBE_S)
        if busy:
            problems.append(
                f"ROS_DOMAIN_ID {os.environ.get('ROS_DOMAIN_ID', '0')} already has spacebot "
                f"node(s) {', '.join(busy)} (another graph is running there): pick another "
                "ROS_DOMAIN_ID, or stop that graph (--no-domain-check to start anyway)"
            )
    return problems


def bag_root_unwritable(root: Path) -> str | None:
    """Why a run directory cannot be created under ``root`` (None: it can)."""
    root = root.expanduser().absolute()
    probe = root
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        return f"bag directory {root}: {probe} is not a directory"
    try:
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as exc:
        return f"bag directory {root} is not writable ({probe}: {exc.strerror})"
    return None


def domain_peers(names: Sequence[str], seconds: float) -> list[str]:
    """Nodes named as ours (``names``) already on this ROS_DOMAIN_ID, looked for for
    ``seconds`` with the nodes' discovery range (LOCALHOST unless set)."""
    import rclpy

    saved = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = child_env()["ROS_AUTOMATIC_DISCOVERY_RANGE"]
    context = rclpy.Context()
    try:
        rclpy.init(context=context)
        node = rclpy.create_node(f"spacebot_bringup_probe_{os.getpid()}", context=context)
        found: set[str] = set()
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            time.sleep(0.1)
            found |= {n for n, _ in node.get_node_names_and_namespaces() if n in names}
        node.destroy_node()
    finally:
        context.try_shutdown()
        if saved is None:
            os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
        else:
            os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = saved
    return sorted(found)


def execute(run: Bringup) -> int:
    from spacebot_ros.bag.writer import new_run_dir
    from spacebot_ros.sim.summary import format_summary

    params = run.params

    def interrupt(signum: int, _frame: Any) -> None:
        if not run.interrupted:
            run.say(f"{signal.Signals(signum).name}: stopping the nodes, finalizing the bag")
        run.interrupted = True

    old = {s: signal.signal(s, interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    bag_dir = None
    if run.record and "recorder" in run.names:
        bag_dir = new_run_dir(
            params.values["recorder"]["bag_root"], params.shared["run.name"], "graph"
        ).resolve()
    with tempfile.TemporaryDirectory(prefix="spacebot-bringup-") as tmp:
        try:
            run.say(
                f"scenario {params.shared['run.name']!r}, {run.mode}, "
                f"{params.shared['run.duration']:g} s at dt = {params.shared['run.dt']:g} s;"
                f" starting {', '.join(run.names)}"
            )
            run.start(Path(tmp), bag_dir)
            if run.wait_ready(float(run.cfg.graph["graph.ready_timeout"])):
                run.run_loop()
        finally:
            plant = run.children.get("plant")
            finished = plant.finished if plant is not None else None
            steps = finished.get("steps", 0) if finished else run.steps
            run.stop(steps, bool(finished and finished.get("complete")))
            for s, h in old.items():
                signal.signal(s, h)
    reports = {n: c.done for n, c in run.children.items() if c.done is not None}
    if "plant" in run.children and run.children["plant"].finished is not None:
        reports["plant"] = {
            **run.children["plant"].finished,
            **{
                k: v
                for k, v in reports.get("plant", {}).items()
                if k in ("cpu_s", "exit_code", "node", "package_dir")
            },
        }
    for name, child in run.children.items():
        code = child.proc.returncode
        named = any(p.startswith(f"{name} exited") for p in run.problems)
        if code not in (0, None) and not run.interrupted and not named and not run.faulted:
            run.problems.append(f"{name} exited with code {code}:\n{child.tail()}")
    result = summarize(run, reports, bag_dir)
    if run.interrupted:
        run.say(f"interrupted; bag {bag_dir} finalized" if bag_dir else "interrupted")
        return EXIT_INTERRUPTED
    if result is not None:
        print(format_summary(result))
        print(format_timing(result, run.mode))
        if run.args.json:
            Path(run.args.json).write_text(
                json.dumps(
                    {
                        "bag": str(result.bag) if result.bag else None,
                        "mode": run.mode,
                        "metrics": result.metrics,
                        "momentum_drift": result.momentum_drift,
                        "wall_time_s": result.wall_time,
                        "real_time_factor": result.real_time_factor,
                        "reports": reports,
                        "problems": run.problems,
                        "ok": not run.problems,
                    },
                    indent=2,
                    default=str,
                )
            )
    if run.problems:
        for p in run.problems:
            run.say(f"FAILED: {p}")
        return EXIT_FAILED
    run.say("all nodes ran, bag complete" if bag_dir else "all nodes ran")
    return EXIT_OK


def summarize(
    run: Bringup, reports: dict[str, dict[str, Any]], bag_dir: Path | None
) -> GraphResult | None:
    plant = reports.get("plant")
    if plant is None:
        return None
    metrics: dict[str, Any] = {"window_s": list(run.params.shared["run.metrics_window"])}
    nan = {
        "mean": [math.nan] * len(run.params.shared["robot.joint_names"]),
        "rms": [math.nan] * len(run.params.shared["robot.joint_names"]),
        "count": 0,  # no bag (--no-record): format_summary says there is no sample
    }
    metrics.update(
        {
            "tracking_error_deg": nan,
            "omega0_deg_s": {
                "mean": [math.nan],
                "mean_abs": [math.nan],
                "rms": [math.nan],
                "count": 0,
            },
        }
    )
    rec = reports.get("recorder")
    if bag_dir is not None and rec is not None and (bag_dir / "metadata.yaml").is_file():
        # a run that stopped early published states 0..steps (one more than it stepped):
        # count those, and the loop's answers as "at most"
        done = bool(plant.get("complete", True))
        run.problems += check_counts(
            rec.get("counts", {}),
            run.topic_names,
            plant["steps"] + (0 if done else 1),
            run.mode if done else "realtime",
        )
        try:
            metrics.update(bag_metrics(bag_dir, run.params, run.topic_names))
        except Exception as exc:  # an unreadable bag is a failed run, reported as such
            run.problems.append(f"bag {bag_dir} does not read back: {exc}")
    elif bag_dir is not None:
        run.problems.append(f"bag {bag_dir} was not finalized")
    ctrl = reports.get("controller", {})
    metrics.update(
        {
            "final_alpha_deg": plant.get("final_alpha_deg"),
            "alpha_drift_deg": plant.get("alpha_drift_deg", math.nan),
            "saturated_joint_steps": ctrl.get("saturated_joint_steps", "n/a"),
        }
    )
    if plant.get("mismatched_torques") and run.mode == "lockstep":
        run.problems.append(
            f"plant ignored {plant['mismatched_torques']} torques that did not "
            "answer its current state"
        )
    return GraphResult(
        bag_dir,
        plant["steps"],
        plant.get("wall_time", 0.0),
        plant.get("sim_time", 0.0),
        metrics,
        plant.get("momentum_drift", {}),
        reports,
        run.problems,
    )


def entry() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry()
