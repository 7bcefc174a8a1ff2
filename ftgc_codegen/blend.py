"""The blend search: convex weights alpha of A = sum alpha_i A_i (seed eq. 4.15) that maximise the worst
pointwise stabilizability margin over the envelope (SPEC §1 "design freedom")."""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from .envelope import Points, envelope_points
from .factor import factorise
from .loop import Blend, Loop

# Weights are rounded so the generated code is byte-identical across machines whose LAPACK differ in the last bits.
DECIMALS = 4
MAX_SEARCH_POINTS = 5000


def _subset(pts: Points, limit: int) -> Points:
    ok = np.flatnonzero(pts.kind != "slice-excluded")
    if ok.size > limit:
        # keep every corner (where margins are usually worst), then an even spread of the rest
        corners = ok[pts.kind[ok] == "corner"]
        rest = np.setdiff1d(ok, corners)
        take = np.linspace(0, rest.size - 1, max(limit - corners.size, 1)).astype(int)
        ok = np.concatenate([corners[:limit], rest[take]])
    return Points(pts.names, pts.values[:, ok], pts.kind[ok])


def worst_margin(loop: Loop, name: str, alpha: dict[str, float], pts: Points) -> float:
    from .checks import evaluate

    sdc = factorise(loop, name, alpha=alpha)
    return float(np.min(evaluate(loop, sdc, pts)["stab"]))


def optimize_blend(loop: Loop, name: str, pts: Points | None = None) -> dict[str, float]:
    """Convex weights maximising the worst stabilizability margin; deterministic (fixed points, fixed start)."""
    fac = loop.factorisations[name]
    assert isinstance(fac, Blend)
    pts = _subset(pts or envelope_points(loop), MAX_SEARCH_POINTS)
    parts = list(fac.parts)

    def weights_of(z: np.ndarray) -> dict[str, float]:
        w = np.exp(z - z.max())
        w = w / w.sum()
        return dict(zip(parts, w.tolist()))

    if len(parts) == 2:
        grid = np.linspace(0.0, 1.0, 21)
        vals = [worst_margin(loop, name, {parts[0]: a, parts[1]: 1 - a}, pts) for a in grid]
        k = int(np.argmax(vals))
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
        r = minimize_scalar(lambda a: -worst_margin(loop, name, {parts[0]: a, parts[1]: 1 - a}, pts),
                            bounds=(lo, hi), method="bounded", options={"xatol": 1e-6})
        a = float(r.x) if -r.fun >= vals[k] else float(grid[k])
        w = {parts[0]: a, parts[1]: 1.0 - a}
    else:
        r = minimize(lambda z: -worst_margin(loop, name, weights_of(z), pts), np.zeros(len(parts)),
                     method="Nelder-Mead", options={"xatol": 1e-5, "fatol": 1e-10, "maxiter": 400})
        w = weights_of(r.x)
    rounded = {p: round(v, DECIMALS) for p, v in w.items()}
    rounded[parts[-1]] = round(1.0 - sum(rounded[p] for p in parts[:-1]), DECIMALS)
    return rounded
