"""The sweep's results directory: one row per case, written as each case finishes.

Layout of DIR::

    sweep.json          spec (text and parsed), package versions, git revision, cases
    cases/<id>.parquet  one file per finished case (written to a temporary name, then renamed,
                        so a kill never leaves half a row)
    results.parquet     every finished row (pyarrow), rewritten after each case
    results.csv         the same rows as CSV

Resuming reads ``cases/``: a case whose id (the hash of its resolved parameters) is there is
finished and is not run again. The whole table is rebuilt from ``cases/`` after each row, so
it stays readable whatever interrupts the sweep.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
from collections.abc import Iterable
from importlib import metadata
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from spacebot_ros.sweep.spec import SweepSpec

VERSIONED = ("spacebot_ros", "numpy", "pin", "dask", "distributed", "pyarrow", "rosbags",
             "matplotlib")
FIRST = ("case_id", "index", "preset", "status", "message")


def versions() -> dict[str, str | None]:
    """Installed versions of what computes and stores the rows."""
    out: dict[str, str | None] = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def _atomic_write(path: Path, write) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    write(tmp)
    os.replace(tmp, path)


class ResultStore:
    """Rows of one results directory: what is finished, and appending new ones."""

    def __init__(self, out: str | Path) -> None:
        self.dir = Path(out)
        self.cases_dir = self.dir / "cases"
        self.rows: dict[str, dict[str, Any]] = {}

    def open(self, spec: SweepSpec, extra: dict[str, Any]) -> None:
        """Create DIR, load finished rows, write sweep.json."""
        from spacebot_ros.runinfo import git_revision

        self.cases_dir.mkdir(parents=True, exist_ok=True)
        self.rows = {r["case_id"]: r for r in self._read_fragments()}
        info = {
            "spec": spec.as_json(), "versions": versions(), "git_revision": git_revision(),
            "updated_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "case_ids": [c.case_id for c in spec.cases], **extra,
        }
        text = json.dumps(info, indent=2, sort_keys=True, default=str)
        _atomic_write(self.dir / "sweep.json", lambda p: p.write_text(text))

    def _read_fragments(self) -> Iterable[dict[str, Any]]:
        for path in sorted(self.cases_dir.glob("*.parquet")):
            yield from pq.read_table(path).to_pylist()

    def finished(self) -> set[str]:
        return set(self.rows)

    def append(self, row: dict[str, Any]) -> None:
        """Store one finished case and rewrite the table files."""
        table = pa.Table.from_pylist([row])
        _atomic_write(self.cases_dir / f"{row['case_id']}.parquet",
                      lambda p: pq.write_table(table, p))
        self.rows[row["case_id"]] = row
        self.write_tables()

    def table(self) -> pa.Table:
        """All rows in case order; columns the union over rows (missing ones are null)."""
        rows = sorted(self.rows.values(), key=lambda r: (r.get("index", 0), r["case_id"]))
        names: list[str] = [c for c in FIRST if any(c in r for r in rows)]
        for r in rows:
            names += [k for k in r if k not in names]
        return pa.Table.from_pylist([{k: r.get(k) for k in names} for r in rows])

    def write_tables(self) -> None:
        table = self.table()
        _atomic_write(self.dir / "results.parquet", lambda p: pq.write_table(table, p))
        _atomic_write(self.dir / "results.csv", lambda p: pacsv.write_csv(table, p))


def read_rows(out: str | Path) -> list[dict[str, Any]]:
    """Every finished row of a results directory, in case order."""
    store = ResultStore(out)
    store.rows = {r["case_id"]: r for r in store._read_fragments()}
    return store.table().to_pylist()


def read_info(out: str | Path) -> dict[str, Any]:
    path = Path(out) / "sweep.json"
    return json.loads(path.read_text()) if path.is_file() else {}
