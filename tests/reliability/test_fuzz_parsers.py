"""Fuzzing the parsers a user's text reaches (issue 13): damage strings, campaign files (TOML bytes and the dicts
they decode to) and success criteria. Whatever the input, the parser returns a result or raises its one-line
FtgcError; any other exception (or a hang) is a defect. Bounded for CI: a fixed number of examples per target,
derandomised under CI=true so a failure reproduces; run longer with FTGC_FUZZ_EXAMPLES=100000.
"""

from __future__ import annotations

import math
import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ftgc_codegen.aircraft.damage import Damage, DamageSpecError
from ftgc_codegen.campaign import CampaignError, CriteriaError, from_dict, load_campaign
from ftgc_codegen.campaign.criteria import Criteria
from ftgc_codegen.errors import FtgcError

N = int(os.environ.get("FTGC_FUZZ_EXAMPLES", "300"))
FUZZ = settings(max_examples=N, deadline=None, derandomize=bool(os.environ.get("CI")),
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@pytest.fixture(scope="module")
def b747():
    from ftgc_codegen.models.b747.aircraft import make_aircraft

    return make_aircraft()


# -------------------------------------------------------------------------------------------- damage strings
KEYS = ["elevator", "aileron", "rudder", "elevator_in", "thrust", "engine1", "engine9", "aero", "case", "wing", "",
        "Rudder", "r u", "1x"]
NUMS = ["0.5", "1", "0", "-1", "1e400", "1_000", "inf", "nan", "0x10", ".5", "5.", "1e-3", "2deg", " 0.7 ", "", "1e",
        "١", "0.5.5"]
VALUES = st.one_of(st.sampled_from(NUMS), st.sampled_from(["out", "stuck", "stuck:min", "stuck:max", "stuck:"]),
                   st.builds(lambda n, u: f"stuck:{n}{u}", st.sampled_from(NUMS), st.sampled_from(["", "deg", "rad",
                                                                                                   "furlong"])),
                   st.text(max_size=8))
ITEM = st.builds(lambda k, v, o: f"{k}={v}{o}", st.sampled_from(KEYS) | st.text(max_size=6), VALUES,
                 st.sampled_from(["", "@5", "@0", "@-1", "@1e400", "@s", "@3s", "@"]) | st.text(max_size=4))
DAMAGE = st.lists(ITEM, max_size=6).map(", ".join) | st.text(max_size=80)


def _check_parsed(d: Damage, ac) -> None:
    for it in d.items:
        assert it.value is None or math.isfinite(it.value)
        assert math.isfinite(it.onset) and it.onset >= 0
    if ac is not None:
        for t in (0.0, *d.onset_times):
            p = d.params(t, ac)
            assert all(math.isfinite(v) for v in p)


@FUZZ
@given(text=DAMAGE)
def test_damage_strings_parse_or_give_one_line(text: str, b747) -> None:
    for ac in (None, b747):
        try:
            d = Damage.parse(text, ac)
        except DamageSpecError as exc:
            assert "\n" not in str(exc) and str(exc)
            continue
        _check_parsed(d, ac)
        keys = [(it.key, it.onset) for it in d.items]
        assert len(set(keys)) == len(keys)  # no keyword twice at one onset


# ---------------------------------------------------------------------------------------------- criteria
ATOMS = st.sampled_from(["x", "y", "mode", "1", "2.5", "'a'", "True", "false", "1e400", "abs(x)", "min(x, y)",
                         "isfinite(x)", "__import__('os')", "x.y", "x[0]", "x ** 2", "lambda: 1", "f(x)"])
OPS = st.sampled_from([" < ", " <= ", " == ", " != ", " and ", " or ", " + ", " - ", " * ", " / ", " % ", " "])
EXPR = st.recursive(ATOMS, lambda e: st.one_of(st.builds(lambda a, o, b: a + o + b, e, OPS, e),
                                               st.builds(lambda a: f"({a})", e), st.builds(lambda a: f"not {a}", e),
                                               st.builds(lambda a: f"-{a}", e)), max_leaves=30)


@FUZZ
@given(text=EXPR | st.text(max_size=60), x=st.floats(allow_nan=True), y=st.integers(-10**30, 10**30),
       mode=st.text(max_size=5))
def test_criteria_parse_and_evaluate_or_give_one_line(text: str, x: float, y: int, mode: str) -> None:
    try:
        c = Criteria(text)
    except CriteriaError as exc:
        assert "\n" not in str(exc)
        return
    try:
        assert isinstance(c.evaluate({"x": x, "y": y, "mode": mode}), bool)
    except CriteriaError as exc:
        assert "\n" not in str(exc)


# ---------------------------------------------------------------------------------------------- campaigns
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10**20, 10**20), st.floats(allow_nan=True),
                    st.text(max_size=12))
