"""GTM trim through the shared machinery (f(x, u, p, tables)): NASA's published level-flight locus, the thesis'
alpha = 3 deg trim (Table 5.1), damage case 6 with lateral trim, and linearize/simulate with run-time tables.

Run as a script (``.venv/bin/python tests/gtm/test_gtm_trim.py [OUT.png]``; data from $FTGC_GTM_DATA,
else <repo>/../shared/data/gtm) to write our locus beside NASA's numbers,
default out/gtm_trim_locus.png (not committed).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from gtm_skip import GTM_PATH, needs_gtm

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.aircraft.linearize import linearize, modes_at
from ftgc_codegen.aircraft.simulate import rk4_step, simulate_ivp, simulate_rk4
from ftgc_codegen.aircraft.trim import TrimResult, trim, trim_nelder_mead
from ftgc_codegen.errors import ModelDefinitionError
from ftgc_codegen.models.gtm.aircraft import KT, make_aircraft
from ftgc_codegen.models.gtm.locus import level_locus, plot_locus
from ftgc_codegen.models.gtm.mass import FT

DEG = math.pi / 180.0
ROOT = Path(__file__).resolve().parents[2]
ALT = 800.0 * FT  # nasa_trim_locus.png: "level-flight trim locus at 800 ft, nominal mass" (data/gtm/README.md)
RESID = 1e-8  # brief / trim_lsq default: every steady state derivative <= 1e-8 (SI units)

# Read from nasa_trim_locus.png (left panel "Trimmed level flight by eas"; NASA GTM_DatasetSim docs/example_plots.pdf
# p. 2). EAS kt -> (alpha deg, elevator deg, throttle %). Read by eye, marker centres located on the raster (axis
# 40..-40 deg = rows 68..801, 9.16 px/deg; throttle 100..20 % on the same rows; EAS 40..140 kt = columns 156..558).
# Reading uncertainty: +-0.15 deg (alpha, elevator) and +-0.3 % (throttle), i.e. ~1.5 px (marker centre +-1 px,
# MATLAB's pixel snapping of markers +-0.5 px); +-0.3 deg where markers overlap (100 kt: the alpha square sits on the
# elevator dot; 130 kt: the elevator dot is under the throttle triangle).
NASA_LOCUS_READ: dict[float, tuple[float, float, float]] = {
    60.0: (9.35, -2.05, 30.5),
    70.0: (6.60, -0.60, 32.4),
    80.0: (4.85, 0.80, 33.6),
    90.0: (3.65, 1.90, 36.5),
    100.0: (2.75, 2.75, 42.4),
    110.0: (2.15, 3.35, 49.9),
    120.0: (1.70, 3.75, 56.7),
    130.0: (1.35, 4.00, 64.0),
}
OCCLUDED = {100.0: ("alpha", "elevator"), 130.0: ("elevator",)}
# Tolerances: our model is NASA's database and build-up (README "Build-up"), so the only expected difference is the
# reading; tolerance = reading uncertainty + 0.1 deg / 0.2 % margin (NASA's trim convergence tolerance and its EAS
# definition are not published with the plot).
TOL_ANGLE, TOL_ANGLE_OCCLUDED, TOL_THROTTLE = 0.25, 0.4, 0.5

# Thesis (seed) Ch. 5 Table 5.1: GTM trimmed to alpha = 3 deg, gamma = 0: elevator 2.66 deg, TAS 93 kt (altitude,
# weight and CG not stated).
THESIS_TAS_KT, THESIS_ELEV_DEG = 93.0, 2.66

pytestmark = needs_gtm


@pytest.fixture(scope="module")
def ac():
    return make_aircraft(GTM_PATH)


@pytest.fixture(scope="module")
def f(ac):
    return rb.dynamics(ac)


@pytest.fixture(scope="module")
def locus(ac):
    return level_locus(ac, sorted(NASA_LOCUS_READ), alt_ft=800.0)


@pytest.fixture(scope="module")
def alpha3(ac, f) -> dict[tuple[int, str], TrimResult]:
    return {(case, lat): trim(ac, ALT, 95 * KT, "tas", p=[case, 0], f=f, alpha=3 * DEG, lateral=lat)
            for case in (0, 6) for lat in ("beta0", "phi0")}


# --- shared machinery with run-time inputs -------------------------------------------------------------------------
def test_dynamics_appends_runtime_inputs(ac, f) -> None:
    assert [f.name_in(i) for i in range(f.n_in())] == ["x", "u", "p", "tables"]
    assert f.size1_in(3) == ac.tables.numel()
    x = np.array([50.0, 0.05, 0.01, 0.02, 0.05, 0, 0.01, 0.02, -0.01, 0, 0, ALT])
    u = np.r_[np.full(4, 0.02), 0.01, -0.01, 0, 0, 0.4, 0.45]
    ref = ac.forces_moments_function()  # the model's own Function, through the wind-axis equations by hand
    F, M = (np.array(v).ravel() for v in ref(x, u, [0, 0], ac.table_dm()))
    m, inertia = (np.array(ca.DM(v)) for v in ac.mass_properties(ca.DM([0, 0])))
    want = np.array(rb.wind_axis_ode(ca.DM(x), ca.DM(F), ca.DM(M), m.item(), ca.DM(inertia))).ravel()
    np.testing.assert_allclose(np.array(f(x, u, [0, 0], ac.table_dm())).ravel(), want, rtol=1e-12, atol=1e-12)


def test_runtime_values_default_is_the_cached_dm(ac, f) -> None:
    (v,) = rb.runtime_values(ac, None, f, 3)
    assert v is ac.table_dm()  # built once (README "API": numpy->DM ~10 ms per call)
    (w,) = rb.runtime_values(ac, {"tables": ac.table_values()})
    assert w.numel() == v.numel()
    with pytest.raises(ModelDefinitionError, match="needs 154831 values"):
        rb.runtime_values(ac, np.zeros(3))
    with pytest.raises(ModelDefinitionError, match="no run-time input"):
        rb.runtime_values(ac, {"table": 0})


# --- NASA's level-flight locus -------------------------------------------------------------------------------------
def test_locus_matches_nasa_plot(locus) -> None:
    for pt in locus:
        a, e, t = NASA_LOCUS_READ[pt.eas_kt]
        occ = OCCLUDED.get(pt.eas_kt, ())
        ta = TOL_ANGLE_OCCLUDED if "alpha" in occ else TOL_ANGLE
        te = TOL_ANGLE_OCCLUDED if "elevator" in occ else TOL_ANGLE
        assert abs(pt.alpha_deg - a) < ta, (pt.eas_kt, pt.alpha_deg, a)
        assert abs(pt.elevator_deg - e) < te, (pt.eas_kt, pt.elevator_deg, e)
        assert abs(pt.throttle_pct - t) < TOL_THROTTLE, (pt.eas_kt, pt.throttle_pct, t)


def test_locus_is_trimmed_level_and_symmetric_controls(locus) -> None:
    for pt in locus:
        r = pt.result
        assert r.max_residual <= RESID
        assert abs(r.as_dict()["state"]["V_eas_mps"] - pt.eas_kt * KT) < 1e-9
        assert abs(r.as_dict()["state"]["gamma_deg"]) < 1e-9 and abs(r.x[2]) < 1e-12  # level, beta0
        np.testing.assert_allclose(r.u[:4], r.u[0], atol=0)  # ganged elevator segments (GTM.trim_controls)
        assert r.u[8] == r.u[9] and r.u[6] == 0 and r.u[7] == 0  # throttles together; stabilizer, flap held at 0
        # the small aileron/rudder balance the CG's -0.0118 ft lateral offset and the asymmetric engine angles
        # (README "Mass", "Engines"); largest at 60 kt (low qbar, most thrust per qbar): -1.4 deg aileron there
        assert abs(r.u[4]) < 2 * DEG and abs(r.u[5]) < 1 * DEG


def test_locus_monotone_like_nasa(locus) -> None:
    a = [p.alpha_deg for p in locus]
    e = [p.elevator_deg for p in locus]
    t = [p.throttle_pct for p in locus]
    assert all(np.diff(a) < 0) and all(np.diff(e) > 0) and all(np.diff(t) > 0)  # front side of the drag curve


@pytest.mark.slow  # ~30-60 s: Nelder-Mead over 6 unknowns at ~0.7 ms per plant call
def test_nelder_mead_trim_agrees(ac, f) -> None:
    """The seed's simplex trim (wings level, sideslip free) = the lsq trim with lateral='phi0'."""
    ref = trim(ac, ALT, 100 * KT, "eas", f=f, lateral="phi0")
    nm = trim_nelder_mead(ac, ALT, 100 * KT, "eas", f=f, restarts=1)
    # same equilibrium; NM's cost J (eq. 2.59) <= ~1e-20 puts the unknowns within ~1e-5 of it
    assert nm.max_residual <= 1e-6
    assert abs(nm.x[1] - ref.x[1]) < 1e-5 and abs(nm.u[0] - ref.u[0]) < 1e-5 and abs(nm.u[8] - ref.u[8]) < 1e-4


