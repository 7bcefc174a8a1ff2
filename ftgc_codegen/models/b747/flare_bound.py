"""What the elevator can still do to the touchdown sink rate in the last second, and what the turbulence does there.

Issue "Airworthy flight" item 5 asks every one of 20 moderate-turbulence landings to touch down at <= 2 m/s. Two
properties of the aircraft, not of the controller, bound how narrow the touchdown's sink-rate spread can be:

1. The climb rate's answer to the elevator is non-minimum phase: a nose-up elevator first pushes the tail down, so the
   aircraft sinks faster before the pitch-up brings the lift (the zero of h'/delta_e; McRuer, Ashkenas & Graham,
   "Aircraft Dynamics and Automatic Control", §2 and §7). ``elevator_climb_response`` flies full nose-up elevator,
   ramped at its rate limit through the actuator lag to its stop, on the linearised model at the landing trim;
   ``elevator_dead_time`` is the time it takes before the climb rate has gained anything. An elevator command
   issued later than that before the wheels touch cannot lower the touchdown sink rate at all, and the nose-down
   side's tail-lift transient (``elevator_window_authority``) is the most it can raise the climb rate inside that
   window.
2. Inside that window the turbulence still moves the sink rate: ``gust_window_spread`` flies the generated nonlinear
   plant open loop (every input held at its trim value) through the project's Dryden turbulence
   (environment/turbulence.py, MIL-F-8785C) for the window's length, from the height that brings the wheels to the
   ground at its end, over many independent turbulence draws, and returns the spread of the climb-rate change. No
   causal controller removes it: what the elevator can do in the window is item 1's, and the gust in the window is
   not known at its start (the along-wind gust's correlation time near the ground is L_u / V ~ 0.3-0.6 s).

So even a controller that brought every landing to the window's start at the same, ideal sink rate would touch
down with at least the window's spread less the window's authority.

3. ``sink_rate_floor`` puts both together: the least climb-rate spread any elevator law can hold in that air, the
   linear-quadratic regulator that knows everything (the aircraft's state, the actuator and the turbulence filters'
   states) on ``gust_linear_model``, with its elevator rate kept inside the rate limit at 3 sigma.

Figures and what they say about item 5: docs/disturbances.md. tests/aircraft/test_b747_flare_bound.py checks each by
a second route: the linear elevator response against the nonlinear plant, the window's spread three ways (Monte Carlo
on the plant, the linear model's covariance, the Dryden autocorrelations), the floor's regulator flown on the plant.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.linalg import expm

H_DOT = 11  # the state h; its rate is the climb rate (aircraft.base.STATE_NAMES)


def _elevator(ac: Any) -> tuple[int, Any]:
    names = list(ac.input_names)
    i = names.index("elevator")
    return i, ac.inputs[i]


def elevator_climb_response(ac: Any, tr: Any, t_s: float = 3.0, effectiveness: float = 1.0, lag_s: float = 0.0,
                            direction: str = "up", dt: float = 0.005) -> tuple[np.ndarray, np.ndarray]:
    """(t, dh') of full elevator from the trim ``tr``: commanded as a ramp at the actuator's rate limit to its stop
    (nose-up: the lower stop; "down": the upper), through a first-order lag ``lag_s`` [s], scaled by the
    surface's ``effectiveness`` (the seed's Lambda, eq. 2.47-2.48), on the linearised model (exact zero-order-hold
    steps). dh' [m/s] is the climb rate's change from the trim's."""
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' (nose-up) or 'down', got {direction!r}")
    if not (0.0 < effectiveness <= 1.0):
        raise ValueError(f"effectiveness must be in (0, 1], got {effectiveness}")
    if not (math.isfinite(lag_s) and lag_s >= 0.0):
        raise ValueError(f"lag_s must be a finite number >= 0 s, got {lag_s}")
    from ftgc_codegen.aircraft.linearize import linearize

    x0, u0 = np.asarray(tr.x, float), np.asarray(tr.u, float)
    A, B = linearize(ac, x0, u0)
    ie, spec = _elevator(ac)
    n = A.shape[0]
    M = expm(np.block([[A, B[:, [ie]]], [np.zeros((1, n + 1))]]) * dt)
    Ad, bd = M[:n, :n], M[:n, n]
    stop = (spec.lo if direction == "up" else spec.hi) - u0[ie]
    sign = math.copysign(1.0, stop)
    steps = int(round(t_s / dt))
    t = np.arange(1, steps + 1) * dt
    x, de, out = np.zeros(n), 0.0, np.empty(steps)
    a = 1.0 - math.exp(-dt / lag_s) if lag_s > 0.0 else 1.0
    for k in range(steps):
        cmd = sign * min(abs(stop), spec.rate * t[k])
        de += a * (cmd - de)
        x = Ad @ x + bd * (effectiveness * de)
        out[k] = A[H_DOT] @ x
    return t, out


