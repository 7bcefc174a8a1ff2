"""Run a campaign on Dask: a LocalCluster of processes by default, or an existing scheduler.

The client builds every model the campaign's scenarios need (once, before submitting: build writes libraries
atomically), submits the runs not yet in the results, and streams each finished run into the result store.
A run that raises, returns non-finite metrics or kills its worker becomes a row with the error; the campaign goes on.
"""

from __future__ import annotations

import datetime as _dt
import json
import logging
import sys
import time
from pathlib import Path
from typing import Any

from ..errors import FtgcError
from .criteria import Criteria
from .spec import Campaign, Run
from .store import FolderLock, ResultStore
from .summary import Summary
from .worker import execute

FLUSH_ROWS = 8  # rows per part file ...
FLUSH_S = 5.0  # ... or this long since the last one, whichever comes first


def outcome(criteria: Criteria, error: str, metrics: dict[str, Any]) -> tuple[str, str]:
    """('success' | 'failure' | 'error', error message): criteria that cannot be evaluated make an error."""
    if error:
        return "error", error
    try:
        return ("success" if criteria.evaluate(metrics) else "failure"), ""
    except FtgcError as exc:
        return "error", str(exc)


def own_metrics(metrics: dict[str, Any], suffix: str, suffixes: list[str]) -> dict[str, Any]:
    """One controller's metrics from a call that flew several: its suffix stripped, the others' dropped."""
    if not suffix:
        return metrics
    out = {}
    for k, v in metrics.items():
        if k.endswith(suffix):
            out[k[: -len(suffix)]] = v
        elif not any(k.endswith(s) for s in suffixes):
            out.setdefault(k, v)  # shared by all controllers
    return out


def make_row(c: Campaign, run: Run, res: dict[str, Any], text_params: set[str]) -> dict[str, Any]:
    """The flat table row of one run: identity, parameters (p.*), metrics (m.*), outcome, timing."""
    run_error = res.get("error", "")
    metrics = own_metrics(res.get("metrics", {}), run.metrics_suffix, [k.metrics_suffix for k in c.controllers])
    oc, err = outcome(c.success, run_error, metrics)
    row: dict[str, Any] = {"key": run.key, "index": run.index, "campaign": c.name, "scenario": run.scenario,
                           "controller": run.controller, "damage": run.damage,
                           "kwargs": json.dumps(run.kwargs, sort_keys=True), "duration_s": run.duration_s}
    for k, v in run.params.items():
        # one type per column across part files: text where any value of the parameter is text
        row[f"p.{k}"] = str(v) if k in text_params else float(v)
    for k, v in metrics.items():
        row[f"m.{k}"] = float(v) if isinstance(v, int) and not isinstance(v, bool) else v
    row.update(outcome=oc, success=oc == "success", error=err, run_error=run_error,
               wall_s=float(res.get("wall_s", 0.0)), worker=res.get("worker", ""),
               finished_utc=_dt.datetime.now(_dt.timezone.utc).isoformat())
    return row


def metrics_of(row: dict[str, Any]) -> dict[str, Any]:
    return {k[2:]: v for k, v in row.items() if k.startswith("m.") and v is not None}


def reevaluate(c: Campaign, rows: list[dict[str, Any]]) -> None:
    """Outcomes under the campaign's current criteria (editing the criteria needs no rerun)."""
    for r in rows:
        oc, err = outcome(c.success, r.get("run_error") or "", metrics_of(r))
        r.update(outcome=oc, success=oc == "success", error=err)


def _text_params(c: Campaign) -> set[str]:
    return {k for r in c.runs for k, v in r.params.items() if isinstance(v, (str, bool))}


def build_models(c: Campaign) -> None:
    from ..build import build

    for m in c.models:
        build(m)


