"""Fuzzing, sanitizer and -Werror runs of the generated C (issue 7): the driver behind `make fuzz|sanitize|werror`.

    python -m ftgc_codegen.fuzz riccati --cases 1000000      # the Riccati step, every (n, m) in DIMS
    python -m ftgc_codegen.fuzz controller [MODEL...]         # generated/<model> controller steps
    python -m ftgc_codegen.fuzz sanitize                      # both, built with ASan + UBSan, smaller counts
    python -m ftgc_codegen.fuzz werror                        # all generated C and the harnesses with -Werror

The harnesses are plain C (tests/c/fuzz_riccati.c, tests/c/fuzz_controller.c) run as subprocesses: a crash or
hang takes down only one shard; the driver records the case (the harness names it), and resumes after it.
Every case is a pure function of (seed, index), so `riccati --start I --count 1 --verbose` replays one case.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from . import paths
from .build import include_flags
from .riccati_standalone import INCLUDE, prefix_for, render

HARNESS_DIR = paths.ROOT / "tests" / "c"
RICCATI_HARNESS = HARNESS_DIR / "fuzz_riccati.c"
CONTROLLER_HARNESS = HARNESS_DIR / "fuzz_controller.c"
DIMS: list[tuple[int, int]] = [(n, m) for n in range(1, 9) for m in range(1, 4)]
KINDS = ("random", "badscale", "near_unstab", "exact_unstab", "imag_axis", "indef_q", "asym_q", "bad_r",
         "nonfinite", "extreme", "structured", "drift")
BASE_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
SAN_FLAGS = ["-O1", "-g", "-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all"]
# Stricter than the manifest's flags, as an integrator's build may be (not -Wmissing-prototypes: CasADi's helpers
# are non-static without prototypes).
WERROR_EXTRA = ["-Wshadow", "-Wstrict-prototypes", "-Wdouble-promotion", "-Wformat=2",
                "-Wundef", "-Wcast-qual", "-Wvla"]
SAN_ENV = {"ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0:halt_on_error=1",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
# Counters of the Riccati harness that must stay zero.
RICCATI_BAD = ("wrong_accept_residual", "wrong_accept_hurwitz", "wrong_reject_changed",
               "wrong_expected_status", "bad_status", "nonfinite_PK", "solver_residual_over_tol")
# Safety counters of the controller harness (never NaN out, known codes) and the full contract (plus: a non-finite
# input gives a negative status).  `sanitize` gates on the first, `controller` and the tests on the second.
CONTROLLER_SAFETY = ("bad_output", "bad_telemetry", "bad_status_code", "fallback_decreased")
CONTROLLER_BAD = (*CONTROLLER_SAFETY, "nonfinite_not_flagged")


def _cc() -> str:
    return os.environ.get("CC", "cc")


def _compile(cmd: list[str]) -> None:
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"compile failed: {' '.join(cmd)}\n{p.stderr[-4000:]}")


def _key(*parts: object) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(repr(p).encode())
    for t in [*sorted(paths.TEMPLATES.glob("*.j2")), *sorted(paths.C_SOURCES.glob("*.[ch]")),
              *sorted(HARNESS_DIR.glob("*.c"))]:
        h.update(t.read_bytes())
    return h.hexdigest()[:16]


def build_riccati_harness(dims: list[tuple[int, int]] | None = None, sanitize: bool = False,
                          workdir: Path | None = None) -> Path:
    """Render the solver for every (n, m), write fuzz_dims.h and compile the harness (cached by content)."""
    dims = sorted(set(dims or DIMS))
    flags = BASE_FLAGS + (SAN_FLAGS if sanitize else ["-O2"])
    work = workdir or paths.BUILD / "fuzz" / f"riccati-{_key(dims, flags)}"
    exe = work / ("fuzz_riccati_san" if sanitize else "fuzz_riccati")
    if exe.exists():
        return exe
    work.mkdir(parents=True, exist_ok=True)
    srcs = []
    for n, m in dims:
        srcs.append(render(n, m, prefix_for(n, m), work)[0])  # [0]: the solver; the ctypes glue is not needed
    head = "".join(f'#include "{prefix_for(n, m)}_riccati.h"\n' for n, m in dims)
    table = " ".join(f"X({n}, {m})" for n, m in dims)
    (work / "fuzz_dims.h").write_text(f"/* written by ftgc_codegen/fuzz.py */\n{head}#define FUZZ_DIMS(X) {table}\n")
    tmp = exe.with_suffix(f".tmp{os.getpid()}")
    _compile([_cc(), *flags, "-I", str(work), *INCLUDE, str(RICCATI_HARNESS), *map(str, srcs), "-o", str(tmp), "-lm"])
    os.replace(tmp, exe)  # atomic: parallel builders never run a half-written file
    return exe


@dataclass
class RiccatiRun:
    cases: int = 0
    seconds: float = 0.0
    crashes: list[int] = field(default_factory=list)
    hangs: list[int] = field(default_factory=list)
    first_bad: list[int] = field(default_factory=list)
    stats: dict = field(default_factory=dict)  # "all" and per-kind counters, summed over shards

    @property
    def wrong(self) -> int:
        return sum(int(self.stats.get("all", {}).get(k, 0)) for k in RICCATI_BAD)

    @property
    def ok(self) -> bool:
        return not self.crashes and not self.hangs and self.wrong == 0

    def summary(self) -> str:
        a = self.stats.get("all", {})
        return (f"{self.cases} Riccati cases in {self.seconds:.1f} s: {a.get('accepted', 0)} accepted, "
                f"{a.get('rejected', 0)} rejected with a negative status; {len(self.crashes)} crashes, "
                f"{len(self.hangs)} hangs, {self.wrong} unflagged-wrong "
                f"(worst accepted residual {a.get('max_oracle_residual', 0.0):.2e})")


def _merge(into: dict, doc: dict) -> None:
    for k, v in doc.items():
        if isinstance(v, dict):
            _merge(into.setdefault(k, {}), v)
        elif k.startswith("max_"):
            into[k] = max(into.get(k, v), v)
        else:
            into[k] = into.get(k, 0) + v


def _run_shard(exe: Path, seed: int, start: int, count: int, kinds: int, timeout: int, env: dict,
               dump: Path | None = None, extra: tuple[str, ...] = ()) -> tuple[list[dict], list[int], list[int]]:
    """Run [start, start + count); on a crash or hang, note the case and go on after it."""
    docs: list[dict] = []
    crashes: list[int] = []
    hangs: list[int] = []
    todo = [(start, count)]
    while todo:
        a, c = todo.pop()
        if c <= 0:
            continue
        cmd = [str(exe), "--seed", str(seed), "--start", str(a), "--count", str(c), "--kinds", str(kinds),
               "--timeout", str(timeout)]
        if dump is not None:
            cmd += ["--dump", str(dump)]
        cmd += list(extra)
        try:
            p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout + 60 + c * 0.05)
            out, rc = p.stdout, p.returncode
        except subprocess.TimeoutExpired as exc:  # backstop if the in-process watchdog itself is stuck
            out, rc = (exc.stdout or b"").decode() if isinstance(exc.stdout, bytes) else (exc.stdout or ""), 3
        if rc == 0:
            docs.append(json.loads(out.strip().splitlines()[-1]))
            continue
        m = re.search(r"(HANG|CRASH) case=(\d+)", out)
        if m is None:  # a sanitizer report or an unknown death: blame the first case of the range
            bad = a
            crashes.append(bad)
            sys.stderr.write(f"fuzz_riccati died (rc {rc}) in cases [{a}, {a + c}): {p.stderr[-3000:]}\n")
        else:
            bad = int(m.group(2))
            (hangs if m.group(1) == "HANG" else crashes).append(bad)
        todo += [(a, bad - a), (bad + 1, a + c - bad - 1)]
    return docs, crashes, hangs


def run_riccati(cases: int, seed: int = 1, jobs: int | None = None, kinds: int | None = None, timeout: int = 10,
                sanitize: bool = False, dims: list[tuple[int, int]] | None = None,
                dump: Path | None = None, extra: tuple[str, ...] = (), start: int = 0) -> RiccatiRun:
    """Fuzz the Riccati step with ``cases`` cases in parallel shards; counts of everything that went wrong.

    ``extra`` goes to the harness unchanged (e.g. ``("--crash-at", "7")`` to test the crash guard)."""
    exe = build_riccati_harness(dims, sanitize)
    env = dict(os.environ, **(SAN_ENV if sanitize else {}))
    mask = (1 << len(KINDS)) - 1 if kinds is None else kinds
    jobs = 1 if dump is not None else (jobs or os.cpu_count() or 1)
    nshard = max(1, min(jobs * 4, cases // 2000 or 1))
    bounds = [start + cases * i // nshard for i in range(nshard + 1)]
    t0 = time.perf_counter()
    run = RiccatiRun()
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futs = [pool.submit(_run_shard, exe, seed, bounds[i], bounds[i + 1] - bounds[i], mask, timeout, env, dump,
                            extra) for i in range(nshard)]
        for f in futs:
            docs, crashes, hangs = f.result()
            run.crashes += crashes
            run.hangs += hangs
            for d in docs:
                run.cases += int(d["count"])
                run.first_bad += d["first_bad"]
                _merge(run.stats, {"all": d["all"], "kinds": d["kinds"]})
    run.cases += len(run.crashes) + len(run.hangs)
    run.seconds = time.perf_counter() - t0
    return run


NMAX, MMAX = 8, 3
_HEAD = ("index", "n", "m", "kind", "warm", "status", "valid_before", "valid_after", "fallbacks_before",
         "fallbacks_after", "expect", "bad", "oracle_residual", "oracle_logrho")
_BLOCKS = (("A", NMAX * NMAX), ("B", NMAX * MMAX), ("Q", NMAX * NMAX), ("R", MMAX * MMAX), ("K_before", MMAX * NMAX),
           ("K_after", MMAX * NMAX), ("P_before", NMAX * NMAX), ("P_after", NMAX * NMAX))
RECORD = 16 + sum(k for _, k in _BLOCKS)


def read_dump(path: Path) -> list[dict]:
    """The records of `fuzz_riccati --dump`: header fields and the case's matrices (column-major, as numpy)."""
    import numpy as np

    raw = np.fromfile(path, dtype=np.float64)
    if raw.size % RECORD:
        raise ValueError(f"{path}: {raw.size} doubles is not a whole number of {RECORD}-double records")
    out = []
    for rec in raw.reshape(-1, RECORD):
        d: dict = {k: rec[i] for i, k in enumerate(_HEAD)}
        for k in ("index", "n", "m", "kind", "warm", "status", "valid_before", "valid_after", "expect", "bad"):
            d[k] = int(d[k])
        d["kind_name"] = KINDS[d["kind"]]
        n, m, off = d["n"], d["m"], 16
        shapes = {"A": (n, n), "B": (n, m), "Q": (n, n), "R": (m, m), "K_before": (m, n), "K_after": (m, n),
                  "P_before": (n, n), "P_after": (n, n)}
        for name, size in _BLOCKS:
            r, c = shapes[name]
            d[name] = rec[off:off + r * c].reshape((r, c), order="F").copy()
            off += size
        out.append(d)
    return out