def elevator_dead_time(ac: Any, tr: Any, effectiveness: float = 1.0, lag_s: float = 0.0, t_max_s: float = 5.0) -> float:
    """Seconds after which full nose-up elevator (``elevator_climb_response``) has first raised the climb rate
    above the trim's: before it, the tail's down-load has the aircraft sinking faster than without the input."""
    t, dh = elevator_climb_response(ac, tr, t_max_s, effectiveness, lag_s)
    dipped = np.flatnonzero(dh < 0.0)
    if dipped.size == 0:
        return 0.0  # minimum phase: no dead time
    after = np.flatnonzero((dh > 0.0) & (np.arange(dh.size) > dipped[0]))
    if after.size == 0:
        raise ValueError(f"the climb rate has not recovered within {t_max_s} s of full nose-up elevator")
    k = after[0]
    # linear between the samples around the crossing
    return float(t[k - 1] + (t[k] - t[k - 1]) * (-dh[k - 1]) / (dh[k] - dh[k - 1]))


def elevator_window_authority(ac: Any, tr: Any, window_s: float, effectiveness: float = 1.0,
                              lag_s: float = 0.0) -> float:
    """The most [m/s] any elevator input inside a window of ``window_s`` seconds can raise the climb rate at its
    end: the nose-down side's tail-lift transient (full nose-down at the rate limit, its largest climb-rate gain
    within the window), since a nose-up input inside the dead time only sinks the aircraft."""
    _, dh = elevator_climb_response(ac, tr, window_s, effectiveness, lag_s, direction="down")
    return float(max(0.0, dh.max()))


def landing_trim(ac: Any, V: float, sink_mps: float, h: float = 3.0, flaps: float = 30.0) -> Any:
    """The landing configuration's trim (flaps, gear down) at airspeed V sinking at ``sink_mps``: the state of the
    last second of a flare."""
    from ftgc_codegen.aircraft.trim import trim

    return trim(ac, h, V, gamma=-math.asin(sink_mps / V), controls=ac.trim_controls(flaps=flaps, gear=1.0))


def gust_window_spread(tr: Any, window_s: float, level: str = "moderate", runs: int = 200, first_seed: int = 0,
                       dt: float = 0.02) -> dict[str, float]:
    """The turbulence's own share of the touchdown sink spread: the generated B747 plant flown open loop from the
    trim ``tr`` (its inputs held) for ``window_s`` seconds through Dryden turbulence of ``level``, from the height
    that its trim sink rate brings to h = 0 at the window's end, ``runs`` times with independent turbulence seeds.
    Returns the mean and standard deviation [m/s] of the change of the inertial climb rate over the window."""
    if not (math.isfinite(window_s) and window_s >= 2 * dt):
        raise ValueError(f"window_s must be a finite number >= two steps ({2 * dt} s), got {window_s}")
    if runs < 2:
        raise ValueError(f"runs must be >= 2 (a spread needs two), got {runs}")
    from ftgc_codegen.build import build
    from ftgc_codegen.closed_loop import AircraftPlant
    from ftgc_codegen.environment.spec import spec_from_mapping

    build("b747")
    plant = AircraftPlant("b747")
    u0 = np.array(tr.u, dtype=float)
    x0 = np.array(tr.x, dtype=float)
    steps = int(round(window_s / dt))
    x0[H_DOT] = -float(trim_climb_rate(plant.aircraft, tr)) * steps * dt  # the wheels at h = 0 at the end
    dhd = np.empty(runs)
    for r in range(runs):
        plant.environment = spec_from_mapping({"turbulence": level, "seed": first_seed + r}).build(
            dt=dt, input_names=plant.input_names, wingspan=plant.aircraft.b)
        plant.reset(x0, u0)
        # The reset state is the still-air trim, which the first step puts into the moving air. A trim in the
        # gust of that instant would hold that gust's lift all through the window (the gust decorrelates within
        # ~0.04 s near the ground, the offset stays): instead the window starts with the trim's velocity over the
        # ground and the air-relative state the gust makes of it (alpha off by the gust, the lift not yet moved).
        plant.step(0.0, u0, dt)
        plant.x = in_the_air(plant.x, x0, plant.wind_at_state)
        start = inertial_climb_rate(plant.x, plant.wind_at_state)
        for k in range(1, steps + 1):
            plant.step(k * dt, u0, dt)
        dhd[r] = inertial_climb_rate(plant.x, plant.wind_at_state) - start
    return {"mean_mps": float(dhd.mean()), "sigma_mps": float(dhd.std(ddof=1)), "runs": float(runs)}


