"""The supervisor: starts the nodes, waits for every match, drives the loop, stops it in order,
and names any node that exits, hangs or faults."""

from __future__ import annotations

import argparse
import math
import os
import queue
import sys
import threading
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from spacebot_ros.bag.topics import GRAPH_TOPICS
from spacebot_ros.bringup.environment import child_env
from spacebot_ros.bringup.options import PROG, Config, realtime_priority_allowed
from spacebot_ros.bringup.processes import (
    Child,
    exit_status,
    node_command,
    overrides_yaml,
    popen_node,
    pump_output,
    reap,
)
from spacebot_ros.nodes.priority import set_realtime_priority
from spacebot_ros.nodes.wiring import LOOP_NODES, NODES, topic_name
from spacebot_ros.params import ConfigError
from spacebot_ros.params.schema import SHARED

# Off the torque's path: in realtime they take what CPU the loop leaves (graph.background_nice).
# Not the planner, even one step ahead: a reference that comes late is a worse one (measured:
# ARNS + S4 with the planner at nice 10 answered 7 400 of 10 000 states with an older step's
# reference and tracked 3x worse than at nice 0).
OFF_PATH_NODES = ("recorder", "viewer")


class Bringup:
    def __init__(self, cfg: Config, args: argparse.Namespace) -> None:
        self.cfg = cfg
        self.args = args
        self.params = cfg.params
        self.mode = str(self.params.shared["run.mode"])
        self.steps = int(round(self.params.shared["run.duration"] / self.params.shared["run.dt"]))
        self.record = not args.no_record
        self.urdf = str(self.params.shared.get("robot.urdf") or "")
        self.viewer = not args.no_viewer
        names = [
            n
            for n in NODES
            if (self.record or n != "recorder") and (self.viewer or n != "viewer")
        ]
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
        if self.args.priority > 0 and self.mode != "realtime":
            self.say("lockstep needs no real-time priority: --priority ignored")
        elif self.args.priority > 0:
            why_not = realtime_priority_allowed(self.args.priority)
            if why_not:
                self.say(f"loop nodes run without real-time priority: {why_not}")
            else:
                priority = min(self.args.priority, 98)
                # supervise from above: a stalled graph must still be seen and stopped
                set_realtime_priority(priority + 1, self.say)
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
            SHARED: {**self.cfg.graph, "graph.rt_priority": priority,
                     # resolved by load_params (beside its file, config/, the share): every
                     # node reads the same file wherever it runs from
                     **({"robot.urdf": self.urdf} if self.urdf else {})}
        }
        # a URDF robot's per-joint values the loader fitted (presets written for another
        # joint count, docs/robots.md): the nodes read the files, so they get them here
        for section, key in sorted(self.params.layers.fitted):
            extra.setdefault(section, {})[key] = self.params.values[section][key]
        if bag_dir is not None:
            extra.setdefault("recorder", {}).update(
                {"bag_dir": str(bag_dir), "run_info_file": str(info_file)})
        if self.viewer:
            extra.setdefault("viewer", {})["run_info_file"] = str(info_file)
        overrides = workdir / "overrides.yaml"
        overrides.write_text(overrides_yaml(self.cfg, extra), encoding="utf-8")
        env = child_env(workdir)
        shared = {**self.params.shared, **self.cfg.graph}
        nice = int(shared.get("graph.background_nice", 0))
        # realtime only: lockstep's results do not depend on who gets the CPU first, and a
        # recorder kept back there would only make the run end later
        nices = {name: nice for name in OFF_PATH_NODES} if self.mode == "realtime" else {}
        for name in self.names:
            proc = popen_node(node_command(name, self.cfg.files, str(overrides)), env,
                              nices.get(name, 0))
            child = Child(name, proc)
            self.children[name] = child
            threading.Thread(
                target=pump_output, args=(child, self.events, self.out, True), daemon=True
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
        elif event == "flushed":
            child.flushed = True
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
                    self.children[ev[0]].explain(f"{ev[0]} stopped before its peers matched")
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
        self.advanced_at, self.last_t = t0, -1.0
        while plant.finished is None:
            if self.interrupted:
                return False
            ev = self.next_event(0.2)
            if self.stalled(plant.progress, time.monotonic()):
                return False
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
                self.problems.append(self.children[name].explain(
                    f"{name} exited during the run with {exit_status(self.children[name].proc)}"
                ))
                self.faulted = True  # the others' codes are the consequence, not the cause
                self.fault_grace()
                return False
        self.loop_wall = time.monotonic() - t0
        if not plant.finished.get("complete"):
            self.problems.append(
                plant.explain(
                    f"plant stopped at step {plant.finished.get('steps')} of {self.steps}"
                )
            )
            return False
        return True

    def stalled(self, progress: Mapping[str, Any], now: float) -> bool:
        """No advance of the plant's simulated time for graph.progress_timeout wall seconds:
        a stalled graph (starved, deadlocked), named as a failure instead of waited on."""
        t = float(progress.get("t", -1.0))
        if t > self.last_t:
            self.last_t, self.advanced_at = t, now
            return False
        limit = float(self.cfg.graph["graph.progress_timeout"])
        if limit <= 0 or now - self.advanced_at < limit:
            return False
        where = f"t = {self.last_t:.3f} s" if self.last_t >= 0 else "before the first step"
        self.problems.append(
            f"the loop made no progress for {limit:g} s (stalled at {where}; "
            f"graph.progress_timeout): nodes alive: "
            + ", ".join(n for n in self.children if self.alive(n))
        )
        self.faulted = True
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
        viewer = self.children.get("viewer")
        if viewer is not None and complete and not self.interrupted:
            # the viewer first: it ends once it has drawn the run's last due state, so the
            # recorder's drain below finds every marker already delivered
            viewer.send(f"drain {steps}")
            self._wait_done(["viewer"], 30.0)
        elif viewer is not None:
            loop = [*loop, "viewer"]
        if rec is not None and complete and not self.interrupted:
            self._flush(loop)
            if viewer is not None:  # the markers of the states 0, every, 2 every, ... < steps
                from spacebot_ros.bringup.report import viewer_every

                rec.send(f"drain {steps} {-(-steps // viewer_every(self))}")
            else:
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
            reap(child.proc, 1.5 if self.interrupted else 10.0)

    def _flush(self, names: list[str], timeout: float = 10.0) -> None:
        """Each loop node sends its last, partial RecordBatch and answers once the recorder
        has it (nodes/batch.py): a realtime controller that skipped the last state still has
        steps pending. Nodes that do not answer in time are named by the drain's counts."""
        for n in names:
            self.children[n].send("flush")
        end = time.monotonic() + timeout
        while time.monotonic() < end and not self.interrupted and any(
            not self.children[n].flushed and self.alive(n) for n in names
        ):
            self.next_event(0.05)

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
