"""generate -> build -> load: determinism, staleness gate, refusal of edited or mismatched artefacts."""

import filecmp
import shutil
import subprocess

import pytest

from ftgc_codegen.build import diff_generated, include_flags
from ftgc_codegen.codegen import generate
from ftgc_codegen.errors import ManifestMismatch
from ftgc_codegen.manifest import read_manifest
from ftgc_codegen.registry import load_model, model_names

from .repo_copy import make_copy, run_cli


def test_two_generations_are_byte_identical(tmp_path):
    m = load_model("ref_servo")
    a = generate(m, tmp_path / "a" / "ref_servo")
    b = generate(m, tmp_path / "b" / "ref_servo")
    assert [p.name for p in a] == [p.name for p in b]
    for pa, pb in zip(a, b):
        assert filecmp.cmp(pa, pb, shallow=False), pa.name


@pytest.mark.parametrize("model", model_names())
def test_committed_generated_folder_is_current(model):
    assert diff_generated(model) == []


def test_generated_c_compiles_warning_free_with_werror(tmp_path):
    folder = generate(load_model("ref_blend"), tmp_path / "ref_blend")[0].parent
    srcs = sorted(str(p) for p in folder.glob("*.c"))
    inc = include_flags(folder, read_manifest(folder))  # the folder and the hand-written solver it compiles
    cmd = ["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", *inc, "-c", *srcs]
    p = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


SETTINGS_DEMO = """import casadi as ca

from ftgc_codegen.loop import Loop, RiccatiSettings
from ftgc_codegen.model import Model


def define() -> Model:
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    lp = Loop("lag", [x], [u], -x + u, Q=[1], R=[1], riccati=RiccatiSettings(tol=1e-9, max_chord=3, chord_rho=0.05))
    return Model("settings_demo", [lp])
"""


@pytest.fixture()
def user_models(tmp_path):
    """A user's project folder (models/ beside the shipped ones, as `--models DIR` gives it); forgotten after."""
    from ftgc_codegen import registry

    def make(name: str, source: str):
        d = tmp_path / "project" / "models" / name
        d.mkdir(parents=True)
        (d / "model.py").write_text(source)
        registry.use_models(d.parent)
        return registry.load_model(name)

    yield make
    registry.use_models(None)


def test_solver_settings_are_compiled_and_recorded(tmp_path, user_models):
    """A loop's RiccatiSettings become its glue's FTGC_RIC_* macros and its manifest entry; generated/ holds only
    that glue (ftgc_codegen/c/ftgc_riccati.c is compiled from where it is, and listed with its hash)."""
    from ftgc_codegen import paths
    from ftgc_codegen.loop import RiccatiSettings

    folder = tmp_path / "settings_demo"
    generate(user_models("settings_demo", SETTINGS_DEMO), folder)
    glue = (folder / "settings_demo_lag_riccati.c").read_text()
    for line in ("#define FTGC_RIC_MAX_CHORD 3", "#define FTGC_RIC_CHORD_RHO 0.05", '#include "ftgc_riccati.c"'):
        assert line in glue
    assert "#define SETTINGS_DEMO_LAG_CARE_TOL 1e-09" in (folder / "settings_demo_lag_riccati.h").read_text()
    assert len(glue.splitlines()) < 30
    doc = read_manifest(folder)
    assert doc["layout"]["loops"][0]["riccati"] == {**RiccatiSettings().__dict__, "tol": 1e-9, "max_chord": 3,
                                                    "chord_rho": 0.05}
    assert set(doc["layout"]["solver_sources"]) == {"ftgc_codegen/c/ftgc_riccati.c", "ftgc_codegen/c/ftgc_riccati.h"}
    assert not any(p.read_text().count("static int lyap_core") for p in paths.SHIPPED_GENERATED.rglob("*.c"))


