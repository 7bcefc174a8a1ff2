"""Standalone builds of the CARE solver (ftgc_codegen/c/ftgc_riccati.c) for its tests, the fuzzer and the benchmark.

Renders the per-loop glue (templates/riccati.{h,c}.j2, as code generation does) for a list of (n, m) variants
into build/riccati/<content key>/, compiles them (in parallel) into one shared library and loads it with ctypes.
Builds are cached by content on disk and per process.

    lib = build([(4, 3), (7, 3)])
    s = lib.solver(7, 3)
    ws = s.new_ws()
    status = s.care(A, B, Q, R, ws)   # numpy arrays, any memory order
    ws.P, ws.K, ws.iterations, ...
"""

from __future__ import annotations

import ctypes
import hashlib
import subprocess
import tempfile
from pathlib import Path

import jinja2
import numpy as np

from . import codegen
from .loop import RiccatiSettings
from .paths import C_SOURCES, TEMPLATES

CFLAGS = [*codegen.CFLAGS, "-shared", "-fPIC"]  # the flags the generated Makefiles use

STATUS = {
    0: "FTGC_OK",
    1: "FTGC_OK_COLD",
    -1: "FTGC_ERR_NONFINITE",
    -2: "FTGC_ERR_R_NOT_PD",
    -3: "FTGC_ERR_NOT_STABILIZABLE",
    -4: "FTGC_ERR_NO_CONVERGENCE",
    -5: "FTGC_ERR_RESIDUAL",
    -6: "FTGC_ERR_NOT_STABILIZING",
    -7: "FTGC_ERR_SINGULAR",
}

_FIELDS = ["P", "K", "valid", "iterations", "cold", "residual", "fallbacks", "chord_iterations",
           "newton_iterations", "sign_iterations", "status"]

_GLUE = """
#include <stddef.h>
#include "{p}_riccati.h"
size_t {p}_h_ws_size(void) {{ return sizeof({p}_care_ws); }}
void {p}_h_offsets(long *o) {{
{offs}
}}
"""


def prefix_for(n: int, m: int) -> str:
    return f"t{n}x{m}"


def _env() -> jinja2.Environment:
    return jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)),
                              undefined=jinja2.StrictUndefined, keep_trailing_newline=True)


INCLUDE = ["-I", str(C_SOURCES)]  # compile flags that find ftgc_riccati.{c,h}


def render(n: int, m: int, prefix: str, outdir: Path, settings: RiccatiSettings | None = None) -> list[Path]:
    """Render ftgc_common.h, <prefix>_riccati.h/.c (the loop glue of code generation) and a ctypes helper into
    outdir; returns the .c files. Compile them with INCLUDE and -I outdir."""
    env = _env()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    (outdir / "ftgc_common.h").write_text(env.get_template("ftgc_common.h.j2").render())
    _, c = codegen.render_solver(env, outdir, prefix, n, m, codegen.solver_macros(settings or RiccatiSettings()))
    offs = "\n".join(f"    o[{i}] = (long)offsetof({prefix}_care_ws, {f});" for i, f in enumerate(_FIELDS))
    g = outdir / f"{prefix}_glue.c"
    g.write_text(_GLUE.format(p=prefix, offs=offs))
    return [c, g]


