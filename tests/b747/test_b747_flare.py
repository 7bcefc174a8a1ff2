"""The B747 flare's sink-rate path (model.py, gs_flare_sink_gain): one controller step, against the flare law and
the kinematics written out here."""

import math

import numpy as np
import pytest

DEG = math.pi / 180


def _alpha_cmd(m, ctrl, tr, h, gain, mode_guidance=1.0, above_slope=None):
    from ftgc_codegen.models.b747.model import INPUTS

    gs = dict(gs_x0=0.0, gs_y0=0.0, gs_h0=3000.0, gs_heading=0.0, gs_gamma_deg=-3.0, gs_h_flare=32.5,
              gs_tau_flare=10.0, gs_speed=72.0, gs_t0=0.0)
    x = np.array(tr.x, dtype=float)
    x[11] = h
    # the aircraft 40 m below the slope (or at the given height above it): the path point nearest to it is on the
    # straight slope, so the flare law's ground speed is the slope's, U = gs_speed cos(gamma)
    slope_h = h + (40.0 if above_slope is None else -above_slope)
    x[9] = (gs["gs_h0"] - slope_h) / math.tan(3.0 * DEG)
    inp = dict.fromkeys(INPUTS, 0.0)
    inp.update(dict(zip(INPUTS[:12], x)))
    inp.update(throttle_applied=tr.u[0], elevator_applied=tr.u[1], aileron_applied=tr.u[2], rudder_applied=tr.u[3],
               throttle_trim=tr.u[0], alpha_trim=x[1], elevator_trim=tr.u[1], aileron_trim=tr.u[2],
               rudder_trim=tr.u[3], V_cmd=150.0, mode_guidance=mode_guidance, gs_flare_sink_gain=gain, **gs)
    for n in m.plant.param_names:
        inp[f"est_{n}"] = 1.0
    ctrl.reset()
    out = ctrl.step([inp[n] for n in INPUTS])
    return float(out[list(ctrl.output_names).index("alpha_cmd")]), x, gs


def _climb_rate(x):
    """-(NED down velocity) of the air velocity in still air (3-2-1 Euler angles), written out."""
    Vt, al, be, phi, th = x[:5]
    u, v, w = Vt * math.cos(al) * math.cos(be), Vt * math.sin(be), Vt * math.sin(al) * math.cos(be)
    return u * math.sin(th) - v * math.sin(phi) * math.cos(th) - w * math.cos(phi) * math.cos(th)


@pytest.mark.parametrize("h", [25.0, 10.0, 3.0])
def test_flare_sink_rate_path_adds_the_gain_times_the_sink_rate_error(setup, h):
    m, ctrl, tr = setup
    base, x, gs = _alpha_cmd(m, ctrl, tr, h, 0.0)
    U = gs["gs_speed"] * math.cos(3.0 * DEG)
    h_off = gs["gs_h_flare"] + U * gs["gs_tau_flare"] * math.tan(-3.0 * DEG)  # guidance.GlideSlope's asymptote
    hdot_flare = -(h - h_off) / gs["gs_tau_flare"]
    hdot = _climb_rate(x)
    for K in (0.25 * DEG, 0.5 * DEG):
        a, _, _ = _alpha_cmd(m, ctrl, tr, h, K)
        assert a - base == pytest.approx(K * (hdot_flare - hdot), rel=1e-6, abs=1e-12)
    assert abs(hdot_flare - hdot) > 0.1  # the check has something to see


def test_flare_sink_rate_path_is_off_outside_the_flare_and_clamped(setup):
    m, ctrl, tr = setup
    K = 0.5 * DEG
    # above the flare height (the aircraft on the slope at 100 m) and with external commands: no contribution
    assert _alpha_cmd(m, ctrl, tr, 100.0, K, above_slope=0.0)[0] == _alpha_cmd(m, ctrl, tr, 100.0, 0.0,
                                                                                above_slope=0.0)[0]
    assert _alpha_cmd(m, ctrl, tr, 10.0, K, mode_guidance=0.0)[0] == _alpha_cmd(m, ctrl, tr, 10.0, 0.0,
                                                                                 mode_guidance=0.0)[0]
    # a huge gain: the command stays inside the path loop's alpha range (the level-flight trim climbs faster than
    # the flare asks, so the path asks nose down, to the range's lower end)
    path = next(lp for lp in m.loops if lp.name == "path")
    assert _alpha_cmd(m, ctrl, tr, 10.0, 50.0)[0] == pytest.approx(float(path.u_lo[0]), abs=1e-12)
    assert _alpha_cmd(m, ctrl, tr, 10.0, -50.0)[0] == pytest.approx(float(path.u_hi[0]), abs=1e-12)