# ---------------------------------------------------------------------------------------------- controllers
def generated_models() -> list[str]:
    from .registry import tree_of, trees

    return sorted(n for t in trees() for n in t.names() if (tree_of(n).generated / n / "manifest.json").is_file())


def _model_sources(model: str, folder: Path | None = None) -> tuple[Path, list[Path], dict]:
    from .build import generated_dir
    from .manifest import read_manifest, verify_layout

    folder = folder or generated_dir(model)
    doc = read_manifest(folder)
    verify_layout(folder, doc)  # the layout's sources and flags are the generated ones (a planted .c edit is fuzzed)
    return folder, [folder / s for s in doc["layout"]["c_sources"]], doc


def build_controller_driver(model: str, sanitize: bool = False, folder: Path | None = None,
                            workdir: Path | None = None) -> Path:
    folder, srcs, doc = _model_sources(model, folder)
    flags = BASE_FLAGS + (SAN_FLAGS if sanitize else ["-O2"])
    key = _key(model, flags, [p.read_bytes() for p in sorted(folder.iterdir()) if p.suffix in (".c", ".h")])
    work = workdir or paths.BUILD / "fuzz" / f"{model}-{key}"
    exe = work / (f"fuzz_{model}_san" if sanitize else f"fuzz_{model}")
    if exe.exists():
        return exe
    work.mkdir(parents=True, exist_ok=True)
    tmp = exe.with_suffix(f".tmp{os.getpid()}")
    _compile([_cc(), *flags, f'-DFUZZ_HEADER="{model}.h"', f"-DFUZZ_MODEL={model}", f"-DFUZZ_MODEL_UP={model.upper()}",
              *include_flags(folder, doc), str(CONTROLLER_HARNESS), *map(str, srcs), "-o", str(tmp), "-lm"])
    os.replace(tmp, exe)
    return exe


