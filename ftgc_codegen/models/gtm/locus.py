"""GTM level-flight trim locus (alpha, elevator, throttle vs EAS), as NASA publishes it for GTM_DesignSim
(data/gtm/README.md, nasa_trim_locus.png: "Trimmed level flight by eas", 800 ft, nominal mass), and its plot.

The trim is the shared least-squares trim (ftgc_codegen/aircraft/trim.py) with the GTM's control map
(GTM.trim_controls: four elevator segments together, both throttles together, stabilizer 0, flaps 0) and gear up.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.aircraft.trim import TrimResult, trim

from .aircraft import GTM, KT
from .mass import FT as FT_M

DEG = math.pi / 180.0


@dataclass(frozen=True)
class LocusPoint:
    """One trimmed level-flight point: EAS [kt], alpha [deg], elevator [deg], throttle [%], the trim itself."""

    eas_kt: float
    alpha_deg: float
    elevator_deg: float
    throttle_pct: float
    result: TrimResult


def level_locus(ac: GTM, eas_kt: Iterable[float], alt_ft: float = 800.0, case: int = 0,
                gear: float = 0.0) -> list[LocusPoint]:
    """Trim level flight (gamma = 0, beta = 0) at each EAS [kt] at alt_ft [ft]."""
    f = rb.dynamics(ac)  # built once; the table DM is cached on the aircraft (README "API")
    out = []
    i_el, i_thr = 0, ac.input_names.index("throttle_l")  # first elevator input (segments or symmetric)
    for v in eas_kt:
        r = trim(ac, alt_ft * FT_M, float(v) * KT, "eas", p=[float(case), gear], f=f)
        out.append(LocusPoint(float(v), r.x[1] / DEG, r.u[i_el] / DEG, 100.0 * r.u[i_thr], r))
    return out


def plot_locus(points: Sequence[LocusPoint], path: str | Path,
               reference: Mapping[float, tuple[float, float, float]] | None = None,
               reference_label: str = "NASA (read from nasa_trim_locus.png)") -> Path:
    """PNG of alpha/elevator (left axis, deg) and throttle (right axis, %) vs EAS, with reference points
    {eas_kt: (alpha_deg, elevator_deg, throttle_pct)} as hollow markers."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    e = np.array([p.eas_kt for p in points])
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    ax2 = ax.twinx()
    ax.plot(e, [p.elevator_deg for p in points], "b-o", label="elevator (ftgc)")
    ax.plot(e, [p.alpha_deg for p in points], "b-s", mfc="none", label="alpha (ftgc)")
    ax2.plot(e, [p.throttle_pct for p in points], "r->", label="throttle (ftgc)")
    if reference:
        re_ = np.array(sorted(reference))
        ref = np.array([reference[k] for k in re_])
        ax.plot(re_, ref[:, 1], "kx", ms=9, label=f"elevator, {reference_label}")
        ax.plot(re_, ref[:, 0], "k+", ms=11, label=f"alpha, {reference_label}")
        ax2.plot(re_, ref[:, 2], "mx", ms=9, label=f"throttle, {reference_label}")
    ax.set_xlabel("EAS [kt]")
    ax.set_ylabel("elevator, alpha [deg]")
    ax2.set_ylabel("throttle [%]")
    ax.set_ylim(-10, 12)
    ax2.set_ylim(20, 70)
    ax.grid(True, ls=":")
    alt = points[0].result.x[11] / FT_M if points else float("nan")
    ax.set_title(f"GTM trimmed level flight by EAS, {alt:.0f} ft, nominal mass, gear up, flaps 0")
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, loc="lower right", fontsize=7)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
