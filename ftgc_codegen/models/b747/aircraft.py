"""Boeing 747-100/200: the seed's reduced aero structure (eq. 2.33-2.44) on NASA CR-2144 data, clean and configured.

Where the numbers come from (every one is cited in data.json):
- mass, inertia, flight conditions: CR-2144 Table IX-3 (FC3-FC10 all have W = 636 636 lb);
- derivatives: the dimensional body-axis tables IX-4 (longitudinal) and IX-8 (lateral, primed) of FC3-FC10, turned
  here into non-dimensional stability-axis derivatives (``derive_fc``) and scheduled in Mach (``MachSchedule``);
- the alpha shape (linear region + smooth stall break) of CL_basic: fits to the Hanke curve of each flap setting
  (the knee moves from 12.3 deg flaps up to 19.2 deg at flaps 30); of Cm_basic: a fit to the flaps-up Hanke curve;
- engines: rounded JT9D-7 class thrust with a density lapse, approximate positions (stated as assumptions).

Modelling choices (why):
- CR-2144's alpha-dot derivatives (Z_wdot, M_wdot) are folded into CL_q, Cm_q (alpha_dot ~ q in the short period), so
  the plant has no algebraic loop; this is the seed's structure (eq. 2.39, 2.43 have q terms only).
- Mach schedule: piecewise cubic Hermite between the flight conditions. The alpha, q, control and lateral derivatives
  have zero Mach slope at the nodes, the zero-alpha terms CL0, Cm0, CDp have the slope that reproduces CR-2144's speed
  derivatives (X_u, Z_u, M_u), so linearising at a node recovers that FC's Table IX-4/IX-8 numbers. Two FCs at the same
  Mach (FC4/FC6, FC7/FC9) are averaged; altitude (aeroelastic) differences at equal Mach are not modelled.
- Cm0 is set so that the trim elevator is zero at each node (CR-2144 gives no trim elevator).
- Drag: parabolic polar CD = CDp(M) + k(M) CLw^2 with k from CD_alpha (Table IX-4 X_w); thrust is speed independent, so
  X_u is all aerodynamic; CD_M = 0 below M 0.66 separates CD from CD_M in X_u (no drag rise before M ~ 0.7), above it
  the polar of the low-Mach nodes gives CD and X_u gives CD_M.
- CG at the aerodynamic reference point (the seed's assumption, §2.3.1), so no moment transfer term.
"""

from __future__ import annotations

import json
import math
from functools import cached_property
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.aircraft.atmosphere import isa
from ftgc_codegen.aircraft.base import Aircraft, InputSpec
from ftgc_codegen.errors import DataFileError

DATA_FILE = Path(__file__).with_name("data.json")
FT = 0.3048
LBF = 4.4482216152605
LB = 0.45359237
SLUGFT2 = 14.59390294 * FT**2
DEG = math.pi / 180.0
M_NO_DRAG_RISE = 0.66  # below this Mach CD_M = 0 is assumed when splitting X_u (see module docstring)


def _v(entry: Any) -> Any:
    return entry["value"] if isinstance(entry, dict) else entry


def load_data(path: Path = DATA_FILE) -> dict[str, Any]:
    """The model's data file (raw CR-2144 numbers with their sources)."""
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise DataFileError(f"cannot read the B747 data file {path}: {exc}") from exc


def softplus(z: Any, k: float) -> Any:
    """Smooth ramp ln(1 + e^(k z)) / k (the stall knee), written overflow-safe for floats and CasADi."""
    if isinstance(z, (ca.SX, ca.MX, ca.DM)):
        return (ca.fmax(k * z, 0) + ca.log1p(ca.exp(-ca.fabs(k * z)))) / k
    return float(np.logaddexp(0.0, k * z)) / k


def _pwl(x: list[float], y: list[float], v: Any) -> Any:
    """Piecewise-linear y(v) through the nodes (x, y), held at the end values (floats or CasADi)."""
    if not isinstance(v, (ca.SX, ca.MX)):
        return float(np.interp(min(max(float(v), x[0]), x[-1]), x, y))
    out = 0.0 * v + y[-1]
    for k in range(len(x) - 2, -1, -1):
        out = ca.if_else(v < x[k + 1], y[k] + (v - x[k]) / (x[k + 1] - x[k]) * (y[k + 1] - y[k]), out)
    return ca.if_else(v <= x[0], y[0], out)


