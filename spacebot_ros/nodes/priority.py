"""Real-time scheduling of the loop nodes (graph.rt_priority), made so it cannot starve a machine.

Measured on a 2-core machine at load 5 with SCHED_FIFO 80 on every thread of the three loop
nodes (DDS threads included): the recorder and the launcher starved, a lockstep run hung for
minutes with two DDS threads at FIFO 80 taking 90 % of the CPU. So, when a priority is asked
for (realtime runs only; lockstep never needs one):

* only the nodes on the torque's path get it (``graph.rt_nodes``: plant and controller by
  default; the pipelined planner may lag a step), and of those the loop thread alone
  (``graph.rt_threads: loop``) or every thread, DDS's receive threads included (``all``);
  the recorder, the viewer and everything else stay under the normal scheduler;
* a node takes it only once its endpoints have matched, never during its imports or
  discovery: there a thread computes for seconds without blocking and the budget below
  killed it (``--priority 80`` used to end the controller, recorder and viewer with SIGXCPU
  before they matched: they inherited bringup's SCHED_FIFO and its budget at fork). Every
  FIFO thread here is set with SCHED_RESET_ON_FORK, so no child inherits it;
* RLIMIT_RTTIME bounds how long that thread may run without blocking (``RT_BUDGET_US``); when
  it is exceeded the kernel sends SIGXCPU and the thread drops back to SCHED_OTHER at once,
  with a warning, instead of holding a core;
* bringup takes a priority one above the nodes' for its own supervision, so a stalled graph is
  still seen and stopped.
"""

from __future__ import annotations

import os
import resource
import signal
from collections.abc import Callable

# A loop step costs < 1 ms of CPU; a FIFO thread that computes for 200 ms without sleeping is
# not a loop any more (a PSO iteration is ~12 ms). Past RT_KILL_US the kernel kills the node
# (should the demotion handler not get to run): bringup then names it; nothing hangs.
RT_BUDGET_US = 200_000
RT_KILL_US = 2_000_000


def thread_ids() -> list[int]:
    """Every thread of this process (Linux: /proc/self/task)."""
    try:
        return sorted(int(t) for t in os.listdir("/proc/self/task"))
    except OSError:
        return [0]


def set_realtime_priority(
    priority: int, on_demoted: Callable[[str], None] | None = None, all_threads: bool = False
) -> str | None:
    """SCHED_FIFO at ``priority`` for the calling thread (``all_threads``: every thread of the
    process as it is now), under an RLIMIT_RTTIME budget, reset on fork.

    Returns None on success, else why not. ``on_demoted(reason)`` is called (from the signal
    handler, in the main thread) if the budget ran out and the threads went back to
    SCHED_OTHER.
    """
    if priority <= 0:
        return "not requested"
    tids = thread_ids() if all_threads else [0]
    try:
        _, hard = resource.getrlimit(resource.RLIMIT_RTTIME)
        if hard == resource.RLIM_INFINITY or hard > RT_KILL_US:
            hard = RT_KILL_US
        soft = min(RT_BUDGET_US, hard)
        resource.setrlimit(resource.RLIMIT_RTTIME, (soft, hard))

        def demote(_signum: int, _frame: object) -> None:
            drop_realtime_priority(thread_ids())  # threads started since inherited it too
            if on_demoted is not None:
                on_demoted(
                    f"a real-time thread ran {soft / 1000:g} ms without blocking "
                    "(RLIMIT_RTTIME): real-time priority dropped, the run goes on under the "
                    "normal scheduler"
                )

        signal.signal(signal.SIGXCPU, demote)
        policy = os.SCHED_FIFO | getattr(os, "SCHED_RESET_ON_FORK", 0)
        for tid in tids:
            try:
                os.sched_setscheduler(tid, policy, os.sched_param(priority))
            except ProcessLookupError:  # a thread that ended meanwhile
                continue
    except (OSError, AttributeError, ValueError) as exc:
        drop_realtime_priority(tids if "tids" in locals() else [0])
        return f"SCHED_FIFO {priority} refused ({exc})"
    return None


def drop_realtime_priority(tids: list[int] | None = None) -> None:
    """Back to SCHED_OTHER (the calling thread, or the threads ``tids``)."""
    for tid in tids or [0]:
        try:
            os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
        except OSError:
            pass


def current_policy(tid: int = 0) -> str:
    """'fifo', 'rr' or 'other', of the calling thread (or thread ``tid``)."""
    policy = os.sched_getscheduler(tid) & ~getattr(os, "SCHED_RESET_ON_FORK", 0)
    return {os.SCHED_FIFO: "fifo", os.SCHED_RR: "rr"}.get(policy, "other")
