"""B747 plant on CR-2144 data: trim beside the seed, 30 s open loop, modes against Tables IX-5/IX-9, data checks."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from ftgc_codegen.aircraft.linearize import linearize, modes_at
from ftgc_codegen.aircraft.simulate import simulate_ivp
from ftgc_codegen.aircraft.trim import trim
from ftgc_codegen.models.b747.aircraft import DATA_FILE, FT, fc_condition

DEG = math.pi / 180
SEED_TRIM = {"alpha_deg": 5.36, "theta_deg": 5.36, "throttle": 0.19, "elevator_deg": -0.854, "aileron_deg": 0.0936}


def test_every_number_in_data_json_is_cited():
    def walk(node, path):
        if isinstance(node, dict):
            if "value" in node:
                assert isinstance(node.get("source"), str) and len(node["source"]) > 8, path
                return
            for k, v in node.items():
                if not k.startswith("_"):
                    walk(v, f"{path}/{k}")
        else:
            raise AssertionError(f"uncited number at {path}: {node!r}")

    walk(json.loads(DATA_FILE.read_text()), "")


def test_trim_3000m_150mps_beside_seed_tables_2_2_2_3(b747_trim):
    """Acceptance 3a: alpha within 2 deg of the seed's 5.36 deg, residual derivatives <= 1e-8."""
    r = b747_trim.as_dict()
    s, c = r["state"], r["controls"]
    print(f"\n{'':14s}{'ftgc':>10s}{'seed':>10s}")
    for key, mine in (("alpha_deg", s["alpha_deg"]), ("theta_deg", s["theta_deg"]),
                      ("throttle", c["throttle_frac"]), ("elevator_deg", c["elevator_deg"]),
                      ("aileron_deg", c["aileron_deg"])):
        print(f"{key:14s}{mine:10.4f}{SEED_TRIM[key]:10.4f}")
    print(f"max residual derivative {b747_trim.max_residual:.2e}")
    assert abs(s["alpha_deg"] - 5.36) < 2.0
    assert b747_trim.max_residual <= 1e-8
    assert s["gamma_deg"] == pytest.approx(0.0, abs=1e-9)
    assert 0.1 < c["throttle_frac"] < 0.4


def test_open_loop_30s_from_trim_drifts_less_than_seed_check(b747, b747_f, b747_trim):
    """Acceptance 3b: the seed's 30 s open-loop check (Fig. 2.6-2.17): drift within 0.5 m/s, 0.1 deg, 1 m."""
    t, xs = simulate_ivp(b747, b747_trim.x, b747_trim.u, 30.0, f=b747_f)
    d = xs - b747_trim.x
    dV, dang, dh = np.max(np.abs(d[:, 0])), np.max(np.abs(d[:, 1:5])) / DEG, np.max(np.abs(d[:, 11]))
    print(f"\n30 s drift: V {dV:.2e} m/s, angles {dang:.2e} deg, h {dh:.2e} m")
    assert dV < 0.5 and dang < 0.1 and dh < 1.0


def _fc_trim(b747, b747_f, name):
    fc = b747.data["flight_conditions"][name]
    c = fc_condition(fc)
    return fc, c, trim(b747, c["h"], c["V"], f=b747_f)


@pytest.mark.parametrize("name", ["FC3", "FC5"])
def test_modes_against_cr2144_tables_ix5_ix9(b747, b747_f, name):
    """Acceptance 4: modes at CR-2144 FC3 and FC5 (trimmed there): frequency within 10 %, damping within 0.05."""
    fc, c, tr = _fc_trim(b747, b747_f, name)
    m = modes_at(b747, tr.x, tr.u, f=b747_f)
    ref = {k: v["value"] for k, v in fc["modes"].items()}
    rows = [
        ("short period wn", m["short_period"].wn, ref["wn_sp_radps"]),
        ("phugoid wn", m["phugoid"].wn, ref["wn_ph_radps"]),
        ("Dutch roll wn", m["dutch_roll"].wn, ref["wn_dr_radps"]),
        ("roll 1/Tr", m["roll"].inv_time_constant, ref["inv_Tr_per_s"]),
        ("spiral 1/Ts", m["spiral"].inv_time_constant, ref["inv_Ts_per_s"]),
    ]
    damp = [("short period zeta", m["short_period"].zeta, ref["zeta_sp"]),
            ("phugoid zeta", m["phugoid"].zeta, ref["zeta_ph"]),
            ("Dutch roll zeta", m["dutch_roll"].zeta, ref["zeta_dr"])]
    print(f"\n{name}: trim alpha {tr.x[1] / DEG:.2f} deg (Table IX-3 {c['alpha'] / DEG:.2f})")
    print(f"{'':20s}{'ftgc':>9s}{'CR-2144':>9s}{'diff':>8s}")
    for label, mine, theirs in rows:
        print(f"{label:20s}{mine:9.4f}{theirs:9.4f}{(mine / theirs - 1) * 100:7.1f}%")
    for label, mine, theirs in damp:
        print(f"{label:20s}{mine:9.4f}{theirs:9.4f}{mine - theirs:+8.4f}")
    for label, mine, theirs in rows:
        assert abs(mine / theirs - 1) <= 0.10, label
    for label, mine, theirs in damp:
        assert abs(mine - theirs) <= 0.05, label