def test_c_counts_match_the_manifest():
    """n_in, n_out and n_tel of the generated C say what the manifest lists (out holds n_out + n_tel values)."""
    import ctypes

    from ftgc_codegen.runtime import load_controller

    for model in ("ref_scalar", "b747"):
        ctrl = load_controller(model)
        lib = ctypes.CDLL(str(ctrl.library))
        lay = ctrl.manifest["layout"]
        got = [getattr(lib, f"{model}_{k}")() for k in ("n_in", "n_out", "n_tel")]
        assert got == [len(lay["inputs"]), len(lay["outputs"]), len(lay["telemetry"])], model


@pytest.fixture()
def repo(tmp_path):
    return make_copy(tmp_path)


def test_build_check_fails_after_a_model_change_and_passes_after_rebuild(repo):
    assert run_cli(repo, "build", "--check", "ref_servo").returncode == 0
    mf = repo / "ftgc_codegen" / "models" / "ref_servo" / "model.py"
    mf.write_text(mf.read_text().replace("W2, C, B = 4.0, 0.5, 2.0", "W2, C, B = 4.0, 0.6, 2.0"))
    p = run_cli(repo, "build", "--check", "ref_servo")
    assert p.returncode == 1
    assert "generated/ref_servo/ref_servo_casadi.c differs from what models/ and templates/ produce" in p.stderr
    assert "run `ftgc-gen build ref_servo`" in p.stderr
    assert run_cli(repo, "build", "ref_servo").returncode == 0
    assert run_cli(repo, "build", "--check", "ref_servo").returncode == 0


def test_hand_edited_generated_file_is_refused(repo):
    c = repo / "ftgc_codegen" / "generated" / "ref_scalar" / "ref_scalar_controller.c"
    c.write_text(c.read_text().replace("acc -= ", "acc += "))
    from ftgc_codegen import manifest

    doc = manifest.read_manifest(c.parent)
    with pytest.raises(ManifestMismatch, match="ref_scalar_controller.c differs from manifest.json"):
        manifest.verify_files(c.parent, doc)
    b = run_cli(repo, "build", "--check", "ref_scalar")
    assert b.returncode == 1 and "ref_scalar_controller.c differs" in b.stderr


def test_library_from_other_sources_is_refused(repo):
    assert run_cli(repo, "build", "ref_scalar").returncode == 0
    old = next((repo / "build" / "ref_scalar").glob("*.so"))
    mf = repo / "ftgc_codegen" / "models" / "ref_scalar" / "model.py"
    mf.write_text(mf.read_text().replace("Q_WEIGHT = 1.0", "Q_WEIGHT = 2.0"))
    assert run_cli(repo, "build", "ref_scalar").returncode == 0
    new = [p for p in (repo / "build" / "ref_scalar").glob("*.so") if p != old]
    assert len(new) == 1 and new[0].name != old.name  # content-hash names: never confused
    code = "from ftgc_codegen import load_controller\nload_controller('ref_scalar')\n"
    import os
    import sys

    def load() -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-c", code], cwd=repo, capture_output=True, text=True,
                              env=dict(os.environ, PYTHONPATH=str(repo)))

    shutil.copy2(old, new[0])  # someone drops a stale library in place: its bytes are not the build record's
    p = load()
    assert p.returncode != 0 and "is not the library that was built" in p.stderr
    # the stale library with its own build record: opened, then refused by its compiled-in source hash
    shutil.copy2(old.with_name(old.name + ".sha256"), new[0].with_name(new[0].name + ".sha256"))
    p = load()
    assert p.returncode != 0 and "was built from other sources" in p.stderr


def test_stale_generated_folder_is_refused_at_load(repo):
    mf = repo / "ftgc_codegen" / "models" / "ref_scalar" / "model.py"
    mf.write_text(mf.read_text().replace("R_WEIGHT = 1.0", "R_WEIGHT = 3.0"))
    import os
    import sys

    code = "from ftgc_codegen import load_controller\nload_controller('ref_scalar')\n"
    p = subprocess.run([sys.executable, "-c", code], cwd=repo, capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(repo)))
    assert p.returncode != 0 and "generated/ref_scalar is stale" in p.stderr