def in_the_air(x: np.ndarray, x_trim: np.ndarray, wind_ned: np.ndarray) -> np.ndarray:
    """x with the air-relative Vt, alpha, beta of x_trim's still-air velocity over the ground flown in the wind."""
    from ftgc_codegen.environment.bundle import air_velocity_body, dcm_body_from_ned

    x = np.array(x, dtype=float)
    C_bn = dcm_body_from_ned(float(x[3]), float(x[4]), float(x[5]))
    v_gnd = dcm_body_from_ned(*(float(v) for v in x_trim[3:6])).T @ air_velocity_body(*(float(v) for v in x_trim[:3]))
    v_b = C_bn @ (v_gnd - np.asarray(wind_ned, float))
    V = float(np.linalg.norm(v_b))
    x[0], x[1], x[2] = V, math.atan2(v_b[2], v_b[0]), math.asin(v_b[1] / V)
    return x


def inertial_climb_rate(x: np.ndarray, wind_ned: np.ndarray) -> float:
    """dh/dt [m/s] over the ground: the air velocity of the 12-state x turned to NED (eq. 2.28) plus the wind."""
    from ftgc_codegen.environment.bundle import air_velocity_body, dcm_body_from_ned

    C_bn = dcm_body_from_ned(float(x[3]), float(x[4]), float(x[5]))
    v = C_bn.T @ air_velocity_body(float(x[0]), float(x[1]), float(x[2])) + np.asarray(wind_ned, float)
    return -float(v[2])


def trim_climb_rate(ac: Any, tr: Any) -> float:
    """The trim's climb rate [m/s] (negative: sinking), from the dynamics at the trim."""
    from ftgc_codegen.aircraft.rigid_body import dynamics

    f = dynamics(ac)
    return float(np.array(f(np.asarray(tr.x, float), np.asarray(tr.u, float), ac.param_defaults)).ravel()[H_DOT])


def gust_window_spread_spectral(ac: Any, tr: Any, window_s: float, level: str = "moderate", n: int = 400) -> float:
    """The same spread from the Dryden spectra's autocorrelations (environment.turbulence, MIL-F-8785C) on a
    heave model, an independent route to ``gust_window_spread``: the along-wind gust u_g changes the lift by
    -(dL/dV) u_g and the vertical gust w_g by -(dL/dalpha) w_g / V (from the linearised model at the trim), the
    aircraft's own sink rate is damped by the heave pole Z_w = -d(alpha')/d(alpha) (the attitude held), and u_g
    and w_g are independent: var = sum over the two of the double integral of h(T - s) h(T - s') R(s - s'),
    h(tau) = k exp(-Z_w tau). The intensities and scale lengths are the ones at the window's heights."""
    from ftgc_codegen.aircraft.linearize import linearize
    from ftgc_codegen.environment.turbulence import correlation_u, correlation_vw, dryden_parameters, level_parameters

    x0, u0 = np.asarray(tr.x, float), np.asarray(tr.u, float)
    A, _ = linearize(ac, x0, u0)
    V, gam = float(x0[0]), float(x0[4] - x0[1])
    z_w = -float(A[1, 1])
    k_u = V * math.cos(gam) * float(A[1, 0])  # d(h'')/d(Vt) = -V cos(gamma) d(alpha')/d(Vt); a tail gust is -Vt
    k_w = V * math.cos(gam) * float(A[1, 1]) / V  # d(h'')/d(w_g): w_g (down) lowers alpha by w_g / V
    w20, row = level_parameters(level)
    P = dryden_parameters(0.0, w20, row)  # h below 10 ft all through the window: the clamped parameters
    s = (np.arange(n) + 0.5) * window_s / n
    ds = window_s / n
    h = np.exp(-z_w * (window_s - s))
    lag = np.abs(s[:, None] - s[None, :]) * V  # separation in metres of air flown
    var_u = k_u**2 * P.sigma_u**2 * (h @ correlation_u(lag, P.L_u) @ h) * ds * ds
    var_w = k_w**2 * P.sigma_w**2 * (h @ correlation_vw(lag, P.L_w) @ h) * ds * ds
    return float(math.sqrt(var_u + var_w))


