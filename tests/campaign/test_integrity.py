"""Campaign results on disk (issue 13, groups 6 and 9): page checksums refuse a corrupt file by name, criteria are
bounded where the file is loaded, a failure after the runs loses no finished row, another campaign's results are
never mixed in, and stale report pictures are removed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from core.corrupt import silent_flip

from ftgc_codegen.campaign import CampaignError, CriteriaError, ResultStore, from_dict, run_campaign
from ftgc_codegen.campaign.criteria import Criteria
from ftgc_codegen.scenarios.base import Scenario, SimResult, register


def test_a_flipped_data_page_is_refused_by_name(tmp_path: Path) -> None:
    s = ResultStore(tmp_path)
    rows = [{"key": f"k{i}", "run_error": "", "m.x": 0.34 + 0.01 * i} for i in range(8)]
    s.append(rows)
    s.consolidate()
    silent_flip(s.results, "m.x")
    with pytest.raises(CampaignError, match=rf"results file {s.results} is unreadable or corrupt \(.*CRC.*\); "
                                            "move it away to rerun its runs"):
        s.read()


def test_a_foreign_parquet_file_without_a_key_column_is_refused_by_name(tmp_path: Path) -> None:
    s = ResultStore(tmp_path)
    s.parts.mkdir(parents=True)
    foreign = s.parts / "part-00000000000000000001-1-00001.parquet"
    pq.write_table(pa.table({"x": [1.0]}), foreign)
    for read in (s.read, s.keys):
        with pytest.raises(CampaignError, match=rf"results file {foreign} is not a campaign results file "
                                                r"\(no key column\); move it away"):
            read()


@pytest.mark.parametrize("text, message", [
    ("'ab'*99999999999999 == 'c'", "arithmetic on text"),  # the issue: crashed after the runs, every row lost
    ("-" * 1990 + "x < 1", "nested deeper than 40 levels"),  # the issue: RecursionError
    ("(" * 60 + "x" + ")" * 60 + " < 1", "nested deeper than 40 levels"),
    ("not " * 100 + "x", "nested deeper than 40 levels"),
    (" and ".join(["x < 1"] * 200), "more than 500 terms"),
    ("x" * 2001, "longer than 2000 characters"),
])
def test_criteria_are_bounded_where_they_are_loaded(text: str, message: str) -> None:
    with pytest.raises(CriteriaError, match=message):
        Criteria(text)


def test_arithmetic_on_a_text_metric_is_an_error_not_a_memory_bomb() -> None:
    c = Criteria("mode * 99999999999999 == 'c'")
    with pytest.raises(CriteriaError, match="arithmetic needs numbers, got str and int"):
        c.evaluate({"mode": "ab"})


def _steady(duration_s: float = 1.0, k: float = 1.0) -> SimResult:
    return SimResult({"t_s": np.zeros(1)}, {"err": 0.1 * k, "mode": "ok"})


register(Scenario("campaign-test-steady", "test only: one metric, k scales it", _steady, 1.0, accepts=("k",),
                  defaults={"k": 1.0}))


@pytest.fixture(scope="module")
def thread_client():
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cl, \
            Client(cl) as client:
        yield client


def _campaign(name: str = "steady", report: dict | None = None) -> object:
    return from_dict({"campaign": {"name": name, "scenario": "campaign-test-steady", "success": "err < 0.25"},
                      "parameters": {"k": [1.0, 2.0, 3.0, 4.0]}, "report": report or {}})


def test_a_failure_after_the_runs_loses_no_finished_row(tmp_path: Path, thread_client, monkeypatch) -> None:
    from ftgc_codegen.campaign import runner

    real = runner.make_row

    def flaky(c, run, res, text):
        if run.index == 1:
            raise MemoryError("made up for the test")
        return real(c, run, res, text)

    monkeypatch.setattr(runner, "make_row", flaky)
    s = run_campaign(_campaign(), tmp_path, client=thread_client, progress=False)
    rows = {r["key"]: r for r in ResultStore(tmp_path).read()}
    assert s.executed == 4 and len(rows) == 4  # every finished run has its row
    bad = next(r for r in rows.values() if r["index"] == 1)
    assert bad["outcome"] == "error" and "making the row failed: MemoryError" in bad["error"]
    assert sorted(r["outcome"] for r in rows.values()) == ["error", "failure", "failure", "success"]


def test_another_campaigns_results_are_never_mixed_in(tmp_path: Path, thread_client) -> None:
    run_campaign(_campaign("first"), tmp_path, client=thread_client, progress=False)
    n = len(pq.read_table(tmp_path / "results.parquet"))
    with pytest.raises(CampaignError, match=rf"{tmp_path} holds the results of another campaign \('first', 4 rows\); "
                                            "give this one another --out, or move them away"):
        run_campaign(_campaign("second"), tmp_path, client=thread_client, progress=False)
    assert len(pq.read_table(tmp_path / "results.parquet")) == n  # untouched


def test_report_typos_are_refused_before_the_runs(tmp_path: Path, thread_client) -> None:
    for key, value in (("worst_by", "err_typo"), ("histograms", ["err", "mdoe"])):
        c = _campaign(report={key: value})
        with pytest.raises(CampaignError, match=rf"\[report\] {key}: '(err_typo|mdoe)' is not a metric of scenario "
                                                "'campaign-test-steady'; metrics: err, mode"):
            run_campaign(c, tmp_path / key, client=thread_client, progress=False)
        assert not (tmp_path / key / "results.parquet").exists()  # refused before any run


def test_a_report_only_run_checks_the_report_against_the_stored_metrics(tmp_path: Path, thread_client) -> None:
    run_campaign(_campaign(), tmp_path, client=thread_client, progress=False)
    with pytest.raises(CampaignError, match=r"\[report\] worst_by: 'nope' is not a metric"):
        run_campaign(_campaign(report={"worst_by": "nope"}), tmp_path, limit=0, progress=False)


def test_stale_report_pictures_are_removed(tmp_path: Path, thread_client) -> None:
    run_campaign(_campaign(report={"histograms": ["err"]}), tmp_path, client=thread_client, progress=False)
    assert (tmp_path / "hist_err.png").exists()
    (tmp_path / "hist_gone.png").write_bytes(b"an earlier report's picture")
    run_campaign(_campaign(report={"histograms": ["err"]}), tmp_path, limit=0, progress=False)
    assert (tmp_path / "hist_err.png").exists() and not (tmp_path / "hist_gone.png").exists()