def run_controller(model: str, steps: int, seed: int = 1, sanitize: bool = False, timeout: int = 10,
                   folder: Path | None = None) -> dict:
    """Fuzz one generated controller; the harness's JSON counts plus 'ok' and the process' return code."""
    exe = build_controller_driver(model, sanitize, folder)
    env = dict(os.environ, **(SAN_ENV if sanitize else {}))
    t0 = time.perf_counter()
    try:
        p = subprocess.run([str(exe), "--seed", str(seed), "--steps", str(steps), "--timeout", str(timeout)],
                           capture_output=True, text=True, env=env, timeout=timeout + 60 + steps * 0.01)
        rc, out, err = p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired:
        rc, out, err = 3, "", "timed out"
    doc: dict = {"model": model, "steps": steps}
    if rc == 0:
        doc = json.loads(out.strip().splitlines()[-1])
    doc.update(returncode=rc, seconds=time.perf_counter() - t0, sanitized=sanitize)
    doc["ok"] = rc == 0 and all(doc.get(k, 1) == 0 for k in CONTROLLER_BAD)
    doc["safe"] = rc == 0 and all(doc.get(k, 1) == 0 for k in CONTROLLER_SAFETY)
    if rc != 0:
        doc["error"] = (out + err)[-3000:]
    return doc


