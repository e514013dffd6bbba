"""spacebot_ros: SIL bench for reactionless control of a free-floating space robot.

One BLAS thread per process. The matrices here are small (PSO's scoring, the largest, is
61 x 150 per candidate), so a second BLAS thread gains little, but a process that loads numpy
and scipy holds two OpenBLAS pools whose helper threads spin after calls: measured, a
simulator run on a 2-core machine used 1.5-2x its wall time in CPU, the second core burnt
and taken from the graph's other nodes or another run. ``OPENBLAS_NUM_THREADS=1`` is set
(unless the user set it) before numpy loads here, and every process started from here
inherits it (the graph's nodes; Dask's nanny sets it for its workers anyway); if numpy was
loaded first, its pools are limited through threadpoolctl.
"""

import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
if "numpy" in sys.modules and os.environ["OPENBLAS_NUM_THREADS"] == "1":
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")

__version__ = "0.1.0"
