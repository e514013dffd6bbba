"""Real-time scheduling of the loop nodes (graph.rt_priority), made so it cannot starve a machine.

Measured on a 2-core machine at load 5 with SCHED_FIFO 80 on every thread of the three loop
nodes (DDS threads included): the recorder and the launcher starved, a lockstep run hung for
minutes with two DDS threads at FIFO 80 taking 90 % of the CPU. So, when a priority is asked
for (realtime runs only; lockstep never needs one):

* only the thread that runs the loop (the executor's, the caller's) gets SCHED_FIFO; DDS's own
  threads stay under the normal scheduler, and so do the recorder and everything else;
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


def set_realtime_priority(
    priority: int, on_demoted: Callable[[str], None] | None = None
) -> str | None:
    """SCHED_FIFO at ``priority`` for the calling thread only, under an RLIMIT_RTTIME budget.

    Returns None on success, else why not. ``on_demoted(reason)`` is called (from the signal
    handler, in the main thread) if the budget ran out and the thread went back to SCHED_OTHER.
    """
    if priority <= 0:
        return "not requested"
    try:
        _, hard = resource.getrlimit(resource.RLIMIT_RTTIME)
        if hard == resource.RLIM_INFINITY or hard > RT_KILL_US:
            hard = RT_KILL_US
        soft = min(RT_BUDGET_US, hard)
        resource.setrlimit(resource.RLIMIT_RTTIME, (soft, hard))

        def demote(_signum: int, _frame: object) -> None:
            drop_realtime_priority()
            if on_demoted is not None:
                on_demoted(
                    f"the loop thread ran {soft / 1000:g} ms without blocking (RLIMIT_RTTIME): "
                    "real-time priority dropped, the run goes on under the normal scheduler"
                )

        signal.signal(signal.SIGXCPU, demote)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError, ValueError) as exc:
        return f"SCHED_FIFO {priority} refused ({exc})"
    return None


def drop_realtime_priority() -> None:
    """Back to SCHED_OTHER (the calling thread)."""
    try:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    except OSError:
        pass


def current_policy() -> str:
    """'fifo', 'rr' or 'other', of the calling thread."""
    policy = os.sched_getscheduler(0)
    return {os.SCHED_FIFO: "fifo", os.SCHED_RR: "rr"}.get(policy, "other")