LONG = (0, 1, 4, 7)  # Vt, alpha, theta, q: the longitudinal states (aircraft.base.STATE_NAMES)


def _gust_model(tr: Any, level: str, wingspan: float) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """The Dryden filters of environment/turbulence.py (MIL-F-8785C) in time at the trim's airspeed, below 10 ft:
    states (x_u, z1, z2, m) driven by white noise of unit intensity (u's and w's), and the rows that give u_g
    (along the heading, = the wind's north at heading 0), w_g (down) and q_g from them."""
    from ftgc_codegen.environment.turbulence import LEVELS, dryden_parameters, level_parameters, rate_lengths

    if level not in LEVELS:
        raise ValueError(f"turbulence level must be one of {', '.join(LEVELS)}, got {level!r}")
    V = float(tr.x[0])
    w20, row = level_parameters(level)
    P = dryden_parameters(0.0, w20, row)
    a, c = 1.0 / P.L_w, 1.0 / rate_lengths(wingspan)[1]
    sq3 = math.sqrt(3.0)
    # in distance: x_u' = -x_u/L_u + sqrt(2/L_u) n_u; z1' = -a z1 + sqrt(a) n_w, z2' = a (z1 - z2), m' = c (y - m);
    # in time d/dt = V d/ds, and noise of unit intensity per metre is sqrt(V) of unit intensity per second
    As = np.array([[-1.0 / P.L_u, 0.0, 0.0, 0.0],
                   [0.0, -a, 0.0, 0.0],
                   [0.0, a, -a, 0.0],
                   [0.0, c * sq3, c * (1.0 - sq3), -c]])
    Bs = np.array([[math.sqrt(2.0 / P.L_u), 0.0], [0.0, math.sqrt(a)], [0.0, 0.0], [0.0, 0.0]])
    y = np.array([0.0, sq3, 1.0 - sq3, 0.0])
    rows = {"u": np.array([P.sigma_u, 0.0, 0.0, 0.0]), "w": P.sigma_w * y,
            "q": -P.sigma_w * c * (y - np.array([0.0, 0.0, 0.0, 1.0]))}
    return V * As, math.sqrt(V) * Bs, rows


