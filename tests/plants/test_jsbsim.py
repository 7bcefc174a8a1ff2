"""JSBSim's B747 as a plant: the mapping both ways, each surface's sign, the thrust map against JSBSim, the damage
emulation, and a short closed-loop flight (ftgc_codegen.plants.jsbsim; docs/plants.md)."""

import math

import casadi as ca
import numpy as np
import pytest

pytest.importorskip("jsbsim")

from ftgc_codegen.plants import jsbsim as J  # noqa: E402
from ftgc_codegen.plants.thrust_map import ThrustMap, measure  # noqa: E402

DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def b747():
    from ftgc_codegen.models.b747.aircraft import make_aircraft

    return make_aircraft()


@pytest.fixture(scope="module")
def trim_point():
    return J.jsbsim_trim(3000.0, 150.0)


def test_state_round_trip_through_jsbsim():
    """ftgc state in (with a wind) -> JSBSim's IC -> JSBSim's own properties -> ftgc state out: the same state."""
    fdm, facts = J.load_fdm()
    x = np.array([140.0, 0.05, -0.02, 0.1, 0.08, -0.3, 0.01, -0.02, 0.015, 1234.0, -567.0, 2500.0])
    wind = np.array([6.0, -4.0, 0.5])
    J.write_state(fdm, x, wind, -facts.gear_depth_m)
    y = J.read_state(fdm, psi_prev=-0.25)
    np.testing.assert_allclose(y[:9], x[:9], rtol=0, atol=1e-9)  # Vt, angles, rates (psi -0.3, not 2 pi - 0.3)
    np.testing.assert_allclose(y[9:], x[9:], rtol=0, atol=1e-6)  # positions [m]
    # the independent route: JSBSim's ground speed in NED equals the air velocity rotated to NED plus the wind
    C = np.array(ca.DM(__import__("ftgc_codegen.aircraft.rigid_body", fromlist=["x"]).body_to_ned(*x[3:6])))
    Vt, al, be = x[:3]
    v_air = C @ np.array([Vt * math.cos(al) * math.cos(be), Vt * math.sin(be), Vt * math.sin(al) * math.cos(be)])
    v_ned = np.array([fdm["velocities/v-north-fps"], fdm["velocities/v-east-fps"], fdm["velocities/v-down-fps"]])
    np.testing.assert_allclose(v_ned * J.FT, v_air + wind, atol=1e-8)


def test_surface_commands_reach_jsbsim_positions_and_stops():
    fdm, facts = J.load_fdm()
    J.write_state(fdm, np.array([150.0, 0.05, 0, 0, 0.05, 0, 0, 0, 0, 0, 0, 3000.0]), np.zeros(3), -10.0)
    for s, d in (("elevator", -0.2), ("elevator", 0.1), ("aileron", 0.3), ("rudder", -0.25), ("elevator", 0.3)):
        fdm[J.SURFACE_COMMANDS[s]] = J.surface_norm(d, facts.stops[s], facts.domains[s])
        fdm.run()
        lo, hi = facts.stops[s]
        assert fdm[J.SURFACE_POSITIONS[s]] == pytest.approx(min(max(d, lo), hi), abs=1e-12)
    assert facts.stops["elevator"] == (-0.35, 0.175) and facts.flap_max_deg == 30.0


