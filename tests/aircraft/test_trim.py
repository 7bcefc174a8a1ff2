"""Trim: the seed's simplex trim, least squares for level/climb/turn, speed kinds, impossible requests."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.aircraft.atmosphere import eas_to_tas
from ftgc_codegen.aircraft.damage import Damage
from ftgc_codegen.aircraft.trim import TrimError, trim
from ftgc_codegen.errors import FtgcError

DEG = math.pi / 180


def test_nelder_mead_matches_lsq(b747, b747_f, b747_trim):
    nm = trim(b747, 3000.0, 150.0, method="nelder-mead", f=b747_f)
    print(f"\nNelder-Mead: J = {nm.cost:.2e}, max residual {nm.max_residual:.2e}")
    assert nm.max_residual < 1e-6
    assert nm.x[1] == pytest.approx(b747_trim.x[1], abs=1e-5)
    np.testing.assert_allclose(nm.u[:2], b747_trim.u[:2], atol=1e-5)


def test_climb_trim_has_the_commanded_flight_path(b747, b747_f, b747_trim):
    r = trim(b747, 3000.0, 150.0, gamma=3 * DEG, f=b747_f)
    assert r.max_residual < 1e-8
    assert r.xdot[11] == pytest.approx(150.0 * math.sin(3 * DEG), rel=1e-9)  # h_dot = V sin(gamma)
    # climbing needs more thrust: extra ~ W sin(gamma) (independent energy check, within 10 %)
    T = lambda tr: sum(float(t) for t in b747.engine_thrust(tr.x, tr.u, tr.p))  # noqa: E731
    assert T(r) - T(b747_trim) == pytest.approx(b747.mass * rb.G * math.sin(3 * DEG), rel=0.1)


def test_coordinated_turn_trim(b747, b747_f):
    w = 1.5 * DEG
    r = trim(b747, 3000.0, 150.0, turn_rate=w, f=b747_f)
    assert r.max_residual < 1e-8
    psi_dot = float(rb.euler_rates(*r.x[[3, 4]], *r.x[6:9])[2])
    assert psi_dot == pytest.approx(w, rel=1e-9)
    assert math.tan(r.x[3]) == pytest.approx(150.0 * w / rb.G, rel=0.02)  # coordinated bank tan(phi) = V w / g
    assert abs(r.x[2]) < 1e-9


def test_eas_speed_kind(b747, b747_f):
    r = trim(b747, 3000.0, 130.0, speed_kind="eas", f=b747_f)
    assert r.x[0] == pytest.approx(float(eas_to_tas(130.0, 3000.0)))
    d = r.as_dict()
    assert d["state"]["V_eas_mps"] == pytest.approx(130.0) and d["speed_kind"] == "eas"
    json.dumps(d)


def test_engine_out_trim_needs_rudder_and_bank(b747, b747_f):
    p = Damage.parse("engine1=out", b747).params(0.0, b747)
    r = trim(b747, 3000.0, 150.0, p=p, f=b747_f)
    assert r.max_residual < 1e-8
    assert r.u[3] < 0  # N_dr < 0, so negative rudder yaws nose right against the lost left engine
    assert abs(r.x[3]) > 0.1 * DEG


@pytest.mark.parametrize("kwargs, match", [
    ({"speed": 60.0}, "below stall"),
    ({"speed": 200.0, "alt": 0.0, "gamma": 15 * DEG}, "not enough thrust"),
    ({"speed": 150.0, "speed_kind": "cas"}, "speed kind"),
    ({"speed": -5.0}, "positive"),
    ({"speed": 150.0, "alt": 40000.0}, "outside the ISA"),
    ({"speed": 150.0, "method": "simplex2"}, "unknown"),
])
def test_impossible_requests_raise_with_reason(b747, b747_f, kwargs, match):
    args = {"alt": 3000.0, **kwargs}
    with pytest.raises(FtgcError, match=match):
        trim(b747, args.pop("alt"), args.pop("speed"), f=b747_f, **args)


def test_trim_error_is_ftgc_error():
    assert issubclass(TrimError, FtgcError)


def test_cli_trim_json(capsys):
    """Acceptance 7: ftgc-gen trim b747 --alt 3000 --speed 150 --json prints one JSON document."""
    from ftgc_codegen.cli import main

    assert main(["trim", "b747", "--alt", "3000", "--speed", "150", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["state"]["V_mps"] == pytest.approx(150.0) and d["max_residual"] < 1e-8
    assert {"alpha_deg", "theta_deg", "h_m"} <= set(d["state"]) and "throttle_frac" in d["controls"]


@pytest.mark.parametrize("argv, match", [
    (["trim", "a380", "--alt", "3000", "--speed", "150"], "known models"),
    (["trim", "b747", "--alt", "3000", "--speed", "150", "--damage", "wing=0.5"], "allowed keywords"),
    (["trim", "b747", "--alt", "3000", "--speed", "60"], "below stall"),
])
def test_cli_trim_errors_are_one_line(capsys, argv, match):
    from ftgc_codegen.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1


def test_cli_trim_table_output(capsys):
    from ftgc_codegen.cli import main

    assert main(["trim", "uav", "--alt", "50", "--speed", "20", "--damage", "thrust=0.9"]) == 0
    out = capsys.readouterr().out
    assert "alpha_deg" in out and "throttle_frac" in out and "damage: thrust=0.9" in out