def gust_linear_model(ac: Any, tr: Any, level: str = "moderate", damage: str = "elevator=0.5",
                      lag_s: float = 0.1) -> dict[str, np.ndarray]:
    """The longitudinal linear model at the trim ``tr`` with the turbulence in it: states X = (z, delta_e, x_u, z1,
    z2, m), z the longitudinal state (Vt, alpha, theta, q) less the air mass's displacement of it, delta_e the
    elevator behind its first-order lag ``lag_s`` (input: its command), the Dryden filters of ``_gust_model``
    driven by white noise through G; C gives the climb rate over the ground. ``damage``: the plant parameters'
    damage (e.g. the elevator's effectiveness).

    The linearisation (eq. 2.28 with the gust as the air mass's motion, rigid_body.state_derivative) puts the gust
    in the state: x_air = z + E W with E the air-relative state's response to the air mass's acceleration, so
    z' = A (z + E W) + b delta_e + J_q q_g and h'_ground = c (z + E W) - W_down."""
    import casadi as ca

    from ftgc_codegen.aircraft.damage import Damage
    from ftgc_codegen.aircraft.rigid_body import ENV_NAMES, state_derivative

    if not (math.isfinite(lag_s) and lag_s > 0.0):
        raise ValueError(f"lag_s must be a finite number > 0 s, got {lag_s}")
    x0, u0 = np.asarray(tr.x, float), np.asarray(tr.u, float)
    p0 = np.asarray(Damage.parse(damage, ac).params(0.0, ac), float)
    xs, us, es = ca.SX.sym("x", 12), ca.SX.sym("u", u0.size), ca.SX.sym("env", len(ENV_NAMES))
    xd = state_derivative(ac, xs, us, ca.DM(p0), es)
    jac = ca.Function("b747_gust_jacobians", [xs, us, es],
                      [ca.jacobian(xd, xs), ca.jacobian(xd, us), ca.jacobian(xd, es)])
    A12, B12, J12 = (np.array(m) for m in jac(x0, u0, np.zeros(len(ENV_NAMES))))
    ie, _ = _elevator(ac)
    L = list(LONG)
    A, b = A12[np.ix_(L, L)], B12[L, ie]
    E = J12[np.ix_(L, [ENV_NAMES.index("wind_n_dot"), ENV_NAMES.index("wind_d_dot")])]
    Jq = J12[L, ENV_NAMES.index("gust_q")]
    c_h, wd_h = A12[11, L], J12[11, ENV_NAMES.index("wind_d")]
    Af, Bf, rows = _gust_model(tr, level, ac.b)
    W = np.vstack([rows["u"], rows["w"]])  # (W_north, W_down) from the filter states (heading 0)
    n = 4 + 1 + 4
    Aa = np.zeros((n, n))
    Aa[:4, :4], Aa[:4, 4] = A, b
    Aa[:4, 5:] = A @ E @ W + np.outer(Jq, rows["q"])
    Aa[4, 4] = -1.0 / lag_s
    Aa[5:, 5:] = Af
    Ba = np.zeros((n, 1))
    Ba[4, 0] = 1.0 / lag_s
    G = np.zeros((n, 2))
    G[5:, :] = Bf
    C = np.zeros(n)
    C[:4], C[5:] = c_h, c_h @ E @ W + wd_h * rows["w"]
    return {"A": Aa, "B": Ba, "G": G, "C": C, "E": E}


def gust_window_spread_linear(ac: Any, tr: Any, window_s: float, level: str = "moderate") -> float:
    """``gust_window_spread`` on ``gust_linear_model`` (the elevator held): the aircraft on its trim over the
    ground, the filters stationary at the window's start, the spread of the climb rate's change over the window
    from the exact covariance propagation (Van Loan). A third route to the window's spread, and the check of the
    linear model the floor below is computed on."""
    from scipy.linalg import solve_continuous_lyapunov

    m = gust_linear_model(ac, tr, level, damage="")
    A, G, C = m["A"], m["G"], m["C"]
    n = A.shape[0]
    S0 = np.zeros((n, n))
    S0[5:, 5:] = solve_continuous_lyapunov(A[5:, 5:], -G[5:] @ G[5:].T)
    # Van Loan over short steps (over the whole window exp(A' T) of the fast w filter, ~exp(23 T), cancels)
    steps = max(1, int(math.ceil(window_s / 0.01)))
    M = expm(np.block([[-A, G @ G.T], [np.zeros((n, n)), A.T]]) * (window_s / steps))
    Phi_s = M[n:, n:].T
    Q_s = Phi_s @ M[:n, n:]
    Phi, Qw = np.eye(n), np.zeros((n, n))
    for _ in range(steps):
        Phi, Qw = Phi_s @ Phi, Phi_s @ Qw @ Phi_s.T + Q_s
    d = C @ Phi - C
    return float(math.sqrt(d @ S0 @ d + C @ Qw @ C))


def _weights(n: int, lag_s: float, speed_weight: float) -> tuple[np.ndarray, np.ndarray]:
    Cv = np.zeros(n)
    Cv[0] = speed_weight ** 0.5
    Kr = np.zeros(n)  # the elevator's rate is (v - delta_e) / lag = Kr X + v / lag
    Kr[4] = -1.0 / lag_s
    return Cv, Kr


