"""The figures of issue 16 for `ftgc-gen bench`, each beside its baseline in the same run (machines differ by 3x,
and a shared one from minute to minute, so only ratios within one run say something):

- the b747-approach flight stepped in C against the same flight stepped in Python (closed_loop.fly, bitwise equal);
- `ftgc-gen sim b747-approach` end to end (six plots, CSV; and with --no-plots) against the flight alone
  (the scenario's run in this process: flight and metrics);
- `ftgc-gen --help` and `ftgc-gen list` against `python -c "import numpy"`;
- a campaign (b747_approach_grid, the first runs) against its ideal, workers x 60 / one run's wall (the median of
  every tenth of those runs, flown alone in this process); and the CPU time of a run inside a worker against the
  same runs alone;
- `ftgc-gen check MODEL` wall per model.

Rows are (build, n, m, what, median, min, max, note) as in ftgc_codegen.bench.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import paths


def _stats(x: list[float]) -> tuple[float, float, float]:
    a = np.asarray(x, dtype=float)
    return float(np.median(a)), float(a.min()), float(a.max())


def _wall(argv: list[str], **kw) -> float:
    t0 = time.perf_counter()
    p = subprocess.run(argv, cwd=paths.ROOT, capture_output=True, text=True, **kw)
    dt = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(argv[:4])} failed: {p.stderr.strip().splitlines()[-1:]}")
    return dt


CLI = [sys.executable, "-m", "ftgc_codegen.cli"]


def flight_rows(repeat: int, duration_s: float | None = None) -> tuple[list[tuple], float]:
    """The approach flight in C and in Python, interleaved; returns the rows and the scenario-run wall (C)."""
    from . import closed_loop
    from .scenarios import get_scenario

    s = get_scenario("b747-approach")
    real = closed_loop.fly
    walls: dict[str, list[float]] = {"python": [], "c": []}
    runs: list[float] = []
    flights: dict[str, object] = {}

    def timed(mode: str):
        def fly(*a, **kw):
            t0 = time.perf_counter()
            f = real(*a, **{**kw, "stepping": mode})
            walls[mode].append(time.perf_counter() - t0)
            flights[mode] = f
            return f
        return fly

    kw = {} if duration_s is None else {"duration_s": duration_s}
    s.run(**kw)  # imports, trim, libraries
    try:
        for _ in range(max(2, repeat // 2)):
            for mode in ("python", "c"):
                closed_loop.fly = timed(mode)
                t0 = time.perf_counter()
                res = s.run(**kw)
                if mode == "c":
                    runs.append(time.perf_counter() - t0)
    finally:
        closed_loop.fly = real
    a, b = flights["python"], flights["c"]
    same = all(np.array_equal(np.ascontiguousarray(getattr(a, f)).view(np.uint8),
                              np.ascontiguousarray(getattr(b, f)).view(np.uint8))
               for f in ("t", "x", "u_cmd", "u", "out", "tel", "status"))
    sim_t = float(res.series["t_s"][-1])
    py, c = _stats(walls["python"]), _stats(walls["c"])
    rows = [("loop", 0, 0, "approach flight, Python-stepped [s]", *py, f"{sim_t:.0f} s simulated"),
            ("loop", 0, 0, "approach flight, C-stepped [s]", *c, f"bitwise equal to the Python-stepped: {same}"),
            ("ratio", 0, 0, "approach flight Python / C", py[0] / c[0], np.nan, np.nan, "same run, interleaved"),
            ("loop", 0, 0, "b747-approach scenario run [s]", *_stats(runs), "flight (C) + metrics, in process")]
    return rows, float(np.median(runs))


def sim_rows(repeat: int, flight_s: float) -> list[tuple]:
    tmp = Path(tempfile.mkdtemp(prefix="ftgc-bench-sim-"))
    try:
        full = [_wall(CLI + ["sim", "b747-approach", "--out", str(tmp / "a")], timeout=900)
                for _ in range(max(2, repeat // 2))]
        bare = [_wall(CLI + ["sim", "b747-approach", "--no-plots", "--out", str(tmp / "b")], timeout=900)
                for _ in range(max(2, repeat // 2))]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    f, b = _stats(full), _stats(bare)
    return [("cli", 0, 0, "sim b747-approach end to end [s]", *f, "process: imports, flight, metrics, CSV, 7 PNGs"),
            ("cli", 0, 0, "sim b747-approach --no-plots [s]", *b, "process: imports, flight, metrics, CSV"),
            ("ratio", 0, 0, "sim end to end / flight", f[0] / flight_s, np.nan, np.nan, "flight: scenario run"),
            ("ratio", 0, 0, "sim --no-plots / flight", b[0] / flight_s, np.nan, np.nan, "")]


def cli_rows(repeat: int) -> list[tuple]:
    from .build import build
    from .registry import model_names

    for m in model_names():  # list reads up-to-date manifests
        build(m)
    t: dict[str, list[float]] = {"numpy": [], "help": [], "list": []}
    for _ in range(max(5, repeat)):
        t["numpy"].append(_wall([sys.executable, "-c", "import numpy"]))
        t["help"].append(_wall(CLI + ["--help"]))
        t["list"].append(_wall(CLI + ["list"]))
    n, h, li = _stats(t["numpy"]), _stats(t["help"]), _stats(t["list"])
    return [("cli", 0, 0, "python -c 'import numpy' [s]", *n, "the baseline"),
            ("cli", 0, 0, "ftgc-gen --help [s]", *h, ""),
            ("cli", 0, 0, "ftgc-gen list [s]", *li, "from the manifests"),
            ("ratio", 0, 0, "--help / import numpy", h[0] / n[0], np.nan, np.nan, ""),
            ("ratio", 0, 0, "list / import numpy", li[0] / n[0], np.nan, np.nan, "")]


def campaign_rows(file: str = "b747_approach_grid.toml", runs: int = 60, workers: int = 2, every: int = 10,
                  label: str = "") -> list[tuple]:
    """A campaign's first ``runs`` on a LocalCluster against its ideal; ``label`` names the figures of a second
    campaign (its own run length: short C-stepped approaches and long Python-stepped turbulent landings)."""
    import os

    from .campaign import load_campaign, run_campaign
    from .campaign.store import ResultStore
    from .campaign.worker import execute

    c = load_campaign(paths.ROOT / "campaigns" / file)
    execute(c.runs[0].to_dict())
    # one run's wall, flown alone here: every ``every``-th of the runs the campaign flies (their parameters differ)
    alone = [execute(c.runs[k].to_dict()) for k in range(0, runs, every)]
    one = float(np.median([r["wall_s"] for r in alone]))
    one_cpu = float(np.median([r["cpu_s"] for r in alone]))
    tmp = Path(tempfile.mkdtemp(prefix="ftgc-bench-campaign-"))
    try:
        s = run_campaign(c, tmp, workers=workers, limit=runs, progress=False, report=False)
        rows = [r for r in ResultStore(tmp).read()]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    ideal = s.workers * 60.0 / one
    cpu = [r["cpu_s"] for r in rows if r.get("cpu_s")]
    wall = [r["wall_s"] for r in rows]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lb = f" ({label})" if label else ""
    return [("campaign", 0, 0, f"one run alone{lb} [s]", one, one, one, f"{c.name}; cpu {one_cpu:.2f} s"),
            ("campaign", 0, 0, f"runs per minute{lb} [/min]", s.runs_per_minute, np.nan, np.nan,
             f"{s.executed} runs on {s.workers} workers in {s.wall_s:.1f} s, cluster start included"),
            ("campaign", 0, 0, f"runs per minute, workers up{lb} [/min]", s.flying_runs_per_minute, np.nan, np.nan,
             f"the same {s.executed} runs: first task submitted to last row ({s.flying_s:.1f} s)"),
            ("campaign", 0, 0, f"run wall inside a worker{lb} [s]", *_stats(wall), "includes waiting for a core"),
            ("campaign", 0, 0, f"run cpu inside a worker{lb} [s]", *_stats(cpu), "first run per worker: imports"),
            ("ratio", 0, 0, f"campaign runs/min / ideal{lb}", s.runs_per_minute / ideal, np.nan, np.nan,
             f"ideal {ideal:.0f}/min = workers x 60 / one run alone; load {load:.1f}"),
            ("ratio", 0, 0, f"campaign runs/min, workers up / ideal{lb}", s.flying_runs_per_minute / ideal, np.nan,
             np.nan, "the batching and the workers' kept libraries, without the cluster's start"),
            ("ratio", 0, 0, f"campaign run cpu alone / in worker{lb}", one_cpu / float(np.median(cpu)), np.nan,
             np.nan, "1 = no overhead inside the worker")]


def check_rows() -> list[tuple]:
    from .registry import model_names

    tmp = Path(tempfile.mkdtemp(prefix="ftgc-bench-check-"))
    rows = []
    try:
        for m in model_names():
            try:
                w = _wall(CLI + ["check", m, "--out", str(tmp)], timeout=1800)
            except RuntimeError as exc:
                rows.append(("check", 0, 0, f"check {m} [s]", np.nan, np.nan, np.nan, str(exc)[:60]))
                continue
            rows.append(("check", 0, 0, f"check {m} [s]", w, w, w, "process, SymPy included"))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return rows


def perf_rows(repeat: int) -> list[tuple]:
    rows, flight_s = flight_rows(repeat)
    rows += sim_rows(repeat, flight_s)
    rows += cli_rows(repeat)
    rows += campaign_rows()
    rows += campaign_rows("b747_landing_turbulence.toml", runs=8, every=4, label="turbulent landings")
    rows += check_rows()
    return rows


TARGETS = {("ratio", "approach flight Python / C", 0): ">= 3x", ("ratio", "sim end to end / flight", 0): "<= 1.5x",
           ("ratio", "--help / import numpy", 0): "<= 1.5x", ("ratio", "list / import numpy", 0): "<= 1.5x",
           ("ratio", "campaign runs/min / ideal", 0): ">= 0.9x",
           ("ratio", "campaign runs/min, workers up / ideal", 0): ">= 0.9x",
           ("ratio", "campaign runs/min / ideal (turbulent landings)", 0): ">= 0.9x"}
