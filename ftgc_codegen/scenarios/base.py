"""Scenario registry and the outputs every run writes: timeseries.csv, metrics.json, run.json, plots (PNG)."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FtgcError


@dataclass
class SimResult:
    """Time series (name -> array, units in the names), metrics and figure specs of one run."""

    series: dict[str, np.ndarray]
    metrics: dict
    figures: list[dict] = field(default_factory=list)  # {"file", "title", "y": [names], "ylabel"}
    trajectory: tuple[str, str, str] | None = None  # series names (x, y, h) for a 3-D trajectory plot


@dataclass
class Scenario:
    name: str
    description: str
    run: Callable[..., SimResult]
    duration_s: float
    seed_figures: str = ""
    # the run's keyword parameters beyond duration_s, declared (the CLI and campaigns check them against this)
    accepts: tuple[str, ...] = ()


SCENARIOS: dict[str, Scenario] = {}


def register(s: Scenario) -> Scenario:
    SCENARIOS[s.name] = s
    return s


def scenario_names() -> list[str]:
    return sorted(SCENARIOS)


def get_scenario(name: str) -> Scenario:
    if name not in SCENARIOS:
        raise FtgcError(f"unknown scenario '{name}'; scenarios: {', '.join(scenario_names())}")
    return SCENARIOS[name]


def json_safe(v):
    """Metrics as strict JSON: non-finite floats become null (a short run may have no 'after 30 s' window)."""
    if isinstance(v, dict):
        return {k: json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_safe(x) for x in v]
    if isinstance(v, (float, np.floating)):
        return float(v) if np.isfinite(v) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def write_csv(path: Path, series: dict[str, np.ndarray]) -> None:
    """All series as columns, one call: each value as '%.10g' (csv module dialect: comma, CRLF line ends)."""
    names = list(series)
    cols = np.column_stack([np.asarray(series[c]) for c in names]) if names else np.zeros((0, 0))
    with open(path, "w", newline="") as fh:
        fh.write(",".join(names) + "\r\n")
        np.savetxt(fh, cols, fmt="%.10g", delimiter=",", newline="\r\n")


def write_outputs(s: Scenario, res: SimResult, out: Path, params: dict, plots: Any = True) -> list[Path]:
    """timeseries.csv, metrics.json, run.json and the plots (plots: True draws them here, False skips them, a
    running ftgc_codegen.plots.PlotProcess draws them there while this writes the rest). The files of an earlier
    run in ``out`` (its run.json lists them) that this run does not write are removed: a folder never mixes runs."""
    from ..argcheck import previous_outputs
    from ..plots import plot_job, render

    out.mkdir(parents=True, exist_ok=True)
    earlier = previous_outputs(out)
    job = plot_job(s.name, res, out)
    if plots is not True and plots is not False:
        plots.submit(job)
    write_csv(out / "timeseries.csv", res.series)
    (out / "metrics.json").write_text(json.dumps(json_safe(res.metrics), indent=2, sort_keys=True, allow_nan=False)
                                      + "\n")
    written = [out / "timeseries.csv", out / "metrics.json", out / "run.json"]
    if plots is True:
        written += render(job)
    elif plots is not False:
        written += plots.wait()
    names_written = [p.name for p in written]
    (out / "run.json").write_text(json.dumps({"scenario": s.name, "params": params, "files": names_written},
                                             indent=2) + "\n")
    for name in sorted(earlier - set(names_written)):
        (out / name).unlink(missing_ok=True)
    return written
