"""CI gates (issue 7 item 5): the commands .ci/run runs fail, naming the cause, on a corrupted generated file, a
stale model and a non-stabilizable factorisation.  (Determinism of two builds: tests/core/test_codegen_build.py.)
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from core.repo_copy import BAD_MODELS, ROOT, add_model, make_copy, run_cli


def _ci(tmp_path: Path, fail: str) -> tuple[int, list[str]]:
    """Run .ci/run with a `make` that logs its targets and fails on ``fail``: (exit code, targets run)."""
    root = tmp_path / "clone"
    (root / ".ci").mkdir(parents=True)
    shutil.copy2(ROOT / ".ci" / "run", root / ".ci" / "run")
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    log = tmp_path / "make.log"
    shim = bin_ / "make"
    shim.write_text(f'#!/bin/sh\necho "$*" >> {log}\n[ "$*" = "{fail}" ] && exit 1\nexit 0\n')
    shim.chmod(0o755)
    p = subprocess.run(["bash", str(root / ".ci" / "run")], env=dict(os.environ, PATH=f"{bin_}:{os.environ['PATH']}"),
                       capture_output=True, text=True, timeout=60)
    return p.returncode, log.read_text().split("\n")[:-1] if log.exists() else []


def test_ci_runs_test_check_and_sanitize_and_stops_at_the_first_failure(tmp_path: Path) -> None:
    assert _ci(tmp_path / "ok", fail="-") == (0, ["test", "test-wheel", "check", "sanitize"])
    rc, ran = _ci(tmp_path / "bad", fail="check")
    assert rc != 0 and ran == ["test", "test-wheel", "check"]


def test_the_make_targets_run_the_gates_in_order(tmp_path: Path) -> None:
    """What make would run for the CI targets (dependencies resolved by make, not read from the text)."""
    venv = tmp_path / "venv"
    venv.mkdir()
    (venv / ".installed").touch()  # newer than pyproject.toml: no set-up step in the plan
    p = subprocess.run(["make", "-n", "-C", str(ROOT), f"VENV={venv}", "PYTEST_JOBS=-n 2", "test", "check",
                        "sanitize"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    plan = [ln.replace(f"{venv}/bin/", "") for ln in p.stdout.splitlines() if ln.startswith(str(venv))]
    assert plan == ["ruff check ftgc_codegen tests", "ftgc-gen build --check", "pytest -q -n 2", "ftgc-gen check",
                    "python -m ftgc_codegen.fuzz werror", "python -m ftgc_codegen.fuzz sanitize"], plan


@pytest.fixture()
def repo(tmp_path: Path) -> Path:
    return make_copy(tmp_path)


def test_build_check_over_all_models_names_a_corrupted_generated_file(repo: Path) -> None:
    c = repo / "ftgc_codegen" / "generated" / "ref_blend" / "ref_blend_coupled_riccati.c"
    raw = bytearray(c.read_bytes())
    raw[len(raw) // 2] ^= 0x01  # one flipped bit, as a bad checkout or disk would leave it
    c.write_bytes(bytes(raw))
    p = run_cli(repo, "build", "--check")  # exactly what `make test` runs
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert f"{c} differs from manifest.json (edited by hand?)" in p.stderr


def test_build_check_over_all_models_names_a_stale_model(repo: Path) -> None:
    mf = repo / "ftgc_codegen" / "models" / "ref_scalar" / "model.py"
    mf.write_text(mf.read_text().replace("R_WEIGHT = 1.0", "R_WEIGHT = 2.0"))
    p = run_cli(repo, "build", "--check")
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert "generated/ref_scalar/ref_scalar_casadi.c differs from what models/ and templates/ produce" in p.stderr
    assert "run `ftgc-gen build ref_scalar` and commit generated/ref_scalar" in p.stderr


def test_a_new_model_without_generated_code_fails_build_check(repo: Path) -> None:
    add_model(repo, "bad_unstab", BAD_MODELS["bad_unstab"])
    p = run_cli(repo, "build", "--check", "bad_unstab")
    assert p.returncode == 1
    assert "generated/bad_unstab/" in p.stderr and "would be created" in p.stderr


def test_check_names_loop_point_and_condition_of_a_non_stabilizable_factorisation(repo: Path) -> None:
    add_model(repo, "bad_unstab", BAD_MODELS["bad_unstab"])
    listed = run_cli(repo, "list", "--json")
    assert '"bad_unstab"' in listed.stdout  # `make check` (ftgc-gen check, all models) would include it
    p = run_cli(repo, "check", "bad_unstab", "--out", str(repo / "pics"))
    assert p.returncode == 1 and "Traceback" not in p.stderr
    err = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(err) == 1
    assert err[0].startswith("ftgc-gen check: error: loop 'coupled' factorisation 'exact': (A, B) not stabilizable "
                             "at x1=0"), err[0]
