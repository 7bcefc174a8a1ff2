"""What a person reads after `ftgc-gen check`: a table of worst margins and a PNG of the margin over a 2-D slice."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .checks import FactorisationReport


def _v(x: float) -> str:
    return "inf" if not np.isfinite(x) else f"{x:.3g}"


def table(reports: list[FactorisationReport]) -> str:
    head = f"{'loop':<14}{'factorisation':<16}{'def':<4}{'points':>7}  {'rel.resid':>10} {'symbolic':<13}" \
           f"{'stab.margin':>12} {'ctrb.margin':>12} {'detect.margin':>14}  result"
    lines = [head, "-" * len(head)]
    for r in reports:
        sym = r.symbolic.split(" (")[0]
        result = "ok" if r.passed else "FAIL"
        if not r.is_default:
            result = "reported"
        lines.append(f"{r.loop:<14}{r.name:<16}{'*' if r.is_default else '':<4}{r.n_points:>7}  "
                     f"{_v(r.residual.value):>10} {sym:<13}{_v(r.stabilizability.value):>12} "
                     f"{_v(r.controllability.value):>12} {_v(r.detectability.value):>14}  {result}")
    lines.append("")
    for r in reports:
        if r.alpha:
            lines.append(f"{r.loop}/{r.name}: blend weights " + ", ".join(f"{k}={v:g}" for k, v in r.alpha.items()))
        for label, w in (("worst residual", r.residual), ("worst stabilizability", r.stabilizability),
                         ("worst detectability", r.detectability)):
            if w.point is not None and (label != "worst residual" or w.value > 0):
                pt = ", ".join(f"{k}={v:.4g}" for k, v in w.point.items())
                lines.append(f"{r.loop}/{r.name}: {label} {_v(w.value)} at {pt}")
    return "\n".join(lines)


def margin_png(rep: FactorisationReport, slice_names: tuple[str, str], path: Path) -> Path | None:
    """log10 of the stabilizability margin over the envelope's 2-D slice (others at nominal)."""
    pts = rep.points
    if pts is None or pts.slice_shape is None or rep.margins is None:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sl = (pts.kind == "slice") | (pts.kind == "slice-excluded")
    g = pts.slice_shape
    i, j = pts.names.index(slice_names[0]), pts.names.index(slice_names[1])
    X = pts.values[i, sl].reshape(g)
    Y = pts.values[j, sl].reshape(g)
    M = np.where(pts.kind[sl] == "slice", rep.margins[sl], np.nan).reshape(g)
    with np.errstate(divide="ignore"):
        L = np.log10(np.clip(M, 1e-16, None))
    fig, ax = plt.subplots(figsize=(6, 4.8))
    cs = ax.pcolormesh(X, Y, L, shading="auto", cmap="viridis")
    fig.colorbar(cs, ax=ax, label="log10 stabilizability margin (PBH, scaled)")
    bad = np.isfinite(M) & (M < rep.margin_tol)
    if np.any(bad):
        ax.scatter(X[bad], Y[bad], marker="x", color="red", s=12, label=f"margin < {rep.margin_tol:g}")
        ax.legend(loc="upper right")
    ax.set_xlabel(slice_names[0])
    ax.set_ylabel(slice_names[1])
    ax.set_title(f"{rep.loop} / {rep.name}: min {rep.stabilizability.value:.3g}")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
