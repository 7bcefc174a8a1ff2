"""The report's groups: a campaign's rows split by the value of its ``[report] dispersion_by`` parameter (the
dispersion table, the criteria counts and the comparison all group this way)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


def value_order(v: str) -> tuple[int, float, str]:
    """Numbers first, in numeric order, then text: "0.5" < "1.0" < "light"."""
    try:
        return 0, float(v), v
    except ValueError:
        return 1, 0.0, v


def by_group(items: list[T], by: str | None, row: Callable[[T], dict[str, Any]] = lambda r: r
             ) -> list[tuple[str, list[T]]]:
    """(group value, items) in value order; one group "all" when ``by`` is None. ``row`` gives an item's row."""
    if not by:
        return [("all", list(items))]
    vals = sorted({str(row(x).get(f"p.{by}")) for x in items}, key=value_order)
    return [(g, [x for x in items if str(row(x).get(f"p.{by}")) == g]) for g in vals]
