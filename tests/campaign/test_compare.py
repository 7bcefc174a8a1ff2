"""Two results folders side by side (campaign/compare.py, `ftgc-gen campaign --compare`): pairing by parameters,
won/lost runs against the rows read by hand, and the exact McNemar p against SciPy's binomial test."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from scipy.stats import binomtest

from ftgc_codegen.campaign import load_campaign
from ftgc_codegen.campaign.compare import compare, markdown, mcnemar_exact, pair
from ftgc_codegen.campaign.store import ResultStore
from ftgc_codegen.cli import main
from ftgc_codegen.errors import FtgcError

from .conftest import APPROACH_HEAD, write

FILE = APPROACH_HEAD + """[parameters]
aileron = [1.0, 0.8, 0.6]
thrust = [1.0, 0.5]
[report]
dispersion_by = "thrust"
[report.criteria]
soft = "touchdown_sink_rate_mps <= 2"
"""


def _rows(sinks: dict[tuple[float, float], float | None], key: str) -> list[dict]:
    return [{"key": f"{key}{a}{t}", "controller": "default", "p.aileron": a, "p.thrust": t,
             "outcome": "error" if s is None else "success", "m.riccati_fallbacks": 0.0,
             "m.touchdown_sink_rate_mps": s} for (a, t), s in sinks.items()]


@pytest.mark.parametrize("won, lost", [(0, 0), (1, 0), (6, 4), (12, 11), (9, 1), (0, 7), (20, 3)])
def test_mcnemar_exact_is_the_binomial_test(won: int, lost: int) -> None:
    ref = 1.0 if won + lost == 0 else binomtest(won, won + lost, 0.5).pvalue
    assert mcnemar_exact(won, lost) == pytest.approx(ref, rel=1e-12)
    with pytest.raises(ValueError):
        mcnemar_exact(-1, 2)


def test_runs_are_paired_by_parameters_and_counted_as_the_rows_say(tmp_path: Path) -> None:
    c = load_campaign(write(tmp_path, FILE))
    a = _rows({(1.0, 1.0): 1.0, (0.8, 1.0): 2.5, (0.6, 1.0): 3.0, (1.0, 0.5): 1.5, (0.8, 0.5): None}, "a")
    b = _rows({(1.0, 1.0): 2.2, (0.8, 1.0): 1.9, (0.6, 1.0): 1.0, (1.0, 0.5): 1.4, (0.6, 0.5): 1.0}, "b")
    pairs, only_a, only_b = pair(c, a, b)  # keys differ (other code): pairing is by parameters
    assert len(pairs) == 4 and (only_a, only_b) == (1, 1)
    got = {(x.criterion, x.group): x for x in compare(c, a, b)}
    soft = got[("soft", "1.0")]
    assert (soft.pairs, soft.met_a, soft.met_b) == (3, 1, 2)
    assert soft.won == ["aileron=0.8", "aileron=0.6"] and soft.lost == ["aileron=1"]
    assert soft.p == pytest.approx(binomtest(2, 3, 0.5).pvalue)
    half = got[("soft", "0.5")]  # the error row of A is unpaired (its B twin is missing): one pair, unchanged
    assert (half.pairs, half.met_a, half.met_b, half.won, half.lost) == (1, 1, 1, [], [])
    assert got[("success", "1.0")].won == [] and got[("success", "1.0")].met_b == 3
    text = "\n".join(markdown(c, a, b, "main", "variant"))
    assert "only in A: 1, only in B: 1" in text
    assert "| soft | default | 1.0 | 3 | 1 | 2 | 2 | 1 |" in text and "aileron=0.8; aileron=0.6" in text


def test_the_cli_compares_two_folders_and_refuses_empty_ones(tmp_path: Path, capsys) -> None:
    f = write(tmp_path, FILE)
    for name, sinks in (("a", {(1.0, 1.0): 2.5, (0.8, 1.0): 1.0}), ("b", {(1.0, 1.0): 1.5, (0.8, 1.0): 1.2})):
        ResultStore(tmp_path / name).append(_rows(sinks, name))
    assert main(["campaign", str(f), "--out", str(tmp_path / "a"), "--compare", str(tmp_path / "b"), "--json"]) == 0
    got = {(x["criterion"], x["group"]): x for x in json.loads(capsys.readouterr().out)}
    assert got[("soft", "1.0")]["won"] == ["aileron=1"] and got[("soft", "1.0")]["lost"] == []
    (tmp_path / "empty").mkdir()
    assert main(["campaign", str(f), "--out", str(tmp_path / "a"), "--compare", str(tmp_path / "empty")]) == 2
    assert "no results in" in capsys.readouterr().err
    assert main(["campaign", str(f), "--compare", str(tmp_path / "b"), "--list"]) == 2
    with pytest.raises(FtgcError):
        from ftgc_codegen.commands.campaign import _compare

        _compare(load_campaign(f), tmp_path / "nowhere", tmp_path / "b", False)
