"""spacebot_ros: SIL bench for reactionless control of a free-floating space robot.

One BLAS thread per process. Every matrix here is tiny (at most tens of rows), so OpenBLAS's
helper threads never speed anything up, but a process that loads numpy and scipy holds two
pools of them, which spin after each call: measured, a simulator run on a 2-core machine used
1.5-2x its wall time in CPU, the second core burnt by the spinning helpers and taken from the
other sweep worker or node. ``OPENBLAS_NUM_THREADS=1`` is set (unless the user set it) before
numpy loads here and in every process started from here (the graph's nodes; Dask's nanny sets
it for its workers anyway); if numpy was loaded first, its pools are limited through
threadpoolctl.
"""

import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
if "numpy" in sys.modules and os.environ["OPENBLAS_NUM_THREADS"] == "1":
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")

__version__ = "0.1.0"