def rate_weighted_lqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, rho: float, lag_s: float,
                      elevator: int) -> np.ndarray:
    """The state feedback v = -K X minimising E[X' Q X + rho elevator_rate^2], the elevator (state ``elevator``)
    behind a first-order lag of its command v: its rate (v - delta_e) / lag = Kr X + v / lag, so
    rho rate^2 = rho (Kr X)^2 + 2 rho (Kr X) v / lag + rho v^2 / lag^2 (a cross-weighted CARE)."""
    from scipy.linalg import solve_continuous_are

    Kr = np.zeros(A.shape[0])
    Kr[elevator] = -1.0 / lag_s
    R = np.array([[rho / lag_s**2]])
    N = (rho / lag_s) * Kr[:, None]
    P = solve_continuous_are(A, B, Q + rho * np.outer(Kr, Kr), R, s=N)
    return np.linalg.solve(R, B.T @ P + N.T)[0]


def regulator_cost(ac: Any, tr: Any, K: np.ndarray, rho: float, level: str = "moderate",
                   damage: str = "elevator=0.5", lag_s: float = 0.1, speed_weight: float = 0.01) -> float:
    """E[h'^2 + speed_weight dV^2 + rho elevator_rate^2] in stationary turbulence under the state feedback
    v = -K X on ``gust_linear_model`` (inf where it does not stabilise)."""
    from scipy.linalg import solve_continuous_lyapunov

    m = gust_linear_model(ac, tr, level, damage, lag_s)
    Acl = m["A"] - m["B"] @ np.asarray(K, float)[None, :]
    if np.any(np.linalg.eigvals(Acl).real >= 0.0):
        return math.inf
    S = solve_continuous_lyapunov(Acl, -m["G"] @ m["G"].T)
    Cv, Kr = _weights(Acl.shape[0], lag_s, speed_weight)
    rate = Kr - np.asarray(K, float) / lag_s
    return float(m["C"] @ S @ m["C"] + Cv @ S @ Cv + rho * rate @ S @ rate)


def sink_rate_floor(ac: Any, tr: Any, level: str = "moderate", damage: str = "elevator=0.5", lag_s: float = 0.1,
                    rate_limit_sigmas: float = 3.0, speed_weight: float = 0.01) -> dict[str, Any]:
    """The least standard deviation of the climb rate [m/s] that an elevator control law can hold in Dryden
    turbulence of ``level`` near the ground, at the trim ``tr`` (``gust_linear_model``): the linear-quadratic
    regulator with *full information* (the aircraft's longitudinal state, the actuator and the turbulence filters'
    states) minimising E[h'^2 + speed_weight dV^2 + rho elevator_rate^2] (``regulator_cost``), rho the smallest
    that keeps the elevator's rate at ``rate_limit_sigmas`` standard deviations inside its rate limit. A control
    law that knows less (every real one) or meets the rate limit as a hard limit does no better than this floor.
    Returns the climb rate's, the elevator's and its rate's standard deviations, rho and the gain K."""
    from scipy.linalg import solve_continuous_lyapunov

    if not (math.isfinite(rate_limit_sigmas) and rate_limit_sigmas > 0.0):
        raise ValueError(f"rate_limit_sigmas must be a finite number > 0, got {rate_limit_sigmas}")
    m = gust_linear_model(ac, tr, level, damage, lag_s)
    Aa, Ba, G, C = m["A"], m["B"], m["G"], m["C"]
    Cv, Kr = _weights(Aa.shape[0], lag_s, speed_weight)
    Q = np.outer(C, C) + np.outer(Cv, Cv)

    def solve(rho: float) -> dict[str, Any]:
        K = rate_weighted_lqr(Aa, Ba, Q, rho, lag_s, 4)
        S = solve_continuous_lyapunov(Aa - Ba @ K[None, :], -G @ G.T)
        rate = Kr - K / lag_s
        return {"sigma_climb_rate_mps": float(math.sqrt(C @ S @ C)),
                "sigma_elevator_rate_degps": float(math.degrees(math.sqrt(rate @ S @ rate))),
                "sigma_elevator_deg": float(math.degrees(math.sqrt(S[4, 4]))), "rho": rho, "K": K}

    _, spec = _elevator(ac)
    limit = math.degrees(spec.rate) / rate_limit_sigmas
    lo, hi = -8.0, 4.0  # log10 rho, bisected for the rate's sigma at the limit's share
    if solve(10.0**lo)["sigma_elevator_rate_degps"] <= limit:
        hi = lo
    else:
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if solve(10.0**mid)["sigma_elevator_rate_degps"] > limit else (lo, mid)
    return solve(10.0**hi)
