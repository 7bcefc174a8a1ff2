"""B747 roll capability against EASA AMC 25.147(f) / FAA AC 25-7 (30 deg to 30 deg the other way in 7 s, landing
configuration, approach speed): CR-2144's aileron derivative alone falls short, the flaps-out spoiler share in
data.json is the smallest that meets it, the linear check agrees with the nonlinear generated plant, and the clean
aircraft is the seed's (no spoiler term)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftgc_codegen.models.b747 import lateral_control as L
from ftgc_codegen.models.b747.aircraft import make_aircraft
from ftgc_codegen.models.b747.scenarios.landing import V_APP


@pytest.fixture(scope="module")
def ac():
    return make_aircraft()


@pytest.fixture(scope="module")
def tr(ac):
    return L.approach_trim(ac, V_APP)


def test_cr2144_aileron_alone_misses_the_criterion(ac, tr):
    saved = ac.sp_dCl_da
    try:
        ac.sp_dCl_da = 0.0
        bank = L.bank_after(ac, tr)
    finally:
        ac.sp_dCl_da = saved
    assert bank < 0.6 * L.CRITERION_BANK_DEG, f"{bank:.1f} deg in 7 s without the spoilers"


def test_the_spoiler_share_is_the_smallest_that_meets_it(ac, tr):
    need = L.size_roll_spoilers(ac, V_APP)
    assert need <= ac.sp_dCl_da <= need + 2e-3, (need, ac.sp_dCl_da)
    assert L.bank_after(ac, tr) >= L.CRITERION_BANK_DEG
    # and within the sideslip-coordinated roll the rudder stays inside its travel (else the figure would be the
    # rudder's, not the lateral control's)
    held = L.bank_after(ac, tr, rudder="held")
    assert held < L.bank_after(ac, tr)


def test_linear_check_matches_the_nonlinear_plant(ac, tr):
    """Full lateral control from the approach trim, rudder held, 4 s: the generated nonlinear plant and the
    linearised lateral model give the same bank within 10 %."""
    from ftgc_codegen.build import build
    from ftgc_codegen.closed_loop import AircraftPlant

    build("b747")
    plant = AircraftPlant("b747", aircraft=ac)
    u = np.array(tr.u, dtype=float)
    plant.reset(np.array(tr.x, dtype=float), u)
    cmd = u.copy()
    cmd[list(ac.input_names).index("aileron")] = ac.inputs[2].hi  # the plant's own rate limit ramps it
    dt, t_s = 0.02, 4.0
    x = plant.x
    for k in range(int(round(t_s / dt))):
        x = plant.step(k * dt, cmd, dt)
    nonlinear = abs(math.degrees(x[3]))
    linear = L.bank_after(ac, tr, t_s=t_s, rudder="held")
    assert nonlinear > 5.0
    assert abs(nonlinear - linear) <= 0.1 * linear, (nonlinear, linear)


def test_clean_aircraft_is_the_seeds(ac):
    """Flaps up the spoiler term is zero: the rolling moment does not depend on its size (seed eq. 2.42)."""
    import casadi as ca

    x = np.zeros(12)
    x[0], x[1], x[2], x[6], x[11] = 150.0, 0.09, 0.02, 0.01, 3000.0
    p = ca.DM(ac.param_defaults)
    out = []
    for k in (0.0, 0.3):
        saved = ac.sp_dCl_da
        try:
            ac.sp_dCl_da = k
            for flaps in (0.0, 20.0):
                u = np.array([0.3, 0.0, 0.1, 0.0, flaps, 0.0, 0.0])
                out.append(float(ac.aero_coefficients(x, u, p)["Cl"]))
        finally:
            ac.sp_dCl_da = saved
    assert out[0] == out[2]  # flaps up: unchanged
    assert out[1] != out[3]  # flaps out: the spoilers act


@pytest.mark.parametrize("fc", [3, 5])
def test_gust_roll_authority_derivatives_are_cr2144s(ac, fc, shared_data):
    """The authority figure's primed derivatives at CR-2144's clean FC3 / FC5 (the model's weight and inertia)
    against Table IX-8, and its ratio recomputed from the published ones."""
    import json

    from ftgc_codegen.aircraft.trim import trim
    from ftgc_codegen.environment.turbulence import dryden_parameters, level_parameters, sigma_p

    path = shared_data / "b747" / "cr2144_747.json"
    if not path.is_file():
        pytest.skip(f"CR-2144 tables not found at {path} (set FTGC_SHARED_DATA)")
    data = json.loads(path.read_text())
    cond, lat = data["flight_conditions_TableIX3"], data["dimensional_TableIX8_lat_body_primed"]
    k = cond["FC"].index(fc)
    V, h = cond["VT_fps"][k] * 0.3048, cond["h_ft"][k] * 0.3048
    tr = trim(ac, h, V, gamma=0.0, controls=ac.trim_controls())
    r = L.gust_roll_authority(ac, tr, "moderate", 0.8)
    for key, col in (("L_p", "LP"), ("L_beta", "LB"), ("L_da", "LDA")):
        assert r[key] == pytest.approx(lat[col][k], rel=0.01), key
    w20, row = level_parameters("moderate")
    P = dryden_parameters(h, w20, row)
    gust = math.hypot(lat["LP"][k] * sigma_p(P.sigma_w, P.L_w, ac.b), lat["LB"][k] * P.sigma_v / V)
    assert r["ratio"] == pytest.approx(lat["LDA"][k] * 0.8 * math.radians(20.0) / gust, rel=0.02)


def test_gust_roll_authority_clean_against_landing(ac, tr):
    """What the closing note rests on: in moderate turbulence the damaged clean aircraft's inboard ailerons (the
    seed's eq. 2.42) cannot balance a 1-sigma gust moment, while the landing configuration (with the spoilers'
    share) balances about two sigma at 10 m."""
    from ftgc_codegen.aircraft.trim import trim

    clean = trim(ac, 2600.0, 145.0, gamma=math.radians(-3.0), controls=ac.trim_controls(speedbrake=1.0))
    rc = L.gust_roll_authority(ac, clean, "moderate", 0.8)
    rl = L.gust_roll_authority(ac, tr, "moderate", 0.8, h_agl=10.0)
    assert rc["ratio"] < 1.0 < 1.5 < rl["ratio"] < 2.5, (rc["ratio"], rl["ratio"])
    # the same aircraft in light turbulence: the figure scales with the gusts (sigma_w 0.1 W20, W20 15 vs 30 kt)
    ll = L.gust_roll_authority(ac, tr, "light", 0.8, h_agl=10.0)
    assert ll["ratio"] == pytest.approx(2.0 * rl["ratio"], rel=1e-6)
    assert rc["at_stop_frac"] == pytest.approx(math.erfc(rc["ratio"] / math.sqrt(2.0)))
