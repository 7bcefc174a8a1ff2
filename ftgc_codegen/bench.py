"""Benchmarks of SPEC "Performance" (ftgc-gen bench, make bench).

For n = 4 and n = 7 (m = 3) a drifting sequence A_k (about 1e-3 relative
change per step) is solved
  * inside C (a timing loop compiled only for this benchmark, clock_gettime
    around every call): warm steps (chord/Newton from the previous solution)
    and cold steps (workspace re-initialised before every call), with the
    shipped flags and with -O2 beside them,
  * per call from Python through ctypes (warm), the harness's way and the
    runtime's way (preallocated buffers, one foreign call),
  * with scipy.linalg.solve_continuous_are and slycot.sb02md on the same
    sequence; the C residuals are recomputed in numpy.
Then (unless --riccati-only) every model's build from clean and a no-op
rebuild, the B747 controller step per call from Python in closed loop, and
the b747-approach wall time.  Medians with min/max; machine and load printed.

    ftgc-gen bench [--steps 400] [--native] [--out DIR] [--readme README.md]
"""

from __future__ import annotations

import ctypes
import json
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sl

from .riccati_standalone import CFLAGS, build, care_residual, prefix_for

BENCH_C = """
#define _POSIX_C_SOURCE 199309L
#include <string.h>
#include <time.h>
#include "{p}_riccati.h"

static double {p}_now(void)
{{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}}

/* Solve the sequence As[k] (k < nsteps, each N*N column-major).  mode 0: warm
 * (one workspace through the sequence, first call cold); mode 1: cold
 * (workspace re-initialised before every call, init not timed).  Per-call
 * times in ns into times[], total loop time returned (ns). */
double {p}_bench(const double *As, int nsteps, const double *B, const double *Q, const double *R,
                 {p}_care_ws *ws, int mode, double *times, int *status, int *iters)
{{
    int k;
    double t0, t1, total = 0.0;
    {p}_care_init(ws);
    for (k = 0; k < nsteps; k++) {{
        if (mode == 1)
            {p}_care_init(ws);
        t0 = {p}_now();
        status[k] = {p}_care_step(As + (long)k * {P}_N * {P}_N, B, Q, R, ws);
        t1 = {p}_now();
        times[k] = t1 - t0;
        iters[k] = ws->iterations;
        total += t1 - t0;
    }}
    return total;
}}

/* Warm steps only, one clock_gettime pair around the whole loop: mean ns per call. */
double {p}_bench_loop(const double *As, int nsteps, const double *B, const double *Q, const double *R,
                      {p}_care_ws *ws)
{{
    int k;
    double t0;
    {p}_care_init(ws);
    (void){p}_care_step(As, B, Q, R, ws);
    t0 = {p}_now();
    for (k = 1; k < nsteps; k++)
        (void){p}_care_step(As + (long)k * {P}_N * {P}_N, B, Q, R, ws);
    return ({p}_now() - t0) / (double)(nsteps - 1);
}}
"""


PRIMARY_OPT = next(f for f in CFLAGS if f.startswith("-O"))  # the generated Makefiles' optimisation level


def drifting_sequence(n: int, m: int, steps: int, seed: int, rel: float = 1e-3) -> tuple:
    rng = np.random.default_rng(seed)
    A0 = rng.standard_normal((n, n))
    B = rng.standard_normal((n, m))
    Q = np.eye(n)
    R = np.eye(m)
    As = [A0]
    for _ in range(steps - 1):
        E = rng.standard_normal((n, n))
        As.append(As[-1] + rel * np.linalg.norm(As[-1]) * E / np.linalg.norm(E))
    return As, B, Q, R


def stats(x) -> tuple[float, float, float]:
    x = np.asarray(x, dtype=float)
    return np.median(x), x.min(), x.max()


