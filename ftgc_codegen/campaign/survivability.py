"""What a person reads after a campaign: report.md with survivability maps, metric histograms, the dispersion of
declared metrics and the worst cases (each with the command that reruns it alone), PNGs beside it."""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from .counts import markdown as counts_markdown
from .dispersion import markdown as dispersion_markdown
from .spec import Campaign, Parameter
from .summary import Summary


def _num(v: Any) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return math.nan
    return f


def _fmt(v: Any) -> str:
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return str(v)


class _Axis:
    """Cells of one map axis: the parameter's listed values, or equal bins of a sampled range."""

    def __init__(self, p: Parameter, values: list[Any], bins: int) -> None:
        self.name = p.name
        self.binned = p.form in ("uniform", "normal")
        if self.binned:
            finite = [v for v in map(_num, values) if math.isfinite(v)]
            lo, hi = (min(finite), max(finite)) if finite else (0.0, 1.0)
            # the declared range, where there is one: maps of two campaigns (or of a partial run) line up
            if p.form == "uniform":
                lo, hi = p.lo, p.hi
            else:
                lo, hi = (p.clip[0] if p.clip[0] is not None else lo), (p.clip[1] if p.clip[1] is not None else hi)
            hi = hi if hi > lo else lo + 1.0
            self.edges = np.linspace(lo, hi, bins + 1)
            self.labels = [f"{a:.3g}–{b:.3g}" for a, b in zip(self.edges[:-1], self.edges[1:])]
        else:
            self.cats = [v if isinstance(v, str) else float(v) for v in p.values]
            self.labels = [_fmt(v) for v in self.cats]

    def index(self, v: Any) -> int | None:
        if self.binned:
            f = _num(v)
            if not math.isfinite(f):
                return None
            return int(min(max(np.searchsorted(self.edges, f, side="right") - 1, 0), len(self.labels) - 1))
        try:
            return self.cats.index(v if isinstance(v, str) else float(v))
        except (ValueError, TypeError):
            return None


def _grid(rows: list[dict[str, Any]], ax: list[_Axis]) -> tuple[np.ndarray, np.ndarray]:
    shape = tuple(len(a.labels) for a in ax)
    n, ok = np.zeros(shape), np.zeros(shape)
    for r in rows:
        idx = tuple(a.index(r.get(f"p.{a.name}")) for a in ax)
        if any(i is None for i in idx):
            continue
        n[idx] += 1
        ok[idx] += bool(r["success"])
    return n, ok


