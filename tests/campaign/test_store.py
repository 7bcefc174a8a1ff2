"""The result store: part files with differing columns, latest row wins, keys for restart and retry."""

from __future__ import annotations

from pathlib import Path

from ftgc_codegen.campaign import ResultStore


def test_an_error_row_first_does_not_drop_the_other_rows_metrics(tmp_path: Path) -> None:
    s = ResultStore(tmp_path)
    s.append([{"key": "a", "outcome": "error", "run_error": "boom"},
              {"key": "b", "outcome": "success", "run_error": "", "m.x": 1.5, "m.ok": True}])
    s.append([{"key": "c", "outcome": "success", "run_error": "", "m.x": 2, "p.name": "z"}])
    rows = {r["key"]: r for r in s.read()}
    assert rows["b"]["m.x"] == 1.5 and rows["b"]["m.ok"] is True and rows["c"]["m.x"] == 2.0
    assert rows["a"]["m.x"] is None
    assert s.keys() == {"a", "b", "c"} and s.keys(with_run_errors=False) == {"b", "c"}
    s.consolidate({"c": 0, "b": 1, "a": 2})
    assert [r["key"] for r in s.read()] == ["c", "b", "a"] and not s.parts.exists()


def test_a_retried_row_replaces_the_error(tmp_path: Path) -> None:
    s = ResultStore(tmp_path)
    s.append([{"key": "a", "outcome": "error", "run_error": "stale build"}])
    s.append([{"key": "a", "outcome": "success", "run_error": "", "m.x": 3.0}])
    assert [r["outcome"] for r in s.read()] == ["success"] and s.keys(with_run_errors=False) == {"a"}