def run(steps: int = 400, repeat: int = 5, native: bool = False, out: Path | None = None, as_json: bool = False,
        riccati_only: bool = False, readme: Path | None = None) -> dict:
    """Measure every figure (the options of ftgc-gen bench, ftgc_codegen/commands/bench.py); the bench.json doc."""
    try:
        import slycot
    except ImportError:  # pragma: no cover
        slycot = None

    dims = [(4, 3), (7, 3)]
    # the shipped flags first (every figure); -O2 and, on request, -march=native for the C rows only
    primary = PRIMARY_OPT
    builds = [(primary, CFLAGS)]
    if primary != "-O2":
        builds.append(("-O2", [f if f != primary else "-O2" for f in CFLAGS]))
    if native:
        builds.append((f"{primary} -march=native", CFLAGS + ["-march=native"]))
    rows = []
    for label, flags in builds:
        extra = {f"bench_{prefix_for(n, m)}.c": BENCH_C.format(p=prefix_for(n, m), P=prefix_for(n, m).upper())
                 for n, m in dims}
        lib = build(dims, extra_sources=extra, cflags=flags)
        for n, m in dims:
            p = prefix_for(n, m)
            s = lib.solver(n, m)
            As, B, Q, R = drifting_sequence(n, m, steps, seed=n)
            Aall = np.concatenate([np.asfortranarray(A).ravel(order="F") for A in As])
            Bf, Qf, Rf = (np.asfortranarray(x) for x in (B, Q, R))
            dp = ctypes.POINTER(ctypes.c_double)
            fn = getattr(s.lib, f"{p}_bench")
            fn.argtypes = [dp, ctypes.c_int, dp, dp, dp, ctypes.c_void_p, ctypes.c_int, dp,
                           ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int)]
            fn.restype = ctypes.c_double
            fl = getattr(s.lib, f"{p}_bench_loop")
            fl.argtypes = [dp, ctypes.c_int, dp, dp, dp, ctypes.c_void_p]
            fl.restype = ctypes.c_double
            ws = s.new_ws()
            c = lambda a, dp=dp: a.ctypes.data_as(dp)  # noqa: E731
            res = {}
            for mode, name in ((0, "warm"), (1, "cold")):
                best = None
                for _ in range(repeat):
                    t = np.zeros(steps)
                    st = np.zeros(steps, dtype=np.intc)
                    it = np.zeros(steps, dtype=np.intc)
                    fn(c(Aall), steps, c(Bf), c(Qf), c(Rf), ws.ptr, mode, c(t),
                       st.ctypes.data_as(ctypes.POINTER(ctypes.c_int)),
                       it.ctypes.data_as(ctypes.POINTER(ctypes.c_int)))
                    tt = t[1:] if mode == 0 else t  # first warm-mode call is a cold start
                    ss = st[1:] if mode == 0 else st
                    ii = it[1:] if mode == 0 else it
                    if best is None or np.median(tt) < np.median(best[0]):
                        best = (tt / 1e3, ss, ii)
                res[name] = best
                bad = int(np.sum(best[1] < 0))
                rows.append((label, n, m, f"C {name} (per call)", *stats(best[0]),
                             f"iters mean {best[2].mean():.2f}, status<0: {bad}"))
            loop = min(fl(c(Aall), steps, c(Bf), c(Qf), c(Rf), ws.ptr) for _ in range(repeat)) / 1e3
            rows.append((label, n, m, "C warm (loop mean)", loop, loop, loop, ""))
            if label != primary:
                continue
            # Python per call (warm)
            ws = s.new_ws()
            s.care(As[0], B, Q, R, ws)
            tp = []
            for A in As[1:]:
                t0 = time.perf_counter()
                s.care(A, B, Q, R, ws)
                tp.append((time.perf_counter() - t0) * 1e6)
            rows.append((label, n, m, "ctypes warm (per call)", *stats(tp), "harness: arrays converted per call"))
            # per call from Python the way the runtime does it: preallocated buffers, pointers taken once
            ws = s.new_ws()
            s.care(As[0], B, Q, R, ws)
            bufs = [np.zeros((n, n), order="F"), np.asfortranarray(B), np.asfortranarray(Q), np.asfortranarray(R)]
            dp_ = ctypes.POINTER(ctypes.c_double)
            ptrs = [b.ctypes.data_as(dp_) for b in bufs]
            fstep, Abuf, wsp = s._step, bufs[0], ws.ptr
            tq = []
            for A in As[1:]:
                t0 = time.perf_counter()
                Abuf[:] = A
                fstep(ptrs[0], ptrs[1], ptrs[2], ptrs[3], wsp)
                tq.append((time.perf_counter() - t0) * 1e6)
            rows.append((label, n, m, "Python warm (runtime style)", *stats(tq), "copy A + one foreign call"))
            # scipy; the C solutions' residuals recomputed in numpy (independent of the solver's own check)
            tsc, dev, cres, own = [], [], [], []
            ws = s.new_ws()
            for A in As:
                t0 = time.perf_counter()
                Ps = sl.solve_continuous_are(A, B, Q, R)
                tsc.append((time.perf_counter() - t0) * 1e6)
                s.care(A, B, Q, R, ws)
                dev.append(np.linalg.norm(ws.P - Ps) / np.linalg.norm(Ps))
                cres.append(care_residual(A, B, Q, R, ws.P))
                own.append(float(ws.residual))
            rows.append((label, n, m, "C residual [rel]", *stats(cres),
                         f"numpy recomputed over the sequence; solver's own max {max(own):.1e}"))
            rows.append(("python", n, m, "scipy solve_continuous_are", *stats(tsc),
                         f"max ||P-P_scipy||/||P_scipy|| {max(dev):.1e}"))
            if slycot is not None:
                tsy = []
                G = B @ np.linalg.solve(R, B.T)
                for A in As:
                    t0 = time.perf_counter()
                    sol = slycot.sb02md(n, A, G, Q, "C")
                    tsy.append((time.perf_counter() - t0) * 1e6)
                rows.append(("python", n, m, "slycot sb02md (G given)", *stats(tsy),
                             f"resid {care_residual(As[-1], B, Q, R, sol[0]):.1e}"))
            wm = np.median(res["warm"][0])
            rows.append(("ratio", n, m, "scipy / C warm", np.median(tsc) / wm, np.nan, np.nan, ""))
            if slycot is not None:
                rows.append(("ratio", n, m, "slycot / C warm", np.median(tsy) / wm, np.nan, np.nan, ""))

    if not riccati_only:
        from .bench_perf import perf_rows

        rows += _system_rows(repeat)
        rows += perf_rows(repeat)  # issue 16: loop in C, CLI, campaign, check (ftgc_codegen/bench_perf.py)
    machine = _machine()
    doc = {"machine": machine, "steps": steps, "rows": [
        {"build": label, "n": n, "m": m, "what": what, "median": _num(med), "min": _num(lo), "max": _num(hi),
         "unit": _unit(label, what), "note": note} for label, n, m, what, med, lo, hi, note in rows]}
    if out:
        out.mkdir(parents=True, exist_ok=True)
        (out / "bench.json").write_text(json.dumps(doc, indent=2) + "\n")
    if readme:
        _write_readme_table(readme, doc)
    if as_json:
        print(json.dumps(doc, indent=2))
        return doc
    print(f"machine: {machine['cpu']}, {machine['cores']} cores, load average {machine['loadavg']}")
    print(f"drifting sequences: {steps} steps, ~1e-3 relative change of A per step, Q = I, R = I")
    print(f"{'build':<18} {'n':>2} {'m':>2}  {'what':<28} {'median':>10} {'min':>10} {'max':>10}  note")
    for label, n, m, what, med, lo, hi, note in rows:
        unit = _unit(label, what)

        def f(v: float, unit: str = unit) -> str:
            if not np.isfinite(v):
                return f"{'':>10}"
            return f"{v:10.2e}" if unit == "rel" else f"{v:10.2f}"

        print(f"{label:<18} {n:>2} {m:>2}  {what:<28} {f(med)} {f(lo)} {f(hi)}  [{unit}] {note}")
    return doc