class StallShapes:
    """Normalised alpha shapes of CL_basic and Cm_basic (slope 1 at low alpha), each from the Hanke curve of the flap
    setting (fit parameters piecewise linear between detents; flaps 0 is the flaps-up fit): the lift bent over at
    its knee, the moment with its two breaks."""

    def __init__(self, d: dict[str, Any]) -> None:
        L, Mm = d["stall_fit_CL"], d["stall_fit_Cm"]
        self.cl = {k: _v(v) for k, v in L.items()}
        self.cm = {k: _v(v) for k, v in Mm.items()}
        c = self.cl
        self.r, self.a_s, self.k_l = c["r"], c["a_s_deg"] * DEG, c["k_per_deg"] / DEG
        knee = _v(d["configurations"]["hanke_flap_lift_knee"])
        self.knee_flaps = [float(v) for v in knee["flaps_deg"]]
        self.knee_a = [float(v) * DEG for v in knee["a_s_deg"]]
        self.knee_k = [float(v) / DEG for v in knee["k_per_deg"]]
        self.knee_r = [float(v) for v in knee["r"]]
        if (self.knee_flaps[0], self.knee_a[0], self.knee_k[0], self.knee_r[0]) != (0.0, self.a_s, self.k_l, self.r):
            raise DataFileError("data.json: hanke_flap_lift_knee at flaps 0 must be stall_fit_CL's a_s, k and r")
        ms = _v(d["configurations"]["hanke_flap_moment_shape"])
        self.moment_flaps = [float(v) for v in ms["flaps_deg"]]
        if self.moment_flaps != self.knee_flaps:
            raise DataFileError("data.json: hanke_flap_moment_shape and hanke_flap_lift_knee must share their detents")
        names = ("c0", "m1_per_deg", "d1_per_deg", "a1_deg", "k1_per_deg", "d2_per_deg", "a2_deg", "k2_per_deg")
        if any(float(ms[k][0]) != float(self.cm[k]) for k in names):
            raise DataFileError("data.json: hanke_flap_moment_shape at flaps 0 must be stall_fit_Cm")
        m1 = [float(v) for v in ms["m1_per_deg"]]
        # per detent: e = d / m1 (the breaks relative to the low-alpha slope), break angles [rad], sharpness [1/rad]
        self.moment_e1 = [float(d1) / s1 for d1, s1 in zip(ms["d1_per_deg"], m1)]
        self.moment_e2 = [float(d2) / s1 for d2, s1 in zip(ms["d2_per_deg"], m1)]
        self.moment_a1 = [float(v) * DEG for v in ms["a1_deg"]]
        self.moment_a2 = [float(v) * DEG for v in ms["a2_deg"]]
        self.moment_k1 = [float(v) / DEG for v in ms["k1_per_deg"]]
        self.moment_k2 = [float(v) / DEG for v in ms["k2_per_deg"]]

    def knee(self, flaps: Any = 0.0) -> tuple[Any, Any, Any]:
        """(a_s [rad], k [1/rad], r) of the lift knee at a flap setting [deg]."""
        x = self.knee_flaps
        return _pwl(x, self.knee_a, flaps), _pwl(x, self.knee_k, flaps), _pwl(x, self.knee_r, flaps)

    def lift(self, a: Any, flaps: Any = 0.0) -> Any:
        """S_L(alpha) [rad]: alpha, bent over to slope r past the knee a_s of the flap setting's Hanke curve."""
        a_s, k, r = self.knee(flaps)
        return a - (1 - r) * softplus(a - a_s, k)

    def lift_slope(self, a: float, flaps: float = 0.0) -> float:
        a_s, k, r = self.knee(flaps)
        return 1 - (1 - r) / (1 + math.exp(-k * (a - a_s)))

    def moment_breaks(self, flaps: Any = 0.0) -> tuple[Any, ...]:
        """(e1, a1 [rad], k1 [1/rad], e2, a2, k2) of the moment shape at a flap setting [deg]."""
        x = self.moment_flaps
        return tuple(_pwl(x, y, flaps) for y in (self.moment_e1, self.moment_a1, self.moment_k1, self.moment_e2,
                                                 self.moment_a2, self.moment_k2))

    def moment(self, a: Any, flaps: Any = 0.0) -> Any:
        """S_m(alpha) [rad]: the flap setting's Hanke Cm shape divided by its low-alpha slope."""
        e1, a1, k1, e2, a2, k2 = self.moment_breaks(flaps)
        return a + e1 * softplus(a - a1, k1) + e2 * softplus(a - a2, k2)

    def moment_slope(self, a: float, flaps: float = 0.0) -> float:
        e1, a1, k1, e2, a2, k2 = self.moment_breaks(flaps)
        s = lambda z, k: 1 / (1 + math.exp(-k * z))  # noqa: E731
        return 1 + e1 * s(a - a1, k1) + e2 * s(a - a2, k2)

    def hanke_cl(self, a_deg: Any) -> Any:
        """The fitted Hanke flaps-up CL curve itself (for the fit check)."""
        c = self.cl
        return c["c0"] + c["b_per_deg"] * (a_deg - (1 - c["r"]) * softplus(a_deg - c["a_s_deg"], c["k_per_deg"]))

    def hanke_cm(self, a_deg: Any) -> Any:
        m = self.cm
        return (m["c0"] + m["m1_per_deg"] * a_deg + m["d1_per_deg"] * softplus(a_deg - m["a1_deg"], m["k1_per_deg"])
                + m["d2_per_deg"] * softplus(a_deg - m["a2_deg"], m["k2_per_deg"]))


