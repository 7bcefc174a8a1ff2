"""Results on disk: one Parquet row per run, streamed as small part files, consolidated at the end.

A part file is written to a temporary name, flushed to disk and renamed (os.replace), so a killed campaign leaves
only whole parts; the next start reads results.parquet plus every part, skips the runs whose keys are there, and
consolidates. Every file is written with Parquet page checksums (CRC32) and read with them verified, so a corrupt
file is refused by name instead of read. A lock (flock on .campaign.lock, released by the kernel when its process
dies, so never stale) keeps two campaign processes from writing the same folder at once.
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
_MOVE = "move it away to rerun its runs"


def _write(table: pa.Table, path: Path) -> None:
    """Write with page checksums, on disk (fsync) before the caller renames it into place."""
    with open(path, "wb") as fh:
        pq.write_table(table, fh, write_page_checksum=True)
        fh.flush()
        os.fsync(fh.fileno())


def _read(f: Path, columns: list[str] | None = None) -> pa.Table:
    """One results file, its page checksums verified; a foreign or corrupt file is refused by name."""
    try:
        names = pq.read_schema(f).names
        if "key" not in names:
            raise CampaignError(f"results file {f} is not a campaign results file (no key column); {_MOVE}")
        cols = None if columns is None else [c for c in columns if c in names]
        return pq.read_table(f, columns=cols, page_checksum_verification=True)
    except (OSError, pa.ArrowException) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CampaignError(f"results file {f} is unreadable or corrupt ({first}); {_MOVE}") from None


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
        files = self._files()
        tables = [_read(f) for f in files]
        if not tables:
            return []
        try:
            rows = pa.concat_tables(tables, promote_options="permissive").to_pylist()
        except pa.ArrowException as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise CampaignError(f"results files in {self.folder} have conflicting columns ({first}); {_MOVE}") from None
        return list({r["key"]: r for r in rows}.values())  # files are read oldest first; dict keeps first position

    def keys(self, with_run_errors: bool = True) -> set[str]:
        """Keys of the stored runs; without those whose run failed (to retry them) when with_run_errors is False."""
        latest: dict[str, bool] = {}
        for f in self._files():
            t = _read(f, ["key", "run_error"])
            errs = t.column("run_error").to_pylist() if "run_error" in t.column_names else [""] * t.num_rows
            latest.update(zip(t.column("key").to_pylist(), (bool(e) for e in errs)))
        return {k for k, failed in latest.items() if with_run_errors or not failed}

    def campaigns(self) -> dict[str, int]:
        """Campaign name -> number of stored rows (a folder holds one campaign's results)."""
        out: dict[str, int] = {}
        for f in self._files():
            t = _read(f, ["key", "campaign"])
            names = t.column("campaign").to_pylist() if "campaign" in t.column_names else [None] * t.num_rows
            for n in names:
                out[str(n)] = out.get(str(n), 0) + 1
        return out

    def append(self, rows: list[dict[str, Any]]) -> Path | None:
        if not rows:
            return None
        self.parts.mkdir(parents=True, exist_ok=True)
        table = _table(rows)
        self._n += 1
        name = f"part-{time.time_ns():020d}-{os.getpid()}-{self._n:05d}.parquet"
        tmp = self.parts / f".{name}.tmp"
        _write(table, tmp)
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
        _write(table, tmp)
        os.replace(tmp, self.results)
        for p in parts:  # a kill here only leaves duplicates, which read() drops
            p.unlink(missing_ok=True)
        try:
            self.parts.rmdir()
        except OSError:  # not empty: another writer's temporary file
            pass
        return self.results


class FolderLock:
    """An exclusive lock on an output folder: flock on .campaign.lock, which holds the owner's pid for the message.
    The kernel releases it when the owner exits or dies, so there is no stale lock to take over (and no race in
    taking one over); the file itself stays."""

    def __init__(self, folder: Path) -> None:
        self.path = Path(folder) / ".campaign.lock"
        self._fd = -1

    def __enter__(self) -> FolderLock:
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.pread(fd, 32, 0).decode(errors="replace").strip()
            os.close(fd)
            raise CampaignError(f"{self.path.parent} is in use by campaign process {owner or '(starting)'}; "
                                "wait for it or give another --out") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        self._fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self._fd >= 0:
            os.ftruncate(self._fd, 0)
            os.close(self._fd)  # releases the flock
            self._fd = -1