def _system_rows(repeat: int) -> list[tuple]:
    """B747 controller step per call from Python, the 300 s approach closed loop, and builds (clean and no-op)."""
    import shutil
    import subprocess
    import sys

    from . import paths
    from .build import build
    from .registry import model_names

    rows: list[tuple] = []
    # builds first: all models from clean (generation + compilation), then a no-op rebuild, each as a process
    t_clean = []
    for _ in range(1):
        shutil.rmtree(paths.BUILD, ignore_errors=True)
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "ftgc_codegen.cli", "build", "--force"], capture_output=True,
                           text=True, cwd=paths.ROOT)
        t_clean.append(time.perf_counter() - t0)
        if p.returncode != 0:
            raise RuntimeError(p.stderr)
    rows.append(("build", 0, 0, "all models from clean [s]", t_clean[0], t_clean[0], t_clean[0],
                 f"{len(model_names())} models, generate + compile"))
    t_noop = []
    for _ in range(max(3, repeat)):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "ftgc_codegen.cli", "build"], capture_output=True, cwd=paths.ROOT)
        t_noop.append(time.perf_counter() - t0)
    rows.append(("build", 0, 0, "no-op rebuild [s]", *stats(t_noop), "process start + hashing"))
    # the B747 controller step (guidance + four SDRE loops) per call from Python, in closed loop
    from .registry import model_module

    b7 = model_module("b747", "scenarios.flights")  # the B747's own scenario code, found by name
    landing = model_module("b747", "scenarios.landing")
    fly, APPROACH, APPROACH_DAMAGE, _approach = b7.fly, landing.APPROACH, landing.APPROACH_DAMAGE, landing._approach

    build("b747")
    times: list[float] = []
    from .runtime import load_controller

    ctrl = load_controller("b747")
    orig = ctrl.step_buffer

    def timed() -> int:
        t0 = time.perf_counter()
        st = orig()
        times.append((time.perf_counter() - t0) * 1e6)
        return st

    real_load = b7.load_controller
    b7.load_controller = lambda name: _Timed(ctrl, timed)
    try:
        fly(60.0, lambda t, c: None, guidance=APPROACH, damage=APPROACH_DAMAGE)
    finally:
        b7.load_controller = real_load
    rows.append(("b747", 0, 0, "controller step per call [us]", *stats(times[10:]), "guidance + 4 SDRE loops"))
    walls = []
    for _ in range(max(1, repeat // 2)):
        t0 = time.perf_counter()
        res = _approach(300.0)
        walls.append(time.perf_counter() - t0)
    sim_t = float(res.series["t_s"][-1])
    rows.append(("b747", 0, 0, "b747-approach wall [s]", *stats(walls), f"{sim_t:.0f} s simulated (to touchdown)"))
    rows.append(("ratio", 0, 0, "approach real time / wall", sim_t / float(np.median(walls)), np.nan, np.nan, ""))
    return rows


class _Timed:
    """A controller whose step_buffer is timed (everything else delegates)."""

    def __init__(self, ctrl, timed) -> None:
        self._c = ctrl
        self.step_buffer = timed

    def __getattr__(self, name: str):
        return getattr(self._c, name)


README_START, README_END = "<!-- bench:start -->", "<!-- bench:end -->"


def _write_readme_table(readme: Path, doc: dict) -> None:
    """Replace the table between the bench markers of the README with this run's medians."""
    m = doc["machine"]
    lines = [README_START, "", f"Measured by `make bench` on {m['cpu']}, {m['cores']} cores, load average "
             f"{m['loadavg'][0]} (medians; min-max in bench.json):", "",
             "| figure | n, m | median | target |", "|---|---|---|---|"]
    primary = PRIMARY_OPT
    targets = {(primary, "C warm (per call)", 7): "<= 8 us", (primary, "Python warm (runtime style)", 7): "<= 12 us",
               ("ratio", "scipy / C warm", 7): ">= 50x", ("ratio", "slycot / C warm", 7): ">= 5x",
               (primary, "C residual [rel]", 4): "<= 1e-10", (primary, "C residual [rel]", 7): "<= 1e-10",
               ("b747", "controller step per call [us]", 0): "<= 60 us",
               ("b747", "b747-approach wall [s]", 0): "<= 2 s", ("build", "all models from clean [s]", 0): "<= 120 s",
               ("build", "no-op rebuild [s]", 0): "<= 2 s"}
    from .bench_perf import TARGETS

    targets.update(TARGETS)
    for r in doc["rows"]:
        if r["median"] is None or "loop mean" in r["what"] or r["build"] == "python":
            continue
        nm = f"{r['n']}, {r['m']}" if r["n"] else ""
        t = targets.get((r["build"], r["what"], r["n"]), "")
        if r["unit"] == "rel":  # the worst case is the figure that matters
            lines.append(f"| {r['build']} {r['what']} (max) | {nm} | {r['max']:.2g} | {t} |")
            continue
        unit = {"x": "x", "s": " s", "us": " us", "/min": "/min"}[r["unit"]]
        lines.append(f"| {r['build']} {r['what']} | {nm} | {r['median']:.3g}{unit} | {t} |")
    lines += ["", README_END]
    text = readme.read_text()
    if README_START in text and README_END in text:
        a, b = text.index(README_START), text.index(README_END) + len(README_END)
        text = text[:a] + "\n".join(lines) + text[b:]
    else:
        text = text.rstrip() + "\n\n" + "\n".join(lines) + "\n"
    readme.write_text(text)


def _unit(label: str, what: str) -> str:
    if label == "ratio":
        return "x"
    if what.endswith("[rel]"):
        return "rel"
    if what.endswith("[/min]"):
        return "/min"
    return "s" if what.endswith("[s]") else "us"


def _num(v: float) -> float | None:
    return float(v) if np.isfinite(v) else None


def _machine() -> dict:
    import os
    import platform

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = os.getloadavg()
    except OSError:
        load = (float("nan"),) * 3
    return {"cpu": cpu, "cores": os.cpu_count(), "loadavg": [round(x, 2) for x in load]}
