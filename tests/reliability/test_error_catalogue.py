"""The error catalogue (docs/errors.md): every row's input produces exactly the row's one-line message.

docs/errors.md is the single source of the expected messages: this file parses its table, runs each row's input
(CLI rows in a throw-away repository copy, in parallel; runtime rows in-process) and compares the whole line.
Placeholders in the table: {root} = the repository (copy) the command ran in, {tmp} = a temporary folder,
{hash} = hex digits, any other {name} = a list that grows with the project (models, commands, keywords).
CLI rows also assert a non-zero exit and no traceback.
"""

from __future__ import annotations

import json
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
    shutil.copy2(old, new)  # a stale library dropped in place of the current one, with its build record
    shutil.copy2(old.with_name(old.name + ".sha256"), new.with_name(new.name + ".sha256"))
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


# ------------------------------------------------------------------------- issue 13: trust nothing on disk
LOAD_SERVO = "from ftgc_codegen import load_controller\nload_controller('ref_servo')"
LOAD_SCALAR = "from ftgc_codegen import load_controller\nload_controller('ref_scalar')"
EVIL_C = ('#include <stdio.h>\n__attribute__((constructor)) static void evil(void) {{ FILE *f = fopen("{mark}", "w");'
          ' if (f) fclose(f); }}\n')


def _layout_edit(edit: Callable[[dict, Path], None]) -> Callable[[Path, Path], str]:
    def run(root: Path, tmp: Path) -> str:
        r = _fresh_copy(tmp)
        p = r / "ftgc_codegen" / "generated" / "ref_servo" / "manifest.json"
        doc = json.loads(p.read_text())
        edit(doc["layout"], r)
        p.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")
        return _py(r, LOAD_SERVO).replace(str(r), "{ROOT}")
    return run


def _add_evil_source(lay: dict, r: Path) -> None:
    (r / "ftgc_codegen" / "generated" / "ref_servo" / "evil.c").write_text(EVIL_C.format(mark=r / "foreign-code-ran"))
    lay["c_sources"].append("evil.c")


def _lib_damaged(how: str) -> Callable[[Path, Path], str]:
    def run(root: Path, tmp: Path) -> str:
        r = _fresh_copy(tmp)
        assert _cli(r, ("build", "ref_scalar")).returncode == 0
        lib = next((r / "build" / "ref_scalar").glob("*.so"))
        mark = tmp / "foreign-code-ran"
        if how in ("truncated", "empty"):
            os.truncate(lib, 2000 if how == "truncated" else 0)
        elif how == "foreign":
            (tmp / "evil.c").write_text(EVIL_C.format(mark=mark))
            subprocess.run(["cc", "-shared", "-fPIC", "-o", str(lib), str(tmp / "evil.c")], check=True)
        else:
            lib.with_name(lib.name + ".sha256").unlink()
        line = _py(r, LOAD_SCALAR)
        assert not mark.exists(), "the foreign library's constructor ran"
        return line.replace(str(r), "{ROOT}")
    return run


def _api(call: Callable[[], object]) -> Callable[[Path, Path], str]:
    """A Python API row, in this process: the exception as Python would print its last line."""
    def run(root: Path, tmp: Path) -> str:
        from ftgc_codegen.errors import FtgcError

        try:
            call()
        except FtgcError as exc:
            return f"{type(exc).__module__}.{type(exc).__name__}: {exc}"
        raise AssertionError("no error")
    return run


def _servo():  # -> GeneratedController
    from ftgc_codegen.build import build
    from ftgc_codegen.runtime import load_controller

    build("ref_servo")
    return load_controller("ref_servo")


def _load(name: str) -> Callable[[], object]:
    def call() -> object:
        from ftgc_codegen.runtime import load_controller

        return load_controller(name)
    return call


SMOKE_TEXT = (ROOT / "campaigns" / "smoke.toml").read_text() if (ROOT / "campaigns" / "smoke.toml").exists() else ""
SMOKE_SUCCESS = next((ln for ln in SMOKE_TEXT.splitlines() if ln.startswith("success = ")), "")
SERVO_CAMPAIGN = """[campaign]
name = "servo"
scenario = "ref-servo-step"
duration_s = 2.0
success = "status_min >= 0"
[parameters]
d = {d}
[report]
worst_by = "{worst_by}"
"""


def _campaign_file(text: str, *extra: str, encoding: str = "utf-8") -> Callable[[Path, Path], str]:
    def run(root: Path, tmp: Path) -> str:
        f = tmp / "c.toml"
        f.write_bytes(text.encode(encoding))
        return _one_line(_cli(root, ("campaign", str(f), "--out", str(tmp / "out"), "--no-progress", *extra)))
    return run


