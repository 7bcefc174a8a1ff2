"""The benchmark command (issue 6): every figure present, written to bench.json and the README table.

No timing is judged here (the benchmark is the only place that does); these tests check that the figures exist,
that the correctness figures printed beside them are what they say (the sequence solved again gives the same
residual and iteration count), that a ratio is the quotient of its figures, and that the README table carries
this run's figures, rewritten between its markers and nowhere else.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from ftgc_codegen import bench
from ftgc_codegen.riccati_standalone import build, care_residual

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


def _replay(n: int, m: int, steps: int) -> tuple[float, float]:
    """The bench's drifting sequence solved again, warm, by the same solver: (worst numpy-recomputed residual,
    mean iterations of the warm calls), the two correctness figures the bench prints."""
    As, B, Q, R = bench.drifting_sequence(n, m, steps, seed=n)
    s = build([(n, m)]).solver(n, m)
    ws = s.new_ws()
    res, its = [], []
    for A in As:
        assert s.care(A, B, Q, R, ws) >= 0
        res.append(care_residual(A, B, Q, R, ws.P))
        its.append(ws.iterations)
    return max(res), float(np.mean(its[1:]))


def test_riccati_figures_json_and_readme(tmp_path: Path, capsys) -> None:
    readme = _readme(tmp_path)
    steps = 40
    doc = bench.run(steps=steps, repeat=1, out=tmp_path, riccati_only=True, readme=readme)
    printed = capsys.readouterr().out
    assert json.loads((tmp_path / "bench.json").read_text()) == json.loads(json.dumps(doc))  # what it returns
    assert set(doc["machine"]) == {"cpu", "cores", "loadavg"} and "load average" in printed
    rows = _rows(doc)
    for n in (4, 7):
        for what in ("C warm (per call)", "C cold (per call)", "C warm (loop mean)", "ctypes warm (per call)",
                     "Python warm (runtime style)", "C residual [rel]"):
            r = rows[(PRIMARY, n, what)]
            assert r["median"] is not None and r["min"] <= r["median"] <= r["max"], r
            assert f"{what:<28}" in printed
        assert rows[("-O2", n, "C warm (per call)")]["median"] is not None
        warm = rows[(PRIMARY, n, "C warm (per call)")]
        # the correctness figures are what they say: the same sequence solved again gives them
        worst, mean_its = _replay(n, 3, steps)
        assert rows[(PRIMARY, n, "C residual [rel]")]["max"] == pytest.approx(worst, rel=1e-12) and worst <= 1e-10
        assert f"iters mean {mean_its:.2f}, status<0: 0" == warm["note"]
        scipy = rows[("python", n, "scipy solve_continuous_are")]
        assert float(re.search(r"P_scipy\|\| ([0-9.e+-]+)", scipy["note"]).group(1)) <= 1e-8
        # a ratio is the quotient of the two figures it names
        assert rows[("ratio", n, "scipy / C warm")]["median"] == pytest.approx(scipy["median"] / warm["median"])
        if bench_has_slycot():
            sly = rows[("python", n, "slycot sb02md (G given)")]
            assert rows[("ratio", n, "slycot / C warm")]["median"] == pytest.approx(sly["median"] / warm["median"])
    text = readme.read_text()
    assert text.startswith("# title\n\nbefore\n\n<!-- bench:start -->")
    assert text.endswith("<!-- bench:end -->\n\nafter\n")
    assert "old table" not in text and "| figure | n, m | median | target |" in text
    # the table carries this run's figures, each beside its SPEC target
    w7 = rows[(PRIMARY, 7, "C warm (per call)")]["median"]
    assert f"| {PRIMARY} C warm (per call) | 7, 3 | {w7:.3g} us | <= 8 us |" in text
    r4 = rows[(PRIMARY, 4, "C residual [rel]")]["max"]
    assert f"| {PRIMARY} C residual [rel] (max) | 4, 3 | {r4:.2g} | <= 1e-10 |" in text


@pytest.mark.slow
def test_full_bench_has_every_figure(tmp_path: Path) -> None:
    """The whole of make bench (rebuilds every model from clean: ~1 min)."""
    doc = bench.run(steps=40, repeat=1, out=tmp_path)
    rows = _rows(doc)
    for key in (("build", 0, "all models from clean [s]"), ("build", 0, "no-op rebuild [s]"),
                ("b747", 0, "controller step per call [us]"), ("b747", 0, "b747-approach wall [s]")):
        r = rows[key]
        assert r["min"] <= r["median"] <= r["max"], key
    sim_s = float(re.match(r"(\d+) s simulated", rows[("b747", 0, "b747-approach wall [s]")]["note"]).group(1))
    assert rows[("ratio", 0, "approach real time / wall")]["median"] == pytest.approx(
        sim_s / rows[("b747", 0, "b747-approach wall [s]")]["median"], rel=0.01)  # sim_s is printed rounded


def test_issue16_figures_are_side_by_side_and_ratios_are_quotients():
    """The C-stepped and Python-stepped flights of one bench run: both measured, bitwise equal, the ratio their
    quotient; --help and list beside the numpy import (no timing judged)."""
    from ftgc_codegen import bench_perf

    rows, flight = bench_perf.flight_rows(2, duration_s=20.0)
    rows += bench_perf.cli_rows(1)
    r = {w: (med, note) for _, _, _, w, med, _, _, note in rows}
    assert r["approach flight, C-stepped [s]"][1] == "bitwise equal to the Python-stepped: True"
    ratio = r["approach flight Python / C"][0]
    assert ratio == pytest.approx(r["approach flight, Python-stepped [s]"][0] / r["approach flight, C-stepped [s]"][0])
    numpy_s = r["python -c 'import numpy' [s]"][0]
    assert r["list / import numpy"][0] == pytest.approx(r["ftgc-gen list [s]"][0] / numpy_s)
    assert flight > 0 and all(np.isfinite(v[0]) for v in r.values())
    elsewhere = {("ratio", w, 0) for w in ("sim end to end / flight", "campaign runs/min / ideal",
                                           "campaign runs/min, workers up / ideal",
                                           "campaign runs/min / ideal (turbulent landings)")}
    assert set(bench_perf.TARGETS) <= {("ratio", w, 0) for w in r} | elsewhere
