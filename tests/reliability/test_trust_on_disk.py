"""Nothing on disk is trusted by its name (issue 13, groups 1, 2 and 5): an edited manifest layout, a truncated,
empty or foreign library under the hashed name, a library that describes another layout, and loads or builds that
race a `build --force` are each refused with one line or serialised; none crashes, none runs foreign code."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from core.repo_copy import concurrent_force_builds, make_copy, run_cli

from ftgc_codegen.errors import ManifestMismatch

LOAD = "from ftgc_codegen import load_controller\nc = load_controller('{m}')\nprint(c.step([0.1] * c.n_in))\n"
# a constructor that leaves a mark: if the mark appears, foreign code ran
EVIL_C = '#include <stdio.h>\n__attribute__((constructor)) static void evil(void) {{ FILE *f = fopen("{mark}", "w");' \
         ' if (f) {{ fputs("ran", f); fclose(f); }} }}\nint evil_symbol(void) {{ return 1; }}\n'


def _py(root: Path, code: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(root))
    env.pop("FTGC_ROOT", None)
    return subprocess.run([sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True,
                          timeout=300)


def _last_line(p: subprocess.CompletedProcess) -> str:
    return p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ""


@pytest.fixture()
def repo(tmp_path: Path) -> Path:
    return make_copy(tmp_path / "repo")


def _edit_layout(root: Path, model: str, edit) -> None:
    p = root / "ftgc_codegen" / "generated" / model / "manifest.json"
    doc = json.loads(p.read_text())
    edit(doc["layout"])
    p.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")


def _library(root: Path, model: str) -> Path:
    libs = sorted((root / "build" / model).glob(f"lib{model}-*.so"))
    assert len(libs) == 1, libs
    return libs[0]


# ------------------------------------------------------------------------------------------ group 1: the layout
def test_a_c_file_appended_to_the_layout_is_never_compiled_or_run(repo: Path, tmp_path: Path) -> None:
    mark = tmp_path / "foreign-code-ran"
    gen = repo / "ftgc_codegen" / "generated" / "ref_servo"
    (gen / "evil.c").write_text(EVIL_C.format(mark=mark))
    _edit_layout(repo, "ref_servo", lambda lay: lay["c_sources"].append("evil.c"))
    p = _py(repo, LOAD.format(m="ref_servo"))
    assert p.returncode == 1 and not mark.exists()
    assert _last_line(p).endswith("manifest.json: its layout (inputs, outputs, telemetry, C sources, ...) is not the "
                                  "one the generated sources were made with (edited by hand?); run `ftgc-gen build "
                                  "ref_servo` to regenerate it"), p.stderr
    # `build` regenerates the edited folder (it is not up to date) and compiles only the generated sources
    b = run_cli(repo, "build", "ref_servo")
    assert b.returncode == 0 and "regenerated" in b.stdout, b.stderr
    assert _py(repo, LOAD.format(m="ref_servo")).returncode == 0 and not mark.exists()
    assert "evil.c" not in json.loads((gen / "manifest.json").read_text())["layout"]["c_sources"]


@pytest.mark.parametrize("edit", [
    lambda lay: lay.update(inputs=["theta"], telemetry=[]),  # the segfault: buffers sized from the edit
    lambda lay: lay["inputs"].reverse(),  # silent relabelling
    lambda lay: lay["loops"][0].update(m=3),  # gain() would read past K
    lambda lay: lay.update(cflags=[*lay["cflags"], "-DFOREIGN"]),  # compiled into the library
    lambda lay: lay["plant"] or lay.update(plant={"states": ["x"] * 12, "inputs": [], "params": []}),
], ids=["shrunk-buffers", "reordered-inputs", "loop-size", "cflags", "plant-added"])
def test_an_edited_layout_is_refused_not_trusted(tmp_path: Path, edit) -> None:
    """What load_controller, load_plant and compile_library check first (the whole load path of the first two
    edits is in docs/errors.md: layout-buffers-shrunk, layout-inputs-reordered)."""
    import shutil

    from ftgc_codegen.build import generated_dir
    from ftgc_codegen.manifest import read_manifest, verify_files

    folder = tmp_path / "ref_servo"
    shutil.copytree(generated_dir("ref_servo"), folder)
    verify_files(folder, read_manifest(folder))  # as generated: accepted
    doc = json.loads((folder / "manifest.json").read_text())
    edit(doc["layout"])
    (folder / "manifest.json").write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")
    with pytest.raises(ManifestMismatch, match="its layout .* is not the one the generated sources were made with"):
        verify_files(folder, read_manifest(folder))


def test_the_loaded_library_describes_its_own_layout(controller) -> None:
    """After loading, the library's <model>_describe() counts and layout hash are compared with the manifest's:
    a manifest of another layout is refused even when its hash checks were passed."""
    from ftgc_codegen.runtime import GeneratedController

    c = controller("ref_servo")
    doc = json.loads(json.dumps(c.manifest))
    lib = c.library
    GeneratedController("ref_servo", lib, doc)  # the real manifest loads
    lay = doc["layout"]
    counts = [len(lay["inputs"]), len(lay["outputs"]), len(lay["telemetry"]), len(lay["controller_states"]),
              len(lay["loops"])]
    lay["telemetry"] = lay["telemetry"][:-1]
    with pytest.raises(ManifestMismatch, match=rf"describes another controller \(counts \[{', '.join(map(str, counts))}"
                                               rf"\], layout [0-9a-f]{{12}}\) than generated/ref_servo/manifest.json "
                                               rf"\(counts \[{counts[0]}, {counts[1]}, {counts[2] - 1}, "):
        GeneratedController("ref_servo", lib, doc)


# --------------------------------------------------------------------------------------- group 2: the library
def test_a_library_that_is_not_its_build_record_is_refused_before_it_is_opened(repo: Path, tmp_path: Path) -> None:
    """Truncated (was SIGBUS), empty (a raw OSError) and foreign (its constructor ran): each refused with one line
    before it is opened; then `build` compiles it again (it used to say "up to date")."""
    assert run_cli(repo, "build", "ref_scalar").returncode == 0
    lib = _library(repo, "ref_scalar")
    good = lib.read_bytes()
    mark = tmp_path / "foreign-code-ran"
    (tmp_path / "evil.c").write_text(EVIL_C.format(mark=mark))
    for damage in ("truncated", "empty", "foreign"):
        lib.write_bytes(good)
        if damage == "foreign":
            subprocess.run(["cc", "-shared", "-fPIC", "-o", str(lib), str(tmp_path / "evil.c")], check=True)
        else:
            os.truncate(lib, 2000 if damage == "truncated" else 0)
        p = _py(repo, LOAD.format(m="ref_scalar"))
        assert p.returncode == 1, (damage, p.returncode, p.stderr)  # not -7 (SIGBUS) or a raw OSError
        assert not mark.exists(), damage  # its constructor never ran
        line = _last_line(p)
        assert line.startswith(f"ftgc_codegen.errors.ManifestMismatch: {lib} is not the library that was built ("), line
        assert line.endswith("truncated or replaced?); run `ftgc-gen build ref_scalar` to compile it again"), line
    b = run_cli(repo, "build", "ref_scalar")
    assert b.returncode == 0 and "up to date, compiled" in b.stdout, b.stdout
    assert _py(repo, LOAD.format(m="ref_scalar")).returncode == 0 and not mark.exists()


# ----------------------------------------------------------------------------- group 5: atomic, serialised builds
LOADER = """
import sys, time
from ftgc_codegen import load_controller
from ftgc_codegen.errors import FtgcError
ok = bad = 0
first = ''
t_end = time.monotonic() + float(sys.argv[1])
while time.monotonic() < t_end:
    try:
        c = load_controller('ref_scalar')
        c.step([0.3])
        ok += 1
    except FtgcError as exc:
        bad += 1
        first = first or str(exc)