class Workspace:
    """A ctypes-allocated <prefix>_care_ws with typed views of the public fields."""

    def __init__(self, solver: Solver):
        self._s = solver
        size = solver.ws_size
        self._buf = (ctypes.c_double * ((size + 7) // 8 + 1))()
        self.ptr = ctypes.cast(self._buf, ctypes.c_void_p)
        self._raw = np.frombuffer(self._buf, dtype=np.uint8)
        solver._init(self.ptr)

    def _view(self, name, dtype, count):
        off = self._s.offsets[name]
        return np.frombuffer(self._buf, dtype=dtype, count=count, offset=off)

    @property
    def P(self):
        n = self._s.n
        return self._view("P", np.float64, n * n).reshape((n, n), order="F").copy()

    @property
    def K(self):
        n, m = self._s.n, self._s.m
        return self._view("K", np.float64, m * n).reshape((m, n), order="F").copy()

    def _int(self, name):
        return int(self._view(name, np.intc, 1)[0])

    valid = property(lambda self: self._int("valid"))
    iterations = property(lambda self: self._int("iterations"))
    cold = property(lambda self: self._int("cold"))
    newton_iterations = property(lambda self: self._int("newton_iterations"))
    sign_iterations = property(lambda self: self._int("sign_iterations"))
    chord_iterations = property(lambda self: self._int("chord_iterations"))
    status = property(lambda self: self._int("status"))
    residual = property(lambda self: float(self._view("residual", np.float64, 1)[0]))
    fallbacks = property(lambda self: int(self._view("fallbacks", np.int64, 1)[0]))

    def raw_PK(self) -> bytes:
        """The bytes of P and K, for bit-for-bit comparisons."""
        n, m = self._s.n, self._s.m
        return self._view("P", np.float64, n * n).tobytes() + self._view("K", np.float64, m * n).tobytes()


def _fa(x, shape):
    a = np.asarray(x, dtype=np.float64)
    if a.shape != shape:
        a = a.reshape(shape)
    return np.asfortranarray(a)


class Solver:
    def __init__(self, lib: ctypes.CDLL, n: int, m: int, prefix: str):
        self.lib, self.n, self.m, self.prefix = lib, n, m, prefix
        dp = ctypes.POINTER(ctypes.c_double)
        self._dp = dp
        f = getattr(lib, f"{prefix}_h_ws_size")
        f.restype = ctypes.c_size_t
        self.ws_size = int(f())
        o = (ctypes.c_long * len(_FIELDS))()
        getattr(lib, f"{prefix}_h_offsets")(o)
        self.offsets = dict(zip(_FIELDS, list(o)))
        self._init = getattr(lib, f"{prefix}_care_init")
        self._init.argtypes = [ctypes.c_void_p]
        self._init.restype = None
        self._step = getattr(lib, f"{prefix}_care_step")
        self._step.argtypes = [dp, dp, dp, dp, ctypes.c_void_p]
        self._step.restype = ctypes.c_int
        self._lyap = getattr(lib, f"{prefix}_lyap")
        self._lyap.argtypes = [dp, dp, dp, ctypes.c_void_p]
        self._lyap.restype = ctypes.c_int

    def new_ws(self) -> Workspace:
        return Workspace(self)

    def _p(self, a):
        return a.ctypes.data_as(self._dp)

    def care(self, A, B, Q, R, ws: Workspace) -> int:
        n, m = self.n, self.m
        A, B, Q, R = _fa(A, (n, n)), _fa(B, (n, m)), _fa(Q, (n, n)), _fa(R, (m, m))
        return int(self._step(self._p(A), self._p(B), self._p(Q), self._p(R), ws.ptr))

    def lyap(self, A, Q, ws: Workspace):
        n = self.n
        A, Q = _fa(A, (n, n)), _fa(Q, (n, n))
        X = np.zeros((n, n), order="F")
        st = int(self._lyap(self._p(A), self._p(Q), self._p(X), ws.ptr))
        return st, X


class Library:
    def __init__(self, path: Path, variants, workdir: Path):
        self.path, self.workdir = path, workdir
        self.lib = ctypes.CDLL(str(path))
        self._solvers = {}
        for n, m in variants:
            self._solvers[(n, m)] = Solver(self.lib, n, m, prefix_for(n, m))

    def solver(self, n: int, m: int) -> Solver:
        return self._solvers[(n, m)]


_CACHE: dict = {}
def _compile_all(cc: str, cflags: list[str], include: list[str], srcs: list[Path], so: Path) -> None:
    """Each source to an object in parallel (one compiler per core), then one link: the same library as one
    `cc ... -shared` call over all of them."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    cflags_c = [f for f in cflags if f != "-shared"]

    def one(src: Path) -> Path:
        obj = src.with_suffix(".o")
        cmd = [cc, *cflags_c, *include, "-c", str(src), "-o", str(obj)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"compile failed: {' '.join(cmd)}\n{r.stdout}\n{r.stderr}")
        return obj

    with ThreadPoolExecutor(max_workers=max(1, os.cpu_count() or 1)) as pool:
        objs = list(pool.map(one, srcs))
    cmd = [cc, *cflags, *map(str, objs), "-o", str(so), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"link failed: {' '.join(cmd)}\n{r.stdout}\n{r.stderr}")


def build(variants, extra_sources: dict[str, str] | None = None, cflags=None,
          settings: RiccatiSettings | None = None) -> Library:
    """Compile all (n, m) variants (plus optional extra C sources {name: text}) into one shared library, cached by
    content in build/riccati/<key>/ (build output, like the models' libraries) and per process."""
    import os
    import shutil

    from . import paths

    variants = sorted(set((int(n), int(m)) for n, m in variants))
    cflags = list(cflags or CFLAGS)
    extra_sources = dict(extra_sources or {})
    key_src = repr((variants, cflags, sorted(extra_sources.items()), settings))
    for t in sorted(TEMPLATES.glob("*.j2")) + sorted(C_SOURCES.glob("*.[ch]")):
        key_src += t.read_text()
    key = hashlib.sha1(key_src.encode()).hexdigest()[:16]
    if key in _CACHE:
        return _CACHE[key]
    work = paths.BUILD / "riccati" / key
    so = work / f"libftgc_riccati_{key}.so"
    if not so.exists():
        # rendered and compiled in a folder of this process, then moved into place: parallel test workers never
        # see (or load) a half-built library
        work.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}-", dir=work.parent))
        srcs = []
        for n, m in variants:
            srcs += render(n, m, prefix_for(n, m), tmp, settings)
        for name, text in extra_sources.items():
            p = tmp / name
            p.write_text(text)
            srcs.append(p)
        _compile_all("gcc", cflags, ["-I", str(tmp), *INCLUDE], srcs, tmp / so.name)
        try:
            os.replace(tmp, work)  # atomic; another process that got there first keeps its own
        except OSError:
            shutil.rmtree(tmp, ignore_errors=True)
    lib = Library(so, variants, work)
    _CACHE[key] = lib
    return lib


# ---------------------------------------------------------------- numerics helpers

def care_residual(A, B, Q, R, P) -> float:
    """The solver's relative residual measure, in numpy.  P G P is formed as
    (P B) R^-1 (P B)^T: forming G = B R^-1 B^T first loses accuracy for badly
    scaled problems (it made scipy's own solutions look 1e-9-inaccurate)."""
    PA = P @ A
    PB = P @ B
    PGP = PB @ np.linalg.solve(R, PB.T)
    PGP = (PGP + PGP.T) / 2
    num = np.linalg.norm(PA + PA.T - PGP + Q)
    den = np.linalg.norm(Q) + 2 * np.linalg.norm(PA) + np.linalg.norm(PGP)
    return float(num / den) if den > 0 else float(num)


def is_hurwitz(M) -> bool:
    return bool(np.all(np.linalg.eigvals(M).real < 0))