# --- alpha = 3 deg (thesis Table 5.1), undamaged and damage case 6 -------------------------------------------------
def test_alpha3_trims_hold_alpha_and_converge(alpha3) -> None:
    for (case, lat), r in alpha3.items():
        assert abs(r.x[1] - 3 * DEG) < 1e-14 and r.max_residual <= RESID, (case, lat)
        assert np.max(np.abs(r.xdot[[0, 1, 2, 3, 4, 6, 7, 8]])) <= RESID
        g = r.as_dict()["state"]["gamma_deg"]
        assert abs(g) < 1e-9
        assert abs(r.x[2 if lat == "beta0" else 3]) < 1e-12


def test_alpha3_is_the_speed_trim_at_that_speed(ac, f, alpha3) -> None:
    r = alpha3[(0, "beta0")]
    s = trim(ac, ALT, float(r.x[0]), "tas", p=[0, 0], f=f)
    assert abs(s.x[1] - 3 * DEG) < 1e-9 and np.max(np.abs(s.u - r.u)) < 1e-8


def test_alpha3_matches_nasa_locus(alpha3) -> None:
    """alpha = 3 deg on NASA's 800 ft locus: between the 90 and 100 kt readings, alpha ~ a + b/EAS^2 (CL ~ 1/qbar)
    gives EAS = 96.9 kt; dalpha/dEAS = -0.09 deg/kt there, so the 0.25 deg reading tolerance is ~3 kt."""
    (a90, _, _), (a100, _, _) = NASA_LOCUS_READ[90.0], NASA_LOCUS_READ[100.0]
    b = (a90 - a100) / (90.0**-2 - 100.0**-2)
    eas_nasa = ((3.0 - (a100 - b / 100.0**2)) / b) ** -0.5
    eas = alpha3[(0, "beta0")].as_dict()["state"]["V_eas_mps"] / KT
    assert abs(eas - eas_nasa) < 3.0, (eas, eas_nasa)


