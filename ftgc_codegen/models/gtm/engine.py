"""GTM T-2 propulsion: two JetCat P70 turbojets (gtm_design.mdl engine block; README "Engines").

Per engine (constants in params.json engine_jetcat_p70, base.engl_*/engr_*):
  RPMref% = polyval(Coeff_throttle, thr%)
  T [lbf] = max(0, (p/p_SL) * polyval(Coeff_thrust, RPMref%) - ram_drag_coef * qbar[psf] * S[ft^2])
  T_vec   = T [cos a2 cos a3, sin a3, -sin a2 cos a3],  a = engl_ang / engr_ang [deg]
  M_cg    = (r_eng - r_cg) x T_vec  (ARS ft)
The second-order throttle lag (A, B, C) is an actuator state and is not part of this static map (NASA bypasses it in
trim). Atmosphere: 1976 standard atmosphere (layer 1 in NASA's sim): ftgc_codegen.aircraft.atmosphere, with a local
layer-1 fallback.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .mass import load_params

# 1976 US Standard Atmosphere, layer 1 (0..11 km geopotential): T0, lapse rate, p0, R, g0 (NASA TM-X-74335).
T0_K = 288.15
LAPSE_K_PER_M = 0.0065
P0_PA = 101325.0
R_AIR = 287.05287
G0 = 9.80665
_EXP = G0 / (R_AIR * LAPSE_K_PER_M)  # 5.2558...


def _isa_local(h_m: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    t = T0_K - LAPSE_K_PER_M * h_m
    pratio = (t / T0_K) ** _EXP
    rho = P0_PA * pratio / (R_AIR * t)
    return rho, pratio, t


def isa_troposphere(h_m: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(density kg/m^3, pressure ratio p/p_SL, temperature K) at altitude h (m): the project's ISA
    (ftgc_codegen.aircraft.atmosphere, same 1976 constants) when present, else the local layer-1 formula."""
    try:
        from ftgc_codegen.aircraft.atmosphere import isa
    except ImportError:
        return _isa_local(h_m)
    t, p, rho, _ = isa(h_m)
    return rho, p / P0_PA, t


def _polyval(c: list[float], x: ca.SX) -> ca.SX:
    y: ca.SX = 0
    for ck in c:  # MATLAB polyval: highest power first
        y = y * x + ck
    return y


def thrust_vectors_lbf(thr_pct: ca.SX, pratio: ca.SX, qbar_psf: ca.SX) -> list[ca.SX]:
    """Left and right thrust vectors [lbf] in ARS/body axes for throttles thr_pct (0..100, 2x1)."""
    prm = load_params()
    eng = prm["engine_jetcat_p70"]
    s_ft2 = float(prm["base"]["S"])
    out: list[ca.SX] = []
    for i, key in enumerate(("engl_ang", "engr_ang")):
        rpm = _polyval(eng["Coeff_throttle"], thr_pct[i])
        t = ca.fmax(0, pratio * _polyval(eng["Coeff_thrust"], rpm) - float(eng["ram_drag_coef"]) * qbar_psf * s_ft2)
        a2, a3 = np.deg2rad(prm["base"][key][1]), np.deg2rad(prm["base"][key][2])
        out.append(t * ca.DM([np.cos(a2) * np.cos(a3), np.sin(a3), -np.sin(a2) * np.cos(a3)]))
    return out


def engine_positions_ft() -> list[np.ndarray]:
    b = load_params()["base"]
    return [np.array(b["engl_pos"], dtype=float), np.array(b["engr_pos"], dtype=float)]
