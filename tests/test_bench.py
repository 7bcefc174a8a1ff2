"""The benchmark command (issue 6): every figure present, written to bench.json and the README table.

No timing is judged here (the benchmark is the only place that does); these tests check that the figures exist,
that the correctness figures printed beside them hold (residuals, agreement with scipy), and that the README
table is rewritten between its markers and nowhere else.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ftgc_codegen import bench

PRIMARY = bench.PRIMARY_OPT


def bench_has_slycot() -> bool:
    try:
        import slycot  # noqa: F401
    except ImportError:
        return False
    return True


def _rows(doc: dict) -> dict:
    return {(r["build"], r["n"], r["what"]): r for r in doc["rows"]}


def _readme(tmp: Path) -> Path:
    p = tmp / "README.md"
    p.write_text("# title\n\nbefore\n\n<!-- bench:start -->\nold table\n<!-- bench:end -->\n\nafter\n")
    return p


def test_riccati_figures_json_and_readme(tmp_path: Path, capsys) -> None:
    readme = _readme(tmp_path)
    bench.main(["--riccati-only", "--steps", "40", "--repeat", "1", "--out", str(tmp_path), "--readme", str(readme)])
    printed = capsys.readouterr().out
    doc = json.loads((tmp_path / "bench.json").read_text())
    assert set(doc["machine"]) == {"cpu", "cores", "loadavg"} and "load average" in printed
    rows = _rows(doc)
    for n in (4, 7):
        for what in ("C warm (per call)", "C cold (per call)", "C warm (loop mean)", "ctypes warm (per call)",
                     "Python warm (runtime style)", "C residual [rel]"):
            r = rows[(PRIMARY, n, what)]
            assert r["median"] is not None and r["min"] <= r["median"] <= r["max"], r
        assert rows[("-O2", n, "C warm (per call)")]["median"] is not None
        assert "status<0: 0" in rows[(PRIMARY, n, "C warm (per call)")]["note"]
        assert rows[(PRIMARY, n, "C residual [rel]")]["max"] <= 1e-10
        assert rows[("python", n, "scipy solve_continuous_are")]["median"] > 0
        assert rows[("ratio", n, "scipy / C warm")]["median"] > 0
        if bench_has_slycot():
            assert rows[("ratio", n, "slycot / C warm")]["median"] > 0
    text = readme.read_text()
    assert text.startswith("# title\n\nbefore\n\n<!-- bench:start -->")
    assert text.endswith("<!-- bench:end -->\n\nafter\n")
    assert "old table" not in text and "| figure | n, m | median | target |" in text
    assert f"| {PRIMARY} C warm (per call) | 7, 3 |" in text and "<= 8 us" in text and "<= 1e-10" in text


@pytest.mark.slow
def test_full_bench_has_every_figure(tmp_path: Path) -> None:
    """The whole of make bench (rebuilds every model from clean: ~1 min)."""
    doc = bench.main(["--steps", "40", "--repeat", "1", "--out", str(tmp_path)])
    rows = _rows(doc)
    for key in (("build", 0, "all models from clean [s]"), ("build", 0, "no-op rebuild [s]"),
                ("b747", 0, "controller step per call [us]"), ("b747", 0, "b747-approach wall [s]"),
                ("ratio", 0, "approach real time / wall")):
        assert rows[key]["median"] > 0, key
