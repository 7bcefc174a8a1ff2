"""The staleness hash covers what generated code is made from, found from the imports: no more, no less.

Edits are made in a throw-away copy of the repository and judged there by `is_up_to_date` (what `build` and the
loader use); the import walk itself is tested on a small package written for the test.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import casadi
import pytest

from ftgc_codegen import manifest, paths
from ftgc_codegen.build import is_up_to_date
from ftgc_codegen.errors import FtgcError
from ftgc_codegen.registry import model_names

from .repo_copy import make_copy

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

MODELS = model_names()


@pytest.fixture(scope="module")
def repo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return make_copy(tmp_path_factory.mktemp("repo"))


def _up_to_date(root: Path) -> dict[str, bool]:
    code = ("import json\nfrom ftgc_codegen.build import is_up_to_date\nfrom ftgc_codegen.registry import model_names\n"
            "print(json.dumps({m: is_up_to_date(m) for m in model_names()}))\n")
    env = dict(os.environ, PYTHONPATH=str(root))
    env.pop("FTGC_ROOT", None)
    p = subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def _stale_after(repo: Path, rel: str) -> set[str]:
    """Append a comment to one file of the copy; the models that become stale (then undo the edit)."""
    f = repo / rel
    old = f.read_bytes()
    f.write_bytes(old + (b"\n# edited by the staleness test\n" if f.suffix == ".py" else b"\n"))
    try:
        return {m for m, ok in _up_to_date(repo).items() if not ok}
    finally:
        f.write_bytes(old)


def test_the_committed_copy_is_up_to_date(repo: Path) -> None:
    assert _up_to_date(repo) == {m: True for m in MODELS}


def test_editing_guidance_marks_exactly_the_models_that_fly_it_stale(repo: Path) -> None:
    # guidance.py is compiled into the B747 and UAV controllers (uav_ndi builds on the UAV model); GTM and the
    # reference loops do not use it
    assert _stale_after(repo, "ftgc_codegen/guidance.py") == {"b747", "uav", "uav_ndi"}


def test_editing_the_aircraft_library_marks_the_models_that_use_it_stale(repo: Path) -> None:
    # uav_ndi has no aircraft.py of its own: it reaches the library through models/uav
    stale = _stale_after(repo, "ftgc_codegen/aircraft/trim.py")
    assert "uav_ndi" in stale and "uav" in stale and "ref_scalar" not in stale
    assert _stale_after(repo, "ftgc_codegen/aircraft/wind_frame.py") == {"b747"}  # only B747 writes wind-axis loops


def test_editing_a_model_data_file_marks_it_and_its_dependants_stale(repo: Path) -> None:
    assert _stale_after(repo, "ftgc_codegen/models/uav/data.json") == {"uav", "uav_ndi"}


def test_editing_the_solver_or_a_template_marks_every_model_stale(repo: Path) -> None:
    assert _stale_after(repo, "ftgc_codegen/c/ftgc_riccati.c") == set(MODELS)
    assert _stale_after(repo, "ftgc_codegen/templates/riccati.c.j2") == set(MODELS)


def test_files_that_do_not_shape_generated_code_are_not_inputs(repo: Path) -> None:
    assert _stale_after(repo, "ftgc_codegen/runtime.py") == set()
    assert _stale_after(repo, "ftgc_codegen/checks.py") == set()  # build reads recorded blend weights
    assert _stale_after(repo, "ftgc_codegen/models/gtm/README.md") == set()


def test_manifest_records_the_inputs_and_says_what_changed() -> None:
    doc = manifest.read_manifest(paths.SHIPPED_GENERATED / "b747")
    assert "ftgc_codegen/guidance.py" in doc["inputs"] and "ftgc_codegen/models/b747/data.json" in doc["inputs"]
    assert manifest.input_hash("b747", doc["inputs"]) == doc["source_hash"]
    edited = dict(doc, inputs=dict(doc["inputs"], **{"ftgc_codegen/guidance.py": "0" * 64}))
    assert manifest.changed_inputs("b747", edited) == ["ftgc_codegen/guidance.py"]


def test_import_walk_follows_every_kind_of_import(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    files = {
        "pkg/__init__.py": "FACE = 1\n",
        "pkg/a.py": "import os\nfrom .b import x\nimport pkg.c\nfrom . import sub\n\ndef f():\n    from .d import y\n",
        "pkg/b.py": "from pkg import FACE\nx = FACE\n",
        "pkg/c.py": "import numpy\n",
        "pkg/d.py": "from .sub.e import z\n",
        "pkg/sub/__init__.py": "",
        "pkg/sub/e.py": "from ..f import w\n",
        "pkg/f.py": "w = 1\n",
        "pkg/unused.py": "",
    }
    for rel, text in files.items():
        (tmp_path / rel).write_text(text)
    # the walk follows the folders it is told are code (the toolchain, a user's models): here only the made-up one
    monkeypatch.setattr(manifest, "_roots", lambda: [("pkg", pkg)])
    got = {p.relative_to(tmp_path).as_posix() for p in manifest.imported_files([pkg / "a.py"])}
    assert got == {"pkg/a.py", "pkg/b.py", "pkg/__init__.py", "pkg/c.py", "pkg/d.py", "pkg/sub/__init__.py",
                   "pkg/sub/e.py", "pkg/f.py"}


# ---------------------------------------------------------------------------------------------- CasADi
def test_casadi_is_pinned_to_the_version_generated_code_is_made_with() -> None:
    deps = tomllib.loads((paths.ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    spec = [d.replace(" ", "") for d in deps if re.match(r"casadi\b", d)]
    assert spec == [f"casadi=={manifest.CASADI_VERSION}"]  # pip cannot install another CasADi beside ftgc
    for m in MODELS:
        assert manifest.read_manifest(paths.SHIPPED_GENERATED / m)["casadi_version"] == manifest.CASADI_VERSION


def test_another_casadi_does_not_make_committed_code_stale(monkeypatch: pytest.MonkeyPatch) -> None:
    from ftgc_codegen import load_controller

    monkeypatch.setattr(casadi, "__version__", "3.6.0")
    assert is_up_to_date("ref_scalar")
    ctrl = load_controller("ref_scalar")  # loading compiles C only; CasADi is not involved
    assert ctrl.step([0.0] * ctrl.n_in).shape == (ctrl.n_out,) and ctrl.status >= 0


def test_generation_refuses_another_casadi(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from ftgc_codegen.codegen import generate
    from ftgc_codegen.registry import load_model

    monkeypatch.setattr(casadi, "__version__", "3.6.0")
    v = re.escape(manifest.CASADI_VERSION)
    with pytest.raises(FtgcError, match=rf"made with CasADi {v} .* has 3\.6\.0; run `pip install casadi=={v}`"):
        generate(load_model("ref_scalar"), tmp_path / "ref_scalar")
    assert not (tmp_path / "ref_scalar" / "manifest.json").exists()