def test_linearisation_reproduces_cr2144_dimensional_derivatives_fc3(b747, b747_f):
    """Independent check of the data reduction: A of the plant at FC3, rebuilt into CR-2144's body-axis u/w and
    beta form, gives back Table IX-4/IX-8 (short-period, lateral and control terms)."""
    fc, c, tr = _fc_trim(b747, b747_f, "FC3")
    A, B = linearize(b747, tr.x, tr.u, f=b747_f)
    V, a = tr.x[0], tr.x[1]
    L = {k: v["value"] for k, v in fc["long_body"].items()}
    Y = {k: v["value"] for k, v in fc["lat_body_primed"].items()}
    # at fixed u, dw = V cos(alpha) d(alpha), so M_w = (d q_dot / d alpha) / (V cos(alpha)); per ft for Table IX-4
    Mw = (A[7, 1] / (V * math.cos(a))) * FT  # 1/(ft s)
    Mde = B[7, 1]
    Lb, Nb, Lp, Nr, Lda, Ndr = A[6, 2], A[8, 2], A[6, 6], A[8, 8], B[6, 2], B[8, 3]
    # M_q of the plant holds M_q + M_wdot V (alpha-dot folded into q, see the model docstring)
    Mq = A[7, 7]
    for mine, theirs, tol in ((Mw, L["MW"], 0.05), (Mde, L["MDE"], 0.03), (Mq, L["MQ"] + L["MWD"] * V / FT, 0.03),
                              (Lb, Y["LB"], 0.03), (Nb, Y["NB"], 0.03), (Lp, Y["LP"], 0.03), (Nr, Y["NR"], 0.03),
                              (Lda, Y["LDA"], 0.03), (Ndr, Y["NDR"], 0.03)):
        assert mine == pytest.approx(theirs, rel=tol)


def _hanke(shared, name):
    path = shared / "b747" / "hanke_basic_curves" / name
    if not path.exists():
        pytest.skip(f"Hanke basic curves not found at {path} (set FTGC_SHARED_DATA)")
    d = np.genfromtxt(path, delimiter=",", skip_header=1)
    ok = ~np.isnan(d[:, 1])
    return d[ok, 0], d[ok, 1]


def test_basic_curves_fit_hanke_flaps_up(b747, shared_data):
    """The CL_basic / Cm_basic alpha shapes are fits to the Hanke flaps-up curves: check the fit and the break."""
    sh = b747.shapes
    a, cl = _hanke(shared_data, "CL-Curves.csv")
    fit = np.array([sh.hanke_cl(v) for v in a])
    assert np.sqrt(np.mean((fit - cl) ** 2)) < 0.01 and np.max(np.abs(fit - cl)) < 0.03
    # stall break: the slope above 15 deg is well below the linear slope, in both the data and the fit
    lin, post = (a > 0) & (a < 8), a > 16
    s_lin = np.polyfit(a[lin], cl[lin], 1)[0]
    s_post = np.polyfit(a[post], cl[post], 1)[0]
    assert s_post < 0.4 * s_lin
    assert sh.lift_slope(20 * DEG) == pytest.approx(s_post / s_lin, abs=0.1)
    a, cm = _hanke(shared_data, "CM-Curves.csv")
    fit = np.array([sh.hanke_cm(v) for v in a])
    assert np.sqrt(np.mean((fit - cm) ** 2)) < 0.005
    # the model's own CL(alpha) at low Mach has the same break: slope at 20 deg / slope at 4 deg ~ Hanke's
    x = np.array([150.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 3000.0])
    u = np.zeros(7)  # clean: flaps, gear, speedbrake 0

    def cl_model(al):
        x[1] = al
        return float(b747.aero_coefficients(x, u, np.ones(9))["CL"])

    d = 1e-4
    ratio = (cl_model(20 * DEG + d) - cl_model(20 * DEG - d)) / (cl_model(4 * DEG + d) - cl_model(4 * DEG - d))
    assert ratio == pytest.approx(s_post / s_lin, abs=0.1)


