"""Damage: one test per kind showing its physical effect, and the string syntax's errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftgc_codegen.aircraft.damage import Damage, DamageSpecError
from ftgc_codegen.errors import FtgcError

DEG = math.pi / 180


def _fm(ac, x, u, p):
    F, M = ac.forces_moments(x, u, p)
    return np.array(F).ravel(), np.array(M).ravel()


def test_effectiveness_scales_control_moment(b747, b747_trim):
    """Lambda = 0.5 on the elevators halves the pitching moment of an elevator step; aileron 0.8 scales roll."""
    x, u = b747_trim.x, b747_trim.u.copy()
    d = Damage.parse("elevator=0.5@5, aileron=0.8@5", b747)
    p_before, p_after = d.params(4.9, b747), d.params(5.0, b747)
    assert np.array_equal(p_before, b747.param_defaults)  # healthy before the onset (Lambda 1, increments 0)
    du = np.zeros(u.size)  # throttle, elevator, aileron, rudder, flaps, gear, speedbrake
    du[1] = 2 * DEG
    dM = [_fm(b747, x, u + du, p)[1][1] - _fm(b747, x, u, p)[1][1] for p in (p_before, p_after)]
    assert dM[1] / dM[0] == pytest.approx(0.5, rel=1e-9)
    da = np.zeros(u.size)
    da[2] = 2 * DEG
    dL = [_fm(b747, x, u + da, p)[1][0] - _fm(b747, x, u, p)[1][0] for p in (p_before, p_after)]
    assert dL[1] / dL[0] == pytest.approx(0.8, rel=1e-9)


def test_stuck_surface_holds(b747):
    d = Damage.parse("rudder=stuck@3, aileron=stuck:2deg@1, elevator=stuck:max@2", b747)
    d.reset()
    u = np.array([0.3, 0.01, 0.02, 0.05])
    assert np.allclose(d.effective_u(0.5, u, b747), u)  # healthy before onset
    got = d.effective_u(3.0, u, b747)  # rudder latched at its command at onset
    later = d.effective_u(4.0, np.array([0.3, -0.1, -0.1, -0.2]), b747)
    assert later[3] == pytest.approx(0.05) and got[3] == pytest.approx(0.05)
    assert later[2] == pytest.approx(2 * DEG)
    assert later[1] == pytest.approx(b747.inputs[1].hi)  # hard-over at the elevator's limit
    d.reset()
    assert d.effective_u(5.0, np.array([0.3, 0, 0, -0.1]), b747)[3] == pytest.approx(-0.1)


def test_engine_out_yawing_moment_sign_and_size(b747, b747_trim):
    """Engine 1 (left outboard) out: nose-left (negative) yawing moment equal to its thrust times its arm."""
    x, u = b747_trim.x, b747_trim.u
    p = Damage.parse("engine1=out@10", b747).params(10.0, b747)
    assert p[4] == 0.0 and np.all(p[5:8] == 1.0)
    dN = _fm(b747, x, u, p)[1][2] - _fm(b747, x, u, np.ones(9))[1][2]
    T1 = float(b747.engine_thrust(x, u, np.ones(9))[0])
    y1 = b747.engine_pos[0][1]
    assert dN < 0
    assert dN == pytest.approx(y1 * T1, rel=1e-9)  # N = -y T for a thrust along x; lost: +y1 T1 with y1 < 0
    # thrust loss composes with engine out
    p2 = Damage.parse("thrust=0.8, engine2=0.5", b747).params(0.0, b747)
    np.testing.assert_allclose(p2[4:8], [0.8, 0.4, 0.8, 0.8])


def test_aero_scaling_scales_the_coefficients(b747, b747_trim):
    x, u = b747_trim.x, b747_trim.u
    p = Damage.parse("aero=1.2", b747).params(0.0, b747)
    T = sum(float(t) for t in b747.engine_thrust(x, u, np.ones(9)))
    F0, M0 = _fm(b747, x, u, np.ones(9))
    F1, M1 = _fm(b747, x, u, p)
    aero0 = F0 - np.array([T, 0, 0])
    aero1 = F1 - np.array([T, 0, 0])
    np.testing.assert_allclose(aero1, 1.2 * aero0, rtol=1e-12, atol=1e-6)


def test_structural_case_parameter_on_an_aircraft_that_has_one():
    class Fake:
        name = "gtm"
        param_names = ("lam_elevator", "k_thrust_1", "k_thrust_2", "k_aero", "case")
        param_defaults = (1.0, 1.0, 1.0, 1.0, 0.0)
        damage_cases = (1, 2, 3, 4, 5, 6)
        inputs = ()
        input_names = ()

    d = Damage.parse("case=6@10, engine2=out", Fake())
    assert d.params(9.0, Fake())[4] == 0.0 and d.params(10.0, Fake())[4] == 6.0
    assert d.params(0.0, Fake())[2] == 0.0


@pytest.mark.parametrize("text, match", [
    ("wing=0.5", "allowed keywords"),
    ("elevator=1.5", r"outside \(0, 1\]"),
    ("elevator=0", r"outside \(0, 1\]"),
    ("aileron=abc", "bad number"),
    ("rudder=stuck:2 furlongs", "bad stuck position"),
    ("engine7=out", "allowed keywords"),
    ("thrust=1.3", "outside 0..1"),
    ("elevator=0.5@-2", "onset"),
    ("elevator", "KEY=VALUE"),
    ("case=6", "allowed keywords"),
])
def test_bad_damage_strings_give_one_line_errors(b747, text, match):
    with pytest.raises(DamageSpecError, match=match) as exc:
        Damage.parse(text, b747)
    assert isinstance(exc.value, FtgcError) and "\n" not in str(exc.value)
    assert text.split(",")[0].split("=")[0] in str(exc.value) or "elevator" in str(exc.value)
