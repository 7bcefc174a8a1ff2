"""NASA GTM T-2 (5.5 % Generic Transport Model) as an ftgc Aircraft: forces and moments about the CG, mass properties.

Units: the Aircraft interface is SI/radians (ftgc_codegen/aircraft/base.py); NASA's database is in degrees, ft, lbf,
slug. Conversions are done here. Body axes = ARS orientation (x fwd, y right, z down), so no axis flips.

Aero (models/gtm/aero.py): C6 about the moment reference ref_cg (25 % MAC), F = qbar S [CX CY CZ],
M_ref = qbar S [b cbar b] .* [Cl Cm Cn]; transfer to the CG M_cg = M_ref + (r_ref - r_cg) x F (thesis eq. 2.45,
README "Transfer to the CG"). Rate normalisation phat = p b / (2V), qhat = q cbar / (2V), rhat = r b / (2V) with
V [ft/s] = 1.689 * max(TAS [kt], 1) (README "Conventions").

Tables at run time: NASA's numbers never enter the expressions. ``GTM.tables`` is a CasADi SX symbol of length
``aero.N_TABLES``; ``forces_moments`` depends on it, so any Function built from these expressions must take it as an
extra input, e.g. f(x, u, p, tables). ``GTM.runtime_inputs`` lists (name, symbol, value-provider) for such extra inputs;
``GTM.table_values()`` gives the numeric vector (loaded from the user's file, see models/gtm/data.py).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ftgc_codegen.aircraft.base import Aircraft, InputSpec
from ftgc_codegen.errors import ModelDefinitionError

if TYPE_CHECKING:
    from ftgc_codegen.aircraft.trim import ControlMap

from . import aero
from .data import GTMData, load
from .engine import engine_positions_ft, isa_troposphere, thrust_vectors_lbf
from .mass import FT, LBF, N_CASES, load_params, mass_expressions

KT = 1852.0 / 3600.0  # m/s per knot
KT_TO_FTS = 1.689  # README "Rate normalisation": V = TAS_kts * 1.689 (NASA's factor, not 1.68781)
PSF = LBF / FT**2  # Pa per lbf/ft^2
D2R = np.pi / 180.0


@dataclass(frozen=True)
class RuntimeInput:
    """An extra input of functions built from this model's expressions, with the provider of its numeric value."""

    name: str
    symbol: ca.SX
    values: Callable[[], np.ndarray]
    dm: Callable[[], ca.DM] | None = None  # the same values as a cached DM (rigid_body.runtime_values uses it)


def _deg(lo: float, hi: float) -> tuple[float, float]:
    return lo * D2R, hi * D2R


# Position limits = the database breakpoint ranges (README "Tables"); NASA's actuator rate limits are not in the
# released parameter files we have, so rates are left open (None).
_ELEV = _deg(-30.0, 20.0)


def _inputs(elevator: str) -> tuple[InputSpec, ...]:
    if elevator == "segments":
        el = tuple(InputSpec(n, "rad", *_ELEV) for n in ("elev_lob", "elev_lib", "elev_rib", "elev_rob"))
    elif elevator == "symmetric":
        el = (InputSpec("elevator", "rad", *_ELEV),)
    else:
        raise ModelDefinitionError(f"GTM elevator mode must be 'segments' or 'symmetric', got {elevator!r}")
    return el + (
        InputSpec("aileron", "rad", *_deg(-30.0, 30.0)),  # AILR = +ail, AILL = -ail (README sign conventions)
        InputSpec("rudder", "rad", *_deg(-45.0, 45.0)),  # both rudder segments; + = TE left
        InputSpec("stabilizer", "rad", *_deg(-12.0, 4.0)),
        InputSpec("flap", "rad", *_deg(0.0, 30.0)),  # all four flap segments (per-degree derivatives)
        InputSpec("throttle_l", "1", 0.0, 1.0),  # fraction of 100 % throttle
        InputSpec("throttle_r", "1", 0.0, 1.0),
    )


