"""CI gates (issue 7 item 5): the commands .ci/run runs fail, naming the cause, on a corrupted generated file, a
stale model and a non-stabilizable factorisation.  (Determinism of two builds: tests/core/test_codegen_build.py.)
"""

from __future__ import annotations

from pathlib import Path

import pytest
from core.repo_copy import BAD_MODELS, ROOT, add_model, make_copy, run_cli


def test_ci_runs_test_check_and_sanitize_in_order() -> None:
    lines = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines()]
    makes = [ln for ln in lines if ln.startswith("make ")]
    assert makes[:3] == ["make test", "make check", "make sanitize"], makes
    mk = (ROOT / "Makefile").read_text()
    for target in ("fuzz:", "sanitize: setup werror", "werror:", "check:"):
        assert f"\n{target}" in mk, target


@pytest.fixture()
def repo(tmp_path: Path) -> Path:
    return make_copy(tmp_path)


def test_build_check_over_all_models_names_a_corrupted_generated_file(repo: Path) -> None:
    c = repo / "generated" / "ref_blend" / "ref_blend_coupled_riccati.c"
    raw = bytearray(c.read_bytes())
    raw[len(raw) // 2] ^= 0x01  # one flipped bit, as a bad checkout or disk would leave it
    c.write_bytes(bytes(raw))
    p = run_cli(repo, "build", "--check")  # exactly what `make test` runs
    assert p.returncode == 1 and "Traceback" not in p.stderr
    assert f"{c} differs from manifest.json (edited by hand?)" in p.stderr


def test_build_check_over_all_models_names_a_stale_model(repo: Path) -> None:
    mf = repo / "models" / "ref_scalar" / "model.py"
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