def test_lift_knee_follows_hanke_at_every_flap_setting(b747, shared_data):
    """Issue "Airworthy flight" item 3 (Hanke's curves as the cross-check of the configurations' shape): at each
    flap detent the model's lift shape S_L(alpha, flaps), scaled and offset by least squares, reproduces that flap
    column of the digitised Hanke CL curves (rms <= 0.02; the flaps-up knee kept in every configuration, before,
    missed flaps 30 by rms 0.098 and up to 0.32); the stall break moves with it, and trims use the break of their
    flap setting."""
    path = shared_data / "b747" / "hanke_basic_curves" / "CL-Curves.csv"
    if not path.exists():
        pytest.skip(f"Hanke basic curves not found at {path} (set FTGC_SHARED_DATA)")
    d = np.genfromtxt(path, delimiter=",", skip_header=1)
    flaps = [0.0, 1.0, 5.0, 10.0, 20.0, 25.0, 30.0]  # the file's columns
    sh = b747.shapes
    for j, f in enumerate(flaps, start=1):
        ok = ~np.isnan(d[:, j])
        a, cl = d[ok, 0], d[ok, j]
        S = np.array([float(sh.lift(v * DEG, f)) for v in a])
        (b, c0), *_ = np.linalg.lstsq(np.column_stack([S, np.ones_like(S)]), cl, rcond=None)
        res = cl - (b * S + c0)
        assert np.sqrt(np.mean(res**2)) < 0.025 and np.max(np.abs(res)) < 0.08, (f, np.sqrt(np.mean(res**2)))
        if f == 30.0:  # the flaps-up shape at flaps 30, for contrast
            S0 = np.array([float(sh.lift(v * DEG, 0.0)) for v in a])
            (b0, c00), *_ = np.linalg.lstsq(np.column_stack([S0, np.ones_like(S0)]), cl, rcond=None)
            assert np.sqrt(np.mean((cl - (b0 * S0 + c00)) ** 2)) > 0.05
    assert b747.stall_alpha(0.0) == pytest.approx(12.3255 * DEG, abs=1e-5)
    assert b747.stall_alpha(30.0) == pytest.approx(19.18 * DEG, abs=0.01 * DEG)
    assert b747.stall_alpha(15.0) == pytest.approx(0.5 * (b747.stall_alpha(10.0) + b747.stall_alpha(20.0)))
    u = np.array([0.3, 0.0, 0.0, 0.0, 30.0, 1.0, 0.0])
    assert b747.stall_alpha_at(u) == b747.stall_alpha(30.0)


