"""Faults of the node graph (docs/graph.md, "Faults"): real DDS, one process per node.

A node killed mid-run, bringup interrupted by SIGINT / SIGTERM, non-finite torques injected by
a foreign publisher, and the start-up checks. Each graph run is short (realtime, 3 s or less);
the test run has a ROS_DOMAIN_ID of its own (graph_helpers.graph_env).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from graph_helpers import CONFIG, ROOT, LiveSubscriber, bag_counts, bag_decoded, graph_env

from spacebot_ros.bag.topics import GRAPH_TOPICS
from spacebot_ros.bringup.processes import node_pids

DT = 0.001
# graph.torque_timeout of the fault runs: above the default 0.05 s so that a loaded machine's
# scheduling gaps (no real-time priority by default) do not trip the watchdog before the fault.
TIMEOUT = 0.3
JS = GRAPH_TOPICS["joint_states"].name
TAU = GRAPH_TOPICS["torque_cmd"].name


@pytest.fixture(scope="module")
def env() -> dict[str, str]:
    from test_graph import _require_ros

    _require_ros()
    return graph_env()


def _bringup(tmp: Path, env: dict[str, str], *args: str, session: bool = False
             ) -> subprocess.Popen:
    cmd = [
        sys.executable,
        "-m",
        "spacebot_ros.bringup",
        "-p",
        str(CONFIG),
        "--bag-root",
        str(tmp / "bags"),
        "--json",
        str(tmp / "result.json"),
        *args,
    ]
    return subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
        start_new_session=session,  # its own process group, for a terminal's Ctrl-C
    )


def _wait_started(proc: subprocess.Popen) -> list[str]:
    """stderr lines up to bringup's 'starting <mode> run' (every node matched)."""
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if "starting realtime run" in line or "starting lockstep run" in line:
            return seen
    raise AssertionError("bringup ended before the run started:\n" + "".join(seen))


def _wait_sim_time(proc: subprocess.Popen, seen: list[str], t_min: float) -> None:
    """Read bringup's progress lines until the plant's simulated time reached ``t_min``
    (a condition on the run, not on the wall clock: a loaded machine takes longer)."""
    for line in proc.stderr:
        seen.append(line)
        m = re.match(r"\s*t =\s*([0-9.]+) /", line)
        if m and float(m.group(1)) >= t_min:
            return
    raise AssertionError(f"bringup ended before t = {t_min} s:\n" + "".join(seen))


def _wait_for(condition, proc: subprocess.Popen, poll: float = 0.05) -> None:
    """Until ``condition()`` holds; fails if bringup ends first (no wall-time limit)."""
    while not condition():
        if proc.poll() is not None:
            raise AssertionError(f"bringup ended (exit {proc.returncode}) before the condition")
        time.sleep(poll)


def _freeze_node_until_bringup_ends(proc: subprocess.Popen, node: str, t_sim: float,
                                    timeout: float) -> tuple[dict[str, int], str]:
    """SIGSTOP ``node`` once the run reached ``t_sim`` s of simulated time, let bringup deal
    with it, then make sure the frozen node is gone. Returns the node pids and stderr."""
    seen = _wait_started(proc)
    pids = node_pids(proc.pid)
    _wait_sim_time(proc, seen, t_sim)
    os.kill(pids[node], signal.SIGSTOP)
    try:
        _, rest = proc.communicate(timeout=timeout)
    finally:
        if _alive(pids[node]):
            os.kill(pids[node], signal.SIGCONT)
            os.kill(pids[node], signal.SIGKILL)
    return pids, "".join(seen) + rest


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _stamps_ns(bag: Path, topic: str) -> np.ndarray:
    return np.array([t for t, _ in bag_decoded(bag, topic)], dtype=np.int64)


# ---------------------------------------------------------------------- a node dies


@pytest.fixture(scope="module")
def killed(env, tmp_path_factory):
    """Realtime, 3 s; the controller is SIGKILLed 1.5 s into the loop."""
    tmp = tmp_path_factory.mktemp("killed")
    proc = _bringup(tmp, env, "--duration", "3.0", "--mode", "realtime",
                    "--set", f"graph.torque_timeout={TIMEOUT}")
    seen = _wait_started(proc)
    pids = node_pids(proc.pid)
    _wait_sim_time(proc, seen, 1.5)
    os.kill(pids["controller"], signal.SIGKILL)
    _, rest = proc.communicate(timeout=90)
    (bag,) = (tmp / "bags").iterdir()
    result = json.loads((tmp / "result.json").read_text())
    return proc.returncode, "".join(seen) + rest, bag, result