@pytest.mark.parametrize("surface, axis", [("elevator", 1), ("aileron", 0), ("rudder", 2)])
def test_each_surface_moves_jsbsim_like_the_own_model(b747, trim_point, surface, axis):
    """The moment a +3 deg command adds about the surface's own axis has the same sign on JSBSim (its aero moments)
    as on the generated model (its forces_moments), so ftgc's sign conventions reach JSBSim unchanged."""
    tp = trim_point
    xs, us = ca.SX.sym("x", 12), ca.SX.sym("u", 7)
    _, Mo = b747.forces_moments(xs, us, ca.DM(b747.param_defaults))
    Mf = ca.Function("M", [xs, us], [Mo])
    k = 1 + ("elevator", "aileron", "rudder").index(surface)
    x_own = np.array(tp.x)
    u_own = np.zeros(7)
    d = 3 * DEG
    own = [float(Mf(x_own, np.where(np.arange(7) == k, v, u_own))[axis]) for v in (-d, d)]
    fdm, facts = J.load_fdm()
    J.write_state(fdm, tp.x, np.zeros(3), -facts.gear_depth_m)
    props = ("moments/l-aero-lbsft", "moments/m-aero-lbsft", "moments/n-aero-lbsft")
    jsb = []
    for v in (-d, d):
        fdm[J.SURFACE_COMMANDS[surface]] = J.surface_norm(v, facts.stops[surface], facts.domains[surface])
        fdm.suspend_integration()
        fdm.run()
        fdm.resume_integration()
        jsb.append(fdm[props[axis]])
    assert np.sign(own[1] - own[0]) == np.sign(jsb[1] - jsb[0]) != 0
    # the sizes differ with the data (docs/plants.md: JSBSim's aileron has 7x CR-2144's roll power), never by 10x
    ratio = (jsb[1] - jsb[0]) * J.LBF * J.FT / (own[1] - own[0])
    assert 0.1 < ratio < 10.0, ratio


def test_thrust_map_was_measured_from_this_jsbsim():
    import hashlib
    from pathlib import Path

    import jsbsim

    m = ThrustMap.load()
    root = Path(jsbsim.get_default_root_dir())
    files = (("aircraft_sha256", m.provenance["aircraft_file"]), ("engine_sha256", m.provenance["engine_file"]))
    for key, rel in files:
        assert hashlib.sha256((root / rel).read_bytes()).hexdigest() == m.provenance[key], rel


@pytest.mark.parametrize("h, mach", [(1234.0, 0.37), (4321.0, 0.52)])
def test_thrust_map_against_jsbsim_off_the_grid(h, mach):
    """Off the map's nodes, JSBSim's engines settled at three throttles give the map's thrust within 0.2 % of the
    full thrust there."""
    m = ThrustMap.load()
    thr = [0.13, 0.56, 0.91]
    T = measure(h, mach, thr)
    full = m.thrust(1.0, h, mach)
    for t, v in zip(thr, T):
        assert abs(m.thrust(t, h, mach) - v) <= 2e-3 * full, (t, v)
        assert m.throttle_for(v, h, mach) == pytest.approx(t, abs=2e-3)


def test_thrust_map_against_jsbsim_in_trimmed_flight(trim_point):
    """The independent route: JSBSim's own trim (engines running in flight, not frozen) at 3000 m, 150 m/s: its
    throttle and thrust lie on the map."""
    m = ThrustMap.load()
    fdm = J._TRIMMER["fdm"][0]
    T = m.thrust(trim_point.jsbsim_throttle, fdm["position/h-sl-meters"], fdm["velocities/mach"])
    assert T == pytest.approx(trim_point.thrust_per_engine_N, rel=2e-3)


def test_trim_differs_from_cr2144_as_expected(trim_point):
    """JSBSim's B747 (a 747-400 guess, 551 098 lb) trims at 3000 m, 150 m/s about 1.6 deg below CR-2144's alpha."""
    from ftgc_codegen.models.b747.scenarios.flights import b747_trim

    own = b747_trim()[1]
    d_alpha = math.degrees(own.x[1] - trim_point.x[1])
    assert 1.2 < d_alpha < 2.0, d_alpha
    assert trim_point.x[0] == pytest.approx(150.0, abs=1e-6) and trim_point.x[11] == pytest.approx(3000.0, abs=1e-3)
    assert trim_point.x[4] == pytest.approx(trim_point.x[1], abs=1e-9)  # level: theta = alpha


def test_trimmed_plant_holds_its_trim(trim_point):
    p = J.JSBSimPlant()
    p.reset(trim_point.x, trim_point.u)
    for k in range(250):
        x = p.step(0.02 * k, trim_point.u, 0.02)
    assert abs(x[11] - 3000.0) < 0.5 and abs(x[0] - 150.0) < 0.1 and abs(x[1] - trim_point.x[1]) < 1e-3
    np.testing.assert_allclose(p.applied[:4], trim_point.u[:4], atol=2e-3)
    assert p.fdm["simulation/dt"] == pytest.approx(0.02 / 3)  # integer sub-steps of at most 1/120 s


