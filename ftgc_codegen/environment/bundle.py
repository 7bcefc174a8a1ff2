"""The disturbances of one run, stepped by the closed loop. Per step, in this order:

    x = dist.perturb(t, x)                          # a due state jump (once)
    y = dist.measure(x)                             # what the controller sees
    u = dist.actuators.step(controller(y))          # delay and lag between command and plant
    wind, wind_dot, gust_pqr = dist.environment(t, x, dt)
    x = plant.step(x, u, wind, wind_dot, gust_pqr, dt)

With an empty spec every call is the identity (or zeros for the environment), bit for bit, and draws nothing.

``environment`` returns, for the step [t, t+dt]:
  wind_ned      the air mass's velocity over the ground at t (m/s, N/E/D: D is down);
  wind_ned_dot  its mean rate of change over the step along the aircraft's path, (W(t+dt) - W(t))/dt, with the
                position at t+dt predicted from the ground velocity at t (so a plant that holds it over the step
                changes the air-relative velocity by exactly the wind's change); for the turbulence this is the
                frozen field's change over the V dt flown;
  gust_pqr      rotational turbulence (p_g, q_g, r_g) in body axes (rad/s): the aero sees p - p_g etc.
It advances the turbulence, so it must be called once per step, in time order (it raises otherwise).

Turbulence frame (documented approximation): the Dryden components are defined along the flight path (u forward,
v right, w down). frame='heading' (default) takes that frame as the heading psi with pitch and bank neglected: the
NED turbulence is Rz(psi) (u, v, w), so w is vertical (as the low-altitude model wants) and the error is second order
in theta and phi. frame='body' uses the full body axes (C_nb (u, v, w)). gust_pqr is rotated into body axes either
way. The frame's rotation is taken at t for both ends of wind_ned_dot, so a turn does not appear as wind change.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import FtgcError
from .actuators import Actuators
from .perturb import Perturbations
from .sensors import SensorModel, typical_sensor
from .turbulence import POE_BY_ROW, DrydenTurbulence
from .units import DEG


def dcm_body_from_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """C_bn (3-2-1 Euler angles): v_body = C_bn v_ned."""
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array([[ct * cp, ct * sp, -st],
                     [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
                     [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct]])


def air_velocity_body(Vt: float, alpha: float, beta: float) -> np.ndarray:
    """(u, v, w) of the air-relative velocity in body axes from airspeed, alpha and beta (seed eq. 2.28)."""
    return np.array([Vt * math.cos(alpha) * math.cos(beta), Vt * math.sin(beta),
                     Vt * math.sin(alpha) * math.cos(beta)])


def _rz(psi: float) -> np.ndarray:
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class Disturbances:
    """Built by ``DisturbanceSpec.build``; see the module docstring for the per-step protocol."""

    # spec: a spec.DisturbanceSpec, which builds this bundle (DisturbanceSpec.build); not imported here, so the two
    # modules depend one way
    def __init__(self, spec: Any, *, dt: float, input_names: Sequence[str], wingspan: float | None = None,
                 track_rad: float = 0.0, surfaces: Sequence[str] | None = None, ground_altitude: float = 0.0):
        self.spec = spec
        self.dt = float(dt)
        self.seed = 0 if spec.seed is None else spec.seed
        self.track_rad = float(track_rad)
        self.ground_altitude = float(ground_altitude)
        self.steady = tuple(spec.winds) + tuple(c.steady(self.track_rad) for c in spec.crosswinds)
        self.turbulence: DrydenTurbulence | None = None
        if spec.turbulence is not None:
            if wingspan is None:
                raise FtgcError("--turbulence needs the aircraft's wingspan (the rotational components use it)")
            ts = spec.turbulence
            self.turbulence = DrydenTurbulence(w20=ts.w20, poe_row=ts.poe_row, wingspan=wingspan,
                                               seed=self.seed if ts.seed is None else ts.seed)
        self._has_wind = spec.has_wind
        # sensors
        noise: dict[str, float] = {}
        if spec.sensor_noise is not None:
            noise = (typical_sensor("noise") if spec.sensor_noise.typical else {}) | dict(spec.sensor_noise.values)
        bias: dict[str, float] = {}
        random_bias: dict[str, float] = {}
        if spec.sensor_bias is not None:
            bias = dict(spec.sensor_bias.values)
            if spec.sensor_bias.typical:
                random_bias = {k: v for k, v in typical_sensor("bias").items() if k not in bias}
        self.sensors = SensorModel(noise, bias, random_bias, seed=self.seed)
        # actuators
        names = tuple(input_names)
        lag: dict[str, float] = {}
        if spec.lag is not None:
            surf = names if surfaces is None else tuple(surfaces)
            bad = [s for s in surf if s not in names]
            if bad:
                raise FtgcError(f"surfaces {bad} are not inputs of the plant ({', '.join(names)})")
            if spec.lag.all_surfaces is not None:
                lag = {s: spec.lag.all_surfaces for s in surf}
            lag |= dict(spec.lag.per_input)
        self.actuators = Actuators(names, self.dt, lag, spec.delay_s)
        self.perturbations = Perturbations(spec.perturbations)
        self.active = bool(self._has_wind or self.sensors.active or self.actuators.active or self.perturbations.active)
        self.reset()

    def reset(self, u0: Sequence[float] | np.ndarray | None = None) -> None:
        """Back to the start: the same seed gives the same run again. ``u0``: the actuators' initial position
        (None: they start at rest at the first command)."""
        if self.turbulence is not None:
            self.turbulence.reset()
        self.sensors.reset()
        self.perturbations.reset()
        if u0 is not None:
            self.actuators.reset(u0)
        else:
            self.actuators.position = None
        self._t_next: float | None = None
        self._s = 0.0  # distance flown through the air [m]
        self._gust_start: list[tuple[float, np.ndarray] | None] = [None] * len(self.spec.gusts)

    # --- the per-step calls ---------------------------------------------------------------------------------------

    def perturb(self, t: float, x: np.ndarray) -> np.ndarray:
        return self.perturbations.apply(t, x) if self.perturbations.active else x

    def measure(self, x: np.ndarray) -> np.ndarray:
        return self.sensors.measure(x)

    def _deterministic(self, n: float, e: float, h_agl: float, s: float) -> np.ndarray:
        w = np.zeros(3)
        if self.steady:
            f = self.spec.profile.factor(h_agl) if self.spec.profile is not None else 1.0
            for sw in self.steady:
                w += f * sw.ned()
        for layer in self.spec.layers:
            w += layer.ned(h_agl)
        for mb in self.spec.microbursts:
            w += mb.ned(n, e, h_agl)
        for g, start in zip(self.spec.gusts, self._gust_start):
            if start is not None:
                w += g.profile(s - start[0]) * start[1]
        return w

    def environment(self, t: float, x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if not self._has_wind:
            return np.zeros(3), np.zeros(3), np.zeros(3)
        if self._t_next is not None and abs(t - self._t_next) > 1e-6 * max(1.0, abs(dt)):
            raise FtgcError(f"environment() called at t = {t:.9g} s, expected {self._t_next:.9g} s: call it once per "
                            "step in time order (reset() starts again)")
        if not dt > 0.0:
            raise FtgcError(f"environment(): step must be > 0 s, got {dt}")
        Vt, al, be, phi, th, psi = (float(v) for v in x[:6])
        n, e, h = float(x[9]), float(x[10]), float(x[11])
        h_agl = h - self.ground_altitude
        V = max(Vt, 0.0)
        ds = V * dt
        for i, g in enumerate(self.spec.gusts):  # a gust starts within this step: its distance origin and axes
            if self._gust_start[i] is None and g.onset <= t + dt + 1e-9:
                self._gust_start[i] = (self._s + V * (g.onset - t), g.direction(psi))
        C_bn = dcm_body_from_ned(phi, th, psi)
        w0 = self._deterministic(n, e, h_agl, self._s)
        pqr_b = np.zeros(3)
        v_air = C_bn.T @ air_velocity_body(Vt, al, be)
        if self.turbulence is not None:
            if self.spec.turbulence.frame == "heading":
                R_nF = _rz(psi)
                C_bF = C_bn @ R_nF
            else:
                R_nF, C_bF = C_bn.T, np.eye(3)
            uvw, pqr = self.turbulence.outputs(h_agl)
            w0 = w0 + R_nF @ uvw
            pqr_b = C_bF @ pqr
        v_gnd = v_air + w0
        n1, e1, h1 = n + v_gnd[0] * dt, e + v_gnd[1] * dt, h_agl - v_gnd[2] * dt
        w1 = self._deterministic(n1, e1, h1, self._s + ds)
        if self.turbulence is not None:
            self.turbulence.advance(ds, h_agl)
            w1 = w1 + R_nF @ self.turbulence.outputs(h1)[0]
        self._s += ds
        self._t_next = t + dt
        return w0, (w1 - w0) / dt, pqr_b

    # --- initial condition ----------------------------------------------------------------------------------------

    def established(self, x: np.ndarray) -> np.ndarray:
        """``x`` turned about the vertical by the wind-correction angle: in the steady wind at its position (steady
        winds, boundary layer, shear layers, microbursts; no turbulence or gust) its ground track is the track its
        air velocity has, so an aircraft set up on the localizer (or at a heading error to it) starts crabbed into
        the crosswind instead of drifting off. Only psi changes, so the air-relative state, and with it the trim,
        are unchanged; without a cross component x comes back as is."""
        x = np.array(x, dtype=float)
        if not self._has_wind:
            return x
        Vt, al, be, phi, th, psi = (float(v) for v in x[:6])
        w = self._deterministic(float(x[9]), float(x[10]), float(x[11]) - self.ground_altitude, 0.0)
        v_air = dcm_body_from_ned(phi, th, psi).T @ air_velocity_body(Vt, al, be)
        vh = math.hypot(v_air[0], v_air[1])
        chi = math.atan2(v_air[1], v_air[0])  # the track to keep
        w_cross = -w[0] * math.sin(chi) + w[1] * math.cos(chi)
        if w_cross == 0.0:
            return x
        if not vh > abs(w_cross):
            raise FtgcError(f"the crosswind ({abs(w_cross):.1f} m/s) is not less than the airspeed's horizontal "
                            f"component ({vh:.1f} m/s): no heading keeps the track")
        # turning the body by d turns the air velocity by d: cross-track ground speed vh sin(d) + w_cross = 0
        x[5] = psi - math.asin(w_cross / vh)
        return x

    # --- run.json -------------------------------------------------------------------------------------------------

    def describe(self) -> dict:
        """What this run's disturbances are, JSON-safe (empty when there are none)."""
        if not self.active:
            return {}
        s = self.spec
        d: dict = {"seed": self.seed, "args": s.cli_args()}
        if self.steady:
            d["steady_wind"] = [{"from_deg": w.from_rad / DEG % 360.0, "speed_mps": w.speed, "up_mps": w.up,
                                 "ned_mps": w.ned().tolist(), "spec": w.spec} for w in self.steady]
        if s.profile is not None:
            p = s.profile
            d["boundary_layer"] = {"kind": p.kind, "z0_m": p.z0 if p.kind == "log" else None,
                                   "exponent": p.exponent if p.kind == "power" else None, "href_m": p.href,
                                   "top_m": p.top, "source": "MIL-F-8785C low-altitude mean wind" if p.kind == "log"
                                   else "power law (assumption)"}
        if s.layers:
            d["shear_layers"] = [{"from_deg": a.from_rad / DEG, "speed_mps": a.speed, "h0_m": a.h0, "h1_m": a.h1}
                                 for a in s.layers]
        if s.microbursts:
            d["microbursts"] = [{"north_m": m.north, "east_m": m.east, "radius_m": m.radius,
                                 "outflow_mps": m.outflow, "zstar_m": m.zstar, "eps_m": m.eps,
                                 "source": "Oseguera & Bowles 1988, NASA TM-100632"} for m in s.microbursts]
        if s.gusts:
            d["gusts"] = [{"amp_mps": g.amp, "length_m": g.length, "axis": g.axis, "onset_s": g.onset,
                           "shape": g.shape, "source": "MIL-F-8785C discrete gust (1-cosine)"} for g in s.gusts]
        if self.turbulence is not None:
            ts = s.turbulence
            d["turbulence"] = {"model": "Dryden, MIL-F-8785C form", "level": ts.level, "w20_mps": ts.w20,
                               "exceedance": POE_BY_ROW[ts.poe_row], "seed": self.turbulence.seed,
                               "frame": ts.frame, "wingspan_m": self.turbulence.wingspan}
        if self.sensors.active:
            d["sensors"] = self.sensors.describe()
        if self.actuators.active:
            d["actuators"] = self.actuators.describe()
        if self.perturbations.active:
            d["perturbations"] = self.perturbations.describe()
        return d
