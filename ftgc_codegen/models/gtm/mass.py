"""GTM T-2 mass, CG and inertia for the healthy aircraft and damage cases 1-6 (SI, body axes).

Numbers: models/gtm/params.json (NASA AC_baseparams_T2.m and DamageModels_T2.m, NOSA 1.3). Frame: ARS (x fwd, y right,
z down; the same orientation as the body axes), so positions and the tensor carry over without sign flips.
Damaged state (README "Mass, geometry, CG"): W = w0 + dW, CG = CG0 + dCG, I = I0 + dI, the .m values in body axes
(the thesis eq. 2.49-2.58 quotes a station frame x aft, z up; SPEC "Pitfalls": use the body-axis signs).
Tensor convention (README): [[Ixx,-Ixy,-Ixz],[-Ixy,Iyy,-Iyz],[-Ixz,-Iyz,Izz]], vector order [Ixx Iyy Izz Ixz Iyz Ixy].
Mass is at full fuel (w0 = 57.75 lb); fuel burn and the gear-down CG/inertia shift are not modelled.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

PARAMS_FILE = Path(__file__).with_name("params.json")

# Exact unit conversions (NIST SP 811).
FT = 0.3048  # m per ft
LBM = 0.45359237  # kg per lbm (weight in lbf at standard g -> mass in kg)
SLUG_FT2 = 14.593902937206364 * FT**2  # kg m^2 per slug ft^2
LBF = 4.4482216152605  # N per lbf
N_CASES = 6


@lru_cache(maxsize=1)
def load_params() -> dict[str, Any]:
    with PARAMS_FILE.open() as fh:
        return json.load(fh)


def inertia_tensor(i6: np.ndarray) -> np.ndarray:
    """[Ixx Iyy Izz Ixz Iyz Ixy] -> full tensor (README "Mass, geometry, CG")."""
    ixx, iyy, izz, ixz, iyz, ixy = (float(v) for v in i6)
    return np.array([[ixx, -ixy, -ixz], [-ixy, iyy, -iyz], [-ixz, -iyz, izz]])


@dataclass(frozen=True)
class MassProps:
    """Mass properties of one case, SI: kg, m (ARS/body axes), kg m^2 about the CG."""

    case: int
    mass: float
    cg: np.ndarray
    inertia: np.ndarray
    # Same in the source units (lb, ft, slug ft^2), for checks against NASA's numbers.
    weight_lb: float
    cg_ft: np.ndarray
    inertia6_slugft2: np.ndarray


def mass_props(case: int = 0) -> MassProps:
    """Healthy (case 0) or damaged (1..6) mass properties (DamageModels_T2.m Mass.dWeight/dCG/dIxxIyyIzzIxzIyzIxy)."""
    if case not in range(N_CASES + 1):
        from ftgc_codegen.errors import ModelDefinitionError

        raise ModelDefinitionError(f"GTM damage case must be an integer 0..{N_CASES}, got {case!r}")
    prm = load_params()
    base = prm["base"]
    w = float(base["w0"])
    cg = np.array(base["cg_pos0"], dtype=float)
    i6 = np.array(base["Inertia0"], dtype=float)
    if case > 0:
        dm = prm["damage_models"][str(case)]
        w += float(dm["Mass.dWeight"])
        cg = cg + np.array(dm["Mass.dCG"], dtype=float)
        i6 = i6 + np.array(dm["Mass.dIxxIyyIzzIxzIyzIxy"], dtype=float)
    return MassProps(
        case=case,
        mass=w * LBM,
        cg=cg * FT,
        inertia=inertia_tensor(i6) * SLUG_FT2,
        weight_lb=w,
        cg_ft=cg,
        inertia6_slugft2=i6,
    )


def _select(case: ca.SX, values: list[np.ndarray]) -> ca.SX:
    """values[k] where k = round(case), as an expression (k outside 0..6 gives the healthy value)."""
    out = ca.DM(values[0])
    for k in range(1, N_CASES + 1):
        out = out + ca.if_else(ca.fabs(case - k) < 0.5, 1, 0) * ca.DM(values[k] - values[0])
    return out


def mass_expressions(case: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(mass kg, CG position m in ARS/body axes (3x1), inertia tensor kg m^2 (3x3)) as functions of the case number."""
    props = [mass_props(k) for k in range(N_CASES + 1)]
    m = _select(case, [np.array([p.mass]) for p in props])
    cg = _select(case, [p.cg.reshape(3, 1) for p in props])
    inertia = _select(case, [p.inertia for p in props])
    return m, cg, inertia