# ---------------------------------------------------------------------------------------------- -Werror
def werror(models: list[str] | None = None, extra: list[str] | None = None) -> list[str]:
    """Compile every generated model (and the harnesses) with -Werror at -O0, -O2 and -O3; the failures."""
    extra = WERROR_EXTRA if extra is None else extra
    failures: list[str] = []
    with tempfile.TemporaryDirectory(prefix="ftgc-werror-") as tmp:
        jobs = []
        for model in models or generated_models():
            folder, srcs, doc = _model_sources(model)
            for opt in ("-O0", "-O2", "-O3"):  # some warnings (bounds, uninitialised) appear only when optimising
                for src in srcs:
                    obj = Path(tmp) / f"{model}{opt}{src.stem}.o"
                    jobs.append((f"generated/{model}/{src.name} ({opt})",
                                 [_cc(), *doc["layout"]["cflags"], *BASE_FLAGS, *extra, opt,
                                  *include_flags(folder, doc), "-c", str(src), "-o", str(obj)]))

        def one(job: tuple[str, list[str]]) -> str | None:
            p = subprocess.run(job[1], capture_output=True, text=True)
            if p.returncode == 0:
                return None
            first = next((ln for ln in p.stderr.splitlines() if "error" in ln), p.stderr.strip())
            return f"{job[0]}: {first}"

        with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
            failures += [f for f in pool.map(one, jobs) if f]
        for opt in ("-O0", "-O2"):  # the harnesses themselves
            try:
                build_riccati_harness([(1, 1), (4, 2), (8, 3)], workdir=Path(tmp) / f"ric{opt}")
            except RuntimeError as exc:
                failures.append(f"tests/c/fuzz_riccati.c ({opt}): {str(exc).splitlines()[-1]}")
            for model in models or generated_models():
                try:
                    build_controller_driver(model, workdir=Path(tmp) / f"{model}{opt}")
                except RuntimeError as exc:
                    failures.append(f"tests/c/fuzz_controller.c for {model} ({opt}): {str(exc).splitlines()[-1]}")
    return failures


# ---------------------------------------------------------------------------------------------- command line
def _print_riccati(run: RiccatiRun, as_json: bool) -> None:
    if as_json:
        print(json.dumps({"cases": run.cases, "seconds": run.seconds, "crashes": run.crashes, "hangs": run.hangs,
                          "unflagged_wrong": run.wrong, "first_bad": run.first_bad[:20], **run.stats}, indent=1))
        return
    print(run.summary())
    for name, k in sorted(run.stats.get("kinds", {}).items()):
        print(f"  {name:13s} {k['cases']:8d} cases  accepted {k['accepted']:8d}  rejected {k['rejected']:8d}  "
              f"wrong {sum(int(k[b]) for b in RICCATI_BAD)}")
    if run.first_bad:
        print(f"  replay a bad case: {RICCATI_HARNESS.name} --start {run.first_bad[0]} --count 1 --verbose")