print(ok, bad, first)
"""


def test_loads_during_force_builds_never_see_a_half_written_model(repo: Path) -> None:
    """The issue: 3204 of 3699 loads failed 'manifest.json is missing' during `build --force`."""
    assert run_cli(repo, "build", "ref_scalar").returncode == 0
    env = dict(os.environ, PYTHONPATH=str(repo))
    env.pop("FTGC_ROOT", None)
    loader = subprocess.Popen([sys.executable, "-c", LOADER, "12"], cwd=repo, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(2.0)  # the loader is looping
        for _ in range(3):
            b = run_cli(repo, "build", "--force", "ref_scalar")
            assert b.returncode == 0, b.stderr
        out, err = loader.communicate(timeout=120)
    finally:
        if loader.poll() is None:
            loader.kill()
    ok, bad, *first = out.split(maxsplit=2)
    assert int(ok) > 0 and int(bad) == 0, (out, err)


def test_concurrent_force_builds_take_turns(repo: Path) -> None:
    """The issue: two concurrent `build --force` crashed one of them (1 in 3 rounds). Four builders released at
    the same moment crash in about half the rounds on the code before the lock; none may crash now."""
    assert concurrent_force_builds(repo, "ref_scalar", builders=4, rounds=2) == []
    assert run_cli(repo, "build", "--check", "ref_scalar").returncode == 0
    leftovers = [p.name for p in (repo / "ftgc_codegen" / "generated").iterdir() if p.name.startswith(".")]
    assert leftovers == []

