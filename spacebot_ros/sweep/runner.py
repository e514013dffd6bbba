"""Run a sweep's cases on Dask (``dask.distributed``) and store each row as it finishes.

The embedded default is a ``LocalCluster`` with one single-threaded worker process per core
(the simulator is pure Python + Pinocchio, so processes, not threads, give the speed-up), no
dashboard. ``scheduler="tcp://HOST:8786"`` runs the same cases on an existing cluster
(dask-scheduler/dask-worker, dask-jobqueue, Kubernetes): each task carries its validated
parameters (file texts included), so workers need the package, not the spec's files.

Losing nothing: a task whose worker dies is rescheduled by the scheduler on another worker
(the nanny restarts the dead one); a case that raises or diverges is a row, never a failed
task; Ctrl-C cancels the pending tasks and keeps every row already written.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

from spacebot_ros.sweep.case import STATUS_OK, failed_row, run_case
from spacebot_ros.sweep.results import ResultStore
from spacebot_ros.sweep.spec import Case, SweepSpec

OnRow = Callable[[dict[str, Any], Any], None]  # (row, dask client)


@dataclass
class SweepOutcome:
    """What one invocation did."""

    total: int
    skipped: int
    ran: int
    failed: int
    wall_time: float
    interrupted: bool = False

    @property
    def cases_per_minute(self) -> float:
        return 60.0 * self.ran / self.wall_time if self.wall_time > 0 else 0.0


class ProgressBar:
    """One self-overwriting line: done/total, failures, elapsed and ETA from the rate so far."""

    def __init__(self, total: int, stream: TextIO | None = None, width: int = 30) -> None:
        self.total, self.done, self.failed = total, 0, 0
        self.stream = stream if stream is not None else sys.stderr
        self.width, self.start = width, time.perf_counter()
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    @staticmethod
    def _clock(seconds: float) -> str:
        s = int(round(seconds))
        return f"{s // 3600:d}:{s // 60 % 60:02d}:{s % 60:02d}"

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        elapsed = time.perf_counter() - self.start
        eta = elapsed / self.done * (self.total - self.done) if self.done else 0.0
        fill = int(self.width * self.done / max(self.total, 1))
        line = (f"[{'#' * fill}{'.' * (self.width - fill)}] {self.done}/{self.total} cases"
                f"  {self.failed} not ok  elapsed {self._clock(elapsed)}  ETA {self._clock(eta)}")
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        if self.tty and self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def local_cluster(workers: int):
    """The embedded cluster: one worker process per core, one thread each, no dashboard."""
    from dask.distributed import LocalCluster

    return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                        dashboard_address=None, silence_logs=40,
                        scheduler_kwargs={"dashboard": False})


def _task(case: Case, bag_root: str | None) -> dict[str, Any]:
    """The task a worker runs (module-level so Dask pickles it by reference)."""
    return run_case(case, bag_root)


def run_sweep(spec: SweepSpec, out: str | Path, *, workers: int | None = None,
              scheduler: str | None = None, client: Any = None, bags: bool = False,
              on_row: OnRow | None = None, progress: TextIO | None = None) -> SweepOutcome:
    """Run every case of ``spec`` not yet in ``out``; rows are stored as cases finish.

    ``client``: an existing ``dask.distributed.Client`` (tests, notebooks); else one is made
    for ``scheduler`` or for an embedded LocalCluster of ``workers`` processes (default: one
    per core). ``on_row(row, client)`` is called after each row is stored.
    """
    from dask.distributed import Client, as_completed

    store = ResultStore(out)
    store.open(spec, {"bags": bags, "scheduler": scheduler or "local"})
    done = store.finished()
    todo = [c for c in spec.cases if c.case_id not in done]
    skipped = len(spec.cases) - len(todo)
    start = time.perf_counter()
    outcome = SweepOutcome(len(spec.cases), skipped, 0, 0, 0.0)
    if not todo:
        return outcome
    bag_root = str(Path(out).resolve() / "bags") if bags else None
    cluster = None
    own_client = client is None
    if own_client:
        if scheduler:
            client = Client(scheduler)
        else:
            cluster = local_cluster(workers or os.cpu_count() or 1)
            client = Client(cluster)
    bar = ProgressBar(len(todo), progress)
    cases = {f"sweep-case-{case.case_id}": case for case in todo}
    futures = [client.submit(_task, case, bag_root, key=f"sweep-case-{case.case_id}",
                             pure=False) for case in todo]
    try:
        for future in as_completed(futures):
            try:
                row = future.result()
            except Exception as exc:  # noqa: BLE001 - e.g. KilledWorker: it killed workers
                row = failed_row(cases[future.key], f"{type(exc).__name__}: {exc}")
            store.append(row)
            outcome.ran += 1
            ok = row["status"] == STATUS_OK
            outcome.failed += 0 if ok else 1
            bar.update(ok)
            if on_row is not None:
                on_row(row, client)
    except KeyboardInterrupt:
        outcome.interrupted = True
        client.cancel(futures)
    finally:
        outcome.wall_time = time.perf_counter() - start
        if own_client:
            client.close()
            if cluster is not None:
                cluster.close()
    return outcome
