"""Campaign tasks batched (issue 16): short runs share a task, every run keeps its own row, and a batch whose task
fails is run again one run per task, so only the run that failed gets the error."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq

from ftgc_codegen.campaign import from_dict, run_campaign, runner
from ftgc_codegen.scenarios.base import Scenario, SimResult, register


class WorkerGone(BaseException):
    """Not an Exception: execute() does not catch it, so the task fails, as it does when a worker dies."""


def _quick(duration_s: float = 1.0, n: float = 0.0) -> SimResult:
    if n == 23:
        raise WorkerGone("the worker went away")
    return SimResult({"t_s": np.zeros(1)}, {"riccati_fallbacks": 0, "n_squared": float(n) ** 2})


register(Scenario("campaign-test-quick", "test only: a run of no time", _quick, 1.0, accepts=("n",),
                  defaults={"n": 0.0}))
SIZES: list[int] = []  # runs per task (module level: the task function is pickled by reference)
_REAL = runner.execute_batch


def counted(runs):
    SIZES.append(len(runs))
    return _REAL(runs)


def test_batch_size_follows_the_runs_wall():
    assert runner.batch_size([], 100, 2) == 1  # nothing known: one run
    assert runner.batch_size([0.1] * 5, 100, 2) == min(runner.BATCH_MAX, int(runner.BATCH_TARGET_S / 0.1))
    assert runner.batch_size([5.0], 100, 2) == 1  # long runs: one per task
    assert runner.batch_size([0.01], 6, 2) == 1  # the tail stays short, so the workers finish together


def test_short_runs_are_batched_and_a_failed_batch_is_retried_one_by_one(tmp_path, monkeypatch):
    from dask.distributed import Client, LocalCluster

    SIZES.clear()
    sizes = SIZES
    monkeypatch.setattr(runner, "execute_batch", counted)
    c = from_dict({"campaign": {"name": "quick", "scenario": "campaign-test-quick", "success": "n_squared < 1e9"},
                   "parameters": {"n": [float(i) for i in range(60)]}})
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address="127.0.0.1:0") as cl, \
            Client(cl) as client:
        s = run_campaign(c, tmp_path, client=client, progress=False, report=False)
    rows = {r["p.n"]: r for r in pq.read_table(tmp_path / "results.parquet").to_pylist()}
    assert s.executed == 60 and sorted(rows) == [float(i) for i in range(60)]
    assert max(sizes) > 1 and len(sizes) < 60, sizes  # batched ...
    assert sum(sizes) > 60  # ... and the batch holding run 23 ran again, one run per task
    assert [n for n, r in rows.items() if r["outcome"] == "error"] == [23.0]
    assert "the worker went away" in rows[23.0]["error"]
    assert all(r["m.n_squared"] == n * n and r["cpu_s"] >= 0 for n, r in rows.items() if n != 23.0)
