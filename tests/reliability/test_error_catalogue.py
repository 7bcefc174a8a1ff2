"""The error catalogue (docs/errors.md): every row's input produces exactly the row's one-line message.

docs/errors.md is the single source of the expected messages: this file parses its table, runs each row's input
(CLI rows in a throw-away repository copy, in parallel; runtime rows in-process) and compares the whole line.
Placeholders in the table: {root} = the repository (copy) the command ran in, {tmp} = a temporary folder,
{hash} = hex digits, any other {name} = a list that grows with the project (models, commands, keywords).
CLI rows also assert a non-zero exit and no traceback.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from core.repo_copy import ROOT, make_copy

DOC = ROOT / "docs" / "errors.md"

MODEL_SRC = '''import casadi as ca

from ftgc_codegen.loop import Loop
from ftgc_codegen.model import Model


def define():
    x1, x2, u = ca.SX.sym("x1"), ca.SX.sym("x2"), ca.SX.sym("u")
    f = ca.vertcat(x2, -x1 + u)
    lp = Loop("demo", {args})
    return Model("{name}", [lp])
'''
# loop-definition rows: the arguments of Loop("demo", ...) in models/<bad>/model.py, then `ftgc-gen list <bad>`
LOOP_ROWS = {
    "loop-f-shape": '[x1, x2], [u], ca.vertcat(x2, -x1 + u, x1), Q=[1, 1], R=[1]',
    "loop-q-shape": '[x1, x2], [u], f, Q=[1, 1, 1], R=[1]',
    "loop-r-shape": '[x1, x2], [u], f, Q=[1, 1], R=[[1, 0], [0, 1]]',
    "loop-unknown-symbol": '[x1, x2], [u], ca.vertcat(x2, ca.SX.sym("w") + u), Q=[1, 1], R=[1]',
    "loop-bias-unhandled": '[x1, x2], [u], ca.vertcat(x2, -x1 + u + 3.0), Q=[1, 1], R=[1], bias=False',
    "loop-q-not-psd": '[x1, x2], [u], f, Q=[[1, 0], [0, -1]], R=[1]',
    "loop-r-not-pd": '[x1, x2], [u], f, Q=[1, 1], R=[-1.0]',
    "loop-missing-q": '[x1, x2], [u], f, R=[1]',
    "loop-missing-r": '[x1, x2], [u], f, Q=[1, 1]',
    "loop-nonfinite-weight": '[x1, x2], [u], f, Q=[float("nan"), 1], R=[1]',
    "loop-weight-not-numbers": '[x1, x2], [u], f, Q=[1, 1], R="one"',
    "loop-state-not-symbol": '["x1", x2], [u], f, Q=[1, 1], R=[1]',
    "loop-track-not-state": '[x1, x2], [u], f, Q=[1, 1, 1], R=[1], track=["speed"]',
}
GTM = "T2_polynomial_aerodatabase.mat"
TRIM = ("trim", "b747", "--alt", "3000", "--speed", "150")
GTM_TRIM = ("trim", "gtm", "--alt", "1000", "--speed", "50")


@dataclass
class Row:
    id: str
    input: str
    message: str
    test: str


def parse_doc(text: str) -> list[Row]:
    rows = []
    for line in text.splitlines():
        if not line.startswith("| ") or line.startswith("| id ") or set(line) <= set("|- "):
            continue
        cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if len(cells) != 4:
            continue
        msg = cells[2]
        if msg.startswith("``") and msg.endswith("``"):
            msg = msg[2:-2].strip()
        rows.append(Row(cells[0].strip("`"), cells[1], msg, cells[3].strip("`")))
    return rows


ROWS = parse_doc(DOC.read_text()) if DOC.exists() else []


def _pattern(message: str, subs: dict[str, str]) -> re.Pattern:
    """{root}, {tmp}: those folders; {hash}: hex digits; any other {name}: a list that grows with the project."""
    out = []
    for p in re.split(r"(\{[a-z]+\})", message):
        if p == "{hash}":
            out.append("[0-9a-f]+")
        elif p in ("{root}", "{tmp}"):
            out.append(re.escape(subs[p[1:-1]]))
        elif re.fullmatch(r"\{[a-z]+\}", p):
            out.append(".+")
        else:
            out.append(re.escape(p))
    return re.compile("".join(out))


def _cli(root: Path, args: tuple[str, ...], env: dict | None = None) -> subprocess.CompletedProcess:
    e = dict(os.environ, PYTHONPATH=str(root), **(env or {}))
    e.pop("FTGC_ROOT", None)
    for k, v in list(e.items()):
        if v is None:
            e.pop(k)
    return subprocess.run([sys.executable, "-m", "ftgc_codegen.cli", *args], cwd=root, env=e, capture_output=True,
                          text=True, timeout=600)


def _one_line(p: subprocess.CompletedProcess) -> str:
    """The user's one line: stderr without argparse's usage block; asserts exit != 0 and no traceback."""
    assert p.returncode != 0, p.stdout
    assert "Traceback" not in p.stderr, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith(("usage:", " "))]
    assert len(lines) == 1, p.stderr
    return lines[0]


def _py(root: Path, code: str) -> str:
    """Run Python in the copy; the last stderr line (the exception as Python prints it)."""
    p = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, timeout=600,
                       env=dict(os.environ, PYTHONPATH=str(root)))
    assert p.returncode != 0, p.stdout
    return p.stderr.strip().splitlines()[-1]


# ---------------------------------------------------------------------------------------------- row inputs
def _loop_row(key: str) -> Callable[[Path, Path], str]:
    def run(root: Path, tmp: Path) -> str:
        name = "bad_" + key.replace("-", "_")
        d = root / "ftgc_codegen" / "models" / name
        d.mkdir(parents=True, exist_ok=True)
        (d / "__init__.py").write_text("")
        (d / "model.py").write_text(MODEL_SRC.format(args=LOOP_ROWS[key], name=name))
        return _one_line(_cli(root, ("list", name)))
    return run


def _gtm(content: Callable[[Path], None] | None, where: str = "file") -> Callable[[Path, Path], str]:
    def run(root: Path, tmp: Path) -> str:
        folder = tmp / "gtm"
        folder.mkdir(exist_ok=True)
        if content is None:
            env = {"FTGC_GTM_DATA": str(tmp / "nowhere")} if where == "missing" else {"FTGC_GTM_DATA": None}
        else:
            content(folder / GTM)
            env = {"FTGC_GTM_DATA": str(folder)}
        return _one_line(_cli(root, GTM_TRIM, env))
    return run


def _fresh_copy(tmp: Path) -> Path:
    return make_copy(tmp / "repo")


def _gen_hand_edit(root: Path, tmp: Path) -> str:
    r = _fresh_copy(tmp)
    c = r / "ftgc_codegen" / "generated" / "ref_scalar" / "ref_scalar_controller.c"
    c.write_text(c.read_text().replace("acc -= ", "acc += "))
    line = _one_line(_cli(r, ("build", "--check", "ref_scalar")))
    return line.replace(str(r), "{ROOT}")


def _gen_manifest_corrupt(root: Path, tmp: Path) -> str:
    r = _fresh_copy(tmp)
    (r / "ftgc_codegen" / "generated" / "ref_scalar" / "manifest.json").write_text('{"files": ')
    return _one_line(_cli(r, ("build", "--check", "ref_scalar"))).replace(str(r), "{ROOT}")


def _gen_file_missing(root: Path, tmp: Path) -> str:
    r = _fresh_copy(tmp)
    (r / "ftgc_codegen" / "generated" / "ref_scalar" / "ref_scalar_cubic_riccati.c").unlink()
    return _one_line(_cli(r, ("build", "--check", "ref_scalar"))).replace(str(r), "{ROOT}")


def _gen_stale_model(root: Path, tmp: Path) -> str:
    r = _fresh_copy(tmp)
    mf = r / "ftgc_codegen" / "models" / "ref_servo" / "model.py"
    mf.write_text(mf.read_text().replace("W2, C, B = 4.0, 0.5, 2.0", "W2, C, B = 4.0, 0.6, 2.0"))
    return _one_line(_cli(r, ("build", "--check", "ref_servo")))


def _load_stale(root: Path, tmp: Path) -> str:
    r = _fresh_copy(tmp)
    mf = r / "ftgc_codegen" / "models" / "ref_scalar" / "model.py"
    mf.write_text(mf.read_text().replace("R_WEIGHT = 1.0", "R_WEIGHT = 3.0"))
    return _py(r, "from ftgc_codegen import load_controller\nload_controller('ref_scalar')")


def _lib_other_sources(root: Path, tmp: Path) -> str:
    r = _fresh_copy(tmp)
    assert _cli(r, ("build", "ref_scalar")).returncode == 0
    old = next((r / "build" / "ref_scalar").glob("*.so"))
    mf = r / "ftgc_codegen" / "models" / "ref_scalar" / "model.py"
    mf.write_text(mf.read_text().replace("Q_WEIGHT = 1.0", "Q_WEIGHT = 2.0"))
    assert _cli(r, ("build", "ref_scalar")).returncode == 0
    new = next(p for p in (r / "build" / "ref_scalar").glob("*.so") if p != old)
    shutil.copy2(old, new)  # a stale library dropped in place of the current one
    return _py(r, "from ftgc_codegen import load_controller\nload_controller('ref_scalar')").replace(str(r), "{ROOT}")


def _runtime(bad: float) -> Callable[[Path, Path], str]:
    def run(root: Path, tmp: Path) -> str:
        from ftgc_codegen.build import build
        from ftgc_codegen.runtime import load_controller

        build("ref_servo")
        ctrl = load_controller("ref_servo")
        ctrl.step([0.1, 0.0, 0.5, 0.7])
        held = ctrl.outputs.copy()
        u = ctrl.step([bad, 0.0, 0.5, 0.7])
        assert np.all(np.isfinite(u)) and np.array_equal(u, held)  # the last finite output is held
        return f"status {ctrl.status}, telemetry pitch.status {ctrl.telemetry['pitch.status']:g}, output held"
    return run


CASES: dict[str, Callable[[Path, Path], str]] = {
    **{k: _loop_row(k) for k in LOOP_ROWS},
    "data-gtm-unset": _gtm(None),
    "data-gtm-missing": _gtm(None, "missing"),
    "data-gtm-truncated": _gtm(lambda p: p.write_bytes(b"MATLAB 5.0 MAT-file" + b"\0" * 1000)),
    "data-gtm-wrong-hash": _gtm(lambda p: p.write_bytes(b"\0" * 1154557)),
    "cli-damage-range": lambda r, t: _one_line(_cli(r, (*TRIM, "--damage", "elevator=2"))),
    "cli-damage-keyword": lambda r, t: _one_line(_cli(r, (*TRIM, "--damage", "wing=0.5"))),
    "cli-damage-syntax": lambda r, t: _one_line(_cli(r, (*TRIM, "--damage", "elevator"))),
    "cli-damage-onset": lambda r, t: _one_line(_cli(r, (*TRIM, "--damage", "rudder=0.5@-2"))),
    "cli-alt-nan": lambda r, t: _one_line(_cli(r, ("trim", "b747", "--alt", "nan", "--speed", "150"))),
    "cli-speed-not-number": lambda r, t: _one_line(_cli(r, ("trim", "b747", "--alt", "3000", "--speed", "abc"))),
    "cli-unknown-model": lambda r, t: _one_line(_cli(r, ("check", "nosuch"))),
    "cli-unknown-loop": lambda r, t: _one_line(_cli(r, ("check", "ref_servo", "noloop"))),
    "cli-unknown-command": lambda r, t: _one_line(_cli(r, ("frobnicate",))),
    "cli-sim-duration": lambda r, t: _one_line(_cli(r, ("sim", "ref-servo-step", "--duration", "-3"))),
    "gen-hand-edit": _gen_hand_edit,
    "gen-manifest-corrupt": _gen_manifest_corrupt,
    "gen-file-missing": _gen_file_missing,
    "gen-stale-model": _gen_stale_model,
    "load-stale": _load_stale,
    "lib-other-sources": _lib_other_sources,
    "runtime-nan-state": _runtime(np.nan),
    "runtime-inf-state": _runtime(np.inf),
}
IN_PROCESS = {"runtime-nan-state", "runtime-inf-state"}


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[str, Path, Path]]:
    """Run every subprocess row once, two at a time (they are independent): id -> (line, root, tmp)."""
    root = make_copy(tmp_path_factory.mktemp("catalogue"))

    def one(key: str) -> tuple[str, tuple[str, Path, Path]]:
        tmp = tmp_path_factory.mktemp(key)
        try:
            return key, (CASES[key](root, tmp), root, tmp)
        except AssertionError as exc:  # reported by the row's own test
            return key, (f"<assertion failed: {exc}>", root, tmp)

    keys = [k for k in CASES if k not in IN_PROCESS]
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 1)) as pool:
        return dict(pool.map(one, keys))


def test_catalogue_has_at_least_15_distinct_rows() -> None:
    assert len(ROWS) >= 15
    assert len({r.id for r in ROWS}) == len(ROWS)
    assert len({r.message for r in ROWS}) >= 15


def test_every_row_names_an_existing_test() -> None:
    ids = {r.id for r in ROWS}
    assert ids == set(CASES), (sorted(ids - set(CASES)), sorted(set(CASES) - ids))
    for r in ROWS:
        assert r.test == f"tests/reliability/test_error_catalogue.py::test_catalogue[{r.id}]", r


@pytest.mark.parametrize("row", ROWS, ids=[r.id for r in ROWS])
def test_catalogue(row: Row, results: dict, tmp_path: Path) -> None:
    if row.id in IN_PROCESS:
        got, root, tmp = CASES[row.id](ROOT, tmp_path), ROOT, tmp_path
    else:
        got, root, tmp = results[row.id]
    got = got.replace("{ROOT}", str(root))
    assert _pattern(row.message, {"root": str(root), "tmp": str(tmp)}).fullmatch(got), (row.message, got)
    assert "\n" not in got
