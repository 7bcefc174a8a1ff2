"""Open-loop simulation: the reference path (scipy solve_ivp on the CasADi plant) and a fixed-step RK4 step as a
CasADi Function (x_{k+1} = rk4(x_k, u_k, p_k, dt), zero-order hold on u and p over the step) for code generation."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from ..errors import FtgcError
from . import rigid_body as rb
from .base import Aircraft

if TYPE_CHECKING:
    from .damage import Damage


class SimulationError(FtgcError):
    """The open-loop simulation failed (non-finite state, integrator failure)."""


def rk4_step(aircraft: Aircraft, f: ca.Function | None = None) -> ca.Function:
    """CasADi Function rk4(x[12], u[nu], p[np], dt, *runtime) -> x_next[12]: one classical Runge-Kutta 4 step.

    Run-time inputs of the plant (e.g. the GTM's ``tables``) follow dt, as in codegen.plant_functions."""
    f = f or rb.dynamics(aircraft)
    x, u, p = ca.SX.sym("x", 12), ca.SX.sym("u", f.size1_in(1)), ca.SX.sym("p", f.size1_in(2))
    rt = rb.runtime_symbols(f, 3)
    dt = ca.SX.sym("dt")
    k1 = f(x, u, p, *rt)
    k2 = f(x + dt / 2 * k1, u, p, *rt)
    k3 = f(x + dt / 2 * k2, u, p, *rt)
    k4 = f(x + dt * k3, u, p, *rt)
    xn = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function(f"rk4_{aircraft.name}", [x, u, p, dt, *rt], [xn],
                       ["x", "u", "p", "dt", *(f.name_in(i) for i in range(3, f.n_in()))], ["x_next"])


def simulate_rk4(aircraft: Aircraft, x0: np.ndarray, u_of_t: Callable[[float, np.ndarray], np.ndarray],
                 t_end: float, dt: float, damage: Damage | None = None, p0: np.ndarray | None = None,
                 step: ca.Function | None = None, runtime: rb.RuntimeValues = None) -> tuple[np.ndarray, np.ndarray]:
    """Fixed-step simulation with the RK4 Function; u_of_t(t, x) gives the commanded input, damage (if any) gives
    p(t) and the effective input. ``runtime``: values of the aircraft's run-time inputs (default: its providers;
    see rigid_body.runtime_values). Returns times (N+1) and states (N+1, 12)."""
    step = step or rk4_step(aircraft)
    rtv = rb.runtime_values(aircraft, runtime, step, 4)  # DMs built once, not per step
    n = int(round(t_end / dt))
    ts = np.arange(n + 1) * dt
    xs = np.empty((n + 1, 12))
    xs[0] = x0
    pdef = np.asarray(aircraft.param_defaults if p0 is None else p0, float)
    if damage is not None:
        damage.reset()
    for k in range(n):
        t = ts[k]
        u = np.asarray(u_of_t(t, xs[k]), float)
        p = pdef
        if damage is not None:
            p = damage.params(t, aircraft, pdef)
            u = damage.effective_u(t, u, aircraft)
        xs[k + 1] = np.array(step(xs[k], u, p, dt, *rtv)).ravel()
        if not np.all(np.isfinite(xs[k + 1])):
            raise SimulationError(f"state became non-finite at t = {ts[k + 1]:.3f} s")
    return ts, xs


def simulate_ivp(aircraft: Aircraft, x0: np.ndarray, u: np.ndarray, t_end: float, p: np.ndarray | None = None,
                 rtol: float = 1e-10, atol: float = 1e-12, t_eval: np.ndarray | None = None,
                 f: ca.Function | None = None, runtime: rb.RuntimeValues = None) -> tuple[np.ndarray, np.ndarray]:
    """Reference open-loop path: solve_ivp (DOP853) with constant input u, parameters p and run-time values
    ``runtime`` (default: the aircraft's providers)."""
    f = f or rb.dynamics(aircraft)
    rtv = rb.runtime_values(aircraft, runtime, f, 3)
    pv = np.asarray(aircraft.param_defaults if p is None else p, float)
    uv = np.asarray(u, float)
    sol = solve_ivp(lambda t, x: np.array(f(x, uv, pv, *rtv)).ravel(), (0.0, t_end), np.asarray(x0, float),
                    method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval)
    if not sol.success:
        raise SimulationError(f"solve_ivp failed: {sol.message}")
    return sol.t, sol.y.T