def test_killed_controller_fails_the_run_naming_it_and_its_signal(killed):
    code, err, _, _ = killed
    assert code == 1, err
    assert "controller exited during the run with signal SIGKILL" in err, err



def test_plant_watchdog_applies_zero_torque_within_its_timeout_after_the_kill(killed):
    _, err, bag, result = killed
    faults = result["reports"]["plant"]["faults"]
    assert faults["watchdog_trips"] == 1, faults
    last_tau_step = int(_stamps_ns(bag, TAU).max() // 1_000_000)
    first = faults["watchdog_first_step"]
    # engaged by the silence it measured, not earlier: at least TIMEOUT of it, and the steps
    # since the last torque are about the silence over DT (the realtime plant steps once per
    # tick; on a loaded machine both the silence and the steps grow together, so the bound is
    # on their ratio, not on wall time)
    silence_s = faults["watchdog_silence_ms"] / 1e3
    assert silence_s >= TIMEOUT, faults
    assert last_tau_step < first <= last_tau_step + 3 * silence_s / DT + 50, (
        last_tau_step, first, silence_s)
    states = bag_decoded(bag, JS)
    effort = {t // 1_000_000: np.asarray(m.effort) for t, m in states}
    after = [effort[k] for k in sorted(effort) if k > first]  # state k+1 holds step k's torque
    assert len(after) >= 50, len(after)  # the grace let the safe steps reach the bag
    assert max(float(np.max(np.abs(e))) for e in after) == 0.0
    before = [effort[k] for k in sorted(effort) if 100 < k <= last_tau_step]
    assert max(float(np.max(np.abs(e))) for e in before) > 0.0  # a real command before
    warn = [
        m.status[0]
        for _, m in bag_decoded(bag, "/diagnostics")
        if m.status[0].name == "spacebot/plant" and "WATCHDOG" in m.status[0].message
    ]
    assert warn and warn[0].level == 1  # WARN


def test_bag_after_the_kill_reads_back_with_every_state_up_to_the_end(killed):
    _, _, bag, result = killed
    steps = result["reports"]["plant"]["steps"]
    js = _stamps_ns(bag, JS) // 1_000_000
    # every state the plant published, 0 .. steps-1, none lost
    assert np.array_equal(np.sort(js), np.arange(len(js))), js[:5]
    assert abs(len(js) - steps) <= 1
    tau = _stamps_ns(bag, TAU) // 1_000_000
    assert 1000 < tau.max() < steps  # the controller answered until the kill, not after
    counts = bag_counts(bag)
    assert abs(counts[GRAPH_TOPICS["base_pose"].name][1] - len(js)) <= 1
    pos = np.array([m.position for _, m in bag_decoded(bag, JS)])
    assert np.all(np.isfinite(pos))


def test_a_hung_controller_trips_the_watchdog_and_bringup_fails_naming_it(env, tmp_path):
    """SIGSTOP: the controller is alive but answers nothing (not even 'stop')."""
    proc = _bringup(tmp_path, env, "--duration", "12.0", "--mode", "realtime",
                    "--set", f"graph.torque_timeout={TIMEOUT}")
    pids, err = _freeze_node_until_bringup_ends(proc, "controller", 1.0, timeout=90)
    assert proc.returncode == 1, err
    limit = max(2.0, 20 * TIMEOUT)  # bringup's allowance (supervisor.torque_silent)
    assert f"controller: no torque for more than {limit:g} s (alive but silent" in err, err
    plant = json.loads((tmp_path / "result.json").read_text())["reports"]["plant"]
    faults = plant["faults"]
    assert faults["watchdog_trips"] == 1 and faults["watchdog_active"]
    # stopped before the end: the watchdog held the rest for the ~6 s bringup allows (in
    # steps: fewer than 6000 when a loaded machine makes the 1 ms timer skip periods)
    assert 1000 <= faults["watchdog_steps"] <= plant["steps"] - 500 < 12000 - 1000, faults
    assert not _alive(pids["controller"])


# ------------------------------------------------------------------ SIGINT / SIGTERM


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_to_bringup_stops_every_node_quickly_and_finalizes_the_bag(env, tmp_path, sig):
    proc = _bringup(tmp_path, env, "--duration", "30.0", "--mode", "realtime")
    seen = _wait_started(proc)
    pids = node_pids(proc.pid)
    assert set(pids) == {"plant", "planner", "controller", "recorder", "viewer"}, pids
    _wait_sim_time(proc, seen, 1.0)
    proc.send_signal(sig)
    # Every node gone, by bringup's own doing (it exits only after reaping them); how fast
    # is measured in bench/bench_faults.py, not asserted here (the suite runs at load 10).
    _, rest = proc.communicate(timeout=120)
    err = "".join(seen) + rest
    assert not any(_alive(p) for p in pids.values()), err
    assert proc.returncode == 130, err
    (bag,) = (tmp_path / "bags").iterdir()
    assert (bag / "metadata.yaml").is_file()
    js = _stamps_ns(bag, JS) // 1_000_000
    assert 500 < len(js) < 30_000
    assert np.array_equal(np.sort(js), np.arange(len(js)))
    counts = bag_counts(bag)
    # stopped mid-flight: topics may differ by the few messages in flight at the signal
    assert abs(counts[GRAPH_TOPICS["base_pose"].name][1] - len(js)) <= 20


# ---------------------------------------------------------------- non-finite torque


def test_nan_torques_from_a_foreign_publisher_are_refused_and_the_state_stays_finite(env, tmp_path):
    """A second publisher on torque_cmd answers every new state with NaN / inf torques,
    labelled as the real ones (so, if accepted, they would be integrated as fresh)."""
    from std_msgs.msg import Float64MultiArray

    from spacebot_ros.nodes.codec import LoopCodecs
    from spacebot_ros.params import load_params

    names = load_params([str(CONFIG)]).shared["robot.joint_names"]
    codec = LoopCodecs(names).torque
    bad = [np.full(len(names), np.nan), np.array([np.inf, 0.0, -np.inf, 1.0])]
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    live = LiveSubscriber(env, {})

    states: list[bytes] = []
    sent = [0]
    lock = threading.Lock()
    pub = live.node.create_publisher(Float64MultiArray, TAU, 100)

    def on_state(raw: bytes) -> None:
        sec = int(np.frombuffer(raw[4:8], "<i4")[0])
        nsec = int(np.frombuffer(raw[8:12], "<u4")[0])
        with lock:
            states.append(raw)
            if len(states) % 3 == 0:  # every third state: one in three steps attacked
                pub.publish(codec.encode(sec * 1_000_000_000 + nsec, bad[sent[0] % 2]))
                sent[0] += 1

    live.node.create_subscription(JointState, JS, on_state, 10000, raw=True)
    try:
        # A generous watchdog timeout: this test is about NaN refusal, not about a loaded
        # machine's scheduling gaps (which the watchdog would rightly report).
        # --no-domain-check: the foreign torque publisher is on the domain on purpose (the
        # busy-domain check rightly finds it)
        proc = _bringup(tmp_path, env, "--duration", "2.0", "--mode", "realtime", "--no-record",
                        "--set", "graph.torque_timeout=1.0", "--no-domain-check")
        _, err = proc.communicate(timeout=90)
    finally:
        live.close()
    assert proc.returncode == 0, err
    plant = json.loads((tmp_path / "result.json").read_text())["reports"]["plant"]
    faults = plant["faults"]
    assert sent[0] > 100
    # Every bad torque the plant took was refused. How many it took depends on the load: its
    # torque subscription keeps the latest sample only, so a real command arriving right after
    # a bad one replaces it before the plant reads it.
    assert 0 < faults["rejected_torques"] <= sent[0], (faults, sent[0])
    assert faults["watchdog_trips"] == 0
    assert np.all(np.isfinite(plant["final_q"])) and np.all(np.isfinite(plant["final_v"]))
    msgs = [deserialize_message(raw, JointState) for raw in states]
    assert len(msgs) > 1500
    assert all(np.all(np.isfinite(m.position)) and np.all(np.isfinite(m.velocity)) for m in msgs)
    # the real commands still drove the loop (how many steps were fresh depends on the load)
    timing = plant["timing"]
    assert timing["steps"] - timing["stale_steps"] > 100, timing


# ------------------------------------------------------------------- start-up checks


def _refused(
    tmp: Path, env: dict[str, str], *args: str, pre: str = ""
) -> subprocess.CompletedProcess:
    code = (
        f"import sys; {pre}\nfrom spacebot_ros.bringup import main\n"
        f"sys.exit(main({[*args, '-p', str(CONFIG), '--duration', '0.3']!r}))"
    )
    return subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60, cwd=ROOT
    )


def test_unwritable_bag_directory_is_refused_before_anything_starts(env, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    out = _refused(tmp_path, env, "--bag-root", str(blocker / "bags"))
    assert out.returncode == 2, out.stderr
    assert f"bag directory {blocker / 'bags'}" in out.stderr and "nothing was started" in out.stderr
    assert "starting plant" not in out.stderr
    out = _refused(tmp_path, env, "--bag-root", "/proc/spacebot_bags")  # read-only, even for root
    assert out.returncode == 2, out.stderr
    # the directory asked for is named first, then why (not just "/proc: No such file")
    assert "bag directory /proc/spacebot_bags cannot be written: " in out.stderr, out.stderr
    assert "(no new directory can be made in /proc)" in out.stderr


def test_missing_interface_package_is_refused_before_anything_starts(env, tmp_path):
    pre = "sys.modules['spacebot_msgs'] = None; sys.modules['spacebot_msgs.msg'] = None"
    out = _refused(tmp_path, env, "--bag-root", str(tmp_path / "bags"), pre=pre)
    assert out.returncode == 2, out.stderr
    assert "interface package spacebot_msgs is not importable" in out.stderr
    assert not (tmp_path / "bags").exists()


def test_domain_with_another_spacebot_graph_is_refused_before_anything_starts(env, tmp_path):
    import rclpy

    saved = {k: os.environ.get(k) for k in ("ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE")}
    os.environ.update({k: env[k] for k in saved})
    try:
        context = rclpy.Context()
        rclpy.init(context=context)
        squatter = rclpy.create_node("controller", context=context)  # as another graph's
    finally:
        for k, v in saved.items():
            os.environ.pop(k, None) if v is None else os.environ.__setitem__(k, v)
    try:
        out = _refused(tmp_path, env, "--bag-root", str(tmp_path / "bags"))
    finally:
        squatter.destroy_node()
        context.try_shutdown()
    assert out.returncode == 2, out.stderr
    assert f"ROS_DOMAIN_ID {env['ROS_DOMAIN_ID']} already has a spacebot graph or node: " in (
        out.stderr
    )
    assert "node controller" in out.stderr
    assert not (tmp_path / "bags").exists()


def test_a_hand_started_plant_on_the_domain_is_found_and_refused(env, tmp_path):
    """A plant started by hand (its own process, waiting for peers) on the same domain: the
    check finds it (by its node name or its endpoints) and nothing is started."""
    plant = subprocess.Popen(
        [sys.executable, "-m", "spacebot_ros.nodes.plant", "--ros-args", "--params-file",
         str(CONFIG)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        live = LiveSubscriber(env, {})
        try:  # until the plant is discoverable at all (it imports Pinocchio first)
            _wait_for(lambda: live.node.count_publishers(JS) > 0, plant)
        finally:
            live.close()
        out = _refused(tmp_path, env, "--bag-root", str(tmp_path / "bags"))
    finally:
        plant.kill()
        plant.wait(timeout=30)
    assert out.returncode == 2, out.stderr
    assert "already has a spacebot graph or node: " in out.stderr, out.stderr
    assert "/spacebot/joint_states" in out.stderr or "node plant" in out.stderr
    assert not (tmp_path / "bags").exists()


# -------------------------------------------------------- the nodes' checks, in process


class _Reached(Exception):
    """The finite input went on to the controller (its clock was set)."""


def _controller_inputs(**bad: float) -> dict[str, np.ndarray]:
    got = {"js": np.zeros(12), "twist": np.zeros(3), "pose": np.array([0, 0, 0, 1.0])}
    got["ref"] = np.zeros(12)
    for key, value in bad.items():
        got[key] = got[key].copy()
        got[key][1] = value
    return got


@pytest.mark.parametrize("key", ["js", "twist", "pose", "ref"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_controller_skips_and_counts_a_state_or_reference_with_a_non_finite_value(key, value):
    from types import SimpleNamespace

    pytest.importorskip("rclpy")
    from spacebot_ros.nodes.controller import ControllerNode

    def reached(_t_ns: int) -> None:
        raise _Reached

    from spacebot_ros.nodes.state_input import PlantStateInput

    node = SimpleNamespace(nonfinite=0, ctx=SimpleNamespace(sim_time=reached),
                           state=SimpleNamespace(finite=PlantStateInput.finite))
    ControllerNode.on_state(node, 5_000_000, _controller_inputs(**{key: value}))
    assert node.nonfinite == 1
    with pytest.raises(_Reached):  # the same set, finite, is computed
        ControllerNode.on_state(node, 5_000_000, _controller_inputs())
    assert node.nonfinite == 1


def test_plant_clips_torque_to_the_limit_and_counts_clipped_joint_steps():
    from types import SimpleNamespace

    pytest.importorskip("rclpy")
    from spacebot_ros.nodes.plant import PlantNode

    node = SimpleNamespace(limit=np.array([200.0, 200.0, 50.0, 50.0]), clipped=0)
    out = PlantNode.clip(node, np.array([250.0, -200.0, -80.0, 49.0]))
    assert np.array_equal(out, [200.0, -200.0, -50.0, 49.0])
    assert node.clipped == 2  # at the limit exactly is not clipped


# ------------------------------------------------------------------ SIGKILL of the recorder


def test_sigkilled_recorder_fails_the_run_and_bag_repair_recovers_what_it_wrote(env, tmp_path):
    proc = _bringup(tmp_path, env, "--duration", "20.0")  # lockstep: deterministic content
    seen = _wait_started(proc)
    pids = node_pids(proc.pid)
    (bag,) = (tmp_path / "bags").iterdir()
    # Kill once a few 1 MiB chunks are on disk (a condition, not a time: a loaded machine is
    # slower); the 20 s run writes ~16 MiB, so this is reached long before the end.
    _wait_for(lambda: sum(f.stat().st_size for f in bag.glob("*.mcap")) > 3 * 2**20, proc)
    os.kill(pids["recorder"], signal.SIGKILL)
    _, rest = proc.communicate(timeout=120)
    err = "".join(seen) + rest
    assert proc.returncode == 1, err
    assert "recorder" in err and "SIGKILL" in err, err
    assert not (bag / "metadata.yaml").exists()  # the writer never closed
    out = subprocess.run([sys.executable, "-m", "spacebot_ros.cli", "bag", "repair", str(bag)],
                         capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "recovered" in out.stdout
    js = _stamps_ns(bag, JS) // 1_000_000
    assert len(js) > 500, out.stdout
    # What was recovered is every state from the first, without a gap.
    assert np.array_equal(np.sort(js), np.arange(len(js)))
    assert f"{JS} {len(js)}" in out.stdout


# ------------------------------------------------------------------ a stalled graph


def test_a_stalled_lockstep_graph_is_a_named_failure_with_a_finalized_bag(env, tmp_path):
    """SIGSTOP the planner: the lockstep loop cannot advance. bringup sees no progress of
    simulated time for graph.progress_timeout, names the stall, stops everything and
    finalizes the bag: a failure with an exit status, never a hang."""
    proc = _bringup(tmp_path, env, "--duration", "20.0", "--set", "graph.progress_timeout=3.0")
    pids, err = _freeze_node_until_bringup_ends(proc, "planner", 0.5, timeout=300)
    assert proc.returncode == 1, err
    assert "the loop made no progress for 3 s (stalled at t = " in err, err
    (bag,) = (tmp_path / "bags").iterdir()
    assert (bag / "metadata.yaml").is_file(), err
    js = _stamps_ns(bag, JS) // 1_000_000
    assert 500 <= len(js) < 20_000 and np.array_equal(np.sort(js), np.arange(len(js)))
    assert not any(_alive(p) for n, p in pids.items() if n != "planner")


# ------------------------------------------------------------- a recorder that falls behind


def test_a_recorder_stalled_for_a_second_and_a_half_loses_nothing(env, tmp_path):
    """The loop's state keeps 5 s of history and the batches 20 s: a recorder frozen
    (SIGSTOP) for 1.5 s in a realtime run catches up, and the bag holds every step of every
    plant topic (the run exits 0)."""
    proc = _bringup(tmp_path, env, "--duration", "4.0", "--mode", "realtime")
    seen = _wait_started(proc)
    pids = node_pids(proc.pid)
    _wait_sim_time(proc, seen, 1.0)
    os.kill(pids["recorder"], signal.SIGSTOP)
    time.sleep(1.5)  # the fault itself: 1.5 s without the recorder
    os.kill(pids["recorder"], signal.SIGCONT)
    _, rest = proc.communicate(timeout=300)
    err = "".join(seen) + rest
    assert proc.returncode == 0, err
    (bag,) = (tmp_path / "bags").iterdir()
    assert len(_stamps_ns(bag, JS)) == 4000
    assert len(_stamps_ns(bag, "/spacebot/momentum")) == 4000


def test_a_bag_short_of_messages_says_exactly_which_steps_it_is_missing(env, tmp_path):
    """The recorder is frozen (SIGSTOP) for longer than the publishers' 1 s of history, in a
    realtime run of the previous wiring (the state on loop_state to the recorder): messages
    are lost. The run fails, and metadata.yaml and the summary name
    the missing steps of every per-step topic, exactly those absent from the bag."""
    import yaml

    proc = _bringup(tmp_path, env, "--duration", "6.0", "--mode", "realtime",
                    "--set", "/**:graph.batch_steps=0")  # batches keep 20 s: no loss here
    seen = _wait_started(proc)
    pids = node_pids(proc.pid)
    _wait_sim_time(proc, seen, 1.0)
    os.kill(pids["recorder"], signal.SIGSTOP)
    time.sleep(2.5)  # the fault itself: 2.5 s without the recorder (> 1 s of history)
    os.kill(pids["recorder"], signal.SIGCONT)
    _, rest = proc.communicate(timeout=300)
    err = "".join(seen) + rest
    assert proc.returncode == 1, err
    (bag,) = (tmp_path / "bags").iterdir()
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    missing = json.loads(meta["rosbag2_bagfile_information"]["custom_data"]["spacebot.missing"])
    steps = missing["steps"]
    js = missing["topics"][JS]
    assert js["missing"] > 0, missing
    have = set((_stamps_ns(bag, JS) // 1_000_000).tolist())
    absent = sorted(set(range(steps)) - have)
    assert js["missing"] == len(absent)
    assert [a for a, _ in js["ranges"]] == [a for a in absent if a - 1 not in absent][:20]
    assert f"{JS}: {len(absent)} of {steps} steps missing" in err, err


def test_a_running_node_refuses_every_parameter_change_use_sim_time_included(env):
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    plant = subprocess.Popen(
        [sys.executable, "-m", "spacebot_ros.nodes.plant", "--ros-args", "--params-file",
         str(CONFIG)], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    live = LiveSubscriber(env, {})
    try:
        client = AsyncParameterClient(live.node, "plant")
        _wait_for(lambda: client.services_are_ready(), plant)
        for param in (Parameter("use_sim_time", value=True),
                      Parameter("integrator.substeps", value=7)):
            future = client.set_parameters([param])
            _wait_for(future.done, plant)
            (result,) = future.result().results
            assert not result.successful, param.name
            assert "fixed for the run" in result.reason or "read-only" in result.reason.lower()
        got = client.get_parameters(["use_sim_time"])
        _wait_for(got.done, plant)
        assert got.result().values[0].bool_value is False
    finally:
        live.close()
        plant.kill()
        plant.wait(timeout=30)


def test_ctrl_c_to_the_whole_process_group_stops_cleanly_and_warns_once(env, tmp_path):
    """A terminal's Ctrl-C signals every process of the group: each node gets SIGINT itself
    and then bringup's 'stop'. The plant answers once (one 'stopped at step' warning)."""
    proc = _bringup(tmp_path, env, "--duration", "30.0", session=True)
    seen = _wait_started(proc)
    _wait_sim_time(proc, seen, 1.0)
    os.killpg(proc.pid, signal.SIGINT)
    _, rest = proc.communicate(timeout=120)
    err = "".join(seen) + rest
    assert proc.returncode == 130, err
    assert err.count("stopped at step") == 1, err
    (bag,) = (tmp_path / "bags").iterdir()
    assert (bag / "metadata.yaml").is_file()


def test_a_failure_message_ends_cleanly_when_the_node_wrote_nothing():
    from spacebot_ros.bringup.processes import Child

    quiet = Child("controller", None)
    assert quiet.explain("controller exited with signal SIGKILL") == (
        "controller exited with signal SIGKILL")  # no dangling colon
    quiet.lines.append("boom")
    assert quiet.explain("controller exited") == "controller exited:\n    [controller] boom"


def test_a_node_whose_teardown_hangs_leaves_with_its_own_status_and_says_where() -> None:
    """After its final report a node's teardown is bounded (runtime.bound_teardown): a hang
    there ends the process with the node's exit code and its Python stacks on stderr, instead
    of holding bringup until it kills the node."""
    code = ("import time\nfrom spacebot_ros.nodes.runtime import bound_teardown\n"
            "bound_teardown(0.3, 3)\n"
            "def stuck_in_teardown():\n    time.sleep(600)\n"
            "stuck_in_teardown()\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=300, cwd=ROOT)
    assert proc.returncode == 3, proc.stderr
    assert "teardown did not finish within 0.3 s" in proc.stderr
    assert "stuck_in_teardown" in proc.stderr  # the stack shows where it hung