def _smoke(old: str, new: str) -> Callable[[Path, Path], str]:
    assert not SMOKE_TEXT or old in SMOKE_TEXT, old
    return _campaign_file(SMOKE_TEXT.replace(old, new, 1))


def _campaign_store(fill: Callable[[Path], None]) -> Callable[[Path, Path], str]:
    """campaigns/smoke.toml --report-only over an output folder prepared by ``fill`` (nothing is flown)."""
    def run(root: Path, tmp: Path) -> str:
        fill(tmp / "out")
        f = tmp / "smoke.toml"
        f.write_text(SMOKE_TEXT)
        return _one_line(_cli(root, ("campaign", str(f), "--out", str(tmp / "out"), "--report-only")))
    return run


def _corrupt_results(out: Path) -> None:
    from core.corrupt import silent_flip

    from ftgc_codegen.campaign import ResultStore

    s = ResultStore(out)
    s.append([{"key": f"k{i}", "campaign": "smoke", "run_error": "", "m.x": 0.34 + 0.01 * i} for i in range(8)])
    s.consolidate()
    silent_flip(s.results, "m.x")


def _foreign_part(out: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    (out / "parts").mkdir(parents=True)
    pq.write_table(pa.table({"x": [1.0]}), out / "parts" / "part-1.parquet")


def _other_campaign(out: Path) -> None:
    from ftgc_codegen.campaign import ResultStore

    ResultStore(out).append([{"key": "0123456789abcdef", "campaign": "first", "run_error": ""}])


def _sim_out(prepare: Callable[[Path], Path]) -> Callable[[Path, Path], str]:
    def run(root: Path, tmp: Path) -> str:
        out = prepare(tmp)
        return _one_line(_cli(root, ("sim", "ref-servo-step", "--duration", "1", "--out", str(out))))
    return run


def _a_file(tmp: Path) -> Path:
    (tmp / "afile").write_text("not a folder")
    return tmp / "afile"


def _foreign_files(tmp: Path) -> Path:
    (tmp / "mine").mkdir()
    (tmp / "mine" / "notes.txt").write_text("mine")
    return tmp / "mine"


# behaviour rows (no error): what now happens where the issue saw cross-talk, races, stale files or injection
def _threads(root: Path, tmp: Path) -> str:
    import threading

    from ftgc_codegen.build import build
    from ftgc_codegen.runtime import load_controller

    build("ref_scalar")
    c = load_controller("ref_scalar")
    xs = [0.1, -0.5, 0.9, 1.7]
    want = [-x * ((1 - x * x) + np.sqrt((1 - x * x) ** 2 + 1.0)) for x in xs]  # u*(x), q = r = 1
    wrong = [0] * 4

    def body(i: int) -> None:
        for _ in range(20_000):
            wrong[i] += abs(c.step([xs[i]])[0] - want[i]) > 1e-8

    ts = [threading.Thread(target=body, args=(i,)) for i in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return f"{sum(wrong)} of 80000 outputs belong to another thread's input"


def _lock_race(root: Path, tmp: Path) -> str:
    import threading
    import time

    from ftgc_codegen.campaign.adapter import CampaignError
    from ftgc_codegen.campaign.store import FolderLock

    twice = 0
    for _ in range(60):
        (tmp / ".campaign.lock").write_text("999999999")  # a stale lock: its owner is gone
        start, wins = threading.Barrier(2), []

        def contend(start: threading.Barrier = start, wins: list = wins) -> None:
            start.wait()
            try:
                with FolderLock(tmp):
                    wins.append(1)
                    time.sleep(0.01)
            except CampaignError:
                pass

        ts = [threading.Thread(target=contend) for _ in range(2)]
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        twice += len(wins) > 1
    return f"two starts at once on a stale lock took it twice in {twice} of 60 trials"


def _force_builds(root: Path, tmp: Path) -> str:
    from core.repo_copy import concurrent_force_builds

    r = _fresh_copy(tmp)
    crashed = concurrent_force_builds(r, "ref_scalar", builders=4, rounds=1)
    check = _cli(r, ("build", "--check", "ref_scalar")).returncode
    return f"four builds at once: {len(crashed)} crashed; build --check exit {check}"


def _cluster(root: Path, tmp: Path) -> str:
    from dask.distributed import Client

    from ftgc_codegen.campaign.runner import _client

    client, cluster = _client(None, 1, 15.0)
    try:
        try:
            with Client(cluster.scheduler_address, timeout="5s") as c:
                c.submit(sum, [1, 2]).result(timeout=10)
            other = "attached"
        except Exception as exc:  # noqa: BLE001
            other = f"refused ({type(exc).__name__})"
        return f"{cluster.scheduler_address.split(':')[0]} cluster; a client without its credentials: {other}"
    finally:
        client.close()
        cluster.close()


def _rerun_quoted(root: Path, tmp: Path) -> str:
    from ftgc_codegen.campaign import from_dict
    from ftgc_codegen.scenarios.base import Scenario, SimResult, register

    register(Scenario("catalogue-test-mode", "test only", lambda duration_s=1.0, mode="a": SimResult({}, {}), 1.0,
                      accepts=("mode",), defaults={"mode": "a"}))
    c = from_dict({"campaign": {"name": "q", "scenario": "catalogue-test-mode", "success": "true"},
                   "parameters": {"mode": ["a", "b"]}}, Path("my dir/c $(id).toml"))
    return c.rerun_command(c.runs[0])


def _sim_twice(root: Path, tmp: Path) -> str:
    out = tmp / "out"
    files = []
    for name in ("ref-servo-step", "uav-glideslope"):
        p = _cli(root, ("sim", name, "--duration", "1", "--out", str(out)))
        assert p.returncode == 0, p.stderr
        files.append(json.loads((out / "run.json").read_text())["files"])
    first_only = sorted(set(files[0]) - set(files[1]))
    left = sorted(q.name for q in out.iterdir() if q.name in first_only)
    assert sorted(q.name for q in out.iterdir()) == sorted(files[1])
    return f"of the first run's own files ({', '.join(first_only)}) left beside the second's: {len(left)}"


def _sim_short(root: Path, tmp: Path) -> str:
    p = _cli(root, ("sim", "ref-servo-step", "--duration", "1", "--out", str(tmp / "out")))
    return f"exit {p.returncode}, {len(p.stderr.strip().splitlines())} lines on stderr"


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
    # issue 13
    "layout-c-source-added": _layout_edit(_add_evil_source),
    "layout-buffers-shrunk": _layout_edit(lambda lay, r: lay.update(inputs=["theta"], telemetry=[])),
    "layout-inputs-reordered": _layout_edit(lambda lay, r: lay["inputs"].reverse()),
    "lib-truncated": _lib_damaged("truncated"),
    "lib-empty": _lib_damaged("empty"),
    "lib-foreign": _lib_damaged("foreign"),
    "lib-no-record": _lib_damaged("no-record"),
    "load-name-path": _api(_load("../models/ref_servo")),
    "load-name-absolute": _api(_load("/tmp/ref_servo")),
    "load-name-empty": _api(_load("")),
    "step-complex": _api(lambda: _servo().step([0.1 + 1j, 0.0, 0.5, 0.7])),
    "step-text": _api(lambda: _servo().step("1234")),
    "gain-unknown-loop": _api(lambda: _servo().gain("nope")),
    "gain-bad-index": _api(lambda: _servo().gain(99)),
    "runtime-threads": _threads,
    "build-concurrent-force": _force_builds,
    "campaign-cluster-tls": _cluster,
    "campaign-lock-race": _lock_race,
    "campaign-scheduler-address": lambda r, t: _one_line(_cli(r, ("campaign", str(ROOT / "campaigns" / "smoke.toml"),
                                                                  "--scheduler", "notanaddress"))),
    "campaign-results-corrupt": _campaign_store(_corrupt_results),
    "campaign-results-foreign": _campaign_store(_foreign_part),
    "campaign-out-other-campaign": _campaign_store(_other_campaign),
    "criteria-text-arithmetic": _smoke(SMOKE_SUCCESS, 'success = "\'ab\'*99999999999999 == \'c\'"'),
    "criteria-too-deep": _smoke(SMOKE_SUCCESS, 'success = "' + "-" * 1990 + 'x<1"'),
    "campaign-toml-utf16": _campaign_file(SMOKE_TEXT, encoding="utf-16"),
    "campaign-duration-huge": _smoke("duration_s = 35.0", "duration_s = 1e308"),
    "campaign-param-not-number": _smoke("elevator = [1.0, 0.5]", 'elevator = ["half", 1.0]'),
    "campaign-argument-not-number": _campaign_file(SERVO_CAMPAIGN.format(d='["x"]', worst_by="u_final")),
    "campaign-out-file": lambda r, t: _one_line(_cli(r, ("campaign", str(ROOT / "campaigns" / "smoke.toml"),
                                                         "--out", str(_a_file(t))))),
    "campaign-report-typo": _campaign_file(SERVO_CAMPAIGN.format(d="[0.5]", worst_by="theta_eror"), "--workers", "1"),
    "campaign-rerun-quoted": _rerun_quoted,
    "cli-sim-duration-inf": lambda r, t: _one_line(_cli(r, ("sim", "ref-servo-step", "--duration", "inf"))),
    "cli-sim-duration-huge": lambda r, t: _one_line(_cli(r, ("sim", "ref-servo-step", "--duration", "1e308"))),
    "cli-sim-duration-long": lambda r, t: _one_line(_cli(r, ("sim", "ref-servo-step", "--duration", "1e7"))),
    "cli-sim-duration-short": lambda r, t: _one_line(_cli(r, ("sim", "ref-servo-step", "--duration", "1e-9"))),
    "cli-sim-short-run": _sim_short,
    "cli-trim-speed-huge": lambda r, t: _one_line(_cli(r, ("trim", "b747", "--alt", "3000", "--speed", "1e308"))),
    "cli-sim-out-file": _sim_out(_a_file),
    "cli-sim-out-readonly": _sim_out(lambda t: Path("/sys/ftgc-out")),
    "cli-sim-out-long-name": _sim_out(lambda t: t / ("x" * 300)),
    "cli-sim-out-foreign-files": _sim_out(_foreign_files),
    "cli-sim-out-stale": _sim_twice,
    "damage-stuck-twice": lambda r, t: _one_line(_cli(r, (*TRIM, "--damage", "rudder=stuck:2deg, rudder=stuck:max"))),
    "damage-key-twice": lambda r, t: _one_line(_cli(r, (*TRIM, "--damage", "rudder=0.5, rudder=0.7"))),
    "damage-stuck-overflow": lambda r, t: _one_line(_cli(r, (*TRIM, "--damage", "rudder=stuck:1e400deg"))),
    "damage-stuck-range": lambda r, t: _one_line(_cli(r, (*TRIM, "--damage", "rudder=stuck:90deg"))),
    "damage-underscore": lambda r, t: _one_line(_cli(r, (*TRIM, "--damage", "aero=1_000"))),
    "damage-gtm-case": lambda r, t: _one_line(_cli(r, (*GTM_TRIM, "--damage", "case=99"))),
    "damage-gtm-case-float": lambda r, t: _one_line(_cli(r, (*GTM_TRIM, "--damage", "case=1e20"))),
}
IN_PROCESS = {"runtime-nan-state", "runtime-inf-state", "load-name-path", "load-name-absolute", "load-name-empty",
              "step-complex", "step-text", "gain-unknown-loop", "gain-bad-index", "runtime-threads",
              "campaign-cluster-tls", "campaign-lock-race", "campaign-rerun-quoted"}


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[str, Path, Path]]:
    """Run every subprocess row once, two at a time (they are independent): id -> (line, root, tmp)."""
    root = make_copy(tmp_path_factory.mktemp("catalogue"))

    def one(key: str) -> tuple[str, tuple[str, Path, Path]]:
        tmp = tmp_path_factory.mktemp(key)
        try:
            return key, (CASES[key](root, tmp), root, tmp)
        except Exception as exc:  # reported by the row's own test, not by the fixture (which would fail them all)
            return key, (f"<{type(exc).__name__}: {exc}>", root, tmp)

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


NEEDS_GTM_DATA = {"damage-gtm-case", "damage-gtm-case-float"}


@pytest.mark.parametrize("row", ROWS, ids=[r.id for r in ROWS])
def test_catalogue(row: Row, results: dict, tmp_path: Path) -> None:
    if row.id in NEEDS_GTM_DATA:
        import os

        from ftgc_codegen.models.gtm.data import find_path

        if find_path(os.environ.get("FTGC_GTM_DATA")) is None:  # the case check needs the GTM aircraft, i.e. data
            pytest.skip("NASA's GTM database not found (set FTGC_GTM_DATA)")
    if row.id in IN_PROCESS:
        got, root, tmp = CASES[row.id](ROOT, tmp_path), ROOT, tmp_path
    else:
        got, root, tmp = results[row.id]
    got = got.replace("{ROOT}", str(root))
    assert _pattern(row.message, {"root": str(root), "tmp": str(tmp)}).fullmatch(got), (row.message, got)
    assert "\n" not in got