def _survivability(c: Campaign, rows: list[dict[str, Any]], out: Path, plt: Any) -> tuple[str | None, list[str]]:
    if not c.report.map:
        return None, []
    params = {p.name: p for p in c.parameters}
    ax = [_Axis(params[m], [r.get(f"p.{m}") for r in rows], c.report.bins) for m in c.report.map]
    labels = [k.label for k in c.controllers]
    fig, axes = plt.subplots(1, len(labels), figsize=(5.4 * len(labels) + 1.0, 4.4), squeeze=False)
    fig.subplots_adjust(wspace=0.45)
    md: list[str] = []
    im = None
    for j, lab in enumerate(labels):
        sub = [r for r in rows if r["controller"] == lab]
        n, ok = _grid(sub, ax)
        frac = np.where(n > 0, ok / np.maximum(n, 1), np.nan)
        a = axes[0][j]
        if len(ax) == 2:
            im = a.imshow(frac.T, origin="lower", cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
            for (ix, iy), v in np.ndenumerate(frac):
                if n[ix, iy]:
                    a.text(ix, iy, f"{100 * v:.0f}%\n({int(n[ix, iy])})", ha="center", va="center", fontsize=8)
            a.set_xticks(range(len(ax[0].labels)), ax[0].labels, rotation=30 if ax[0].binned else 0)
            a.set_yticks(range(len(ax[1].labels)), ax[1].labels)
            a.set_xlabel(ax[0].name)
            a.set_ylabel(ax[1].name)
            md.append(f"**{lab}** — success rate (runs) by {ax[0].name} (columns) × {ax[1].name} (rows), "
                      "over all other parameters:\n")
            md.append("| " + f"{ax[1].name} \\ {ax[0].name} | " + " | ".join(ax[0].labels) + " |")
            md.append("|---" * (len(ax[0].labels) + 1) + "|")
            for iy in reversed(range(len(ax[1].labels))):
                cells = [f"{100 * frac[ix, iy]:.0f}% ({int(n[ix, iy])})" if n[ix, iy] else "–"
                         for ix in range(len(ax[0].labels))]
                md.append(f"| {ax[1].labels[iy]} | " + " | ".join(cells) + " |")
            md.append("")
        else:
            x = np.arange(len(ax[0].labels))
            a.bar(x, np.nan_to_num(frac), color="tab:green")
            a.set_xticks(x, ax[0].labels)
            a.set_ylim(0, 1)
            a.set_xlabel(ax[0].name)
            a.set_ylabel("success rate")
            md.append(f"**{lab}** — success rate by {ax[0].name}: " + ", ".join(
                f"{lb}: {100 * f:.0f}% ({int(k)})" for lb, f, k in zip(ax[0].labels, frac, n) if k) + "\n")
        a.set_title(f"{lab}: {int(ok.sum())}/{int(n.sum())} succeed")
    if im is not None:
        fig.colorbar(im, ax=axes[0].tolist(), label="success rate", shrink=0.9)
    fig.suptitle(f"{c.name}: survivability", fontsize=11)
    name = "survivability_" + "_x_".join(c.report.map) + ".png"
    fig.savefig(out / name, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return name, md


def _histograms(c: Campaign, rows: list[dict[str, Any]], out: Path, plt: Any) -> list[str]:
    files = []
    th = c.success.thresholds()
    for m in c.report.histograms:
        col = f"m.{m}"
        per = {k.label: [r[col] for r in rows if r["controller"] == k.label and r.get(col) is not None]
               for k in c.controllers}
        vals = [v for vs in per.values() for v in vs]
        if not vals:
            continue
        fig, a = plt.subplots(figsize=(6.4, 3.6))
        if all(isinstance(v, bool) for v in vals):
            labels = list(per)
            w = 0.8 / max(len(labels), 1)
            for i, lab in enumerate(labels):
                t = sum(per[lab])
                a.bar(np.array([0, 1]) + i * w, [len(per[lab]) - t, t], width=w, label=lab)
            a.set_xticks([w * (len(labels) - 1) / 2, 1 + w * (len(labels) - 1) / 2], ["false", "true"])
        else:
            finite = [float(v) for v in vals if math.isfinite(float(v))]
            if not finite:
                plt.close(fig)
                continue
            edges = np.histogram_bin_edges(finite, bins=min(30, max(5, int(math.sqrt(len(finite))) + 1)))
            for lab, vs in per.items():
                f = [float(v) for v in vs if math.isfinite(float(v))]
                if f:
                    a.hist(f, bins=edges, alpha=0.55, label=f"{lab} ({len(f)})")
            for t in th.get(m, []):
                if edges[0] - (edges[-1] - edges[0]) <= t <= edges[-1] + (edges[-1] - edges[0]):
                    a.axvline(t, color="k", linestyle="--", linewidth=1)
        a.set_xlabel(m)
        a.set_ylabel("runs")
        a.set_title(f"{c.name}: {m}")
        a.grid(True, alpha=0.3)
        a.legend(fontsize=8)
        fig.tight_layout()
        name = f"hist_{re.sub(r'[^A-Za-z0-9_.-]', '_', m)}.png"
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        files.append(name)
    return files


def worst_cases(c: Campaign, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Errors first, then failures, then the rest; within each, by the worst_by metric (worst first)."""
    rank = {"error": 0, "failure": 1, "success": 2}
    col = f"m.{c.report.worst_by}" if c.report.worst_by else None
    sign = -1.0 if c.report.worst_order == "max" else 1.0

    def key(r: dict[str, Any]) -> tuple[int, float, int]:
        v = _num(r.get(col)) if col else math.nan
        return rank[r["outcome"]], (sign * v if math.isfinite(v) else math.inf), r["index"]

    return sorted(rows, key=key)[: c.report.worst]


def write_report(c: Campaign, rows: list[dict[str, Any]], out: Path, summary: Summary | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    by_key = {r.key: r for r in c.runs}
    md = [f"# Campaign {c.name}", ""]
    if c.description:
        md += [c.description, ""]
    ctrls = ", ".join(f"{k.label} → `{k.scenario}`" for k in c.controllers)
    md += [f"- scenario: `{c.scenario}`" + (f" (controllers: {ctrls})" if len(c.controllers) > 1 else ""),
           f"- sampling: {c.sampling}" + (f", {c.samples} samples, seed {c.seed}" if c.sampling == "monte-carlo"
                                          else ""),
           f"- duration: {c.duration_s:g} s per run" + (f"; base damage `{c.damage}`" if c.damage else ""),
           f"- success: `{c.success.text}`",
           f"- swept: {', '.join(c.swept) or 'nothing'}; runs in the campaign: {len(c.runs)}, "
           f"in the results: {len(rows)}",
           ""]
    if summary is not None and summary.executed:
        md += [f"This invocation ran {summary.executed} runs in {summary.wall_s:.1f} s on {summary.workers} "
               f"workers: **{summary.runs_per_minute:.1f} runs/min** ({summary.skipped} were already done"
               + (f", {summary.remaining} left for later" if summary.remaining else "") + ").", ""]
    md += ["| controller | runs | success | failure | error | success rate | median wall per run (s) |",
           "|---|---|---|---|---|---|---|"]
    for k in c.controllers:
        sub = [r for r in rows if r["controller"] == k.label]
        cnt = {o: sum(r["outcome"] == o for r in sub) for o in ("success", "failure", "error")}
        rate = f"{100 * cnt['success'] / len(sub):.1f} %" if sub else "–"
        wall = f"{np.median([r['wall_s'] for r in sub]):.2f}" if sub else "–"
        md.append(f"| {k.label} | {len(sub)} | {cnt['success']} | {cnt['failure']} | {cnt['error']} | {rate} "
                  f"| {wall} |")
    md.append("")
    png, map_md = _survivability(c, rows, out, plt)
    if png:
        md += ["## Survivability", "", f"![survivability]({png})", ""] + map_md
    hists = _histograms(c, rows, out, plt)
    if hists:
        md += ["## Metric distributions", "", "Dashed lines: thresholds in the success criteria.", ""]
        md += [f"![{h}]({h})" for h in hists] + [""]
    md += counts_markdown(c, rows)
    md += dispersion_markdown(c, rows)
    worst = worst_cases(c, rows)
    if worst:
        wb = c.report.worst_by
        md += ["## Worst cases", "", f"Errors first, then failures, then by `{wb}` ({c.report.worst_order} first)."
               if wb else "Errors first, then failures.", "",
               "| # | outcome | controller | parameters | " + (f"{wb} | " if wb else "") + "note | rerun alone |",
               "|---|---|---|---|" + ("---|" if wb else "") + "---|---|"]
        for i, r in enumerate(worst, 1):
            run = by_key[r["key"]]
            ps = ", ".join(f"{p}={_fmt(run.params[p])}" for p in c.swept) or run.damage or "–"
            note = (r["error"] or "").replace("|", "/")[:120]
            cells = [str(i), r["outcome"], r["controller"], ps] + ([_fmt(r.get(f"m.{wb}"))] if wb else [])
            md.append("| " + " | ".join(cells + [note, f"`{c.rerun_command(run)}`"]) + " |")
        md.append("")
    errs: dict[str, int] = {}
    for r in rows:
        if r["outcome"] == "error":
            errs[r["error"][:200]] = errs.get(r["error"][:200], 0) + 1
    if errs:
        md += ["## Errors", "", "| runs | message |", "|---|---|"]
        md += [f"| {n} | {m.replace('|', '/')} |" for m, n in sorted(errs.items(), key=lambda kv: -kv[1])] + [""]
    md += ["Results: `results.parquet` (one row per run: `p.*` parameters, `m.*` metrics, outcome, error, wall_s).",
           ""]
    made = set(hists) | ({png} if png else set())
    for old in [*out.glob("hist_*.png"), *out.glob("survivability_*.png")]:
        if old.name not in made:  # an earlier report's picture of a metric or map no longer asked for
            old.unlink(missing_ok=True)
    path = out / "report.md"
    path.write_text("\n".join(md))
    return path
