"""The damage string's issue-14 keywords: what they parse to, and one clear error for each kind of mistake."""

from __future__ import annotations

import math

import pytest

from ftgc_codegen.aircraft.damage import Damage, DamageSpecError, allowed_keywords

DEG = math.pi / 180


def test_new_keywords_listed(b747):
    kw = allowed_keywords(b747)
    for k in ("hyd1", "hyd2", "hyd3", "hyd4", "d_lift", "d_drag", "d_roll", "d_yaw", "stabilizer"):
        assert k in kw


def test_parse_new_items(b747):
    d = Damage.parse("hyd3=out@8, d_lift=-0.04@8, rudder=runaway:10deg:5dps@3, elevator=runaway:min@2, "
                     "stabilizer=runaway:0.05rad:0.01radps@1", b747)
    kinds = [(i.key, i.kind, i.onset) for i in d.items]
    assert kinds == [("hyd3", "hydraulic", 8.0), ("d_lift", "increment", 8.0), ("rudder", "runaway", 3.0),
                     ("elevator", "runaway", 2.0), ("stabilizer", "runaway", 1.0)]
    r = d.items[2]
    assert r.value == pytest.approx(10 * DEG) and r.rate == pytest.approx(5 * DEG) and r.stuck_mode == "at"
    assert d.items[3].stuck_mode == "min" and d.items[3].rate is None
    assert d.items[4].value == pytest.approx(0.05) and d.items[4].rate == pytest.approx(0.01)


def test_increments_add(b747):
    d = Damage.parse("d_roll=0.002, d_roll=0.001@5", b747)
    i = b747.param_names.index("d_roll")
    assert d.params(4.0, b747)[i] == pytest.approx(0.002)
    assert d.params(5.0, b747)[i] == pytest.approx(0.003)


@pytest.mark.parametrize("text, fragment", [
    ("hyd3=0.5", "hyd<N>=out"),
    ("hyd9=out", "has no 'hyd9'"),
    ("d_lift=much", "bad number"),
    ("d_lift=inf", "finite"),
    ("d_foo=0.1", "has no 'd_foo'"),
    ("rudder=runaway", "runaway:POS"),
    ("rudder=runaway:", "bad runaway position"),
    ("rudder=runaway:5deg:fast", "bad runaway rate"),
    ("rudder=runaway:5deg:0dps", "rate must be > 0"),
    ("rudder=runaway:5deg:1dps:2", "runaway:POS"),
    ("rudder=runaways:max", "runaway:POS"),
    ("stabilizer=runaway:max", "needs a position and a rate"),
    ("stabilizer=runaway:2deg", "needs a position and a rate"),
    ("stabilizer=0.5", "has no 'stabilizer'"),
    ("stabilizer=stuck:2deg", "has no 'stabilizer'"),
])
def test_errors(b747, text, fragment):
    with pytest.raises(DamageSpecError, match=None) as e:
        Damage.parse(text, b747)
    assert fragment in str(e.value)
    assert "\n" not in str(e.value)
