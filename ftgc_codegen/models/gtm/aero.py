"""NASA GTM T-2 aero build-up (gtm_design.mdl, GTM_T2/Aero) as CasADi expressions with PARAMETRIC tables.

Source of every term: /work/shared/data/gtm/README.md "Build-up, as implemented in gtm_design.mdl" (cited per block
below as README §...). Licence rule (README "Using it in the project", SPEC §6): no number of NASA's
``T2_polynomial_aerodatabase.mat`` may appear in code or in generated files. Therefore every table is a CasADi
``interpolant(name, 'linear', grid_dims, m)`` whose *breakpoints and values are both inputs*: the symbolic function only
knows the table *dimensions* (which are checked against the file at load time); the numbers travel in one flat vector
``tables`` that is built at run time from the loaded file by :func:`table_vector`.

Layout of ``tables`` (see :data:`TABLES`): for each table in order, its breakpoint vectors (concatenated) followed by
its values, CasADi order (output index fastest, then grid dimension 1, 2, ... i.e. Fortran order). Then the 4x6 flap
derivatives. The vector length is :data:`N_TABLES`.

Inputs of :func:`aero_function` (degrees, as in the database; README "Conventions"):
  alpha_deg, beta_deg, phat, qhat, rhat, surf[18] (deg, order :data:`SURFACES`; GEAR 0 = up .. 1 = down), case, tables.
Output: C6 = [CX CY CZ Cl Cm Cn] (body axes, moments about the moment reference ref_cg = 25 % MAC).

Simplification (README "Dynamic, case 0"): the hybrid-Kalviste split is taken with Ω = 0, so p_osc = p, q_osc = q,
r_osc = r and the rotary-balance term dC6_w(α, 0, β) is identically zero in NASA's table (its what = 0 slice is all
zeros), hence dC6_w is not carried in the table vector. The case > 0 dynamic build-up is implemented in full.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ftgc_codegen.errors import DataFileError

from .data import GTMData

# Surface deflections in degrees (README "Damage on surfaces": the 18 surface 6-vectors). Names match
# DamageModels_T2.m (<SURF>.gain). GEAR is the gear position 0 (up) .. 1 (down).
SURFACES: tuple[str, ...] = (
    "STAB", "ELLOB", "ELLIB", "ELRIB", "ELROB", "AILL", "AILR",
    "SPOLOB", "SPOLIB", "SPORIB", "SPOROB", "RUDU", "RUDL",
    "FLAPLOB", "FLAPLIB", "FLAPRIB", "FLAPROB", "GEAR",
)  # fmt: skip
N_SURF = len(SURFACES)
N_CASES = 6  # README "Damage cases" 1..6

# Constants of the .mdl build-up (not database values; README sections cited).
ELEV_ARMS = {"ELLOB": -0.07, "ELLIB": -0.03, "ELRIB": 0.03, "ELROB": 0.07}  # README "Elevator and stabilizer"
SPO_GAIN_IN = np.array([0.45, 0.45, 0.45, 0.26, 0.45, 0.26])  # README "Spoilers", inboard
SPO_GAIN_OUT = np.array([0.55, 0.55, 0.55, 0.74, 0.55, 0.74])  # README "Spoilers", outboard
RUD_GAIN_U = np.array([0.5, 0.5, 0.5, 0.67, 0.67, 0.5])  # README "Rudder", upper
RUD_GAIN_L = np.array([0.5, 0.5, 0.5, 0.33, 0.33, 0.5])  # README "Rudder", lower
MIRROR = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])  # README "Ailerons": left = right(α,-β) .* [1 -1 1 -1 1 -1]


@dataclass(frozen=True)
class TableSpec:
    """One parametric table: grid keys in GTMData (or '@gear'/'@case' for project-made axes), dims, outputs."""

    name: str
    data_key: str
    grid_keys: tuple[str, ...]
    dims: tuple[int, ...]
    out_shape: tuple[int, ...]

    @property
    def m(self) -> int:
        return int(np.prod(self.out_shape))

    @property
    def n_grid(self) -> int:
        return int(sum(self.dims))

    @property
    def n_values(self) -> int:
        return int(np.prod(self.dims)) * self.m


_A32 = ("C6_bas.alpha", "C6_bas.beta")
# README "Tables" (shapes and axes). dC3_sym (all zero, unused) and dC6_w (zero on the Ω = 0 slice) are not carried.
TABLES: tuple[TableSpec, ...] = (
    TableSpec("bas", "C6_bas.data", _A32, (32, 27), (6,)),
    TableSpec("ele", "dC3_ele.data", ("dC3_ele.alpha", "dC3_ele.beta", "dC3_ele.stab", "dC3_ele.elev"),
              (32, 27, 4, 6), (3,)),
    TableSpec("ail", "dC6_ail.data", ("dC6_ail.alpha", "dC6_ail.beta", "dC6_ail.ail"), (32, 27, 7), (6,)),
    TableSpec("rud", "dC6_rud.data", ("dC6_rud.alpha", "dC6_rud.beta", "dC6_rud.rud"), (32, 27, 4), (6,)),
    TableSpec("spo", "dC6_spo.data", ("dC6_spo.alpha", "dC6_spo.beta", "dC6_spo.spo"), (32, 27, 3), (6,)),
    TableSpec("lgr", "dC3_lgr.data", ("dC3_lgr.alpha", "@gear"), (32, 2), (3,)),
    TableSpec("p", "dC3_p.data", ("dC3_p.alpha", "dC3_p.phat"), (24, 15), (3,)),
    TableSpec("q", "dC3_q.data", ("dC3_q.alpha", "dC3_q.qhat"), (24, 15), (3,)),
    TableSpec("r", "dC3_r.data", ("dC3_r.alpha", "dC3_r.rhat"), (25, 15), (3,)),
    TableSpec("dbas", "dC6_damage.bas.data", ("dC6_damage.bas.alpha", "dC6_damage.bas.beta", "@case"),
              (18, 13, 6), (6,)),
    # ddscale: alpha x case x [p q r] x C6 -> outputs (k, j) flattened k*6 + j.
    TableSpec("ddscale", "dC6_damage.ddscale.data", ("dC6_damage.ddscale.alpha", "@case"), (18, 6), (3, 6)),
    # ddinc: only the CY slice is used by the released sim (README "Dynamic, case > 0"); outputs k = p, q, r.
    TableSpec("ddinc", "dC6_damage.ddinc.data[...,1]", ("dC6_damage.ddinc.alpha", "@case"), (24, 6), (3,)),
)  # fmt: skip
N_FLAPS = 24  # flaps.flaplob/lib/rib/rob, per-degree [CX CY CZ Cl Cm Cn] (README "Flaps and gear")
FLAP_KEYS = ("flaps.flaplob", "flaps.flaplib", "flaps.flaprib", "flaps.flaprob")


def _layout() -> tuple[dict[str, tuple[int, int]], int, int]:
    off: dict[str, tuple[int, int]] = {}
    k = 0
    for t in TABLES:
        off[t.name] = (k, k + t.n_grid)
        k += t.n_grid + t.n_values
    return off, k, k + N_FLAPS


OFFSETS, FLAP_OFFSET, N_TABLES = _layout()
_SPEC = {t.name: t for t in TABLES}
_INTERP = {t.name: ca.interpolant(f"gtm_{t.name}", "linear", list(t.dims), t.m) for t in TABLES}


def _array(data: GTMData, key: str) -> np.ndarray:
    if key == "@gear":
        return np.array([0.0, 1.0])  # README: dC3_lgr columns [gear_up gear_down]
    if key == "@case":
        return np.arange(1.0, N_CASES + 1.0)  # README "Damage cases" 1..6
    if key.endswith("[...,1]"):
        return np.asarray(data[key[: -len("[...,1]")]])[..., 1]
    return np.asarray(data[key])


def table_vector(data: GTMData) -> np.ndarray:
    """The run-time table vector (length N_TABLES) from the loaded database (data.load(path)); checks every
    dimension."""
    parts: list[np.ndarray] = []
    for t in TABLES:
        for key, n in zip(t.grid_keys, t.dims, strict=True):
            g = _array(data, key).astype(float).ravel()
            if g.size != n or np.any(np.diff(g) <= 0):
                raise DataFileError(f"{data.path}: axis {key} has {g.size} points (expected {n}, increasing)")
            parts.append(g)
        v = _array(data, t.data_key).astype(float)
        if v.shape != t.dims + t.out_shape:
            raise DataFileError(f"{data.path}: {t.data_key} has shape {v.shape}, expected {t.dims + t.out_shape}")
        v = v.reshape(t.dims + (t.m,))
        # CasADi parametric interpolant order: output fastest, then grid dims in order (Fortran order).
        parts.append(np.moveaxis(v, -1, 0).ravel(order="F"))
    for key in FLAP_KEYS:
        parts.append(np.asarray(data[key], dtype=float).ravel())
    vec = np.concatenate(parts)
    assert vec.size == N_TABLES
    return vec


Sym = ca.SX | ca.MX


class _Tables:
    """Lookups into the symbolic table vector T."""

    def __init__(self, T: Sym) -> None:
        self.T = T

    def grid(self, name: str, dim: int) -> Sym:
        g0, _ = OFFSETS[name]
        t = _SPEC[name]
        s = g0 + int(sum(t.dims[:dim]))
        return self.T[s : s + t.dims[dim]]

    def __call__(self, name: str, *x: Sym, clip: bool = False) -> Sym:
        t = _SPEC[name]
        g0, v0 = OFFSETS[name]
        xs = list(x)
        if clip:  # README "Interpolation": the damage tables clip at their breakpoint range
            for i, xi in enumerate(xs):
                g = self.grid(name, i)
                xs[i] = ca.fmin(ca.fmax(xi, g[0]), g[t.dims[i] - 1])
        return _INTERP[name](ca.vertcat(*xs), self.T[g0:v0], self.T[v0 : v0 + t.n_values])

    def flaps(self, k: int) -> Sym:
        return self.T[FLAP_OFFSET + 6 * k : FLAP_OFFSET + 6 * (k + 1)]


def _x_z_m(v: Sym) -> Sym:
    """Place a [CX CZ Cm] 3-vector into [CX 0 CZ 0 Cm 0]."""
    return ca.vertcat(v[0], 0, v[1], 0, v[2], 0)


def _y_l_n(v: Sym) -> Sym:
    """Place a [CY Cl Cn] 3-vector into [0 CY 0 Cl 0 Cn]."""
    return ca.vertcat(0, v[0], 0, v[1], 0, v[2])


def surface_gains(case: Sym, damage_models: dict[str, dict]) -> dict[str, Sym]:
    """DamageModels{case}.<SURF>.gain as expressions of the case number (default 1; README "Damage on surfaces")."""
    gains: dict[str, Sym] = {}
    for s in SURFACES:
        g: Sym = 1
        for k in range(1, N_CASES + 1):
            gk = damage_models[str(k)].get(f"{s}.gain", 1.0)
            if gk != 1.0:
                g = g + (gk - 1.0) * ca.if_else(ca.fabs(case - k) < 0.5, 1, 0)
        gains[s] = g
    return gains


def build_c6(
    alpha_deg: Sym,
    beta_deg: Sym,
    phat: Sym,
    qhat: Sym,
    rhat: Sym,
    surf: Sym,
    case: Sym,
    T: Sym,
    damage_models: dict[str, dict],
) -> Sym:
    """C6 = basic + surfaces + dynamic (README "Build-up"), all angles in degrees; returns a 6x1 expression."""
    tab = _Tables(T)
    a, b = alpha_deg, beta_deg
    d = {s: surf[i] for i, s in enumerate(SURFACES)}
    g = surface_gains(case, damage_models)
    damaged = case > 0.5

    # Basic (README "Basic"): C6_bas + dC6_damage.bas (clipped) when case > 0.
    c6 = tab("bas", a, b)
    c6 = c6 + ca.if_else(damaged, tab("dbas", a, b, case, clip=True), ca.DM.zeros(6))

    # Stabilizer and elevator segments (README "Elevator and stabilizer").
    stab = d["STAB"]
    e0 = tab("ele", a, b, stab, 0)
    c6 = c6 + g["STAB"] * _x_z_m(e0)
    for s, arm in ELEV_ARMS.items():
        e = 0.25 * (tab("ele", a, b, stab, d[s]) - e0)  # [CX CZ Cm] of this segment
        c6 = c6 + g[s] * ca.vertcat(e[0], 0, e[1], arm * e[1], e[2], -arm * e[0])  # Cl += arm CZ, Cn -= arm CX

    # Ailerons (README "Ailerons"): right table; left = right(α, -β, AILL) mirrored.
    c6 = c6 + g["AILR"] * tab("ail", a, b, d["AILR"])
    c6 = c6 + g["AILL"] * MIRROR * tab("ail", a, -b, d["AILL"])

    # Spoilers (README "Spoilers"): right-spoiler table, left mirrored, inboard/outboard gains.
    c6 = c6 + g["SPORIB"] * SPO_GAIN_IN * tab("spo", a, b, d["SPORIB"])
    c6 = c6 + g["SPOROB"] * SPO_GAIN_OUT * tab("spo", a, b, d["SPOROB"])
    c6 = c6 + g["SPOLIB"] * SPO_GAIN_IN * MIRROR * tab("spo", a, -b, d["SPOLIB"])
    c6 = c6 + g["SPOLOB"] * SPO_GAIN_OUT * MIRROR * tab("spo", a, -b, d["SPOLOB"])

    # Rudder (README "Rudder"): negative-rudder table; s = -1 if δ >= 0 else +1; dC6_rud(α, sβ, -|δ|) .* [1 s 1 s 1 s].
    for seg, gain in (("RUDU", RUD_GAIN_U), ("RUDL", RUD_GAIN_L)):
        dr = d[seg]
        sgn = ca.if_else(dr >= 0, -1, 1)
        lat = ca.vertcat(1, sgn, 1, sgn, 1, sgn)
        # -|δ| written as s·δ (same value): its AD derivative at δ = 0 is s, where fabs' would be 0 and stall a trim
        c6 = c6 + g[seg] * gain * lat * tab("rud", a, sgn * b, sgn * dr)

    # Flaps (per-degree derivatives) and gear (README "Flaps and gear").
    for k, s in enumerate(("FLAPLOB", "FLAPLIB", "FLAPRIB", "FLAPROB")):
        c6 = c6 + g[s] * tab.flaps(k) * d[s]
    c6 = c6 + g["GEAR"] * _x_z_m(tab("lgr", a, d["GEAR"]))

    # Dynamic, case 0 (README "Dynamic, case 0", with Ω = 0: forced-oscillation terms only, linear extrapolation).
    dyn0 = _y_l_n(tab("p", a, phat)) + _x_z_m(tab("q", a, qhat)) + _y_l_n(tab("r", a, rhat))
    # Dynamic, case > 0 (README "Dynamic, case > 0"): Σ_k ddscale(α,case,k,:) ⊙ dC3_k(α,k̂) (clipped tables),
    # plus CY += Σ_k ddinc(α,case,k,CY) k̂ (ddinc: linear extrapolation in α).
    sc = tab("ddscale", a, case, clip=True)
    dyn1 = (
        sc[0:6] * _y_l_n(tab("p", a, phat, clip=True))
        + sc[6:12] * _x_z_m(tab("q", a, qhat, clip=True))
        + sc[12:18] * _y_l_n(tab("r", a, rhat, clip=True))
    )
    inc = tab("ddinc", a, ca.fmin(ca.fmax(case, 1), N_CASES))
    dyn1 = dyn1 + ca.vertcat(0, ca.dot(inc, ca.vertcat(phat, qhat, rhat)), 0, 0, 0, 0)
    return c6 + ca.if_else(damaged, dyn1, dyn0)


def aero_function(damage_models: dict[str, dict] | None = None, sym: type = ca.SX) -> ca.Function:
    """gtm_aero(alpha_deg, beta_deg, phat, qhat, rhat, surf[18], case, tables[N_TABLES]) -> C6[6]."""
    if damage_models is None:
        from .mass import load_params

        damage_models = load_params()["damage_models"]
    names = ("alpha_deg", "beta_deg", "phat", "qhat", "rhat")
    scal = [sym.sym(n) for n in names]
    surf = sym.sym("surf", N_SURF)
    case = sym.sym("case")
    T = sym.sym("tables", N_TABLES)
    c6 = build_c6(*scal, surf, case, T, damage_models)
    return ca.Function("gtm_aero", [*scal, surf, case, T], [c6], [*names, "surf", "case", "tables"], ["C6"])


def aero_model(data: GTMData | None = None) -> tuple[Callable[..., Sym], np.ndarray]:
    """(expression builder build_c6-like without the damage-model argument, table vector from the loaded file)."""
    from .mass import load_params

    dm = load_params()["damage_models"]

    def builder(alpha_deg: Sym, beta_deg: Sym, phat: Sym, qhat: Sym, rhat: Sym, surf: Sym, case: Sym, T: Sym) -> Sym:
        return build_c6(alpha_deg, beta_deg, phat, qhat, rhat, surf, case, T, dm)

    return builder, table_vector(data)