def _client(scheduler: str | None, workers: int, connect_timeout_s: float) -> tuple[Any, Any]:
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout=f"{connect_timeout_s}s"), None
        except (OSError, TimeoutError) as exc:
            raise FtgcError(f"cannot reach the Dask scheduler at {scheduler}: {exc}") from None
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_campaign(c: Campaign, out: Path, *, scheduler: str | None = None, workers: int = 2,
                 limit: int | None = None, progress: bool = True, client: Any = None,
                 report: bool = True, connect_timeout_s: float = 15.0, retry_errors: bool = False,
                 gtm_data: Path | None = None) -> Summary:
    """Execute the runs of ``c`` not yet in ``out``/results.parquet (at most ``limit`` of them) and report.
    ``gtm_data``: NASA's GTM tables, given to every run whose scenario takes them (not part of a run's key)."""
    out = Path(out)
    store = ResultStore(out)
    order = {r.key: r.index for r in c.runs}
    with FolderLock(out):
        done = store.keys(with_run_errors=not retry_errors)
        todo = [r for r in c.runs if r.key not in done]
        skipped = len(c.runs) - len(todo)
        if limit is not None:  # a limit counts scenario calls: the rows of one call are made together
            calls = list(dict.fromkeys(r.call_key or r.key for r in todo))[:limit]
            keep = set(calls)
            todo = [r for r in todo if (r.call_key or r.key) in keep]
        t0 = time.perf_counter()
        n_workers = 0
        if todo:
            build_models(c)
            own = client is None
            cluster = None
            if own:
                client, cluster = _client(scheduler, workers, connect_timeout_s)
            try:
                n_workers = _n_workers(client)
                _execute(c, todo, client, store, progress, gtm_data)
            finally:
                if own:
                    client.close()
                    if cluster is not None:
                        cluster.close()
        wall = time.perf_counter() - t0
        store.consolidate(order)
        rows = [r for r in store.read() if r["key"] in order]
    remaining = len(c.runs) - len(rows)
    reevaluate(c, rows)
    counts: dict[str, dict[str, int]] = {}
    for r in rows:
        d = counts.setdefault(r["controller"], {"success": 0, "failure": 0, "error": 0})
        d[r["outcome"]] += 1
    s = Summary(c.name, out, total=len(c.runs), skipped=skipped, executed=len(todo), remaining=remaining,
                wall_s=wall, workers=n_workers, counts=counts)
    if report and rows:
        from .survivability import write_report

        s.report = write_report(c, rows, out, s)
    return s


def _n_workers(client: Any) -> int:
    try:
        return len(client.scheduler_info(n_workers=-1).get("workers", {}))
    except TypeError:  # older distributed: no n_workers argument
        return len(client.scheduler_info().get("workers", {}))


def _execute(c: Campaign, todo: list[Run], client: Any, store: ResultStore, progress: bool,
             gtm_data: Path | None = None) -> None:
    from dask.distributed import as_completed
    from tqdm import tqdm

    text = _text_params(c)
    calls: dict[str, list[Run]] = {}  # one task per call: controllers flown by one call share it
    for r in todo:
        calls.setdefault(r.call_key or r.key, []).append(r)
    first = [rs[0] for rs in calls.values()]
    # task keys carry the call key, so the scheduler's dashboard and logs name the run
    from ..registry import trees

    user = [str(t.models) for t in trees() if not t.shipped]
    # where the worker finds the models and the data: the same as this client's (paths, not part of the run key)
    where = {"models_dir": user[0] if user else None, "gtm_data": str(gtm_data) if gtm_data is not None else None}
    futures = client.map(execute, [{**r.to_dict(), **where} for r in first], key=[f"ftgc-run-{k}" for k in calls],
                         pure=False)
    fut_runs = {f.key: calls[f.key.removeprefix("ftgc-run-")] for f in futures}
    buf: list[dict[str, Any]] = []
    last = time.monotonic()
    errors = 0
    bar = tqdm(total=len(todo), desc=c.name, unit="run", file=sys.stderr, disable=not progress, dynamic_ncols=True)
    try:
        for fut in as_completed(futures):
            runs = fut_runs[fut.key]
            if fut.status == "finished":
                res = fut.result()
            else:  # the task itself failed: the worker died (crash in C, out of memory) or could not unpickle
                exc = fut.exception()
                res = {"error": f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"[:500],
                       "metrics": {}, "wall_s": 0.0}
            buf.extend(make_row(c, run, res, text) for run in runs)
            fut.release()
            bar.update(len(runs))
            errors += sum(b["outcome"] == "error" for b in buf[-len(runs):])
            bar.set_postfix_str(f"{errors} errors", refresh=False)
            if len(buf) >= FLUSH_ROWS or time.monotonic() - last > FLUSH_S:
                store.append(buf)
                buf, last = [], time.monotonic()
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    finally:
        store.append(buf)  # whatever finished before an interrupt is kept
        bar.close()
