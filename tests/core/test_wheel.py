"""Installable: the wheel (`python -m build`) installed (not editable) into a fresh venv gives a working ftgc-gen
from a folder outside the checkout, and the tutorial runs there against it.

Slow (a wheel build, a venv and a compile of every tutorial step: about a minute): `make test-wheel` runs it, and
CI (.ci/run) does. The fresh venv gets the wheel alone (--no-deps, no index); its dependencies come from this
environment's site-packages through a .pth line, which is not processed as a site folder, so the checkout's own
editable install stays out of it and only the wheel's ftgc_codegen is importable."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from .tutorial_runner import ROOT, run_tutorial

pytestmark = pytest.mark.slow


def _run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=900, **kw)
    assert p.returncode == 0, (cmd, p.stdout[-2000:], p.stderr[-4000:])
    return p


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> dict:
    tmp = tmp_path_factory.mktemp("wheel")
    dist = tmp / "dist"
    _run([sys.executable, "-m", "build", "--wheel", "--no-isolation", "--outdir", str(dist), str(ROOT)])
    (whl,) = dist.glob("ftgc-*.whl")
    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    py = venv / "bin" / "python"
    site = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]).stdout.strip())
    (site / "_ftgc_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "--no-index", str(whl)])
    home = tmp / "home"
    home.mkdir()
    env = dict(os.environ, HOME=str(home), XDG_CACHE_HOME=str(home / ".cache"), PATH=f"{venv / 'bin'}:"
               + os.environ.get("PATH", ""))
    env.pop("PYTHONPATH", None)
    return {"wheel": whl, "venv": venv, "python": str(py), "site": site, "env": env, "tmp": tmp}


def test_wheel_carries_one_package_with_its_data(installed) -> None:
    names = zipfile.ZipFile(installed["wheel"]).namelist()
    tops = {n.split("/")[0] for n in names if not n.split("/")[0].endswith(".dist-info")}
    assert tops == {"ftgc_codegen"}, tops  # no top-level models (or anything else) in site-packages
    for need in ("ftgc_codegen/c/ftgc_riccati.c", "ftgc_codegen/templates/controller.c.j2",
                 "ftgc_codegen/models/b747/data.json", "ftgc_codegen/models/ref_blend/blend.json",
                 "ftgc_codegen/generated/ref_servo/manifest.json", "ftgc_codegen/generated/b747/b747_casadi.c",
                 "ftgc_codegen/plants/data/jsbsim_b747_thrust_map.json", "ftgc_codegen/export/templates/fmu.c.j2"):
        assert need in names, need


def test_installed_cli_flies_a_shipped_model_and_builds_outside_site_packages(installed) -> None:
    work = installed["tmp"] / "elsewhere"
    work.mkdir()
    env = installed["env"]
    ftgc = str(installed["venv"] / "bin" / "ftgc-gen")
    p = _run([str(installed["python"]), "-c", "import ftgc_codegen; print(ftgc_codegen.__file__)"], cwd=work, env=env)
    assert p.stdout.startswith(str(installed["site"])), p.stdout  # the wheel's copy, not the checkout
    _run([ftgc, "build", "--check", "ref_servo"], cwd=work, env=env)  # generated code travelled intact
    p = _run([ftgc, "sim", "ref-servo-step", "--out", "o"], cwd=work, env=env)
    assert (work / "o" / "metrics.json").exists(), p.stdout
    libs = list((Path(env["XDG_CACHE_HOME"]) / "ftgc" / "build" / "ref_servo").glob("libref_servo-*.so"))
    assert libs, "the shipped model's library goes to the user cache"
    assert not list(installed["site"].rglob("*.so")), "nothing compiled into site-packages"
    assert not (installed["site"] / "build").exists() and not (installed["site"] / "models").exists()


def test_tutorial_runs_against_the_installed_wheel(installed) -> None:
    ran = run_tutorial(installed["tmp"] / "pitch_project", [str(installed["venv"] / "bin" / "ftgc-gen")],
                       installed["python"], env=installed["env"])
    assert ran == {"file": 2, "sh": 3, "python": 1}
    assert not list(installed["site"].rglob("tutorial_pitch*")), "the user's model stays in the user's folder"
