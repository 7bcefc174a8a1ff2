"""ISA 1976 standard atmosphere, troposphere and lower stratosphere (0..20 km geopotential).

Works on floats (returns floats) and on CasADi SX/MX (returns expressions, branch by ``ca.if_else``), so the same
code serves the symbolic plant and numeric trims. Constants: U.S. Standard Atmosphere 1976 (NOAA-S/T 76-1562).
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca

from ..errors import FtgcError

G0 = 9.80665  # m/s^2, standard gravity (USSA 1976)
R_AIR = 287.05287  # J/(kg K), specific gas constant of dry air (USSA 1976: R*/M0)
GAMMA = 1.4
T0 = 288.15  # K, sea level
P0 = 101325.0  # Pa
RHO0 = P0 / (R_AIR * T0)  # 1.225 kg/m^3
LAPSE = -0.0065  # K/m, troposphere
H_TROPO = 11000.0  # m, tropopause
T11 = T0 + LAPSE * H_TROPO  # 216.65 K
P11 = P0 * (T11 / T0) ** (-G0 / (LAPSE * R_AIR))  # 22632 Pa
H_MAX = 20000.0  # m, top of the isothermal layer this model covers
H_MIN = -1000.0  # m, allow a little below sea level (the troposphere formula holds there)


class AtmosphereRangeError(FtgcError):
    """Altitude outside the ISA layers this model implements."""


def _symbolic(h: Any) -> bool:
    return isinstance(h, (ca.SX, ca.MX, ca.DM))


def isa(h: Any) -> tuple[Any, Any, Any, Any]:
    """Temperature [K], pressure [Pa], density [kg/m^3], speed of sound [m/s] at geopotential altitude h [m]."""
    if not _symbolic(h):
        h = float(h)
        if not (H_MIN <= h <= H_MAX) or math.isnan(h):
            raise AtmosphereRangeError(f"altitude {h:g} m outside the ISA model range {H_MIN:g}..{H_MAX:g} m")
        if h <= H_TROPO:
            T = T0 + LAPSE * h
            p = P0 * (T / T0) ** (-G0 / (LAPSE * R_AIR))
        else:
            T = T11
            p = P11 * math.exp(-G0 * (h - H_TROPO) / (R_AIR * T11))
        return T, p, p / (R_AIR * T), math.sqrt(GAMMA * R_AIR * T)
    # symbolic: clamp so neither branch evaluates outside its domain (keeps derivatives finite)
    hs = ca.fmin(ca.fmax(h, H_MIN), H_MAX)
    h_tr = ca.fmin(hs, H_TROPO)
    T_tr = T0 + LAPSE * h_tr
    p_tr = P0 * (T_tr / T0) ** (-G0 / (LAPSE * R_AIR))
    p_st = P11 * ca.exp(-G0 * (hs - H_TROPO) / (R_AIR * T11))
    T = ca.if_else(hs <= H_TROPO, T_tr, T11)
    p = ca.if_else(hs <= H_TROPO, p_tr, p_st)
    return T, p, p / (R_AIR * T), ca.sqrt(GAMMA * R_AIR * T)


def density(h: Any) -> Any:
    """Air density [kg/m^3] at altitude h [m]."""
    return isa(h)[2]


def speed_of_sound(h: Any) -> Any:
    """Speed of sound [m/s] at altitude h [m]."""
    return isa(h)[3]


def eas_to_tas(v_eas: Any, h: Any) -> Any:
    """True airspeed from equivalent airspeed: V_TAS = V_EAS sqrt(rho0 / rho) (same dynamic pressure)."""
    rho = density(h)
    return v_eas * (RHO0 / rho) ** 0.5


def tas_to_eas(v_tas: Any, h: Any) -> Any:
    """Equivalent airspeed from true airspeed."""
    rho = density(h)
    return v_tas * (rho / RHO0) ** 0.5
