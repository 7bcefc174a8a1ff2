"""The B747's lift feed-forward on the final (model.py LIFT_FF_ALPHA_RAD, input gs_lift_ff_share): one controller
step against the formula written out here, and the formula's alpha - alpha_0 against the plant's own lift curve."""

import math

import casadi as ca
import numpy as np
import pytest

DEG = math.pi / 180


@pytest.fixture(scope="module")
def landing():
    """The landing configuration (flaps 30, gear down) trimmed on the -3 deg final at 71.6 m/s, 100 m."""
    from ftgc_codegen.aircraft.trim import trim
    from ftgc_codegen.build import build
    from ftgc_codegen.registry import load_model
    from ftgc_codegen.runtime import load_controller

    build("b747")
    m = load_model("b747")
    tr = trim(m.plant, 100.0, 71.6, gamma=-3.0 * DEG, controls=m.plant.trim_controls(flaps=30.0, gear=1.0))
    return m, load_controller("b747"), tr


def _step(m, ctrl, tr, share, flaps=30.0, gs_speed=74.6, mode_guidance=1.0):
    """One step on the slope at 100 m; the target's airspeed gs_speed (3 m/s above the aircraft's by default),
    so the speed command is off the airspeed and the feed-forward has something to act on."""
    from ftgc_codegen.models.b747.model import INPUTS

    x = np.array(tr.x, dtype=float)
    inp = dict.fromkeys(INPUTS, 0.0)
    inp.update(dict(zip(INPUTS[:12], x)))
    x_on_slope = (3000.0 - x[11]) / math.tan(3.0 * DEG)
    inp.update(xe=x_on_slope, throttle_applied=tr.u[0], elevator_applied=tr.u[1], aileron_applied=tr.u[2],
               rudder_applied=tr.u[3], flaps_applied=flaps, gear_applied=1.0, throttle_trim=tr.u[0],
               alpha_trim=x[1], elevator_trim=tr.u[1], aileron_trim=tr.u[2], rudder_trim=tr.u[3], V_cmd=71.6,
               mode_guidance=mode_guidance, gs_x0=0.0, gs_y0=0.0, gs_h0=3000.0, gs_heading=0.0, gs_gamma_deg=-3.0,
               gs_h_flare=27.5, gs_tau_flare=10.0, gs_speed=gs_speed, gs_flare_sink_gain=0.25 * DEG,
               gs_lift_ff_share=share)
    for n in m.plant.param_names:
        inp[f"est_{n}"] = 1.0
    ctrl.reset()
    out = ctrl.step([inp[n] for n in INPUTS])
    names = list(ctrl.output_names)
    return float(out[names.index("alpha_cmd")]), float(out[names.index("V_cmd_out")]), float(x[0])


def _alpha_minus_alpha0_fc1() -> float:
    """CL / CL_a of CR-2144 FC1 (landing configuration), from the data file's derived derivatives."""
    from ftgc_codegen.models.b747.aircraft import make_aircraft

    d = make_aircraft().config_derivatives["FC1"]
    return d["CL"] / d["CL_a"]


@pytest.mark.parametrize("share", [0.5, 1.0])
def test_lift_feed_forward_adds_its_share_of_the_lift_holding_alpha(landing, share):
    m, ctrl, tr = landing
    base, V_c, Vt = _step(m, ctrl, tr, 0.0)
    a, V_c2, _ = _step(m, ctrl, tr, share)
    assert V_c2 == V_c and abs(V_c - Vt) > 1.0  # the check has something to see
    expected = share * 2.0 * _alpha_minus_alpha0_fc1() * (V_c - Vt) / V_c
    assert a - base == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert abs(expected) > 0.2 * DEG


def test_lift_feed_forward_fades_in_with_the_landing_flaps_and_needs_the_guidance(landing):
    m, ctrl, tr = landing
    base, V_c, Vt = _step(m, ctrl, tr, 0.0, flaps=27.5)
    half = _step(m, ctrl, tr, 0.5, flaps=27.5)[0] - base
    assert half == pytest.approx(0.5 * 0.5 * 2.0 * _alpha_minus_alpha0_fc1() * (V_c - Vt) / V_c, rel=1e-9)
    assert abs(half) > 0.1 * DEG
    for kw in (dict(flaps=25.0), dict(flaps=0.0), dict(mode_guidance=0.0)):
        assert _step(m, ctrl, tr, 0.5, **kw)[0] == _step(m, ctrl, tr, 0.0, **kw)[0], kw


def test_fc1_alpha_minus_alpha0_is_the_plants_lift_curve_at_the_landing_trim(landing):
    """The feed-forward's linearisation, L ~ V^2 CL_a (alpha - alpha_0): the plant's own CL and dCL/dalpha at the
    landing trim (the Hanke-shaped lift curve with the FC1 increments, elevator and q terms included) give
    CL / CL_a within 3 % of FC1's, and one Newton step of the full share holds the lift over a 3 m/s gust to 1 %."""
    m, _, tr = landing
    ac = m.plant
    x = ca.DM(np.array(tr.x, dtype=float))
    u = ca.DM(np.array(tr.u, dtype=float))
    p = ca.DM([1.0] * len(ac.ESTIMATED_PARAMS))
    al = ca.SX.sym("al")
    xs = ca.vertcat(x[0], al, x[2:])
    cl = ca.Function("cl", [al], [ac.aero_coefficients(xs, u, p)["CL"]])
    dcl = ca.Function("dcl", [al], [ca.jacobian(ac.aero_coefficients(xs, u, p)["CL"], al)])
    a0 = float(tr.x[1])
    ratio = float(cl(a0)) / float(dcl(a0))
    assert ratio == pytest.approx(_alpha_minus_alpha0_fc1(), rel=0.03)
    V = float(tr.x[0])  # the trim's airspeed: the speed command
    dV = -3.0  # a gust takes 3 m/s of it away
    da = 2.0 * _alpha_minus_alpha0_fc1() * (-dV) / V  # the formula with V_c = V, Vt = V + dV
    lift_trim = float(cl(a0)) * V**2
    assert float(cl(a0)) * (V + dV) ** 2 < 0.93 * lift_trim  # without it the gust costs 8 % of the lift
    assert float(cl(a0 + da)) * (V + dV) ** 2 == pytest.approx(lift_trim, rel=0.01)
