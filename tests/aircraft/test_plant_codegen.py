"""The plant generated to C with its RK4 step against the reference path (CasADi f + solve_ivp), issue 3."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ftgc_codegen.aircraft.rigid_body import dynamics
from ftgc_codegen.aircraft.trim import trim
from ftgc_codegen.build import build
from ftgc_codegen.models.b747.aircraft import make_aircraft
from ftgc_codegen.runtime import load_plant


@pytest.fixture(scope="module")
def b747():
    build("b747")
    ac = make_aircraft()
    return ac, load_plant("b747"), dynamics(ac), trim(ac, 3000.0, 150.0)


def test_generated_b747_plant_matches_solve_ivp_over_30s(b747):
    """30 s open loop from the 3000 m / 150 m/s trim with 0.5 deg elevator, aileron and rudder steps at 1 s:
    C RK4 at dt = 0.01 s vs solve_ivp (DOP853, rtol 1e-10) step by step with the same ZOH inputs. RK4's
    global error is O(dt^4), ~1e-9 of the motion here, so the issue's 1e-6 relative bound holds with margin."""
    ac, plant, f, tr = b747
    x0, u0, p0 = np.array(tr.x), np.array(tr.u), np.array(tr.p)
    du = np.zeros_like(u0)
    names = list(ac.input_names)
    for k, nm in enumerate(names):
        if nm != names[0] and k <= 3:
            du[k] = np.radians(0.5)

    def u_of(t: float) -> np.ndarray:
        return u0 + (du if t >= 1.0 else 0.0)

    dt, n = 0.01, 3000
    x = x0.copy()
    xs = []
    xr = x0.copy()
    ref = []
    for k in range(n):
        uk = u_of(k * dt)
        x = plant.step(x, uk, p0, dt).copy()
        assert plant.status == 0
        xs.append(x)
        sol = solve_ivp(lambda t, y, uk=uk: np.array(f(y, uk, p0)).ravel(), (0, dt), xr, method="DOP853",
                        rtol=1e-10, atol=1e-10)
        xr = sol.y[:, -1]
        ref.append(xr)
    xs, ref = np.array(xs), np.array(ref)
    scale = np.maximum(np.abs(ref).max(axis=0), 1.0)
    err = np.abs(xs - ref).max(axis=0) / scale
    assert err.max() <= 1e-6, dict(zip(plant.state_names, err))
    assert np.ptp(xs[:, 3]) > np.radians(0.5)  # the steps moved the aircraft (phi changed)


def test_plant_f_equals_the_casadi_reference(b747):
    ac, plant, f, tr = b747
    rng = np.random.default_rng(1)
    for _ in range(50):
        x = np.array(tr.x) + rng.normal(scale=[5, .05, .05, .2, .05, .5, .1, .1, .1, 100, 100, 50])
        u = np.array(tr.u) + rng.normal(scale=0.02, size=len(tr.u))
        ref = np.array(f(x, u, tr.p)).ravel()
        np.testing.assert_allclose(plant.f(x, u, tr.p), ref, rtol=1e-12, atol=1e-12)


def test_non_finite_state_is_flagged_and_not_propagated(b747):
    _, plant, _, _ = b747
    out = plant.step(np.full(12, np.nan), np.zeros(len(plant.input_names)), plant.param_defaults, 0.01)
    assert plant.status < 0 and np.all(np.isnan(out))  # the (non-finite) input state comes back, flagged
