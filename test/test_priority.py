"""Real-time priority that cannot starve the machine (nodes/priority.py)."""

import os
import subprocess
import sys

import pytest

CHILD = r"""
import os, sys, time
from spacebot_ros.nodes.priority import current_policy, set_realtime_priority
said = []
why = set_realtime_priority(10, said.append)
if why:
    print("REFUSED", why); sys.exit(0)
print("POLICY", current_policy(), flush=True)
t0 = time.process_time()
while not said and time.process_time() - t0 < 5.0:   # compute without ever blocking
    pass
print("DEMOTED", bool(said), current_policy(), round(time.process_time() - t0, 3), flush=True)
"""


def test_a_fifo_loop_thread_that_never_blocks_is_demoted_within_its_budget():
    out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    if out.stdout.startswith("REFUSED"):
        pytest.skip("SCHED_FIFO not permitted here: " + out.stdout)
    lines = dict(line.split(" ", 1) for line in out.stdout.splitlines())
    assert lines["POLICY"] == "fifo"
    demoted, policy, cpu = lines["DEMOTED"].split()
    assert demoted == "True" and policy == "other"
    assert float(cpu) < 5.0  # the budget (0.2 s of CPU) ended it, not the 5 s guard


def _in_child(code: str) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh Python; skip where it printed REFUSED (no SCHED_FIFO here)."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr
    if out.stdout.startswith("REFUSED"):
        pytest.skip("SCHED_FIFO not permitted here")
    return out


def test_only_the_calling_thread_gets_the_priority():
    code = (
        "import os, threading\n"
        "from spacebot_ros.nodes.priority import set_realtime_priority\n"
        "t = threading.Thread(target=lambda: __import__('time').sleep(2)); t.start()\n"
        "why = set_realtime_priority(10)\n"
        "flag = getattr(os, 'SCHED_RESET_ON_FORK', 0)\n"
        "pols = {int(x): os.sched_getscheduler(int(x)) & ~flag\n"
        "        for x in os.listdir('/proc/self/task')}\n"
        "print('REFUSED' if why else sorted(pols.values()))\n"
    )
    out = _in_child(code)
    assert out.stdout.strip() == str(sorted([os.SCHED_OTHER, os.SCHED_FIFO]))


def test_all_threads_gets_every_thread_of_the_process():
    code = (
        "import os, threading, time\n"
        "from spacebot_ros.nodes.priority import current_policy, set_realtime_priority, "
        "thread_ids\n"
        "ts = [threading.Thread(target=time.sleep, args=(2,)) for _ in range(3)]\n"
        "[t.start() for t in ts]\n"
        "why = set_realtime_priority(10, all_threads=True)\n"
        "print('REFUSED' if why else sorted({current_policy(t) for t in thread_ids()}), "
        "len(thread_ids()))\n"
    )
    out = _in_child(code)
    policies, count = out.stdout.rsplit(" ", 1)
    assert policies == "['fifo']" and int(count) >= 4


def test_a_child_of_a_fifo_process_starts_under_the_normal_scheduler():
    """bringup supervises at FIFO: the nodes it starts must not inherit it (nor its budget,
    which killed them with SIGXCPU during their imports)."""
    code = (
        "import os, subprocess, sys\n"
        "from spacebot_ros.nodes.priority import set_realtime_priority\n"
        "why = set_realtime_priority(10)\n"
        "child = 'import os; print(os.sched_getscheduler(0))'\n"
        "print('REFUSED' if why else subprocess.run([sys.executable, '-c', child], "
        "capture_output=True, text=True).stdout.strip())\n"
    )
    out = _in_child(code)
    assert int(out.stdout.strip()) == os.SCHED_OTHER


def test_a_realtime_graph_with_priority_80_runs_to_the_end(tmp_path):
    """--priority 80 used to end the controller, recorder and viewer with SIGXCPU before their
    peers matched (they inherited bringup's FIFO and budget). Now the loop nodes take it once
    matched, the recorder and viewer never: the run completes and the bag is whole."""
    from graph_helpers import graph_env, run_bringup
    from test_graph import _require_ros

    from spacebot_ros.bringup.options import realtime_priority_allowed

    _require_ros()
    if realtime_priority_allowed(80):
        pytest.skip("SCHED_FIFO not permitted here")
    run = run_bringup(tmp_path, "--duration", "2.0", "--mode", "realtime", "--priority", "80",
                      env=graph_env())
    assert run.returncode == 0, run.explain()
    assert "SIGXCPU" not in run.stderr
    reports = run.result["reports"]
    assert set(reports) >= {"plant", "planner", "controller", "recorder", "viewer"}
    assert all(r["exit_code"] == 0 for r in reports.values())