def fc_condition(fc: dict[str, Any]) -> dict[str, float]:
    """SI flight condition of a CR-2144 FC (Table IX-3) with ISA density (keeps q-bar consistent with the plant)."""
    h = _v(fc["h_ft"]) * FT
    V = _v(fc["VT_fps"]) * FT
    _, _, rho, a = isa(h)
    return {"h": h, "V": V, "rho": rho, "M": V / a, "qbar": 0.5 * rho * V**2, "alpha": _v(fc["alpha_deg"]) * DEG}


# The derived derivatives are rounded to DERIVED_DIGITS significant digits: NumPy's OpenBLAS picks its kernels by
# the CPU (DYNAMIC_ARCH), and they round the 2x2 products below differently in the last bit (AMD EPYC against an
# AVX-512 Intel: 63 of the derivatives), so without it the committed generated C would depend on the machine that
# generated it and `build --check` would fail on another. CR-2144's tables give 3-4 significant digits. Means are
# math.fsum's (exactly rounded), not np.mean's, for the same reason.
DERIVED_DIGITS = 10


def _fixed(v: float) -> float:
    """v rounded to DERIVED_DIGITS significant digits (NaN and inf as they are)."""
    return float(f"{v:.{DERIVED_DIGITS}g}") if math.isfinite(v) else float(v)


def _mean(v: list[float]) -> float:
    return math.fsum(v) / len(v)


def derive_fc(fc: dict[str, Any], geo: dict[str, float], mass: dict[str, float]) -> dict[str, float]:
    """Non-dimensional stability-axis derivatives of one FC from CR-2144 Tables IX-4 and IX-8 (body axes)."""
    L = {k: _v(v) for k, v in fc["long_body"].items()}
    Y = {k: _v(v) for k, v in fc["lat_body_primed"].items()}
    cond = fc_condition(fc)
    V, q, a0, M = cond["V"], cond["qbar"], cond["alpha"], cond["M"]
    m, Ix, Iy, Iz, Ixz = mass["m"], mass["Ix"], mass["Iy"], mass["Iz"], mass["Ixz"]
    S, b, c = geo["S"], geo["b"], geo["c"]
    qS = q * S
    ca_, sa = math.cos(a0), math.sin(a0)
    R = np.array([[ca_, sa], [-sa, ca_]])  # body (x, z) components -> stability components
    # longitudinal, Table IX-4: per-mass (per-Iy) derivatives to SI, then rotated to stability axes
    Db = np.array([[L["XU"], L["XW"]], [L["ZU"], L["ZW"]]])
    Ds = R @ Db @ R.T
    Mus, Mws = np.array([L["MU"], L["MW"]]) / FT @ R.T
    Zq_s = ca_ * L["ZQ"] * FT
    Zwd_s = ca_**2 * L["ZWD"]
    Mwd_s = ca_ * L["MWD"] / FT
    k1 = qS / (m * V)
    out: dict[str, float] = {"M": M, "alpha": a0, "V": V, "h": cond["h"]}
    # trim lift with the thrust component: T cos(a) = D, L + T sin(a) = W  (level flight, thrust on body x)
    W = m * rb.G
    # X_us = -k1 (2 CD + M CD_M)  [thrust speed independent]; CD_M = 0 below M_NO_DRAG_RISE
    two_cd_plus = -Ds[0, 0] / k1
    out["CDxu"] = two_cd_plus
    out["CD"] = two_cd_plus / 2 if M < M_NO_DRAG_RISE else float("nan")  # high-Mach CD from the polar later
    CD = out["CD"] if M < M_NO_DRAG_RISE else 0.0
    out["CL"] = (W - CD * qS * math.tan(a0)) / qS
    out["CL_a"] = -Ds[1, 1] / k1 - CD  # Z_ws = -k1 (CL_a + CD)
    out["CD_a"] = out["CL"] - Ds[0, 1] / k1  # X_ws = k1 (CL - CD_a)
    out["CL_M"] = (-Ds[1, 0] / k1 - 2 * out["CL"]) / M  # Z_us = -k1 (2 CL + M CL_M)
    kM = qS * c / (Iy * V)
    out["Cm_a"] = Mws / kM
    out["Cm_M"] = Mus / kM / M  # M_us = kM (2 Cm + M Cm_M), aero Cm at trim ~ 0 (thrust moment small, see tests)
    # q and alpha-dot terms, alpha-dot folded into q (module docstring)
    out["Cm_q"] = (L["MQ"] + Mwd_s * V) * 2 * Iy * V / (qS * c**2)
    out["CL_q"] = -(Zq_s + Zwd_s * V) * 2 * m * V / (qS * c)
    out["CL_de"] = -(-sa * L["XDE"] + ca_ * L["ZDE"]) * FT * m / qS
    out["Cm_de"] = L["MDE"] * Iy / (qS * c)
    # lateral, Table IX-8: un-prime, dimensionalise, non-dimensionalise in body axes, rotate to stability axes
    D = 1 - Ixz**2 / (Ix * Iz)
    A = np.array([[1.0, Ixz / Ix], [Ixz / Iz, 1.0]])  # [L'; N'] D = A [L/Ix; N/Iz]
    out["CY_b"] = Y["YB"] * FT * m / qS
    out["CY_dr"] = Y["YDR"] * V * m / qS
    nd = {"b": (1.0, "B"), "p": (2 * V / b, "P"), "r": (2 * V / b, "R"), "da": (1.0, "DA"), "dr": (1.0, "DR")}
    body: dict[str, np.ndarray] = {}
    for key, (scale, tag) in nd.items():
        ln = np.linalg.solve(A, D * np.array([Y["L" + tag], Y["N" + tag]]))
        body[key] = np.array([ln[0] * Ix, ln[1] * Iz]) * scale / (qS * b)  # [Cl_b, Cn_b]
    for key in ("b", "da", "dr"):
        out["Cl_" + key], out["Cn_" + key] = R @ body[key]  # eq. 2.37-2.38 inverted
    Dr = np.column_stack([body["p"], body["r"]])
    Drs = R @ Dr @ R.T  # stability-axis moments against stability-axis rates
    out["Cl_p"], out["Cl_r"], out["Cn_p"], out["Cn_r"] = Drs[0, 0], Drs[0, 1], Drs[1, 0], Drs[1, 1]
    return {k: _fixed(float(v)) for k, v in out.items()}  # the same on every CPU (DERIVED_DIGITS)


