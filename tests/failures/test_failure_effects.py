"""Issue 14's failure modes, each against a hand calculation from the model's data (models/b747/data.json,
aircraft.py): sign and size of the forces and moments they change, and that the healthy plant is unchanged."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.aircraft.atmosphere import isa
from ftgc_codegen.aircraft.damage import Damage

DEG = math.pi / 180


def _fm(ac, x, u, p):
    F, M = ac.forces_moments(x, u, p)
    return np.array(F).ravel(), np.array(M).ravel()


def _p(ac, text, t=1e6):
    return Damage.parse(text, ac).params(t, ac)


def _qS(ac, x):
    return 0.5 * isa(x[11])[2] * x[0] ** 2 * ac.S


def test_healthy_plant_bit_for_bit(b747, b747_trim):
    """The plant with the five new parameters at their defaults is the design models' plant (nine parameters)
    to the last bit: x + 0.0 == x."""
    x, u = b747_trim.x, b747_trim.u
    p14 = np.array(b747.param_defaults)
    xs, us, p9 = ca.SX.sym("x", 12), ca.SX.sym("u", 7), ca.SX.sym("p", 9)
    f9 = ca.Function("f9", [xs, us, p9], [rb.state_derivative(b747, xs, us, p9)])
    f14 = rb.dynamics(b747)
    a = np.array(f9(x, u, p14[:9])).ravel()
    b = np.array(f14(x, u, p14, *([np.zeros(12)] if f14.n_in() > 3 else []))).ravel()
    assert np.array_equal(a, b)


def test_engines_3_4_out_yaw_right_no_roll(b747, b747_trim):
    """Engines 3 and 4 (right wing, y = +39, +69 ft) out: thrust T_i = throttle T_SL (rho/rho0)^n each is gone, so
    the body yawing moment changes by +(y3 + y4) T (the left engines yaw the nose right, N = -y Fx), the pitching
    moment by -(z3 + z4) T (thrust line below the CG), the rolling moment not at all (thrust along x)."""
    x, u = b747_trim.x, b747_trim.u
    p0, p1 = _p(b747, ""), _p(b747, "engine3=out, engine4=out")
    (F0, M0), (F1, M1) = _fm(b747, x, u, p0), _fm(b747, x, u, p1)
    T = u[0] * b747.T_sl * (isa(x[11])[2] / 1.225) ** b747.lapse
    y3, y4 = b747.engine_pos[2][1], b747.engine_pos[3][1]
    z3, z4 = b747.engine_pos[2][2], b747.engine_pos[3][2]
    assert M1[2] - M0[2] == pytest.approx((y3 + y4) * T, rel=1e-9)
    assert M1[2] - M0[2] > 0
    assert M1[1] - M0[1] == pytest.approx(-(z3 + z4) * T, rel=1e-9)
    assert M1[0] - M0[0] == pytest.approx(0.0, abs=1e-6 * T)
    assert F1[0] - F0[0] == pytest.approx(-2 * T, rel=1e-9)
    # size: 33 m x ~150 kN ~ 5 MN m at full throttle; the rudder's authority at this condition (eq. 2.44, 2.38)
    qSb = _qS(b747, x) * b747.b
    M_ = x[0] / isa(x[11])[3]
    dr_needed = (M1[2] - M0[2]) / (qSb * -float(b747.sched["Cn_dr"](M_)) * math.cos(x[1]))
    assert 0 < dr_needed < 25 * DEG  # trim-able with rudder at 150 m/s (about 5 deg at the trim throttle)


def test_hydraulic_groups(b747):
    """The assumed panel assignment (aircraft.HYDRAULIC_PANELS): systems 3 + 4 lost leave the left panels (half of
    each elevator pair and of the ailerons) and both rudder halves; 1 + 3 lose the upper rudder."""
    names = b747.param_names
    p = dict(zip(names, _p(b747, "hyd3=out, hyd4=out")))
    assert (p["lam_elevator_in"], p["lam_elevator_out"], p["lam_aileron"], p["lam_rudder"]) == (0.5, 0.5, 0.5, 1.0)
    p = dict(zip(names, _p(b747, "hyd1=out, hyd3=out")))
    assert (p["lam_elevator_in"], p["lam_elevator_out"], p["lam_aileron"], p["lam_rudder"]) == (1.0, 0.5, 1.0, 0.5)
    p = dict(zip(names, _p(b747, "hyd1=out, hyd2=out, hyd3=out, hyd4=out")))
    assert all(p[n] == 0.0 for n in ("lam_elevator_in", "lam_elevator_out", "lam_aileron", "lam_rudder"))
    # composes with an effectiveness item by multiplication; before the onset nothing
    p = dict(zip(names, _p(b747, "aileron=0.8, hyd4=out@5, hyd3=out@5", t=6.0)))
    assert p["lam_aileron"] == pytest.approx(0.4)
    assert dict(zip(names, _p(b747, "hyd4=out@5, hyd3=out@5", t=4.9)))["lam_aileron"] == 1.0


def test_hydraulic_loss_halves_roll_control(b747, b747_trim):
    x, u = b747_trim.x, b747_trim.u.copy()
    du = np.zeros(7)
    du[2] = 5 * DEG
    dL = [_fm(b747, x, u + du, p)[1][0] - _fm(b747, x, u, p)[1][0]
          for p in (_p(b747, ""), _p(b747, "hyd3=out, hyd4=out"))]
    assert dL[1] / dL[0] == pytest.approx(0.5, rel=1e-9)


def test_wing_increments_forces_and_moments(b747, b747_trim):
    """d_lift, d_drag, d_roll, d_yaw are stability-axis increments: body forces by eq. 2.33-2.34, moments by
    eq. 2.37-2.38, each times q-bar S (b for the moments)."""
    x, u = b747_trim.x, b747_trim.u
    qS, a = _qS(b747, x), x[1]
    F0, M0 = _fm(b747, x, u, _p(b747, ""))
    F, M = _fm(b747, x, u, _p(b747, "d_lift=-0.02, d_drag=0.01, d_roll=0.004, d_yaw=0.002"))
    dCL, dCD, dCl, dCn = -0.02, 0.01, 0.004, 0.002
    assert F[0] - F0[0] == pytest.approx(qS * (-dCD * math.cos(a) + dCL * math.sin(a)), rel=1e-9)
    assert F[2] - F0[2] == pytest.approx(qS * (-dCD * math.sin(a) - dCL * math.cos(a)), rel=1e-9)
    assert M[0] - M0[0] == pytest.approx(qS * b747.b * (dCl * math.cos(a) - dCn * math.sin(a)), rel=1e-9)
    assert M[2] - M0[2] == pytest.approx(qS * b747.b * (dCl * math.sin(a) + dCn * math.cos(a)), rel=1e-9)
    assert M[1] == pytest.approx(M0[1], rel=1e-12)  # no pitching-moment increment (not modelled)


def test_right_wing_damage_rolls_right_yaws_right(b747, b747_trim):
    """wing_damage (models/b747/scenarios/failures.py): a right-wing lift loss Delta CL at span station eta rolls
    right by Delta Cl = -Delta CL eta / 2 > 0, its drag yaws right by Delta Cn = Delta CD eta / 2 > 0."""
    from ftgc_codegen.models.b747.scenarios.failures import WING_ETA, wing_damage

    x, u = b747_trim.x, b747_trim.u
    qSb = _qS(b747, x) * b747.b
    F0, M0 = _fm(b747, x, u, _p(b747, ""))
    F, M = _fm(b747, x, u, _p(b747, wing_damage(-0.01, 0.004, 0.0)))
    a = x[1]
    dCl, dCn = 0.01 * WING_ETA / 2, 0.004 * WING_ETA / 2
    assert M[0] - M0[0] == pytest.approx(qSb * (dCl * math.cos(a) - dCn * math.sin(a)), rel=1e-6)
    assert M[0] - M0[0] > 0 and M[2] - M0[2] > 0
    # size against the roll authority left after systems 3 and 4: full aileron at half effectiveness
    M_ = x[0] / isa(x[11])[3]
    roll_left = 0.5 * float(b747.sched["Cl_da"](M_)) * 20 * DEG
    # Delta CL = -0.01 (2 % of the trim CL 0.49) already asks 1.2x the roll authority left (Cl_da 0.013 / rad):
    # the boundary the engine-separation campaign finds
    assert 1.1 < dCl / roll_left < 1.3


def test_stabilizer_acts_as_twice_the_elevator(b747, b747_trim):
    """One degree of stabilizer = STABILIZER_PER_ELEVATOR (2) degrees of healthy elevator: nose-down for +."""
    x, u = b747_trim.x, b747_trim.u.copy()
    M0 = _fm(b747, x, u, _p(b747, ""))[1][1]
    Ms = _fm(b747, x, u, _p(b747, "stabilizer=runaway:1deg:10dps", t=1.0))[1][1]
    du = np.zeros(7)
    du[1] = b747.STABILIZER_PER_ELEVATOR * DEG
    Me = _fm(b747, x, u + du, _p(b747, ""))[1][1]
    assert Ms - M0 == pytest.approx(Me - M0, rel=1e-9)
    M_ = x[0] / isa(x[11])[3]
    hand = _qS(b747, x) * b747.c * float(b747.sched["Cm_de"](M_)) * 2 * DEG
    assert Ms - M0 == pytest.approx(hand, rel=1e-9)
    assert Ms - M0 < 0


def test_stabilizer_runaway_ramps(b747):
    d = Damage.parse("stabilizer=runaway:-3deg:0.5dps@10", b747)
    i = b747.param_names.index("stabilizer")
    got = [d.params(t, b747)[i] / DEG for t in (9.99, 10.0, 12.0, 15.9, 16.0, 100.0)]
    assert got == pytest.approx([0.0, 0.0, -1.0, -2.95, -3.0, -3.0])
    assert d.time_varying(b747)
    assert not Damage.parse("rudder=runaway:max@3", b747).time_varying(b747)


def test_rudder_runaway_position_and_moment(b747, b747_trim):
    """runaway:max moves the rudder from where it is at the onset at its rate limit (50 deg/s) to +25 deg; the
    yawing moment is nose left (Cn_dr < 0, + rudder = trailing edge left), of size q S b Cn_dr dr (eq. 2.44, 2.38)."""
    d = Damage.parse("rudder=runaway:max@3", b747)
    u = np.array(b747_trim.u, dtype=float)
    pos = [d.effective_u(t, u, b747)[3] / DEG for t in (2.99, 3.0, 3.2, 3.5, 10.0)]
    assert pos == pytest.approx([0.0, 0.0, 10.0, 25.0, 25.0], abs=1e-9)
    d2 = Damage.parse("rudder=runaway:-5deg:2dps@0", b747)
    d2.reset()
    assert d2.effective_u(0.0, u, b747)[3] == pytest.approx(u[3])
    assert d2.effective_u(1.0, u + 0.3, b747)[3] / DEG == pytest.approx(u[3] / DEG - 2.0)  # commands ignored
    x = b747_trim.x
    ue = u.copy()
    ue[3] = 25 * DEG
    dN = _fm(b747, x, ue, _p(b747, ""))[1][2] - _fm(b747, x, u, _p(b747, ""))[1][2]
    M_ = x[0] / isa(x[11])[3]
    a = x[1]
    hand = _qS(b747, x) * b747.b * (float(b747.sched["Cl_dr"](M_)) * math.sin(a)
                                     + float(b747.sched["Cn_dr"](M_)) * math.cos(a)) * (25 * DEG - u[3])
    assert dN == pytest.approx(hand, rel=1e-9)
    assert dN < 0


def test_elevator_jam_holds_position(b747):
    d = Damage.parse("elevator=stuck:-3deg@5", b747)
    u = np.zeros(7)
    u[1] = 0.1
    assert d.effective_u(4.0, u, b747)[1] == 0.1
    assert d.effective_u(6.0, u, b747)[1] == pytest.approx(-3 * DEG)
