"""Rigid-body equations: the wind-axis form (A.7, A.10, A.16) against the chain rule of the body-axis form."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from ftgc_codegen.aircraft import atmosphere as atm
from ftgc_codegen.aircraft import rigid_body as rb


def _random_inertia(rng: np.random.Generator) -> np.ndarray:
    # a physical full tensor (Ixy, Iyz != 0): I = R diag(principal) R^T with triangle inequalities kept
    a, b = rng.uniform(1e6, 4e7, 2)
    c = rng.uniform(abs(a - b) + 1e5, a + b)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return Q @ np.diag([a, b, c]) @ Q.T


def test_wind_axis_equals_chain_rule_of_body_axis_1000_states():
    """Acceptance 1: at 1000 random states, forces, moments and full inertia tensors the wind-axis x_dot equals
    d(body->wind)/d(xb) * body-axis xb_dot (CasADi AD of eq. A.2-A.4) to 1e-10 relative."""
    xb = ca.SX.sym("xb", 12)
    F, M, m = ca.SX.sym("F", 3), ca.SX.sym("M", 3), ca.SX.sym("m")
    I = ca.SX.sym("I", 3, 3)
    x = rb.body_to_wind_state(xb)
    chain = ca.jacobian(x, xb) @ rb.body_axis_ode(xb, F, M, m, I)
    wind = rb.wind_axis_ode(x, F, M, m, I)
    fun = ca.Function("cmp", [xb, F, M, m, I], [chain, wind])
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(1000):
        Vt = rng.uniform(20, 300)
        al, be = rng.uniform(-0.5, 0.5), rng.uniform(-0.4, 0.4)
        u, v, w = Vt * math.cos(al) * math.cos(be), Vt * math.sin(be), Vt * math.sin(al) * math.cos(be)
        rest = np.concatenate([rng.uniform(-1.2, 1.2, 2), rng.uniform(-3, 3, 1), rng.uniform(-0.5, 0.5, 3),
                               rng.uniform(-1e4, 1e4, 2), rng.uniform(0, 1e4, 1)])
        mass = rng.uniform(10, 4e5)
        Fv = rng.normal(size=3) * mass * 5
        Mv = rng.normal(size=3) * 1e6
        c, wv = (np.array(o).ravel() for o in fun(np.r_[u, v, w, rest], Fv, Mv, mass, _random_inertia(rng)))
        worst = max(worst, float(np.max(np.abs(c - wv) / (np.abs(wv) + 1e-3))))
    print(f"worst relative difference wind vs chain rule of body form: {worst:.2e}")
    assert worst < 1e-10


def test_full_inertia_moment_equation_matches_seed_eq_2_27_when_symmetric():
    """With Ixy = Iyz = 0, I^-1 (M - w x I w) is the seed's eq. 2.27 written out."""
    rng = np.random.default_rng(2)
    Ix, Iy, Iz, Ixz = 1.8e7, 3.3e7, 4.9e7, 9.7e5
    I = np.array([[Ix, 0, -Ixz], [0, Iy, 0], [-Ixz, 0, Iz]])
    for _ in range(20):
        p, q, r = rng.normal(size=3)
        Mx, My, Mz = rng.normal(size=3) * 1e6
        rhs = np.array([Mx + (Iy - Iz) * q * r + Ixz * p * q, My + (Iz - Ix) * p * r + Ixz * (r**2 - p**2),
                        Mz + (Ix - Iy) * p * q - Ixz * q * r])  # eq. 2.27
        ref = np.linalg.solve(I, rhs)
        got = np.array(rb.angular_acceleration(ca.DM([p, q, r]), ca.DM([Mx, My, Mz]), ca.DM(I))).ravel()
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-15)