class MachSchedule:
    """Piecewise cubic Hermite in Mach through node values and slopes; linear extrapolation with the end slopes."""

    def __init__(self, nodes: list[float], values: list[float], slopes: list[float] | None = None) -> None:
        self.x = [float(v) for v in nodes]
        self.y = [float(v) for v in values]
        self.m = [float(v) for v in slopes] if slopes is not None else [0.0] * len(nodes)

    def __call__(self, M: Any) -> Any:
        x, y, m = self.x, self.y, self.m
        sym = isinstance(M, (ca.SX, ca.MX))
        res = y[-1] + m[-1] * (M - x[-1])
        for i in range(len(x) - 2, -1, -1):
            h = x[i + 1] - x[i]
            t = (M - x[i]) / h
            seg = ((2 * t**3 - 3 * t**2 + 1) * y[i] + (t**3 - 2 * t**2 + t) * h * m[i]
                   + (-2 * t**3 + 3 * t**2) * y[i + 1] + (t**3 - t**2) * h * m[i + 1])
            res = ca.if_else(M < x[i + 1], seg, res) if sym else (seg if M < x[i + 1] else res)
        low = y[0] + m[0] * (M - x[0])
        return ca.if_else(M < x[0], low, res) if sym else (low if M < x[0] else res)


class B747(Aircraft):
    """Boeing 747-100/200 on CR-2144 data; inputs throttle, elevator, aileron, rudder and the configuration (flap
    setting, gear, speedbrake): clean from FC3-FC10, flaps 20 / 30 from FC2 / FC1 (data.json "configurations")."""

    name = "b747"
    # The first nine parameters are the seed's damage (eq. 2.47-2.48 Lambda, thrust, aero scale): the controller's
    # design models take them and the controller has an est_* estimate of each (ESTIMATED_PARAMS). The five after
    # them (issue 14) act on the plant only: aerodynamic increments of a damaged wing (stability axes, added to
    # eq. 2.39, 2.40, 2.42, 2.44) and the stabilizer's deflection from its trim setting; at their defaults (0) the
    # plant is the healthy one, bit for bit (x + 0.0 == x).
    ESTIMATED_PARAMS = ("lam_elevator_in", "lam_elevator_out", "lam_aileron", "lam_rudder",
                        "k_thrust_1", "k_thrust_2", "k_thrust_3", "k_thrust_4", "k_aero")
    PLANT_ONLY_PARAMS = ("d_lift", "d_drag", "d_roll", "d_yaw", "stabilizer")
    param_names = ESTIMATED_PARAMS + PLANT_ONLY_PARAMS
    param_defaults = (1.0,) * 9 + (0.0,) * 5
    n_engines = 4
    # Stabilizer effectiveness relative to the elevator: CR-2144 gives only the elevator derivatives; an elevator
    # of ~25-30 % of the tail chord has a flap effectiveness tau ~ 0.5 (thin-airfoil theory, Glauert: 0.61 at
    # 25 %, with the usual empirical ~0.8 correction), so one radian of stabilizer acts as 1 / tau = 2 rad of
    # elevator (CL_ih = CL_de / tau, Cm_ih = Cm_de / tau). Assumption.
    STABILIZER_PER_ELEVATOR = 2.0
    # Hydraulic systems 1-4 driving each surface group, one tuple of systems per panel; a panel works while any of
    # its systems has pressure, a group's effectiveness is the share of its panels that work (hinge-moment and
    # rate reductions of a half-powered panel are not modelled). ASSUMPTION, not a checked Boeing assignment: the
    # 747-100/200's four-system pattern as summarised in public accounts of El Al 1862 (Netherlands Aviation Safety
    # Board AAR 92-11: systems 3 and 4 lost with engines 3 and 4; the crew kept pitch, roll and yaw control): left
    # panels on systems 1/2, right panels on 3/4, outboard elevators on one system each, the two rudder halves on
    # 1+3 (upper) and 2+4 (lower).
    HYDRAULIC_PANELS = {
        "lam_elevator_in": ((1, 2), (3, 4)),  # left inboard, right inboard elevator
        "lam_elevator_out": ((1,), (4,)),  # left outboard, right outboard elevator
        "lam_aileron": ((1, 2), (3, 4)),  # left, right (inboard) aileron: the model's one lateral control
        "lam_rudder": ((1, 3), (2, 4)),  # upper, lower rudder
    }

    def __init__(self, data: dict[str, Any] | None = None) -> None:
        d = data if data is not None else load_data()
        self.data = d
        g = d["geometry"]
        self.S = _v(g["S_ft2"]) * FT**2
        self.b = _v(g["b_ft"]) * FT
        self.c = _v(g["cbar_ft"]) * FT
        fc3 = d["flight_conditions"]["FC3"]
        self.mass = _v(fc3["W_lb"]) * LB  # Table IX-3, FC3-FC10 share W and inertias
        self.Ix, self.Iy = _v(fc3["Ix_slugft2"]) * SLUGFT2, _v(fc3["Iy_slugft2"]) * SLUGFT2
        self.Iz, self.Ixz = _v(fc3["Iz_slugft2"]) * SLUGFT2, _v(fc3["Ixz_slugft2"]) * SLUGFT2
        c = d["controls"]
        cf = d["configurations"]
        lim = {k: [v * DEG for v in _v(c[k + "_deg"])] for k in ("elevator", "aileron", "rudder")}
        self.inputs = (
            InputSpec("throttle", "-", 0.0, 1.0, _v(c["throttle_rate_per_s"])),
            InputSpec("elevator", "rad", *lim["elevator"], _v(c["elevator_rate_dps"]) * DEG),
            InputSpec("aileron", "rad", *lim["aileron"], _v(c["aileron_rate_dps"]) * DEG),
            InputSpec("rudder", "rad", *lim["rudder"], _v(c["rudder_rate_dps"]) * DEG),
            # configuration: trailing-edge flap setting, gear (0 up .. 1 down), speedbrake (0 .. 1 flight detent)
            InputSpec("flaps", "deg", 0.0, 30.0, _v(cf["flaps_rate_dps"])),
            InputSpec("gear", "-", 0.0, 1.0, _v(cf["gear_rate_per_s"])),
            InputSpec("speedbrake", "-", 0.0, 1.0, _v(cf["speedbrake_rate_per_s"])),
        )
        self.placards_kcas = dict(_v(cf["placards_kcas"]))
        self.ei_share = _v(c["elevator_inboard_share"])
        e = d["engines"]
        self.T_sl = _v(e["max_thrust_sl_lbf"]) * LBF
        self.lapse = _v(e["density_lapse_exponent"])
        self.engine_pos = [(x * FT, y * FT, z * FT) for x, y, z in zip(_v(e["x_ft"]), _v(e["y_ft"]), _v(e["z_ft"]))]
        self.shapes = StallShapes(d)
        self._build_schedules()
        self._build_configurations()

    # ---- data reduction ----
    def mass_dict(self) -> dict[str, float]:
        return {"m": self.mass, "Ix": self.Ix, "Iy": self.Iy, "Iz": self.Iz, "Ixz": self.Ixz}

    @cached_property
    def fc_derivatives(self) -> dict[str, dict[str, float]]:
        """Non-dimensional stability-axis derivatives per CR-2144 flight condition (FC3..FC10)."""
        geo = {"S": self.S, "b": self.b, "c": self.c}
        res = {n: derive_fc(fc, geo, self.mass_dict()) for n, fc in self.data["flight_conditions"].items()}
        # parabolic polar CD = CDp + k CL^2 through the low-Mach nodes gives CD where X_u also holds CD_M
        low = [r for r in res.values() if r["M"] < M_NO_DRAG_RISE]
        for r in low:
            r["k"] = r["CD_a"] / (2 * r["CL"] * r["CL_a"])
        k_mean = _mean([r["k"] for r in low])
        cdp_mean = _mean([r["CD"] - r["k"] * r["CL"] ** 2 for r in low])
        for r in res.values():
            if math.isnan(r["CD"]):
                r["CD"] = cdp_mean + k_mean * r["CL"] ** 2
                r["CL_a"] += -r["CD"]  # CL_a had CD = 0 subtracted; include it now
                r["k"] = r["CD_a"] / (2 * r["CL"] * r["CL_a"])
            r["CD_M"] = (r["CDxu"] - 2 * r["CD"]) / r["M"]
        return res

    def _build_schedules(self) -> None:
        groups: dict[float, list[dict[str, float]]] = {}
        for r in self.fc_derivatives.values():
            groups.setdefault(round(r["M"], 2), []).append(r)
        nodes = sorted(groups)
        sh = self.shapes

        def mean(key: str) -> list[float]:
            return [_mean([r[key] for r in groups[n]]) for n in nodes]

        Mn = mean("M")
        al = mean("alpha")
        # coefficient of the alpha shape so that the local slope equals CR-2144's at the node alpha
        cla = [v / sh.lift_slope(a) for v, a in zip(mean("CL_a"), al)]
        cma = [v / sh.moment_slope(a) for v, a in zip(mean("Cm_a"), al)]
        self.sched: dict[str, MachSchedule] = {}
        S = self.sched
        S["CL_a"] = MachSchedule(Mn, cla)
        S["Cm_a"] = MachSchedule(Mn, cma)
        CL = mean("CL")
        S["CL0"] = MachSchedule(Mn, [c - k * sh.lift(a) for c, k, a in zip(CL, cla, al)], mean("CL_M"))
        S["Cm0"] = MachSchedule(Mn, [-k * sh.moment(a) for k, a in zip(cma, al)], mean("Cm_M"))
        kk = mean("k")
        S["k"] = MachSchedule(Mn, kk)
        S["CDp"] = MachSchedule(
            Mn,
            [cd - k * cl**2 for cd, k, cl in zip(mean("CD"), kk, CL)],
            [cdm - 2 * k * cl * clm for cdm, k, cl, clm in zip(mean("CD_M"), kk, CL, mean("CL_M"))],
        )
        for key in ("CL_q", "Cm_q", "CL_de", "Cm_de", "CY_b", "CY_dr", "Cl_b", "Cl_p", "Cl_r", "Cl_da", "Cl_dr",
                    "Cn_b", "Cn_p", "Cn_r", "Cn_da", "Cn_dr"):
            S[key] = MachSchedule(Mn, mean(key))
        self.mach_nodes = Mn

    # ---- configurations (flaps, gear, speedbrake) ----
    CONFIG_KEYS = ("CL0", "CL_a", "Cm0", "Cm_a", "CDp", "k", "CL_q", "Cm_q", "CL_de", "Cm_de", "CY_b", "CY_dr", "Cl_b",
                   "Cl_p", "Cl_r", "Cl_da", "Cl_dr", "Cn_b", "Cn_p", "Cn_r", "Cn_da", "Cn_dr")

    @cached_property
    def config_derivatives(self) -> dict[str, dict[str, float]]:
        """Non-dimensional stability-axis derivatives of CR-2144 FC1 and FC2 (Tables IX-3, IX-4, IX-8, each at its own
        weight and inertia), derived exactly as the clean conditions are."""
        geo = {"S": self.S, "b": self.b, "c": self.c}
        out = {}
        for name in ("FC1", "FC2"):
            fc = self.data["configurations"][name]
            mass = {"m": _v(fc["W_lb"]) * LB, **{k: _v(fc[f"{k}_slugft2"]) * SLUGFT2 for k in ("Ix", "Iy", "Iz",
                                                                                                "Ixz")}}
            r = derive_fc(fc, geo, mass)
            r["k"] = r["CD_a"] / (2 * r["CL"] * r["CL_a"])  # parabolic polar through the FC (as the clean nodes)
            out[name] = r
        return out

    def _build_configurations(self) -> None:
        """Increments of the scheduled coefficients at flaps 20 (FC2) and flaps 30 (FC1) over the clean model at the
        same Mach and alpha (gear drag taken out: both FCs are gear down), so that the model reproduces CR-2144's
        derivatives at FC1/FC2 exactly (trim elevator zero there, as at the clean nodes)."""
        cf = self.data["configurations"]
        sh = self.shapes
        self.gear_dCD = _v(cf["gear_dCD"])
        self.sb_dCD, self.sb_dCL = _v(cf["speedbrake_dCD"]), _v(cf["speedbrake_dCL"])
        # flight spoilers ganged to the lateral control with the flaps out (data.json, models/b747/lateral_control.py)
        self.sp_dCl_da = _v(cf["roll_spoilers_dCl_da"])
        shape = _v(cf["hanke_flap_lift_shape"])
        self.flap_nodes = [float(v) for v in shape["flaps_deg"]]
        dcl = [float(v) for v in shape["dCL_at_alpha5"]]
        i20, i30 = self.flap_nodes.index(20.0), self.flap_nodes.index(30.0)
        # weights of the flaps-20 increment and of the (flaps-30 - flaps-20) step, piecewise linear in the setting
        self.phi20 = [min(v / dcl[i20], 1.0) if k <= i20 else 1.0 for k, v in enumerate(dcl)]
        self.phi30 = [0.0 if k <= i20 else (v - dcl[i20]) / (dcl[i30] - dcl[i20]) for k, v in enumerate(dcl)]
        self.config_increments: dict[str, dict[str, float]] = {}
        S = self.sched
        for name in ("FC2", "FC1"):
            r = self.config_derivatives[name]
            M, a = r["M"], r["alpha"]
            flaps = 20.0 if name == "FC2" else 30.0  # the lift and moment shapes of the FC's own flap setting
            cla = r["CL_a"] / sh.lift_slope(a, flaps)
            cma = r["Cm_a"] / sh.moment_slope(a, flaps)
            total = {"CL_a": cla, "Cm_a": cma, "CL0": r["CL"] - cla * sh.lift(a, flaps),
                     "Cm0": -cma * sh.moment(a, flaps),
                     "k": r["k"], "CDp": r["CD"] - r["k"] * r["CL"] ** 2 - self.gear_dCD * _v(cf[name]["gear"])}
            for key in self.CONFIG_KEYS:
                v = total[key] if key in total else r[key]
                total[key] = v
            self.config_increments[name] = {key: total[key] - float(S[key](M)) for key in self.CONFIG_KEYS}

    def _flap_weights(self, flaps: Any) -> tuple[Any, Any]:
        """(phi20, phi30) at a flap setting [deg]: Hanke's lift-increment shape between the detents."""
        return _pwl(self.flap_nodes, self.phi20, flaps), _pwl(self.flap_nodes, self.phi30, flaps)

    @staticmethod
    def _flaps_out(flaps: Any) -> Any:
        """0 flaps up .. 1 from flaps 1 on (the first detent, where the 747's leading-edge flaps extend)."""
        if not isinstance(flaps, (ca.SX, ca.MX)):
            return min(max(float(flaps), 0.0), 1.0)
        return ca.fmin(ca.fmax(flaps, 0.0), 1.0)

    def trim_controls(self, flaps: float = 0.0, gear: float = 0.0, speedbrake: float = 0.0):
        """Trim unknowns: throttle and the three surfaces; the configuration held where it is set."""
        from ftgc_codegen.aircraft.trim import ControlMap

        m = np.zeros((7, 4))
        m[:4, :4] = np.eye(4)
        return ControlMap(self.input_names[:4], m, np.array([0, 0, 0, 0, flaps, gear, speedbrake], dtype=float))

    # ---- the model ----
    def mass_properties(self, p: ca.SX) -> tuple[ca.SX, ca.SX]:
        I = ca.SX(3, 3)
        I[0, 0], I[1, 1], I[2, 2] = self.Ix, self.Iy, self.Iz
        I[0, 2] = I[2, 0] = -self.Ixz  # eq. 2.10
        return ca.SX(self.mass), I

    def aero_coefficients(self, x: Any, u: Any, p: Any) -> dict[str, Any]:
        """Stability-axis CL, CD, CY, Cl, Cm, Cn (eq. 2.39-2.44) before the aero uncertainty scale."""
        Vt, al, be, p_, q_, r_, h = x[0], x[1], x[2], x[6], x[7], x[8], x[11]
        _, _, _, a_snd = isa(h)
        M = Vt / a_snd
        sh = self.shapes
        w20, w30 = self._flap_weights(u[4])
        inc20, inc30 = self.config_increments["FC2"], self.config_increments["FC1"]

        class _Cfg:  # the clean schedule plus the configuration increments (flaps 20 -> FC2, 30 -> FC1)
            def __getitem__(_, key):
                f = self.sched[key]
                if key not in inc20:
                    return f
                return lambda M_: f(M_) + w20 * inc20[key] + w30 * (inc30[key] - inc20[key])

        S = _Cfg()
        lam_ei, lam_eo, lam_a, lam_r = p[0], p[1], p[2], p[3]
        d_lift, d_drag, d_roll, d_yaw, stab = self.plant_only(p)
        de, da, dr = u[1], u[2], u[3]
        gear, sb = u[5], u[6]
        de_eff = (self.ei_share * lam_ei + (1 - self.ei_share) * lam_eo) * de  # eq. 2.48 per elevator pair
        de_eff = de_eff + self.STABILIZER_PER_ELEVATOR * stab  # stabilizer off its trim setting (assumption above)
        qh = q_ * self.c / (2 * Vt)
        ps = (ca.cos(al) * p_ + ca.sin(al) * r_) * self.b / (2 * Vt)  # stability-axis rates
        rs = (-ca.sin(al) * p_ + ca.cos(al) * r_) * self.b / (2 * Vt)
        CLw = S["CL0"](M) + S["CL_a"](M) * sh.lift(al, u[4])  # CL_basic(alpha, M), the knee of the flap setting
        CL = CLw + S["CL_q"](M) * qh + S["CL_de"](M) * de_eff + self.sb_dCL * sb  # eq. 2.39 (+ speedbrake)
        CD = S["CDp"](M) + S["k"](M) * CLw**2 + self.gear_dCD * gear + self.sb_dCD * sb  # eq. 2.40 (polar form)
        CY = S["CY_b"](M) * be + S["CY_dr"](M) * lam_r * dr  # eq. 2.41 (CY_p not in CR-2144: 0)
        Cl = (S["Cl_b"](M) * be + S["Cl_p"](M) * ps + S["Cl_r"](M) * rs + S["Cl_da"](M) * lam_a * da
              + S["Cl_dr"](M) * lam_r * dr)  # eq. 2.42
        Cl = Cl + self.sp_dCl_da * self._flaps_out(u[4]) * lam_a * da  # + flight spoilers, flaps out (assumption)
        # eq. 2.43, the alpha shape of the flap setting's Hanke Cm curve
        Cm = S["Cm0"](M) + S["Cm_a"](M) * sh.moment(al, u[4]) + S["Cm_q"](M) * qh + S["Cm_de"](M) * de_eff
        Cn = (S["Cn_b"](M) * be + S["Cn_p"](M) * ps + S["Cn_r"](M) * rs + S["Cn_da"](M) * lam_a * da
              + S["Cn_dr"](M) * lam_r * dr)  # eq. 2.44
        # damaged-wing increments (issue 14; sizes are the scenario's, scenarios/failures.py wing_damage)
        CL, CD, Cl, Cn = CL + d_lift, CD + d_drag, Cl + d_roll, Cn + d_yaw
        return {"CL": CL, "CD": CD, "CY": CY, "Cl": Cl, "Cm": Cm, "Cn": Cn, "M": M}

    def plant_only(self, p: Any) -> list[Any]:
        """d_lift, d_drag, d_roll, d_yaw, stabilizer from p; zeros when p holds only the estimated nine (the
        controller's design models), so those models are the same expressions as before."""
        n = p.numel() if hasattr(p, "numel") else len(p)
        if n == len(self.ESTIMATED_PARAMS):
            return [0.0] * len(self.PLANT_ONLY_PARAMS)
        return [p[len(self.ESTIMATED_PARAMS) + k] for k in range(len(self.PLANT_ONLY_PARAMS))]

    def engine_thrust(self, x: Any, u: Any, p: Any) -> list[Any]:
        """Thrust of each engine [N]: T_i = k_i throttle T_SL (rho/rho0)^n (data.json engines)."""
        rho = isa(x[11])[2]
        T = u[0] * self.T_sl * (rho / 1.225) ** self.lapse
        return [p[4 + i] * T for i in range(self.n_engines)]

    def forces_moments(self, x: ca.SX, u: ca.SX, p: ca.SX) -> tuple[ca.SX, ca.SX]:
        C = self.aero_coefficients(x, u, p)
        k_aero = p[8]
        al = x[1]
        rho = isa(x[11])[2]
        qS = 0.5 * rho * x[0] ** 2 * self.S * k_aero
        ca_, sa = ca.cos(al), ca.sin(al)
        CX = -C["CD"] * ca_ + C["CL"] * sa  # eq. 2.33
        CZ = -C["CD"] * sa - C["CL"] * ca_  # eq. 2.34
        Clb = C["Cl"] * ca_ - C["Cn"] * sa  # eq. 2.37
        Cnb = C["Cl"] * sa + C["Cn"] * ca_  # eq. 2.38
        F = qS * ca.vertcat(CX, C["CY"], CZ)  # eq. 2.17-2.19 aero part
        Mo = qS * ca.vertcat(self.b * Clb, self.c * C["Cm"], self.b * Cnb)  # eq. 2.20-2.22, CG at the ref point
        for T, pos in zip(self.engine_thrust(x, u, p), self.engine_pos):
            Fe, Me = rb.engine_force_moment(T, (1.0, 0.0, 0.0), pos, (0.0, 0.0, 0.0))
            F, Mo = F + Fe, Mo + Me
        return F, Mo

    def stall_alpha(self, flaps: float = 0.0) -> float:
        """Angle of attack of the stall break [rad]: the knee a_s of the flap setting's Hanke lift fit, where the
        curve bends over (flaps up) or peaks (flaps 20-30: r < 0, CL max); trims above it are refused."""
        return float(self.shapes.knee(flaps)[0])

    def stall_alpha_at(self, u: Any) -> float:
        return self.stall_alpha(float(u[4]))  # inputs: throttle, three surfaces, flaps, gear, speedbrake


def make_aircraft() -> B747:
    """The registry entry point."""
    return B747()
