"""A throw-away copy of the repository for tests that edit models or generated files."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PARTS = ("ftgc_codegen", "docs", "tests", "pyproject.toml")  # tests: the copy is a checkout (paths.CHECKOUT)


def make_copy(dest: Path) -> Path:
    for part in PARTS:
        src = ROOT / part
        if src.is_dir():
            shutil.copytree(src, dest / part, ignore=shutil.ignore_patterns("__pycache__", "*.so"))
        elif src.exists():
            shutil.copy2(src, dest / part)
    return dest


def run_cli(root: Path, *args: str) -> subprocess.CompletedProcess:
    """Run ftgc-gen inside the copy (its own ftgc_codegen and models come first on the path)."""
    env = dict(os.environ, PYTHONPATH=str(root))
    env.pop("FTGC_ROOT", None)
    return subprocess.run([sys.executable, "-m", "ftgc_codegen.cli", *args], cwd=root, env=env,
                          capture_output=True, text=True, timeout=600)


BAD_MODELS = {
    "bad_inexact": '''
import casadi as ca
from ftgc_codegen.loop import Envelope, Given, Loop
from ftgc_codegen.model import Model

def define():
    a, q, u = ca.SX.sym("alpha"), ca.SX.sym("q"), ca.SX.sym("u")
    # small-angle "factorisation" of sin(alpha): the kind of approximation Appendix B makes
    hand = Given(A=ca.blockcat([[0, 1], [-1, -0.5]]), B=ca.vertcat(0, 1))
    lp = Loop("pitch", [a, q], [u], ca.vertcat(q, -ca.sin(a) - 0.5 * q + u), Q=[1, 1], R=[1],
              factorisations={"small_angle": hand}, envelope=Envelope(ranges={"alpha": (-0.5, 0.5), "q": (-1, 1)}))
    return Model("bad_inexact", [lp])
''',
    "bad_unstab": '''
import casadi as ca
from ftgc_codegen.loop import Envelope, Loop
from ftgc_codegen.model import Model

def define():
    x1, x2, u = ca.SX.sym("x1"), ca.SX.sym("x2"), ca.SX.sym("u")
    # x2 is unstable and reached only through x1 * x2: not stabilizable where x1 = 0
    lp = Loop("coupled", [x1, x2], [u], ca.vertcat(u, x2 + x1 * x2 * 0 + x1 * x1 * x2), Q=[1, 1], R=[1],
              envelope=Envelope(ranges={"x1": (-1.0, 1.0), "x2": (-1.0, 1.0)}, slice=("x1", "x2")))
    return Model("bad_unstab", [lp])
''',
}


def add_model(root: Path, name: str, source: str) -> None:
    d = root / "ftgc_codegen" / "models" / name
    d.mkdir(parents=True, exist_ok=True)
    (d / "__init__.py").write_text("")
    (d / "model.py").write_text(source)


BUILDER = """
import sys, time
from pathlib import Path
from ftgc_codegen.build import build
from ftgc_codegen.registry import load_model
load_model(sys.argv[1])  # imports and the model definition done first: all builders start generating together
Path(sys.argv[3]).write_text("ready")
while not Path(sys.argv[2]).exists():
    time.sleep(0.001)
build(sys.argv[1], force=True)
print("ok")
"""


def concurrent_force_builds(root: Path, model: str, builders: int, rounds: int) -> list[str]:
    """``builders`` processes run `build --force MODEL` at the same moment, ``rounds`` times; the failures' last
    stderr lines (issue 13: two concurrent --force builds crashed one of them)."""
    import time

    env = dict(os.environ, PYTHONPATH=str(root))
    env.pop("FTGC_ROOT", None)
    sync = root / ".builders"
    failures = []
    for r in range(rounds):
        sync.mkdir(exist_ok=True)
        go = sync / f"go{r}"
        ready = [sync / f"ready{r}-{i}" for i in range(builders)]
        procs = [subprocess.Popen([sys.executable, "-c", BUILDER, model, str(go), str(rd)], cwd=root, env=env,
                                  stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for rd in ready]
        t_end = time.monotonic() + 300
        while not all(rd.exists() for rd in ready) and time.monotonic() < t_end and \
                all(p.poll() is None for p in procs):
            time.sleep(0.01)
        go.write_text("go")
        for p in procs:
            out, err = p.communicate(timeout=300)
            if p.returncode != 0 or out.strip() != "ok":
                failures.append((err.strip().splitlines() or ["(no output)"])[-1])
    shutil.rmtree(sync, ignore_errors=True)
    return failures