def test_alpha3_beside_thesis_table_5_1(alpha3) -> None:
    """Table 5.1 states neither altitude nor weight/CG; its 93 kt TAS is itself ~4 % below NASA's own 800 ft locus
    (alpha = 3 deg at ~97 kt EAS, test above). The bound is therefore that size (6 % in speed, 0.4 deg of elevator =
    the elevator change over ~5 kt on the locus), a same-regime check rather than a model check."""
    r = alpha3[(0, "beta0")]
    tas_kt = r.x[0] / KT
    assert abs(tas_kt / THESIS_TAS_KT - 1) < 0.06, tas_kt
    assert abs(r.u[0] / DEG - THESIS_ELEV_DEG) < 0.4, r.u[0] / DEG


def test_case6_lateral_trim(ac, f, alpha3) -> None:
    """Case 6 (left stabilizer off, README "Damage on surfaces": STAB, ELLOB, ELLIB gains 0): only the right elevator
    segments act; the lateral trim holds beta = 0 (bank solved) or phi = 0 (sideslip solved) with aileron + rudder."""
    for lat in ("beta0", "phi0"):
        r = alpha3[(6, lat)]
        u = r.u.copy()
        u[0:2] += 5 * DEG  # left elevator segments: no effect once the left stabilizer is gone
        xd = np.array(f(r.x, u, r.p, ac.table_dm())).ravel()
        assert np.max(np.abs(xd[[0, 1, 2, 6, 7, 8]])) <= RESID
        assert abs(r.u[4]) < 2 * DEG and abs(r.u[5]) < 2 * DEG  # small lateral trim inputs
    b0, p0 = alpha3[(6, "beta0")], alpha3[(6, "phi0")]
    assert abs(b0.x[3]) > 0.05 * DEG and abs(p0.x[2]) > 0.05 * DEG  # the asymmetry needs a bank or a sideslip
    # the two lateral choices change the longitudinal trim only at second order
    assert abs(b0.x[0] - p0.x[0]) < 0.01 and abs(b0.u[0] - p0.u[0]) < 0.05 * DEG