def _print_controller(doc: dict) -> None:
    print(f"{doc['model']}: {doc.get('steps')} controller steps ({doc.get('adversarial_steps', '?')} adversarial, "
          f"{doc.get('nonfinite_steps', '?')} with NaN/Inf) in {doc['seconds']:.1f} s"
          f"{' under ASan+UBSan' if doc['sanitized'] else ''}: "
          + ("ok" if doc["ok"] else
             f"safe, but {doc['nonfinite_not_flagged']} NaN/Inf steps returned a non-negative status" if doc["safe"]
             else "FAILED " + json.dumps({k: doc.get(k) for k in (*CONTROLLER_BAD, "returncode")}))
          + f"; recovered after every burst within {doc.get('max_recovery_steps', '?')} steps"
          + (f" except {doc['no_recovery']} times" if doc.get("no_recovery") else ""))
    if doc.get("error"):
        print(doc["error"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ftgc_codegen.fuzz", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("riccati", help="fuzz the Riccati step")
    r.add_argument("--cases", type=int, default=1_000_000)
    r.add_argument("--seed", type=int, default=1)
    r.add_argument("--jobs", type=int)
    r.add_argument("--sanitize", action="store_true")
    r.add_argument("--json", action="store_true")
    c = sub.add_parser("controller", help="fuzz generated controller steps")
    c.add_argument("models", nargs="*")
    c.add_argument("--steps", type=int, default=1_000_000)
    c.add_argument("--seed", type=int, default=1)
    c.add_argument("--sanitize", action="store_true")
    s = sub.add_parser("sanitize", help="ASan + UBSan: every generated controller and the Riccati harness")
    s.add_argument("--cases", type=int, default=20_000)
    s.add_argument("--steps", type=int, default=20_000)
    a = sub.add_parser("all", help="riccati, then controller (both run; exit 1 if either found something)")
    a.add_argument("--cases", type=int, default=1_000_000)
    a.add_argument("--steps", type=int, default=1_000_000)
    sub.add_parser("werror", help="compile all generated C and the harnesses with -Werror")
    args = ap.parse_args(argv)

    if args.cmd == "riccati":
        run = run_riccati(args.cases, args.seed, args.jobs, sanitize=args.sanitize)
        _print_riccati(run, args.json)
        return 0 if run.ok else 1
    if args.cmd == "controller":
        docs = [run_controller(m, args.steps, args.seed, args.sanitize) for m in args.models or generated_models()]
        for d in docs:
            _print_controller(d)
        return 0 if all(d["ok"] for d in docs) else 1
    if args.cmd == "all":
        t0 = time.perf_counter()
        run = run_riccati(args.cases)
        _print_riccati(run, False)
        docs = [run_controller(m, args.steps) for m in generated_models()]
        for d in docs:
            _print_controller(d)
        print(f"fuzz: {time.perf_counter() - t0:.0f} s in all")
        return 0 if run.ok and all(d["ok"] for d in docs) else 1
    if args.cmd == "sanitize":
        ok = True
        for m in generated_models():
            d = run_controller(m, args.steps, sanitize=True)
            _print_controller(d)
            ok &= d["safe"]  # sanitizer reports, crashes, NaN outputs; the status contract is `make fuzz`'s
        run = run_riccati(args.cases, sanitize=True)
        print(run.summary() + " under ASan+UBSan")
        ok &= run.ok
        print("sanitize: clean" if ok else "sanitize: FAILED")
        return 0 if ok else 1
    fails = werror()
    for f in fails:
        print(f)
    print(f"werror: {len(generated_models())} generated models and the fuzz harnesses compile with -Werror "
          f"({' '.join(WERROR_EXTRA)}) at -O0/-O2/-O3" if not fails else f"werror: {len(fails)} failures")
    return 0 if not fails else 1


if __name__ == "__main__":
    sys.exit(main())