ANY = st.recursive(SCALARS, lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=8), c, max_size=4),
                   max_leaves=12)
BASE = {"campaign": {"name": "fuzz", "scenario": "ref-servo-step", "duration_s": 2.0, "success": "status_min >= 0"},
        "parameters": {"d": [0.5, 0.7]}, "report": {}}
FIELDS = [("campaign", k) for k in ("name", "scenario", "sampling", "samples", "seed", "duration_s", "damage",
                                    "success", "controllers", "models", "description", "typo")] + \
         [("parameters", k) for k in ("d", "ref", "onset_s", "elevator", "duration_s", "x")] + \
         [("report", k) for k in ("map", "histograms", "worst_by", "worst_order", "worst", "bins", "typo")]
VALUES_FOR = {("campaign", "controllers"): st.lists(st.text(max_size=5) | st.dictionaries(
    st.sampled_from(["label", "scenario", "controller", "args", "metrics_suffix", "x"]), ANY, max_size=4),
    max_size=3)}


@st.composite
def campaigns(draw) -> dict:
    """A valid campaign with a few fields replaced by anything (or a whole table replaced)."""
    import copy

    doc = copy.deepcopy(BASE)
    for table, key in draw(st.lists(st.sampled_from(FIELDS), max_size=3)):
        doc.setdefault(table, {})
        if not isinstance(doc[table], dict):
            continue
        doc[table][key] = draw(VALUES_FOR.get((table, key), ANY))
    if draw(st.integers(0, 9)) == 0:
        doc[draw(st.sampled_from(["campaign", "parameters", "report", "other"]))] = draw(ANY)
    return doc


@FUZZ
@given(doc=campaigns())
def test_campaign_dicts_load_or_give_one_line(doc: dict) -> None:
    try:
        c = from_dict(doc)
    except FtgcError as exc:
        assert "\n" not in str(exc)
        return
    assert 1 <= len(c.runs) <= 100_000 and 1.0 <= c.duration_s <= 3600.0


TOML_LINES = st.sampled_from(['[campaign]', 'name = "fuzz"', 'scenario = "ref-servo-step"', 'duration_s = 2.0',
                              'success = "status_min >= 0"', '[parameters]', 'd = [0.5, 0.7]', '[report]',
                              'worst = 3', 'd = { linspace = [0, 1, 3] }', 'x = [[[[[[1]]]]]]', 'a.b.c = 1',
                              '"""', "'''", '= 1', '[[campaign]]', 'duration_s = inf', 'duration_s = nan'])


@FUZZ
@given(lines=st.lists(TOML_LINES | st.text(max_size=20), max_size=12), encoding=st.sampled_from(["utf-8", "utf-16",
                                                                                                  "latin-1"]))
def test_campaign_files_load_or_give_one_line(lines: list[str], encoding: str, tmp_path_factory) -> None:
    p = tmp_path_factory.mktemp("fuzz") / "c.toml"
    try:
        p.write_bytes("\n".join(lines).encode(encoding))
    except UnicodeEncodeError:
        return
    try:
        load_campaign(p)
    except CampaignError as exc:
        assert "\n" not in str(exc) and str(p) in str(exc)
