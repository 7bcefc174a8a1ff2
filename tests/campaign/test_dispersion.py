"""The report's dispersion table: the normal-fit figures against SciPy and sampling, the table on known rows."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import norm

from ftgc_codegen.campaign import load_campaign
from ftgc_codegen.campaign.dispersion import dispersions, markdown, normal_outside, sd_for_all_inside

from .conftest import APPROACH_HEAD, CAMPAIGNS, write


@pytest.mark.parametrize("mean, sd, lo, hi", [(0.0, 1.0, -1.0, 1.0), (1.7, 8.85, -5.0, 5.0),
                                              (1.5, 0.98, -math.inf, 2.0), (525.0, 359.0, 150.0, 900.0),
                                              (0.0, 1.0, -9.0, 9.0), (3.0, 0.5, -math.inf, 2.0)])
def test_normal_outside_is_scipys_and_what_sampling_finds(mean: float, sd: float, lo: float, hi: float) -> None:
    p = normal_outside(mean, sd, lo, hi)
    # independent route 1: SciPy's normal distribution (relative: the 9-sigma case is 2e-19)
    ref = norm.cdf(lo, mean, sd) + norm.sf(hi, mean, sd)
    assert p == pytest.approx(ref, rel=1e-9, abs=1e-300)
    # independent route 2: the fraction of samples outside, within 5 binomial sigmas
    x = np.random.default_rng(7).normal(mean, sd, 400_000)
    frac = float(np.mean((x < lo) | (x > hi)))
    assert abs(frac - p) <= 5.0 * math.sqrt(max(p * (1 - p), 1e-12) / x.size) + 1e-6


def test_normal_outside_edges_and_bad_input() -> None:
    assert normal_outside(0.5, 0.0, 0.0, 1.0) == 0.0 and normal_outside(2.0, 0.0, 0.0, 1.0) == 1.0
    for bad in ((math.nan, 1.0, 0.0, 1.0), (0.0, -1.0, 0.0, 1.0), (0.0, 1.0, 2.0, 1.0)):
        with pytest.raises(ValueError):
            normal_outside(*bad)


@pytest.mark.parametrize("n", [1, 5, 20, 200])
def test_sd_for_all_inside_matches_the_closed_form(n: int) -> None:
    # a band centred on the mean: P(all inside) = (1 - 2 Phi(-h/sd))^n = 1/2  <=>  sd = h / Phi^-1(1 - p/2)
    h, p = 5.0, 1.0 - 0.5 ** (1.0 / n)
    assert sd_for_all_inside(0.0, -h, h, n) == pytest.approx(h / norm.ppf(1.0 - p / 2.0), rel=1e-9)
    # one-sided: P(X > 2) = p  <=>  sd = (2 - mean) / Phi^-1(1 - p)
    one = sd_for_all_inside(1.2, -math.inf, 2.0, n)
    assert one == (math.inf if n == 1 else pytest.approx(0.8 / norm.ppf(1.0 - p), rel=1e-9))
    assert sd_for_all_inside(6.0, -h, h, n) is None  # the mean outside: no spread gets there


def _rows(values: dict[str, list[float | None]], metric: str) -> list[dict]:
    rows = []
    for group, vs in values.items():
        for i, v in enumerate(vs):
            rows.append({"controller": "default", "p.turbulence": group, "p.seed": i, f"m.{metric}": v,
                         "outcome": "failure" if v is None else "success", "success": v is not None})
    return rows


def test_the_table_counts_what_the_rows_hold(tmp_path: Path) -> None:
    c = load_campaign(CAMPAIGNS / "b747_landing_turbulence.toml")
    assert c.report.dispersion["touchdown_lateral_offset_m"] == (-5.0, 5.0)
    assert c.report.dispersion["touchdown_sink_rate_mps"] == (-math.inf, 2.0)
    assert c.report.dispersion_by == "turbulence"
    lat = {"light": [1.0, -2.0, 3.0, 0.5, -1.5, 4.0], "moderate": [1.0, -6.0, 32.0, 2.0, None, -4.0]}
    rows = _rows(lat, "touchdown_lateral_offset_m")
    ds = {d.group: d for d in dispersions(c, rows) if d.metric == "touchdown_lateral_offset_m"}
    lt, md = ds["light"], ds["moderate"]
    v = np.array(lat["light"])
    assert (lt.runs, lt.n, lt.inside) == (6, 6, 6)
    assert lt.mean == pytest.approx(v.mean()) and lt.sd == pytest.approx(v.std(ddof=1))
    assert lt.sd_mad == pytest.approx(1.4826 * np.median(np.abs(v - np.median(v))))
    assert lt.p_all_inside == pytest.approx((1 - normal_outside(v.mean(), v.std(ddof=1), -5, 5)) ** 6)
    # the run without a value is in the group but not in the fit, and makes "all inside" impossible
    assert (md.runs, md.n, md.inside, md.min, md.max) == (6, 5, 3, -6.0, 32.0)
    assert md.p_all_inside == 0.0 and md.sd_mad == pytest.approx(1.4826 * 5.0) and md.sd_mad < md.sd / 2
    text = "\n".join(markdown(c, rows))
    assert "## Dispersion" in text and "| touchdown_lateral_offset_m | default | moderate | 6 |" in text
    assert "3 of 6" in text and "No group has two runs with a value of: `touchdown_past_threshold_m`" in text


def test_campaigns_without_a_dispersion_table_report_none(tmp_path: Path) -> None:
    c = load_campaign(write(tmp_path, APPROACH_HEAD + """[parameters]
aileron = [1.0, 0.8]
"""))
    assert c.report.dispersion == {} and markdown(c, _rows({"all": [1.0, 2.0]}, "x")) == []
