"""Results on disk: one Parquet row per run, streamed as small part files, consolidated at the end.

A part file is written to a temporary name and renamed (os.replace), so a killed campaign leaves only whole parts;
the next start reads results.parquet plus every part, skips the runs whose keys are there, and consolidates.
A lock file keeps two campaign processes from writing the same folder at once.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .adapter import CampaignError

RESULTS = "results.parquet"
PARTS = "parts"


def _cell(v: Any) -> Any:
    return json.dumps(v, sort_keys=True) if isinstance(v, (dict, list)) else v


def _table(rows: list[dict[str, Any]]) -> pa.Table:
    """Columns from the union of the rows' keys (Table.from_pylist would take the first row's keys only, and an
    error row first in a batch would drop every metric column of the rest)."""
    cols = list(dict.fromkeys(k for r in rows for k in r))
    return pa.Table.from_pydict({k: [_cell(r.get(k)) for r in rows] for k in cols})


class ResultStore:
    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self.parts = self.folder / PARTS
        self._n = 0

    @property
    def results(self) -> Path:
        return self.folder / RESULTS

    def _files(self) -> list[Path]:
        files = [self.results] if self.results.exists() else []
        return files + (sorted(self.parts.glob("part-*.parquet")) if self.parts.exists() else [])

    def read(self) -> list[dict[str, Any]]:
        """Every stored row (the latest one wins for a key: a retried run replaces its error), flat columns."""
        tables = []
        for f in self._files():
            try:
                tables.append(pq.read_table(f))
            except (OSError, pa.ArrowInvalid) as exc:
                raise CampaignError(f"results file {f} is unreadable ({exc}); move it away to rerun its runs") from None
        if not tables:
            return []
        rows = pa.concat_tables(tables, promote_options="permissive").to_pylist()
        return list({r["key"]: r for r in rows}.values())  # files are read oldest first; dict keeps first position

    def keys(self, with_run_errors: bool = True) -> set[str]:
        """Keys of the stored runs; without those whose run failed (to retry them) when with_run_errors is False."""
        latest: dict[str, bool] = {}
        for f in self._files():
            try:
                t = pq.read_table(f, columns=[c for c in ("key", "run_error") if c in pq.read_schema(f).names])
            except (OSError, pa.ArrowInvalid) as exc:
                raise CampaignError(f"results file {f} is unreadable ({exc}); move it away to rerun its runs") from None
            errs = t.column("run_error").to_pylist() if "run_error" in t.column_names else [""] * t.num_rows
            latest.update(zip(t.column("key").to_pylist(), (bool(e) for e in errs)))
        return {k for k, failed in latest.items() if with_run_errors or not failed}

    def append(self, rows: list[dict[str, Any]]) -> Path | None:
        if not rows:
            return None
        self.parts.mkdir(parents=True, exist_ok=True)
        table = _table(rows)
        self._n += 1
        name = f"part-{time.time_ns():020d}-{os.getpid()}-{self._n:05d}.parquet"
        tmp = self.parts / f".{name}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, self.parts / name)
        return self.parts / name

    def consolidate(self, order: dict[str, int] | None = None) -> Path | None:
        """Merge everything into results.parquet (rows in campaign order where known), then drop the parts."""
        parts = sorted(self.parts.glob("part-*.parquet")) if self.parts.exists() else []
        if not parts:
            if self.parts.exists() and not any(self.parts.iterdir()):
                self.parts.rmdir()
            return self.results if self.results.exists() else None
        rows = self.read()
        if order:
            rows.sort(key=lambda r: (order.get(r["key"], len(order)), r["key"]))
        table = _table(rows)
        tmp = self.folder / f".{RESULTS}.tmp{os.getpid()}"
        pq.write_table(table, tmp)
        os.replace(tmp, self.results)
        for p in parts:  # a kill here only leaves duplicates, which read() drops
            p.unlink(missing_ok=True)
        try:
            self.parts.rmdir()
        except OSError:  # not empty: another writer's temporary file
            pass
        return self.results


class FolderLock:
    """An exclusive lock on an output folder (a file holding the owner's pid; a dead owner's lock is taken over)."""

    def __init__(self, folder: Path) -> None:
        self.path = Path(folder) / ".campaign.lock"

    def __enter__(self) -> FolderLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                try:
                    pid = int(self.path.read_text().strip() or 0)
                except (OSError, ValueError):
                    pid = 0
                if pid and _alive(pid):
                    raise CampaignError(f"{self.path.parent} is in use by campaign process {pid}; "
                                        "wait for it or give another --out") from None
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(str(os.getpid()))
            return self
        raise CampaignError(f"could not lock {self.path.parent}")

    def __exit__(self, *exc: object) -> None:
        self.path.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
