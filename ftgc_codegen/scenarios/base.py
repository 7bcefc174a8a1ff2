"""Scenario registry and the outputs every run writes: timeseries.csv, metrics.json, run.json, plots (PNG).

Scenarios live beside their models (<models>/<name>/scenarios.py) and register themselves here when that module is
imported; the registry imports those modules on first use (registry.scenario_modules), so the toolchain names no
model. A scenario declares what it takes (``accepts``) and which models it flies (``models``; by default the model
whose folder registers it): the CLI and campaigns read both from the declaration."""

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
    # the run's keyword parameters beyond duration_s, declared (the CLI and campaigns check them against this):
    # "damage" (a damage string), "disturbances", "plant", "gtm_data" (the path of NASA's GTM tables), or any other
    # keyword argument of run (a number or string a campaign may sweep)
    accepts: tuple[str, ...] = ()
    # the models it flies, the aircraft first (its damage keywords apply); () = the model whose folder registers it
    models: tuple[str, ...] = ()
    # the default of each accepted number or text argument: its type is what a campaign's values are checked
    # against at load (a test keeps these equal to the run function's own defaults)
    defaults: dict[str, Any] = field(default_factory=dict)


SCENARIOS: dict[str, Scenario] = {}
_loaded: set[str] = set()  # scenarios modules imported so far


def _model_of(module: str) -> str | None:
    """The model folder a module belongs to: ftgc_codegen.models.<name>.* or the user package's <name>.*."""
    from ..registry import SHIPPED, USER_PACKAGE

    for pkg in (SHIPPED.package, USER_PACKAGE):
        if module.startswith(pkg + "."):
            return module[len(pkg) + 1:].split(".")[0]
    return None


def register(s: Scenario) -> Scenario:
    if not s.models:  # registered from a model's folder: that model (elsewhere: none unless declared)
        m = _model_of(getattr(s.run, "__module__", "") or "")
        s.models = (m,) if m is not None else ()
    SCENARIOS[s.name] = s
    return s


def load_all() -> dict[str, Scenario]:
    """Import the scenarios module of every known model folder (once each): they register their scenarios."""
    import importlib

    from ..registry import scenario_modules

    for _model, module in scenario_modules():
        if module not in _loaded:
            importlib.import_module(module)
            _loaded.add(module)
    return SCENARIOS


def scenario_names() -> list[str]:
    return sorted(load_all())


def get_scenario(name: str) -> Scenario:
    if name not in load_all():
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
