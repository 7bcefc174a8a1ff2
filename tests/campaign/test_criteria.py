"""The success-criteria evaluator: the language it accepts, and the code it refuses."""

from __future__ import annotations

import math

import pytest

from ftgc_codegen.campaign.criteria import Criteria, CriteriaError

M = {"reached_threshold": True, "touchdown_sink_rate_mps": 2.1, "threshold_lateral_offset_m": -4.0,
     "riccati_fallbacks": 0, "status_min": 0, "x_nan": math.nan, "name": "sdre"}


@pytest.mark.parametrize("expr, expected", [
    ("reached_threshold and touchdown_sink_rate_mps < 3 and abs(threshold_lateral_offset_m) < 10 "
     "and riccati_fallbacks == 0", True),
    ("touchdown_sink_rate_mps < 2", False),
    ("0 <= touchdown_sink_rate_mps < 3", True),
    ("not reached_threshold or riccati_fallbacks > 0", False),
    ("max(touchdown_sink_rate_mps, 5) == 5 and min(1, 2, 3) == 1", True),
    ("touchdown_sink_rate_mps * 2 - 1 > 3 and -threshold_lateral_offset_m % 3 == 1", True),
    ("isnan(x_nan) and not isfinite(x_nan)", True),
    ("x_nan < 1", False),  # NaN never passes a comparison
    ("name == 'sdre' and reached_threshold == true", True),
])
def test_accepts_the_expression_language(expr: str, expected: bool) -> None:
    assert Criteria(expr).evaluate(M) is expected


@pytest.mark.parametrize("expr", [
    "__import__('os').system('true')",
    "open('/etc/passwd')",
    "reached_threshold.__class__",
    "[x for x in ()]",
    "(lambda: 1)()",
    "touchdown_sink_rate_mps ** 10 ** 10",
    "M['a']",
    "eval('1')",
    "abs(x=1)",
    "a if b else c",
    "__builtins__",
    "x := 1",
    "1; 2",
    "",
])
def test_rejects_code(expr: str) -> None:
    with pytest.raises(CriteriaError):
        Criteria(expr)


def test_unknown_metric_is_named() -> None:
    with pytest.raises(CriteriaError, match="touchdown_speed"):
        Criteria("touchdown_speed < 3").evaluate(M)


def test_thresholds_for_reference_lines() -> None:
    th = Criteria("touchdown_sink_rate_mps < 3 and abs(threshold_lateral_offset_m) < 10 and 0 == riccati_fallbacks")
    assert th.thresholds() == {"touchdown_sink_rate_mps": [3.0], "threshold_lateral_offset_m": [10.0],
                               "riccati_fallbacks": [0.0]}
