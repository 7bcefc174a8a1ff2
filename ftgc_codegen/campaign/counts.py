"""Counts of more criteria than the success one: per named criterion ([report] criteria), controller and group, the
runs that meet it and the ones that do not.

A campaign's success criterion is one line, often stricter than the question asked of it (issue "Airworthy flight"
item 5 asks zone, sink, lateral and no sustained oscillation; the landing campaign's success adds the actuators'
saturation limits). The report counts each declared criterion from the same rows, so the figure a note quotes comes
out of the report, not out of a script beside it. A run whose criterion cannot be evaluated (an error row, a metric
it lacks) does not meet it and is named as such.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ..errors import FtgcError
from .criteria import Criteria
from .groups import by_group
from .spec import Campaign


@dataclass
class Count:
    criterion: str
    controller: str
    group: str  # the dispersion_by parameter's value, or "all"
    runs: int
    met: int
    missed: list[str] = field(default_factory=list)  # the runs that do not meet it, by their other parameters
    unevaluated: int = 0  # of those, runs the criterion could not be evaluated on (errors, missing metrics)


def _metrics(row: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in row.items():
        if k.startswith("m.") and v is not None and not (isinstance(v, float) and math.isnan(v)):
            out[k[2:]] = v
    return out


def meets(crit: Criteria, row: dict[str, Any]) -> tuple[bool, bool]:
    """(met, evaluated) of one stored row: an error row, or one lacking a metric the criterion names, is not
    evaluated and does not meet it."""
    if row.get("outcome") == "error":
        return False, False
    try:
        return bool(crit.evaluate(_metrics(row))), True
    except FtgcError:
        return False, False


def label(c: Campaign, row: dict[str, Any], skip: str | None = None) -> str:
    """A run named by its swept parameters (``skip``: one to leave out, e.g. the group's)."""
    return ", ".join(f"{p}={_fmt(row.get(f'p.{p}'))}" for p in c.swept if p != skip) or str(row.get("key", "?"))


def _fmt(v: Any) -> str:
    if isinstance(v, float) and v.is_integer():
        return str(int(v))
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def counts(c: Campaign, rows: list[dict[str, Any]]) -> list[Count]:
    """One Count per declared criterion, controller and group (rows as the store returns them)."""
    by = c.report.dispersion_by
    out = []
    for name, crit in c.report.criteria.items():
        for k in c.controllers:
            sub = [r for r in rows if r["controller"] == k.label]
            for g, gr in by_group(sub, by):
                cnt = Count(name, k.label, g, len(gr), 0)
                for r in gr:
                    ok, evaluated = meets(crit, r)
                    if ok:
                        cnt.met += 1
                        continue
                    cnt.unevaluated += not evaluated
                    cnt.missed.append(label(c, r, by) + ("" if evaluated else " (not evaluated)"))
                out.append(cnt)
    return out


def markdown(c: Campaign, rows: list[dict[str, Any]]) -> list[str]:
    """The report's criteria section ([] when the campaign declares none)."""
    if not c.report.criteria:
        return []
    by = c.report.dispersion_by
    md = ["## Criteria", "",
          "Runs meeting each criterion of `[report] criteria` (the success grammar, over the same rows); a run it "
          "cannot be evaluated on (an error, a missing metric) does not meet it.", ""]
    md += [f"- `{n}`: `{cr.text}`" for n, cr in c.report.criteria.items()] + [""]
    md += [f"| criterion | controller | {by or 'group'} | met | runs not meeting it |", "|---|---|---|---|---|"]
    for n in counts(c, rows):
        miss = "; ".join(n.missed) if n.missed else "–"
        md.append(f"| {n.criterion} | {n.controller} | {n.group} | {n.met} of {n.runs} | {miss} |")
    return md + [""]