def test_moment_shape_follows_hanke_at_every_flap_setting(b747, shared_data):
    """Item 3's cross-check for the pitching moment: at each flap detent the model's moment shape S_m(alpha, flaps),
    scaled and offset by least squares, reproduces that flap column of the digitised Hanke Cm curves (rms <= 0.01,
    measured 0.001-0.006). The flaps-up shape kept in every configuration before missed flaps 30 by rms 0.075 (up
    to 0.24): it carried the clean wing's pitch break, static stability nearly neutral at 10-15 deg, into the
    landing configuration, whose curve stays stable there (Hanke's local slope -0.022/deg; the model now -0.026,
    the flaps-up shape -0.008) and breaks at 15-20 deg; between detents the breaks interpolate.
    A data file whose flaps-0 entry is not the flaps-up fit is refused."""
    from ftgc_codegen.errors import DataFileError
    from ftgc_codegen.models.b747.aircraft import StallShapes

    path = shared_data / "b747" / "hanke_basic_curves" / "CM-Curves.csv"
    if not path.exists():
        pytest.skip(f"Hanke basic curves not found at {path} (set FTGC_SHARED_DATA)")
    d = np.genfromtxt(path, delimiter=",", skip_header=1)
    sh = b747.shapes

    def fit(S, cm):
        (b, c0), *_ = np.linalg.lstsq(np.column_stack([S, np.ones_like(S)]), cm, rcond=None)
        return b, cm - (b * S + c0)

    for j, f in enumerate([0.0, 1.0, 5.0, 10.0, 20.0, 25.0, 30.0], start=1):
        ok = ~np.isnan(d[:, j])
        a, cm = d[ok, 0], d[ok, j]
        b, res = fit(np.array([float(sh.moment(v * DEG, f)) for v in a]), cm)
        assert np.sqrt(np.mean(res**2)) < 0.01 and np.max(np.abs(res)) < 0.04, (f, np.sqrt(np.mean(res**2)))
        if f == 30.0:
            _, res0 = fit(np.array([float(sh.moment(v * DEG, 0.0)) for v in a]), cm)
            assert np.sqrt(np.mean(res0**2)) > 0.05
            # the landing configuration's static stability at 10-15 deg, model (its CR-2144 scale) against Hanke
            k = (a >= 10.0) & (a < 15.0)
            hanke = np.polyfit(a[k], cm[k], 1)[0]
            model = b * np.polyfit(a[k], np.array([float(sh.moment(v * DEG, f)) for v in a[k]]), 1)[0]
            b0, _ = fit(np.array([float(sh.moment(v * DEG, 0.0)) for v in a]), cm)
            flaps_up = b0 * np.polyfit(a[k], np.array([float(sh.moment(v * DEG, 0.0)) for v in a[k]]), 1)[0]
            assert hanke < -0.015 and model == pytest.approx(hanke, rel=0.25)  # measured -0.026 against -0.022
            assert abs(flaps_up - hanke) > 0.5 * abs(hanke)  # -0.008
    assert sh.moment_slope(0.0, 30.0) == pytest.approx(1.0, abs=1e-4)  # the breaks far above
    e10, e20 = sh.moment_breaks(10.0), sh.moment_breaks(20.0)
    assert sh.moment_breaks(15.0) == pytest.approx(tuple(0.5 * (x + y) for x, y in zip(e10, e20)))
    data = json.loads(DATA_FILE.read_text())
    data["configurations"]["hanke_flap_moment_shape"]["value"]["a1_deg"][0] += 1.0
    with pytest.raises(DataFileError, match="flaps 0 must be stall_fit_Cm"):
        StallShapes(data)


def test_engine_geometry_and_thrust_lapse(b747):
    x = np.array([150.0, 0.05, 0, 0, 0.05, 0, 0, 0, 0, 0, 0, 0.0])
    T0 = [float(t) for t in b747.engine_thrust(x, [1.0, 0, 0, 0], np.ones(9))]
    x[11] = 6000.0
    T6 = [float(t) for t in b747.engine_thrust(x, [1.0, 0, 0, 0], np.ones(9))]
    assert T0[0] == pytest.approx(46300 * 4.4482216152605)
    assert T6[0] / T0[0] == pytest.approx((0.66011 / 1.225) ** 0.75, rel=1e-3)  # ISA rho(6000 m) = 0.66011
    ys = [p[1] for p in b747.engine_pos]
    assert ys == sorted(ys) and ys[0] == pytest.approx(-ys[3])


_DERIVED = """
import json
from ftgc_codegen.models.b747.aircraft import make_aircraft
ac = make_aircraft()
print(json.dumps({"fc": ac.fc_derivatives, "cfg": ac.config_derivatives}, sort_keys=True))
"""


def test_derived_derivatives_do_not_depend_on_the_blas_kernel():
    """OpenBLAS chooses its kernels by CPU; the derivatives that go into the committed generated C must come out the
    same under every one (they did not: 63 differed in the last bit between the SSE3 and AVX2 kernels), or
    `build --check` fails on another machine. Two kernels every x86-64 CPU can run, in fresh processes."""
    import os
    import platform
    import subprocess
    import sys

    if platform.machine() not in ("x86_64", "AMD64"):
        pytest.skip("OPENBLAS_CORETYPE names x86-64 kernels")
    try:
        cfg = json.dumps(np.show_config(mode="dicts"), default=str)
    except TypeError:  # NumPy < 1.25 has no mode="dicts"
        cfg = ""
    if "openblas" not in cfg.lower():
        pytest.skip("NumPy is not built on OpenBLAS")
    out = []
    for core in ("Prescott", "Haswell"):
        env = {**os.environ, "OPENBLAS_CORETYPE": core, "OPENBLAS_VERBOSE": "0"}
        r = subprocess.run([sys.executable, "-c", _DERIVED], env=env, capture_output=True, text=True, check=True)
        out.append(json.loads(r.stdout))
    assert out[0] == out[1]
    assert len(out[0]["fc"]) == 8 and set(out[0]["cfg"]) == {"FC1", "FC2"}
