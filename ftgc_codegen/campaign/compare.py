"""Two results folders of one campaign, run by run: per criterion (the success one and each of [report] criteria)
the runs each meets, the runs that change (won: met only in B; lost: met only in A), and the exact McNemar test on
the changed pairs.

A controller variant is judged on the same seeds as the design it would replace, so the question is not "10 or 12
of 20" but "which runs changed, and could that be chance": with 6 won and 4 lost the two-sided exact McNemar p is
0.75, which is what the turbulent-landing variants keep showing. Runs are paired by controller and swept
parameters, not by key: a key names the code that flew it, and the two folders were flown by different code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from .counts import label, meets
from .groups import by_group
from .spec import Campaign


def mcnemar_exact(won: int, lost: int) -> float:
    """Two-sided exact McNemar p-value: the binomial test of ``won`` against ``won + lost`` changed pairs at 1/2."""
    if won < 0 or lost < 0:
        raise ValueError(f"mcnemar_exact: counts must be >= 0, got won={won}, lost={lost}")
    n = won + lost
    if n == 0:
        return 1.0
    k = min(won, lost)
    tail = math.fsum(math.comb(n, i) for i in range(k + 1)) / 2.0**n
    return min(1.0, 2.0 * tail)


@dataclass
class Comparison:
    criterion: str
    controller: str
    group: str  # the dispersion_by parameter's value, or "all"
    pairs: int  # runs present in both folders
    met_a: int
    met_b: int
    won: list[str] = field(default_factory=list)  # met in B only
    lost: list[str] = field(default_factory=list)  # met in A only

    @property
    def p(self) -> float:
        return mcnemar_exact(len(self.won), len(self.lost))


def _pair_key(c: Campaign, row: dict[str, Any]) -> tuple[Any, ...]:
    return (row.get("controller"),) + tuple(str(row.get(f"p.{p}")) for p in c.swept)


def pair(c: Campaign, rows_a: list[dict[str, Any]], rows_b: list[dict[str, Any]]
         ) -> tuple[list[tuple[dict[str, Any], dict[str, Any]]], int, int]:
    """(pairs in A's order, runs only in A, runs only in B), by controller and swept parameters."""
    b = {_pair_key(c, r): r for r in rows_b}
    pairs = [(r, b[_pair_key(c, r)]) for r in rows_a if _pair_key(c, r) in b]
    keys_a = {_pair_key(c, r) for r in rows_a}
    return pairs, len(keys_a) - len(pairs), sum(1 for k in b if k not in keys_a)


def compare(c: Campaign, rows_a: list[dict[str, Any]], rows_b: list[dict[str, Any]]) -> list[Comparison]:
    """One Comparison per criterion and controller over the paired runs."""
    pairs, _, _ = pair(c, rows_a, rows_b)
    by = c.report.dispersion_by
    crits = {"success": c.success, **c.report.criteria}
    out = []
    for name, crit in crits.items():
        for k in c.controllers:
            sub = [(ra, rb) for ra, rb in pairs if ra.get("controller") == k.label]
            for g, gr in by_group(sub, by, lambda p: p[0]):
                cmp = Comparison(name, k.label, g, 0, 0, 0)
                for ra, rb in gr:
                    cmp.pairs += 1
                    a, b = meets(crit, ra)[0], meets(crit, rb)[0]
                    cmp.met_a += a
                    cmp.met_b += b
                    if b and not a:
                        cmp.won.append(label(c, ra, by))
                    elif a and not b:
                        cmp.lost.append(label(c, ra, by))
                out.append(cmp)
    return out


def markdown(c: Campaign, rows_a: list[dict[str, Any]], rows_b: list[dict[str, Any]], name_a: str = "A",
             name_b: str = "B") -> list[str]:
    """The comparison as a Markdown table (criteria, counts, won/lost runs, exact McNemar p)."""
    pairs, only_a, only_b = pair(c, rows_a, rows_b)
    md = [f"# Campaign {c.name}: {name_a} (A) against {name_b} (B)", "",
          f"{len(pairs)} runs paired by controller and swept parameters; only in A: {only_a}, only in B: {only_b}. "
          "Won: met in B only; lost: met in A only; p: two-sided exact McNemar test on the changed runs.", "",
          f"| criterion | controller | {c.report.dispersion_by or 'group'} | runs | A | B | won | lost | p | "
          "won runs | lost runs |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in compare(c, rows_a, rows_b):
        md.append(f"| {r.criterion} | {r.controller} | {r.group} | {r.pairs} | {r.met_a} | {r.met_b} | {len(r.won)} | "
                  f"{len(r.lost)} | {r.p:.3g} | {'; '.join(r.won) or '–'} | {'; '.join(r.lost) or '–'} |")
    return md + [""]