def test_damage_is_emulated_on_the_jsbsim_side(trim_point):
    """Lambda scales the surface (the controller still sees the actuator position), an engine out is a force
    cancelling that engine's thrust, the aero scale scales JSBSim's aero forces and moments, stuck:max is the stop."""
    p = J.JSBSimPlant(damage="elevator=0.5, engine1=out, thrust=0.8, aero=0.9, rudder=stuck:max")
    u = np.array(trim_point.u)
    p.reset(trim_point.x, u)
    p.step(0.0, u, 0.02)
    f = p.fdm
    assert f["fcs/elevator-pos-rad"] == pytest.approx(0.5 * u[1], abs=1e-9)
    assert p.applied[1] == pytest.approx(u[1], abs=1e-9)
    assert f["fcs/rudder-pos-rad"] == pytest.approx(p.facts.stops["rudder"][1])
    thrust = [f[f"propulsion/engine[{i}]/thrust-lbs"] for i in range(4)]
    loss = thrust[0] * 1.0 + sum(0.2 * T for T in thrust[1:])
    assert f["forces/fbx-external-lbs"] == pytest.approx(-loss - 0.1 * f["forces/fbx-aero-lbs"], rel=1e-9)
    assert f["moments/m-external-lbsft"] != 0.0
    assert f["forces/fbz-external-lbs"] == pytest.approx(-0.1 * f["forces/fbz-aero-lbs"], rel=1e-9)
    # the aero-scale forces act at the CG: the pitching moment of the external reactions is the thrust loss's
    # (engines below the CG) plus -0.1 times the aero pitching moment, nothing from the aero-scale forces' lever
    z_cg = f["inertia/cg-z-in"]
    m_thr = sum(-(1.0 if i == 0 else 0.2) * thrust[i] * -(z - z_cg) / 12.0
                for i, (_, _, z) in enumerate(p.facts.engines))
    assert f["moments/m-external-lbsft"] == pytest.approx(m_thr - 0.1 * f["moments/m-aero-lbsft"], rel=1e-6)


def test_short_closed_loop_flight_on_jsbsim():
    """20 s of b747-hold on JSBSim (alpha +2 deg at 5 s): no NaN, surfaces inside JSBSim's stops, the upset decays."""
    from ftgc_codegen.scenarios import get_scenario

    res = get_scenario("b747-hold").run(duration_s=20.0, plant="jsbsim")
    s, m = res.series, res.metrics
    assert all(np.all(np.isfinite(v)) for v in s.values())
    st = J.prepared_model()[1].stops
    for name in ("elevator", "aileron", "rudder"):
        assert np.all(np.radians(s[f"{name}_deg"]) >= st[name][0] - 1e-12)
        assert np.all(np.radians(s[f"{name}_deg"]) <= st[name][1] + 1e-12)
    assert m["elevator_trim_healthy_deg"] < -4.0  # JSBSim's trim elevator, not CR-2144's
    assert np.abs(s["q_degps"][s["t_s"] >= 15.0]).max() < 0.5
    assert m["riccati_fallbacks"] == 0


def test_sim_refuses_jsbsim_for_other_aircraft(capsys):
    from ftgc_codegen.cli import main

    rc = main(["sim", "uav-glideslope", "--plant", "jsbsim"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0 and len(err) == 1 and "flies only its own plant" in err[0] and "b747-hold" in err[0]


def test_cross_plant_verdict_names_what_differs():
    from ftgc_codegen.report import cross_plant_verdict

    own = {"elev_osc_deg": 0.2, "gamma_rms_deg": 0.1, "gs_max_m": 9.0, "landed": True, "td_in_zone": True,
           "q_pp_last20_degps": 0.002}
    assert cross_plant_verdict(own, dict(own, elev_osc_deg=0.45, gamma_rms_deg=0.19)) == (True, [])
    ok, bad = cross_plant_verdict(own, dict(own, elev_osc_deg=2.0, gs_max_m=4000.0, landed=False, td_in_zone=False,
                                            q_pp_last20_degps=0.5))
    assert not ok and len(bad) == 5 and "elevator oscillation RMS [deg] 2 vs own 0.2" in bad[0]