# --- linearize / simulate with the run-time table vector -----------------------------------------------------------
def test_linearize_and_modes(ac, f, locus) -> None:
    """A = df/dx by AD with the run-time tables, against finite differences. beta = 0 and qhat = 0 are breakpoints
    of NASA's tables (README "Tables": beta -45..45 with 0, qhat -0.0075..0.0075 with 0), so at a symmetric trim the
    plant is only one-sided differentiable in beta and q: there AD must equal one of the one-sided differences."""
    r = next(p for p in locus if p.eas_kt == 100.0).result
    A, B = linearize(ac, r.x, r.u, r.p, f=f)
    tab = ac.table_dm()
    h = 1e-7  # inside one table cell on either side (alpha cells are >= 1 deg, qhat cells ~1e-3)

    def fx(dx: np.ndarray) -> np.ndarray:
        return np.array(f(r.x + dx, r.u, r.p, tab)).ravel()

    for j in range(12):
        e = np.zeros(12)
        e[j] = h
        fwd, bwd = (fx(e) - fx(0 * e)) / h, (fx(0 * e) - fx(-e)) / h
        ok = [np.allclose(A[:, j], d, rtol=1e-4, atol=1e-5) for d in (fwd, bwd)]
        assert any(ok), j
        if j not in (2, 6, 7, 8):  # smooth directions: both sides agree
            assert all(ok), j
    assert B.shape == (12, 10)
    m = modes_at(ac, r.x, r.u, r.p, f=f)
    assert m["short_period"].wn > m["phugoid"].wn and m["short_period"].zeta > 0 and m["dutch_roll"].zeta > 0


def test_simulate_from_trim_stays_trimmed(ac, f, locus) -> None:
    """From a trim with residual <= 1e-15 both integrators stay put: RK4 of a steady state is exact up to the
    residual, and the slowest unstable growth (none here; spiral stable) cannot amplify 1e-15 to 1e-8 in 5 s."""
    r = next(p for p in locus if p.eas_kt == 100.0).result
    step = rk4_step(ac, f)
    assert [step.name_in(i) for i in range(step.n_in())] == ["x", "u", "p", "dt", "tables"]
    _, xs = simulate_rk4(ac, r.x, lambda t, x: r.u, 5.0, 0.01, p0=r.p, step=step)
    _, xi = simulate_ivp(ac, r.x, r.u, 5.0, p=r.p, f=f, runtime=[ac.table_dm()])
    for traj in (xs, xi):
        assert np.max(np.abs(traj[-1, :9] - r.x[:9])) < 1e-8


# --- CLI -----------------------------------------------------------------------------------------------------------
def _cli(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "ftgc_codegen.cli", "trim", *args], capture_output=True, text=True,
                          cwd=ROOT, env=env, timeout=120)


def test_cli_trim_gtm_eas_knots() -> None:
    cp = _cli("gtm", "--alt", "800", "--alt-unit", "ft", "--speed", "100", "--speed-kind", "eas", "--speed-unit", "kt",
              "--gtm-data", str(GTM_PATH), "--json")
    assert cp.returncode == 0, cp.stderr
    d = json.loads(cp.stdout)
    assert abs(d["state"]["V_eas_kt"] - 100.0) < 1e-9 and abs(d["state"]["h_m"] - ALT) < 1e-9
    assert abs(d["state"]["alpha_deg"] - NASA_LOCUS_READ[100.0][0]) < TOL_ANGLE_OCCLUDED
    assert d["max_residual"] <= RESID


def test_cli_trim_gtm_alpha_case6() -> None:
    cp = _cli("gtm", "--alt", "800", "--alt-unit", "ft", "--speed", "95", "--speed-unit", "kt", "--alpha", "3",
              "--damage", "case=6", "--lateral", "phi0", "--gtm-data", str(GTM_PATH), "--json")
    assert cp.returncode == 0, cp.stderr
    d = json.loads(cp.stdout)
    assert abs(d["state"]["alpha_deg"] - 3) < 1e-12 and abs(d["state"]["phi_deg"]) < 1e-10
    assert d["damage"] == "case=6" and d["max_residual"] <= RESID


def main(argv: list[str]) -> int:
    """Write our locus beside NASA's numbers as a PNG (default out/gtm_trim_locus.png) and print the table."""
    out = Path(argv[0]) if argv else ROOT / "out" / "gtm_trim_locus.png"
    ac = make_aircraft(os.environ.get("FTGC_GTM_DATA") or ROOT.parent / "shared" / "data" / "gtm")
    pts = level_locus(ac, sorted({*NASA_LOCUS_READ, *range(60, 131, 5)}), alt_ft=800.0)
    plot_locus(pts, out, NASA_LOCUS_READ)
    cols = ("EAS kt", "alpha", "NASA", "elev", "NASA", "thr %", "NASA", "resid")
    print(" ".join(f"{c:>{w}s}" for c, w in zip(cols, (7, 7, 6, 7, 6, 7, 6, 8), strict=True)))
    for p in pts:
        n = NASA_LOCUS_READ.get(p.eas_kt)
        ns = [f"{v:6.2f}" for v in n] if n else ["     -"] * 3
        print(f"{p.eas_kt:7.1f} {p.alpha_deg:7.3f} {ns[0]} {p.elevator_deg:7.3f} {ns[1]} {p.throttle_pct:7.2f} {ns[2]} "
              f"{p.result.max_residual:8.1e}")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
