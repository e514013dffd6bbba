"""Real-time scheduling of the loop nodes (graph.rt_priority)."""

from __future__ import annotations

import os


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
