"""Small electric UAV: the Aerosonde parameter set of Beard & McLain (2012) as the seed's UAV stand-in.

Full 6-DOF: longitudinal aerodynamics and the electric motor/propeller model of data/uav/README.md, lateral
aerodynamics from the book's Aerosonde lateral derivatives (recalled from the book, flagged in data.json; the seed's
UAV study is longitudinal, so the lateral set only has to be a sensible stable airframe). Forces in the stability frame
are rotated to body axes as in the seed's eq. 2.33-2.34; the lateral derivatives are the book's body-axis ones.

Zero throttle: thrust is clamped at T >= 0, i.e. a stopped or feathered propeller that gives neither thrust nor
windmilling drag (the fit extrapolated to delta_t = 0 would give about -23 N at 25 m/s, README note). The loss-of-thrust
scenario is therefore a clean glider. Propeller torque is neglected (it only adds a small rolling moment).
Density is ISA at the current altitude (the book uses a constant 1.2682 kg/m^3).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import casadi as ca

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.aircraft.atmosphere import isa
from ftgc_codegen.aircraft.base import Aircraft, InputSpec
from ftgc_codegen.errors import DataFileError

DATA_FILE = Path(__file__).with_name("data.json")
DEG = math.pi / 180.0


def _v(e: Any) -> Any:
    return e["value"] if isinstance(e, dict) else e


class UAV(Aircraft):
    """Aerosonde-class electric UAV; inputs throttle, elevator, aileron, rudder."""

    name = "uav"
    param_names = ("lam_elevator", "lam_aileron", "lam_rudder", "k_thrust", "k_aero")
    param_defaults = (1.0, 1.0, 1.0, 1.0, 1.0)

    def __init__(self) -> None:
        try:
            d = json.loads(DATA_FILE.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise DataFileError(f"cannot read the UAV data file {DATA_FILE}: {exc}") from exc
        self.data = d
        self.mass = _v(d["mass_kg"])
        self.Jx, self.Jy, self.Jz, self.Jxz = (_v(d[k]) for k in ("Jx", "Jy", "Jz", "Jxz"))
        self.S, self.c, self.b = _v(d["S_m2"]), _v(d["c_m"]), _v(d["b_m"])
        self.lon = {k: _v(v) for k, v in d["long"].items()}
        self.lat = {k: _v(v) for k, v in d["lat"].items()}
        self.prop = {k: _v(v) for k, v in d["prop"].items()}
        c = d["controls"]
        rate = _v(c["surface_rate_dps"]) * DEG
        lim = {k: [v * DEG for v in _v(c[k + "_deg"])] for k in ("elevator", "aileron", "rudder")}
        self.inputs = (
            InputSpec("throttle", "-", 0.0, 1.0, _v(c["throttle_rate_per_s"])),
            InputSpec("elevator", "rad", *lim["elevator"], rate),
            InputSpec("aileron", "rad", *lim["aileron"], rate),
            InputSpec("rudder", "rad", *lim["rudder"], rate),
        )

    def mass_properties(self, p: ca.SX) -> tuple[ca.SX, ca.SX]:
        I = ca.SX(3, 3)
        I[0, 0], I[1, 1], I[2, 2] = self.Jx, self.Jy, self.Jz
        I[0, 2] = I[2, 0] = -self.Jxz
        return ca.SX(self.mass), I

    def lift_coefficient(self, al: Any) -> Any:
        """CL(alpha) with the book's sigma blend to flat-plate lift past the stall (README)."""
        L = self.lon
        Mb, a0 = L["stall_M"], L["stall_alpha0"]
        e1, e2 = ca.exp(-Mb * (al - a0)), ca.exp(Mb * (al + a0))
        sig = (1 + e1 + e2) / ((1 + e1) * (1 + e2))
        return (1 - sig) * (L["CL0"] + L["CL_alpha"] * al) + sig * 2 * ca.sign(al) * ca.sin(al) ** 2 * ca.cos(al)

    def thrust(self, Va: Any, dt: Any, rho: Any) -> Any:
        """Motor/propeller thrust [N] (README model). At low throttle the fit goes negative: the windmilling
        propeller's drag, which is what lets the airframe hold 20 m/s on the seed's -4 deg slope (clean it glides
        flatter than -4 deg and would accelerate). Loss of thrust (damage k_thrust = 0) is a stopped propeller: no
        thrust and no windmilling drag."""
        P = self.prop
        D = P["D_m"]
        KQ = (1.0 / P["KV_rpm_per_V"]) * 60.0 / (2 * math.pi)  # K_V = K_Q [V s/rad]
        Vin = P["V_max"] * dt
        a = rho * D**5 * P["CQ0"] / (2 * math.pi) ** 2
        b = rho * D**4 * P["CQ1"] * Va / (2 * math.pi) + KQ**2 / P["R_ohm"]
        c = rho * D**3 * P["CQ2"] * Va**2 - KQ * Vin / P["R_ohm"] + KQ * P["i0_A"]
        Om = (-b + ca.sqrt(ca.fmax(b**2 - 4 * a * c, 0))) / (2 * a)  # positive root of a W^2 + b W + c = 0
        T = (rho * D**4 * P["CT0"] * Om**2 / (4 * math.pi**2) + rho * D**3 * P["CT1"] * Va * Om / (2 * math.pi)
             + rho * D**2 * P["CT2"] * Va**2)
        return T

    def forces_moments(self, x: ca.SX, u: ca.SX, p: ca.SX) -> tuple[ca.SX, ca.SX]:
        Va, al, be, pr, qr, rr, h = x[0], x[1], x[2], x[6], x[7], x[8], x[11]
        dth, de, da, dr = u[0], u[1] * p[0], u[2] * p[1], u[3] * p[2]  # Lambda per surface (eq. 2.48)
        L, Y = self.lon, self.lat
        rho = isa(h)[2]
        qS = 0.5 * rho * Va**2 * self.S * p[4]
        qh = qr * self.c / (2 * Va)
        ph, rh = pr * self.b / (2 * Va), rr * self.b / (2 * Va)
        CL = self.lift_coefficient(al) + L["CL_q"] * qh + L["CL_de"] * de
        CD = L["CD0"] + L["CD_alpha"] * al + L["CD_q"] * qh + L["CD_de"] * de
        Cm = L["Cm0"] + L["Cm_alpha"] * al + L["Cm_q"] * qh + L["Cm_de"] * de
        CY = Y["CY_beta"] * be + Y["CY_p"] * ph + Y["CY_r"] * rh + Y["CY_da"] * da + Y["CY_dr"] * dr
        Cl = Y["Cl_beta"] * be + Y["Cl_p"] * ph + Y["Cl_r"] * rh + Y["Cl_da"] * da + Y["Cl_dr"] * dr
        Cn = Y["Cn_beta"] * be + Y["Cn_p"] * ph + Y["Cn_r"] * rh + Y["Cn_da"] * da + Y["Cn_dr"] * dr
        ca_, sa = ca.cos(al), ca.sin(al)
        CX = -CD * ca_ + CL * sa  # eq. 2.33
        CZ = -CD * sa - CL * ca_  # eq. 2.34
        T = p[3] * self.thrust(Va, dth, rho)
        Fe, Me = rb.engine_force_moment(T, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        F = qS * ca.vertcat(CX, CY, CZ) + Fe
        M = qS * ca.vertcat(self.b * Cl, self.c * Cm, self.b * Cn) + Me
        return F, M

    def stall_alpha(self) -> float:
        """The book's blending angle alpha0 [rad]: trims above it are refused."""
        return self.lon["stall_alpha0"]


def make_aircraft() -> UAV:
    """The registry entry point."""
    return UAV()