def test_flight_path_angles_against_rotation_matrices():
    """gamma, chi, mu from the state equal the angles of C_wn = C_wb (eq. 2.2) C_bn (eq. 2.28 transposed)."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        x = np.zeros(12)
        x[0] = 100
        x[1:3] = rng.uniform(-0.3, 0.3, 2)
        x[3:6] = rng.uniform(-1.0, 1.0, 3) * [1.2, 0.8, 3]
        al, be = x[1], x[2]
        Cwb = np.array([[math.cos(al) * math.cos(be), math.sin(be), math.sin(al) * math.cos(be)],
                        [-math.cos(al) * math.sin(be), math.cos(be), -math.sin(al) * math.sin(be)],
                        [-math.sin(al), 0, math.cos(al)]])
        Cwn = Cwb @ np.array(rb.body_to_ned(*x[3:6])).T
        # C_wn = R1(mu) R2(gamma) R3(chi): C[0,2] = -sin(gamma), C[0,1]/C[0,0] = tan(chi), C[1,2]/C[2,2] = tan(mu)
        g_ref = -math.asin(Cwn[0, 2])
        c_ref = math.atan2(Cwn[0, 1], Cwn[0, 0])
        m_ref = math.atan2(Cwn[1, 2], Cwn[2, 2])
        g, c, m = (float(v) for v in rb.flight_path_angles(ca.DM(x)))
        assert g == pytest.approx(g_ref, abs=1e-12)
        assert math.remainder(c - c_ref, 2 * math.pi) == pytest.approx(0, abs=1e-12)
        assert math.remainder(m - m_ref, 2 * math.pi) == pytest.approx(0, abs=1e-12)
        th = rb.theta_for_gamma(al, be, x[3], g)
        assert math.remainder(th - x[4], 2 * math.pi) == pytest.approx(0, abs=1e-9) or abs(x[4]) > 1.0


def test_moment_transfer_and_engine_moment():
    F = ca.DM([1000.0, 0.0, 0.0])
    M = rb.transfer_moment(ca.DM.zeros(3), F, [0.0, 0.0, 2.0], [0.0, 0.0, 0.0])
    assert float(M[1]) == pytest.approx(2000.0)  # thrust line below the CG pitches nose up
    Fe, Me = rb.engine_force_moment(1000.0, (1.0, 0.0, 0.0), (5.0, -10.0, 2.0), (1.0, 0.0, 0.0))
    np.testing.assert_allclose(np.array(Me).ravel(), [0.0, 2000.0, 10000.0])  # left engine yaws nose right
    np.testing.assert_allclose(np.array(Fe).ravel(), [1000.0, 0, 0])


def test_isa_float_and_symbolic_agree_with_tables():
    # USSA 1976 table (geopotential altitude): 3000 m 0.90925 kg/m^3, 11000 m 0.36392; a(0) = 340.294 m/s
    for h, rho in ((0.0, 1.225), (3000.0, 0.90925), (11000.0, 0.36392)):
        assert atm.density(h) == pytest.approx(rho, rel=2e-4)
    # independent route: integrate the hydrostatic equation dp/dh = -rho g, rho = p / (R T(h))
    from scipy.integrate import solve_ivp

    T = lambda h: atm.T0 + atm.LAPSE * min(h, atm.H_TROPO)  # noqa: E731
    sol = solve_ivp(lambda h, p: -p / (atm.R_AIR * T(h)) * atm.G0, (0, 18000), [atm.P0], rtol=1e-11, atol=1e-6,
                    dense_output=True)
    for h in (2000.0, 9000.0, 14000.0, 18000.0):
        assert atm.isa(h)[1] == pytest.approx(float(sol.sol(h)[0]), rel=1e-8)
    hs = ca.SX.sym("h")
    fs = ca.Function("isa", [hs], list(atm.isa(hs)))
    for h in (0.0, 5000.0, 11000.0, 16000.0):
        np.testing.assert_allclose([float(v) for v in fs(h)], atm.isa(h), rtol=1e-12)
    assert atm.speed_of_sound(0.0) == pytest.approx(340.294, abs=1e-3)
    assert atm.eas_to_tas(atm.tas_to_eas(150.0, 3000.0), 3000.0) == pytest.approx(150.0)
    with pytest.raises(atm.AtmosphereRangeError, match="outside"):
        atm.isa(30000.0)
