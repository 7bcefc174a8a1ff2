"""Dispersion of a campaign's metrics: per group, the mean, the standard deviation, the runs inside declared limits,
and what a normal fit says about meeting them in *every* run.

A count such as "10 of 20 inside" moves by a few runs from seed to seed and from one controller variant to the next;
the spread behind it does not. Certification of automatic landing is written that way (a touchdown dispersion at a
stated probability, not a count), so the report gives both: the observed count, the fitted probability that one
run falls outside the limits, the chance that all n runs fall inside, and the standard deviation at which that
chance would be one half with the same mean. The fit is an estimate (heavy tails, such as a float, make it
optimistic), which is why the observed count and the extremes stand beside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from .groups import by_group
from .spec import Campaign


def normal_outside(mean: float, sd: float, lo: float, hi: float) -> float:
    """P(X < lo or X > hi) for X ~ N(mean, sd^2); sd = 0 is the point mass at the mean."""
    if not (math.isfinite(mean) and math.isfinite(sd)) or sd < 0.0:
        raise ValueError(f"normal_outside: mean and sd must be finite, sd >= 0; got mean={mean}, sd={sd}")
    if lo > hi:
        raise ValueError(f"normal_outside: limits must be lo <= hi, got [{lo}, {hi}]")
    if sd == 0.0:
        return 0.0 if lo <= mean <= hi else 1.0
    s = sd * math.sqrt(2.0)
    # both tails from erfc (not 1 - cdf): the precision holds far out; erfc(+-inf) covers one-sided limits
    below = 0.5 * math.erfc((mean - lo) / s)
    above = 0.5 * math.erfc((hi - mean) / s)
    return min(max(below + above, 0.0), 1.0)


def sd_for_all_inside(mean: float, lo: float, hi: float, n: int, chance: float = 0.5) -> float | None:
    """The standard deviation at which n independent normal runs with this mean all fall inside [lo, hi] with the
    given chance; None when the mean itself is outside (no spread gets there)."""
    if not lo <= mean <= hi or n < 1 or not 0.0 < chance < 1.0:
        return None
    if math.isinf(lo) and math.isinf(hi):
        return math.inf
    p_out = 1.0 - chance ** (1.0 / n)  # the per-run outside probability that gives the chance
    if (math.isinf(lo) or math.isinf(hi)) and p_out >= 0.5:
        return math.inf  # one-sided: the outside probability only tends to 1/2
    a, b = 0.0, 1.0
    for _ in range(1100):  # bracket: the outside probability rises with sd (to 1/2 for a one-sided limit)
        if normal_outside(mean, b, lo, hi) >= p_out:
            break
        b *= 2.0
    else:
        return math.inf
    for _ in range(200):  # bisection on a monotone function
        m = 0.5 * (a + b)
        if normal_outside(mean, m, lo, hi) < p_out:
            a = m
        else:
            b = m
    return 0.5 * (a + b)


@dataclass
class Dispersion:
    metric: str
    controller: str
    group: str  # the dispersion_by parameter's value, or "all"
    runs: int  # runs in the group (errors included: an error is a run that did not meet the limits)
    n: int  # runs with a finite value of the metric
    mean: float
    sd: float  # sample standard deviation (n - 1)
    sd_mad: float  # 1.4826 x the median absolute deviation: the sd of the bulk, one outlier does not move it
    lo: float
    hi: float
    min: float
    max: float
    inside: int  # runs observed inside [lo, hi]
    p_outside: float  # one run outside, normal fit
    p_all_inside: float  # all `runs` inside, normal fit (a run without a value counts as outside)
    sd_needed: float | None  # the sd for p_all_inside = 0.5 at this mean


def _median(v: list[float]) -> float:
    s = sorted(v)
    k = len(s) // 2
    return s[k] if len(s) % 2 else 0.5 * (s[k - 1] + s[k])


def dispersions(c: Campaign, rows: list[dict[str, Any]]) -> list[Dispersion]:
    """One Dispersion per declared metric, controller and group (rows as the store returns them)."""
    by = c.report.dispersion_by
    out = []
    for metric, (lo, hi) in c.report.dispersion.items():
        for k in c.controllers:
            sub = [r for r in rows if r["controller"] == k.label]
            for g, gr in by_group(sub, by):
                vals = []
                for r in gr:
                    v = r.get(f"m.{metric}")
                    try:
                        f = float(v)
                    except (TypeError, ValueError):
                        continue
                    if math.isfinite(f):
                        vals.append(f)
                if len(vals) < 2:
                    continue
                mean = sum(vals) / len(vals)
                sd = math.sqrt(sum((v - mean) ** 2 for v in vals) / (len(vals) - 1))
                med = _median(vals)
                sd_mad = 1.4826 * _median([abs(v - med) for v in vals])
                p_out = normal_outside(mean, sd, lo, hi)
                missing = len(gr) - len(vals)
                p_all = (1.0 - p_out) ** len(vals) if missing == 0 else 0.0
                out.append(Dispersion(metric, k.label, g, len(gr), len(vals), mean, sd, sd_mad, lo, hi, min(vals),
                                      max(vals), sum(lo <= v <= hi for v in vals), p_out, p_all,
                                      sd_for_all_inside(mean, lo, hi, len(gr))))
    return out


def _lim(lo: float, hi: float) -> str:
    if math.isinf(lo):
        return f"≤ {hi:.4g}"
    if math.isinf(hi):
        return f"≥ {lo:.4g}"
    return f"{lo:.4g} … {hi:.4g}"


def markdown(c: Campaign, rows: list[dict[str, Any]]) -> list[str]:
    """The report's dispersion section ([] when the campaign declares none)."""
    if not c.report.dispersion:
        return []
    ds = dispersions(c, rows)
    by = c.report.dispersion_by
    md = ["## Dispersion", "",
          "Mean and standard deviation (n − 1) over the runs with a value; *σ (MAD)*: 1.4826 × the median "
          "absolute deviation, the spread of the bulk that one outlier does not move; *inside*: runs observed "
          "within the limits; *P(one outside)*, *P(all inside)*: a normal fit with that mean and σ (a run without a "
          "value counts as outside); *σ for ½*: the σ at which all the group's runs would be inside with chance ½ "
          "at the same mean. Heavy tails (a float, a bounce) make the fit optimistic: read it with the extremes.",
          "",
          f"| metric | controller | {by or 'group'} | runs | mean | σ | σ (MAD) | min | max | limits | inside | "
          "P(one outside) | P(all inside) | σ for ½ |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in ds:
        need = "—" if d.sd_needed is None else f"{d.sd_needed:.3g}"
        md.append(f"| {d.metric} | {d.controller} | {d.group} | {d.runs} | {d.mean:.4g} | {d.sd:.3g} | "
                  f"{d.sd_mad:.3g} | "
                  f"{d.min:.4g} | {d.max:.4g} | {_lim(d.lo, d.hi)} | {d.inside} of {d.runs} | {d.p_outside:.3f} | "
                  f"{d.p_all_inside:.3g} | {need} |")
    none = [m for m in c.report.dispersion if m not in {d.metric for d in ds}]
    if none:
        md += ["", "No group has two runs with a value of: " + ", ".join(f"`{m}`" for m in none) + "."]
    return md + [""]
