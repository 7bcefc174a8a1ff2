"""Inertially smoothed air data: what the controller is given for airspeed, angle of attack and the wind.

The air-data sensors (pitot, vanes) see the turbulence; the inertial reference (INS) does not. A flight-path and
speed controller fed raw vane alpha and pitot airspeed chases every gust: holding the vane's alpha makes the aircraft
ride the vertical gusts and works the elevator stop to stop, and holding pitot airspeed works the throttle. Transport
air-data/inertial systems blend the two (a complementary filter, as in "inertially smoothed" airspeed and alpha):

    W_hat += (dt / tau) (W - W_hat)            the wind estimate, INS minus air data, low-passed
    v_air' = v_ground - W_hat                   ground velocity from the INS, so v_air' = v_air + (W - W_hat)

so below 1/tau the controller sees the air data, above it the inertial velocity; the ground velocity it computes
from v_air' + W_hat stays the INS's, exactly. Only the longitudinal plane is smoothed: the body-y (sideslip) part of
W - W_hat stays in the air data and the wind estimate, because the lateral loops coordinate on the sideslip the
fin feels (smoothing it too put the B747's ailerons at their stops three times as long in moderate turbulence).
With a constant wind W_hat = W, so nothing changes (bit for bit: the air data are not recomputed).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import FtgcError
from .bundle import air_velocity_body, dcm_body_from_ned


class InertialSmoothing:
    """``apply(x_measured, wind) -> (x_for_controller, wind_estimate)`` once per step, in time order; the state
    layout is the 12-state one (Vt, alpha, beta, phi, theta, psi, p, q, r, xe, ye, h). ``tau_s``: the blend's
    time constant [s]; ``dt``: the step [s]."""

    def __init__(self, tau_s: float, dt: float) -> None:
        if not (math.isfinite(tau_s) and tau_s > 0.0):
            raise FtgcError(f"air-data smoothing time constant must be a finite number > 0 s, got {tau_s}")
        if not (math.isfinite(dt) and 0.0 < dt <= tau_s):
            raise FtgcError(f"air-data smoothing step must be in (0, tau = {tau_s}] s, got {dt}")
        self.tau_s, self.dt = float(tau_s), float(dt)
        self.reset()

    def reset(self) -> None:
        self.wind_hat: np.ndarray | None = None

    def apply(self, x: np.ndarray, wind: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = np.asarray(wind, dtype=float)
        if self.wind_hat is None:
            self.wind_hat = w.copy()  # starts settled: the first step sees the air data as they are
        else:
            self.wind_hat = self.wind_hat + (self.dt / self.tau_s) * (w - self.wind_hat)
        d = w - self.wind_hat
        if not d.any():
            return x, w
        Vt, al, be, phi, th, psi = (float(v) for v in x[:6])
        C_bn = dcm_body_from_ned(phi, th, psi)
        d = d - C_bn[1] * (C_bn[1] @ d)  # keep the body-y (sideslip) part in the air data
        v_b = air_velocity_body(Vt, al, be) + C_bn @ d
        V = float(np.linalg.norm(v_b))
        if not V > 0.0:
            return x, w
        x = np.array(x, dtype=float)
        x[0], x[1], x[2] = V, math.atan2(v_b[2], v_b[0]), math.asin(max(-1.0, min(1.0, v_b[1] / V)))
        return x, w - d
