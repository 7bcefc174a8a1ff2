"""GTM Aircraft: unit conversions, rate normalisation, CG transfer (thesis eq. 2.45) and thrust, checked by hand in
NASA's units (ft, lbf, slug) against the SI model; tables enter only as the run-time input."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from gtm_skip import GTM_PATH, needs_gtm

from ftgc_codegen.models.gtm import aero
from ftgc_codegen.models.gtm import data as gtm_data
from ftgc_codegen.models.gtm.aircraft import make_aircraft
from ftgc_codegen.models.gtm.mass import load_params, mass_props

pytestmark = needs_gtm
P = load_params()
B = P["base"]
ENG = P["engine_jetcat_p70"]


@pytest.fixture(scope="module")
def ac():
    return make_aircraft(GTM_PATH)


@pytest.fixture(scope="module")
def fm(ac):
    return ac.forces_moments_function()


def _isa(h_m: float) -> tuple[float, float]:
    t = 288.15 - 0.0065 * h_m
    pr = (t / 288.15) ** (9.80665 / (287.05287 * 0.0065))
    return 101325.0 * pr / (287.05287 * t), pr


def _hand(x: np.ndarray, u: np.ndarray, case: int, gear: float) -> tuple[np.ndarray, np.ndarray]:
    """README build-up in NASA units: forces lbf, moments lbf ft about the CG, then SI."""
    fn, vec = aero.aero_function(), ca.DM(aero.table_vector(gtm_data.load(GTM_PATH)))
    vt, al, be = x[0], x[1], x[2]
    rho, pr = _isa(x[11])
    rho_slug = rho / 515.3788183931961  # kg/m^3 -> slug/ft^3
    v_fts_true = vt / 0.3048
    qbar = 0.5 * rho_slug * v_fts_true**2  # psf
    v_norm = 1.689 * max(vt / (1852 / 3600), 1.0)
    b, c, s = B["b"], B["Cbar"], B["S"]
    el = np.rad2deg(u[0:4])
    ail, rud, stab, flap = np.rad2deg(u[4:8])
    surf = [stab, *el, -ail, ail, 0, 0, 0, 0, rud, rud, flap, flap, flap, flap, gear]
    c6 = np.array(
        fn(
            np.rad2deg(al),
            np.rad2deg(be),
            x[6] * b / (2 * v_norm),
            x[7] * c / (2 * v_norm),
            x[8] * b / (2 * v_norm),
            surf,
            case,
            vec,
        )
    ).ravel()
    f = qbar * s * c6[:3]
    m_ref = qbar * s * np.array([b, c, b]) * c6[3:]
    cg = mass_props(case).cg_ft
    m = m_ref + np.cross(np.array(B["ref_cg"]) - cg, f)
    for i, (pos, ang) in enumerate((("engl_pos", "engl_ang"), ("engr_pos", "engr_ang"))):
        rpm = np.polyval(ENG["Coeff_throttle"], 100 * u[8 + i])
        t = max(0.0, pr * np.polyval(ENG["Coeff_thrust"], rpm) - 0.01 * qbar * s)
        a2, a3 = np.deg2rad(B[ang][1]), np.deg2rad(B[ang][2])
        tv = t * np.array([np.cos(a2) * np.cos(a3), np.sin(a3), -np.sin(a2) * np.cos(a3)])
        f = f + tv
        m = m + np.cross(np.array(B[pos]) - cg, tv)
    return f * 4.4482216152605, m * 4.4482216152605 * 0.3048


def test_forces_moments_match_hand_computation(ac, fm) -> None:
    rng = np.random.default_rng(3)
    tab = ac.table_dm()
    for k in range(40):
        x = np.zeros(12)
        x[0] = rng.uniform(20, 60)
        x[1], x[2] = np.deg2rad(rng.uniform(-4, 20)), np.deg2rad(rng.uniform(-10, 10))
        x[3:6] = rng.uniform(-0.5, 0.5, 3)
        x[6:9] = rng.uniform(-1.0, 1.0, 3)
        x[11] = rng.uniform(0, 1500)
        u = np.r_[
            np.deg2rad(rng.uniform(-20, 15, 4)),
            np.deg2rad(rng.uniform(-20, 20)),
            np.deg2rad(rng.uniform(-30, 30)),
            np.deg2rad(rng.uniform(-6, 2)),
            np.deg2rad(rng.uniform(0, 20)),
            rng.uniform(0, 1, 2),
        ]
        case, gear = k % 7, float(k % 3 == 0)
        f_got, m_got = (np.array(v).ravel() for v in fm(x, u, [case, gear], tab))
        f_want, m_want = _hand(x, u, case, gear)
        np.testing.assert_allclose(f_got, f_want, rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(m_got, m_want, rtol=1e-11, atol=1e-11)


def test_static_thrust_sea_level(ac, fm) -> None:
    x = np.zeros(12)  # Vt = 0: rate normalisation saturates at 1 kt, qbar = 0
    f, m = (np.array(v).ravel() for v in fm(x, np.r_[np.zeros(8), 1.0, 1.0], [0, 0], ac.table_dm()))
    f0, _ = (np.array(v).ravel() for v in fm(x, np.r_[np.zeros(8), 0.0, 0.0], [0, 0], ac.table_dm()))
    t_max = np.polyval(ENG["Coeff_thrust"], np.polyval(ENG["Coeff_throttle"], 100.0))  # lbf per engine
    assert 14.0 < t_max < 17.0  # JetCat P70: ~70 N
    assert np.all(np.isfinite(f)) and np.all(np.isfinite(m))
    assert f[0] == pytest.approx(2 * t_max * 4.4482216152605 * np.cos(np.deg2rad(2.0)), rel=2e-3)
    assert f0[0] > 0 and f0[0] < f[0]  # idle thrust is small but positive


def test_plant_needs_the_table_input(ac) -> None:
    x, u, p = ca.SX.sym("x", 12), ca.SX.sym("u", len(ac.inputs)), ca.SX.sym("p", 2)
    f, m = ac.forces_moments(x, u, p)
    with pytest.raises(RuntimeError, match="free"):
        ca.Function("no_tables", [x, u, p], [f, m])
    g = ca.Function("with_tables", [x, u, p, ac.tables], [f, m])
    assert g.n_in() == 4 and g.size1_in(3) == aero.N_TABLES
    assert [r.name for r in ac.runtime_inputs] == ["tables"] and ac.runtime_inputs[0].symbol is ac.tables


def test_interface_shape(ac) -> None:
    assert ac.input_names == (
        "elev_lob",
        "elev_lib",
        "elev_rib",
        "elev_rob",
        "aileron",
        "rudder",
        "stabilizer",
        "flap",
        "throttle_l",
        "throttle_r",
    )
    assert ac.param_names == ("case", "gear") and ac.param_defaults == (0.0, 0.0)
    sym = make_aircraft(ac.table_values(), elevator="symmetric")
    assert sym.input_names[0] == "elevator" and len(sym.inputs) == 7
    x = np.zeros(12)
    x[0], x[1] = 48.0, np.deg2rad(3)
    fa = ac.forces_moments_function()(x, np.r_[[0.05] * 4, np.zeros(4), 0.5, 0.5], [0, 0], ac.table_dm())
    fs = sym.forces_moments_function()(x, np.r_[0.05, np.zeros(4), 0.5, 0.5], [0, 0], sym.table_dm())
    for a, b in zip(fa, fs, strict=True):
        np.testing.assert_allclose(np.array(a), np.array(b), rtol=1e-14)


def test_trim_neighbourhood_is_plausible(ac, fm) -> None:
    """At the thesis trim (Table 5.1: 93 kt, alpha 3 deg, gamma 0, elevator 2.66 deg; 800 ft) the pitching moment
    about the CG is ~0 (it brackets zero between 0 and 4 deg elevator) and the aero lift is near the weight."""
    x = np.zeros(12)
    x[0], x[1], x[4], x[11] = 93 * 1852 / 3600, np.deg2rad(3.0), np.deg2rad(3.0), 800 * 0.3048

    def fz_my(de: float) -> tuple[float, float]:
        u = np.r_[[np.deg2rad(de)] * 4, np.zeros(4), 0.4, 0.4]
        f, m = (np.array(v).ravel() for v in fm(x, u, [0, 0], ac.table_dm()))
        return f[2], m[1]

    w = mass_props(0).mass * 9.80665
    fz, my = fz_my(2.66)
    assert abs(my) < 1.0  # N m (qbar S cbar ~ 1.4e2 N m: |Cm| < 0.007)
    assert fz_my(0.0)[1] > 0 > fz_my(4.0)[1]
    assert -fz == pytest.approx(w * np.cos(np.deg2rad(3.0)), rel=0.12)


def test_atmosphere_matches_local_layer1() -> None:
    from ftgc_codegen.models.gtm.engine import _isa_local, isa_troposphere

    h = ca.SX.sym("h")
    f = ca.Function("a", [h], [*isa_troposphere(h), *_isa_local(h)])
    for hv in (0.0, 250.0, 3000.0):
        out = [float(v) for v in f(hv)]
        np.testing.assert_allclose(out[:3], out[3:], rtol=1e-12)
        assert out[0] == pytest.approx(_isa(hv)[0], rel=1e-12) and out[1] == pytest.approx(_isa(hv)[1], rel=1e-12)


def test_plant_function_with_shared_rigid_body(ac) -> None:
    pytest.importorskip("ftgc_codegen.aircraft.rigid_body")
    f = ac.plant_function()
    assert f.name_in() == ["x", "u", "p", "tables"]
    x = np.zeros(12)
    x[0], x[1], x[4], x[11] = 48.0, np.deg2rad(3.0), np.deg2rad(3.0), 250.0
    xdot = np.array(f(x, np.r_[[np.deg2rad(2.66)] * 4, np.zeros(4), 0.4, 0.4], [6, 0], ac.table_dm())).ravel()
    assert xdot.shape == (12,) and np.all(np.isfinite(xdot))
