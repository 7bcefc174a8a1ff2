"""Nonlinear dynamic inversion (NDI) baseline for the UAV glide slope (seed §4.4.1, the DI of refs 53-54).

Three channels, each inverting the aircraft's own CasADi model (models/uav/aircraft.py):
- pitch rate: q' = M_y(delta_e) / Iy (+ inertia coupling) is affine in delta_e for this airframe (Cm linear in
  delta_e), so delta_e = (nu_q - q'(delta_e = 0)) / (dq'/d delta_e) gives q' = nu_q exactly (one Newton step on an
  affine map); nu_q = k_q (q_cmd - q);
- flight path (outer loop, time-scale separation): q_cmd = nu_gamma = k_g (gamma_c - gamma) + k_i int(gamma_c -
  gamma) dt, the desired gamma' (gamma' = q - alpha' ~ q once the short period has settled);
- speed: Vt' is affine in the thrust T (T cos(alpha) cos(beta) / m), so T_des = m (nu_V - Vt'(T = 0)) /
  (cos(alpha) cos(beta)) with nu_V = k_V (v_c - Vt), and throttle from T(Vt, throttle) = T_des by Newton steps on
  the propeller model (clamped to 0..1: a stopped or saturated motor cannot be inverted).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.aircraft.atmosphere import isa

from ..uav.aircraft import UAV


@dataclass(frozen=True)
class NdiGains:
    """k_gamma = 1/tau_gamma and k_v = 1/tau_v make the NDI realise the guidance's own first-order loop models
    (seed eq. 3.22-3.23), so the ZEM commands mean what their derivation assumes."""

    k_q: float = 8.0  # 1/s, pitch-rate loop
    k_gamma: float = 1.0  # 1/s, flight-path proportional (= 1 / tau_gamma of the UAV guidance)
    k_i: float = 0.2  # 1/s^2, flight-path integral
    k_v: float = 0.5  # 1/s, speed loop (= 1 / tau_v)
    newton_steps: int = 8


def pitch_accel_affine(ac: UAV, x: ca.SX, throttle: ca.SX, p: ca.SX | None = None) -> tuple[ca.SX, ca.SX]:
    """q'(x, u) = a + b delta_e: (a, b) from the plant's own equations (b = dq'/d delta_e = qbar S c Cm_de / Iy)."""
    pv = ca.DM(ac.param_defaults) if p is None else p
    de = ca.SX.sym("de_ndi")
    qd = rb.state_derivative(ac, x, ca.vertcat(throttle, de, 0.0, 0.0), pv)[7]
    a = ca.substitute(qd, de, 0.0)
    b = ca.substitute(ca.jacobian(qd, de), de, 0.0)
    return a, b


def elevator_for(ac: UAV, x: ca.SX, throttle: ca.SX, nu_q: ca.SX) -> ca.SX:
    """delta_e with q' = nu_q (unsaturated)."""
    a, b = pitch_accel_affine(ac, x, throttle)
    return (nu_q - a) / b


def thrust_required(ac: UAV, x: ca.SX, elevator: ca.SX, nu_v: ca.SX) -> ca.SX:
    """Thrust T with Vt' = nu_v (thrust along the body x axis through the CG)."""
    p0 = list(ac.param_defaults)
    p0[ac.param_names.index("k_thrust")] = 0.0  # the airframe without thrust
    vd0 = rb.state_derivative(ac, x, ca.vertcat(0.0, elevator, 0.0, 0.0), ca.DM(p0))[0]
    m = float(ac.mass)
    return m * (nu_v - vd0) / (ca.cos(x[1]) * ca.cos(x[2]))


def throttle_for(ac: UAV, Va: ca.SX, h: ca.SX, T_des: ca.SX, steps: int = 8) -> ca.SX:
    """Throttle with thrust(Va, throttle) = T_des by Newton steps on the propeller model, clamped to 0..1."""
    rho = isa(h)[2]
    d = ca.SX.sym("dth_ndi")
    T = ac.thrust(Va, d, rho)
    th = 0.7 + 0.0 * Va
    for _ in range(steps):
        Tk = ca.substitute(T, d, th)
        dT = ca.substitute(ca.jacobian(T, d), d, th)
        th = ca.fmin(ca.fmax(th - (Tk - T_des) / ca.fmax(dT, 1e-3), 0.0), 1.0)
    return th
