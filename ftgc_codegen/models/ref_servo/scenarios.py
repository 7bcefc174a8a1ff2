"""Reference scenarios on the reference models (known answers; the main job until the aircraft land)."""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from ftgc_codegen.runtime import load_controller
from ftgc_codegen.scenarios.base import Scenario, SimResult, register


def _ref_servo_step(duration_s: float = 20.0, d: float = 0.7, ref: float = 0.5) -> SimResult:
    """Reference (c): the pendulum with a constant moment d tracks a theta step; z carries d, the servo
    removes the steady-state error. Known answer: theta -> ref, u -> (w2 sin(ref) - d) / b."""
    from .model import W2, B, C

    ctrl = load_controller("ref_servo")
    dt = ctrl.dt
    n = int(round(duration_s / dt))
    x = np.zeros(2)
    rows = np.zeros((n + 1, 7))
    for k in range(n + 1):
        t = k * dt
        r = ref if t >= 1.0 else 0.0
        u = float(ctrl.step([x[0], x[1], r, d])[0])
        tel = ctrl.telemetry
        rows[k] = [t, x[0], r, x[1], u, tel["pitch.iterations"], tel["pitch.status"]]
        if k < n:
            x = solve_ivp(lambda _t, y, uk: [y[1], -W2 * np.sin(y[0]) - C * y[1] + B * uk + d], (0, dt), x,
                          args=(u,), rtol=1e-9, atol=1e-12).y[:, -1]
    t, th, r = rows[:, 0], rows[:, 1], rows[:, 2]
    after = t >= 6.0
    u_eq = (W2 * np.sin(ref) - d) / B
    metrics = {
        "theta_error_rms_after_6s_rad": float(np.sqrt(np.mean((th[after] - r[after]) ** 2))),
        "theta_final_error_rad": float(th[-1] - ref),
        "u_final": float(rows[-1, 4]),
        "u_equilibrium_analytic": float(u_eq),
        "riccati_iterations_mean": float(rows[:, 5].mean()),
        "riccati_fallbacks": int(ctrl.telemetry["pitch.fallbacks"]),
        "status_min": int(rows[:, 6].min()),
    }
    series = {"t_s": t, "theta_rad": th, "theta_ref_rad": r, "q_radps": rows[:, 3], "u": rows[:, 4],
              "riccati_iterations": rows[:, 5]}
    figs = [{"file": "theta.png", "title": "ref_servo: theta tracking with a constant moment",
             "y": ["theta_rad", "theta_ref_rad"], "ylabel": "theta (rad)"},
            {"file": "control.png", "title": "ref_servo: control", "y": ["u"], "ylabel": "u (-)"}]
    return SimResult(series, metrics, figs)


register(Scenario("ref-servo-step", "reference (c): z bias state + integral servo tracking a step",
                  _ref_servo_step, 20.0, accepts=('d', 'ref'), defaults={"d": 0.7, "ref": 0.5}))
