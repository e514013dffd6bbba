"""The node processes: how each is started, what it prints, how it is stopped and reaped."""

from __future__ import annotations

import json
import os
import queue
import signal
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml

from spacebot_ros.bringup.options import Config
from spacebot_ros.nodes.wiring import NODES, PROTOCOL
from spacebot_ros.params.schema import SHARED


@dataclass
class Child:
    name: str
    proc: Any
    lines: list[str] = field(default_factory=list)  # non-protocol output, for error reports
    ready: bool = False
    finished: dict[str, Any] | None = None  # the plant's report when its steps are done
    flushed: bool = False  # answered "flush": its last RecordBatch is in the recorder's hands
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

    def explain(self, headline: str) -> str:
        """``headline``, then the node's last lines when it wrote any (no dangling colon)."""
        tail = self.tail()
        return f"{headline}:\n{tail}" if tail else headline


def pump_output(child: Child, events: queue.SimpleQueue, out: IO[str], echo: bool) -> None:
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


def nested(values: Mapping[str, Any]) -> dict[str, Any]:
    """Dotted parameter names as the nested mappings our parameter files use: rcl (Jazzy)
    does not reliably let a dotted name in a later file override the same name written nested
    in earlier ones (``a: {b: 1}`` in two files, then ``a.b: 2``, kept 1). A name that would
    collide with another (``robot.base`` beside ``robot.base.mass``) stays dotted."""
    out: dict[str, Any] = {}
    flat: dict[str, Any] = {}
    for key in sorted(values):
        parts = key.split(".")
        node = out
        ok = True
        for part in parts[:-1]:
            child = node.setdefault(part, {})
            if not isinstance(child, dict):
                ok = False
                break
            node = child
        if ok and parts[-1] not in node:
            node[parts[-1]] = values[key]
        else:
            flat[key] = values[key]
    out.update(flat)
    return out


def overrides_yaml(cfg: Config, extra: Mapping[str, Mapping[str, Any]]) -> str:
    """The command line's overrides as one more ROS 2 parameter file (types preserved),
    nested as the parameter files are (``nested``)."""
    doc: dict[str, Any] = {}
    for section in (SHARED, *NODES):
        values = {**cfg.overrides.get(section, {}), **extra.get(section, {})}
        if values:
            doc[section] = {"ros__parameters": nested(values)}
    return yaml.safe_dump(doc, default_flow_style=None, sort_keys=True)


def popen_node(cmd: list[str], env: dict[str, str], nice: int = 0) -> Any:
    """Start a node; ``nice`` > 0 lowers its CPU share (every thread, DDS's too, inherits it)."""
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
        preexec_fn=(lambda: lower_cpu_share(nice)) if nice > 0 else None,
    )


def lower_cpu_share(nice: int) -> None:
    """In the child, after its setsid: nice ``nice`` for it and every thread it will start,
    and for its session's autogroup. With autogroups on (Linux's default), a session is
    scheduled as one group against the others, so a process nice alone would change nothing
    against the loop nodes, each in a session of its own. Only ever raised: a launcher that
    already runs niced keeps its own value (lowering it needs privileges)."""
    try:
        if nice > os.getpriority(os.PRIO_PROCESS, 0):
            os.setpriority(os.PRIO_PROCESS, 0, nice)
    except OSError:
        pass
    try:
        with open("/proc/self/autogroup", "w", encoding="ascii") as f:
            f.write(str(nice))
    except OSError:  # no autogroups (or not ours to change): the process nice still holds
        pass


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


def reap(proc: Any, grace: float = 10.0) -> None:
    try:
        proc.wait(timeout=grace)
    except Exception:
        proc.terminate()
        try:
            proc.wait(timeout=5.0)
        except Exception:
            proc.kill()
            proc.wait(timeout=5.0)


def node_pids(ppid: int) -> dict[str, int]:
    """pid of each node process that ``ppid`` (a bringup) started, by its module name, from
    /proc: for soak benches and fault tests that signal or measure one node."""
    out = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmd = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if int(stat.rsplit(")", 1)[1].split()[1]) != ppid:
            continue
        for word in cmd:
            if word.startswith(b"spacebot_ros.nodes."):
                out[word.decode().rsplit(".", 1)[1]] = int(entry.name)
    return out