class GTM(Aircraft):
    """NASA GTM T-2 with damage case 0..6 as a parameter (README "Damage cases")."""

    name = "gtm"
    param_names = ("case", "gear")  # "case" is the shared damage keyword (aircraft/damage.py: case=6@T)
    param_defaults = (0.0, 0.0)
    damage_cases = tuple(range(1, N_CASES + 1))  # DamageModels_T2.m cases 1..6 (0 is the healthy aircraft)

    def __init__(
        self, tables: GTMData | np.ndarray | str | os.PathLike[str] | None = None, elevator: str = "segments"
    ) -> None:
        self.elevator = elevator
        self.inputs = _inputs(elevator)
        self.tables = ca.SX.sym("gtm_tables", aero.N_TABLES)
        self._source = tables
        self._values: np.ndarray | None = None
        self._dm: ca.DM | None = None
        self.runtime_inputs = (RuntimeInput("tables", self.tables, self.table_values, self.table_dm),)
        prm = load_params()
        self._base = prm["base"]
        self._damage_models = prm["damage_models"]

    # --- run-time table vector -------------------------------------------------------------------------------------
    def table_values(self) -> np.ndarray:
        """The numeric table vector (loaded on first use from the given data or path; DataFileError without one)."""
        if self._values is None:
            src = self._source
            if isinstance(src, np.ndarray):
                vec = np.asarray(src, dtype=float).ravel()
                if vec.size != aero.N_TABLES:
                    raise ModelDefinitionError(f"GTM table vector has {vec.size} entries, expected {aero.N_TABLES}")
            elif isinstance(src, GTMData):
                vec = aero.table_vector(src)
            else:
                vec = aero.table_vector(load(src))
            vec.setflags(write=False)
            self._values = vec
        return self._values

    def table_dm(self) -> ca.DM:
        """table_values() as a CasADi DM; pass this (built once) to Function calls: numpy->DM per call is ~10 ms."""
        if self._dm is None:
            self._dm = ca.DM(self.table_values())
        return self._dm

    # --- surfaces -------------------------------------------------------------------------------------------------
    def surfaces_deg(self, u: ca.SX, p: ca.SX) -> ca.SX:
        """The 18 aero surface deflections [deg] (aero.SURFACES order) from the inputs u [rad] and gear p[1]."""
        r2d = 180.0 / np.pi
        if self.elevator == "segments":
            el = [u[i] * r2d for i in range(4)]
            k = 4
        else:
            el = [u[0] * r2d] * 4
            k = 1
        ail, rud, stab, flap = (u[k + i] * r2d for i in range(4))
        s = {
            "STAB": stab, "ELLOB": el[0], "ELLIB": el[1], "ELRIB": el[2], "ELROB": el[3],
            "AILL": -ail, "AILR": ail,  # README sign conventions: AILR = +ail, AILL = -ail
            "SPOLOB": 0, "SPOLIB": 0, "SPORIB": 0, "SPOROB": 0,  # spoilers not commanded by this model
            "RUDU": rud, "RUDL": rud,
            "FLAPLOB": flap, "FLAPLIB": flap, "FLAPRIB": flap, "FLAPROB": flap,
            "GEAR": p[1],
        }  # fmt: skip
        return ca.vertcat(*(s[n] for n in aero.SURFACES))

    def throttles(self, u: ca.SX) -> ca.SX:
        n = len(self.inputs)
        return ca.vertcat(u[n - 2], u[n - 1])

    # --- Aircraft interface ---------------------------------------------------------------------------------------
    def mass_properties(self, p: ca.SX) -> tuple[ca.SX, ca.SX]:
        m, _, inertia = mass_expressions(p[0])
        return m, inertia

    def cg_position(self, p: ca.SX) -> ca.SX:
        """CG in ARS/body axes [m] (DamageModels_T2.m Mass.dCG added for case > 0)."""
        return mass_expressions(p[0])[1]

    def aero_coefficients(self, x: ca.SX, u: ca.SX, p: ca.SX) -> ca.SX:
        """C6 = [CX CY CZ Cl Cm Cn] about ref_cg (README "Build-up")."""
        vt, alpha, beta = x[0], x[1], x[2]
        b, c = float(self._base["b"]), float(self._base["Cbar"])
        v_fts = KT_TO_FTS * ca.fmax(vt / KT, 1.0)  # README "Rate normalisation": TAS saturated at >= 1 kt
        phat = x[6] * b / (2 * v_fts)
        qhat = x[7] * c / (2 * v_fts)
        rhat = x[8] * b / (2 * v_fts)
        r2d = 180.0 / np.pi
        return aero.build_c6(
            alpha * r2d, beta * r2d, phat, qhat, rhat, self.surfaces_deg(u, p), p[0], self.tables, self._damage_models
        )

    def forces_moments(self, x: ca.SX, u: ca.SX, p: ca.SX) -> tuple[ca.SX, ca.SX]:
        """Body-axis aero + thrust force [N] and moment about the CG [N m] (gravity excluded)."""
        vt, h = x[0], x[11]
        rho, pratio, _ = isa_troposphere(h)
        qbar = 0.5 * rho * vt**2  # Pa
        s_m2 = float(self._base["S"]) * FT**2
        b_m, c_m = float(self._base["b"]) * FT, float(self._base["Cbar"]) * FT
        c6 = self.aero_coefficients(x, u, p)
        f_aero = qbar * s_m2 * c6[0:3]  # README "Forces"
        m_ref = qbar * s_m2 * ca.vertcat(b_m * c6[3], c_m * c6[4], b_m * c6[5])  # README "Moments", about ref_cg
        r_cg = self.cg_position(p)
        r_ref = ca.DM(self._base["ref_cg"]) * FT
        m_cg = m_ref + ca.cross(r_ref - r_cg, f_aero)  # thesis eq. 2.45; README "Transfer to the CG"

        thr_pct = 100.0 * self.throttles(u)
        f_eng = ca.SX.zeros(3)
        m_eng = ca.SX.zeros(3)
        for t_lbf, r_ft in zip(thrust_vectors_lbf(thr_pct, pratio, qbar / PSF), engine_positions_ft(), strict=True):
            t_n = t_lbf * LBF
            f_eng = f_eng + t_n
            m_eng = m_eng + ca.cross(ca.DM(r_ft) * FT - r_cg, t_n)  # README "Engines": (r_eng - r_cg) x T
        return f_aero + f_eng, m_cg + m_eng

    # --- convenience ----------------------------------------------------------------------------------------------
    def forces_moments_function(self) -> ca.Function:
        """gtm_forces_moments(x[12], u, p[2], tables[N_TABLES]) -> (F[3] N, M[3] N m about the CG)."""
        x = ca.SX.sym("x", 12)
        u = ca.SX.sym("u", len(self.inputs))
        p = ca.SX.sym("p", len(self.param_names))
        f, m = self.forces_moments(x, u, p)
        return ca.Function("gtm_forces_moments", [x, u, p, self.tables], [f, m], ["x", "u", "p", "tables"], ["F", "M"])

    def plant_function(self) -> ca.Function:
        """f_gtm(x, u, p, tables) -> xdot: the shared rigid-body equations, rigid_body.dynamics(self)."""
        from ftgc_codegen.aircraft.rigid_body import dynamics

        return dynamics(self)

    def trim_controls(self, stabilizer: float = 0.0, flap: float = 0.0) -> ControlMap:
        """Trim unknowns (elevator, aileron, rudder, throttle): the four elevator segments move together, both
        throttles together; stabilizer and flaps are held [rad] (NASA's level-flight trim locus in
        data/gtm/nasa_trim_locus.png is elevator + throttle at stabilizer 0, flaps 0). u = offset + M v."""
        from ftgc_codegen.aircraft.trim import ControlMap

        names = self.input_names
        m = np.zeros((len(names), 4))
        off = np.zeros(len(names))
        for i, n in enumerate(names):
            if n.startswith("elev"):
                m[i, 0] = 1.0
            elif n in ("aileron", "rudder"):
                m[i, 1 if n == "aileron" else 2] = 1.0
            elif n.startswith("throttle"):
                m[i, 3] = 1.0
        off[names.index("stabilizer")] = stabilizer
        off[names.index("flap")] = flap
        return ControlMap(("elevator", "aileron", "rudder", "throttle"), m, off)


def make_aircraft(
    tables: GTMData | np.ndarray | str | os.PathLike[str] | None = None, elevator: str = "segments"
) -> GTM:
    """The GTM model. ``tables``: loaded GTMData, a table vector, a path (file/folder/checkout, read lazily on the
    first table_values() call) or None (symbolic use only: code generation needs no numbers). ``elevator``:
    'segments' (LOB, LIB, RIB, ROB inputs) or 'symmetric' (one elevator input driving all four)."""
    return GTM(tables, elevator)
