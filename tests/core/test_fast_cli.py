"""The fast command line (issue 16): what --help and list import, list from the manifests equal to list from the
models, the CSV written in one call equal to the csv module's, sim --no-plots, the plot process."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from .repo_copy import ROOT

HEAVY = ("numpy", "casadi", "scipy", "sympy", "matplotlib", "jinja2", "ftgc_codegen.scenarios", "ftgc_codegen.runtime")


def imported_by(*argv: str) -> set[str]:
    code = ("import sys, io, contextlib\nfrom ftgc_codegen.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    try:\n        main(sys.argv[1:])\n    except SystemExit:\n        pass\n"
            "print('\\n'.join(sorted(sys.modules)))")
    p = subprocess.run([sys.executable, "-c", code, *argv], cwd=ROOT, capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert p.returncode == 0, p.stderr
    return set(p.stdout.split())


@pytest.mark.parametrize("argv", [("--help",), ("list",), ("list", "b747", "--json"), ("sim", "--help"),
                                  ("trim", "--help")])
def test_help_and_list_import_nothing_heavy(argv):
    from ftgc_codegen.build import build
    from ftgc_codegen.registry import model_names

    if argv[0] == "list":
        for m in model_names() if len(argv) == 1 else argv[1:2]:
            build(m)  # list reads an up-to-date manifest; a stale one falls back to the model (and CasADi)
    mods = imported_by(*argv)
    heavy = sorted(m for m in mods if any(m == h or m.startswith(h + ".") for h in HEAVY))
    if argv[0] == "sim":  # sim's options come from the disturbance module (numpy), nothing else heavy
        heavy = [m for m in heavy if not m.startswith("numpy")]
    assert not heavy, heavy


def test_list_from_manifests_equals_list_from_models():
    """The manifest's listing (written at generation) against the model loaded now, for every model."""
    from ftgc_codegen.build import build, generated_dir
    from ftgc_codegen.codegen import listing
    from ftgc_codegen.commands.list import model_entry
    from ftgc_codegen.registry import load_model, model_names

    for name in model_names():
        build(name)
        fast = model_entry(name)
        m = load_model(name)
        slow = json.loads(json.dumps({"name": name, **listing(m), "interface": m.interface.to_dict()}))
        assert fast == slow, name
        assert (generated_dir(name) / "manifest.json").exists()


def test_list_of_a_stale_model_loads_it(tmp_path, monkeypatch):
    """A manifest whose source hash differs (models/ edited since) is not trusted: the model is loaded."""
    from ftgc_codegen import build
    from ftgc_codegen.commands import list as list_cmd

    folder = tmp_path / "generated" / "ref_servo"
    folder.mkdir(parents=True)
    doc = json.loads((build.generated_dir("ref_servo") / "manifest.json").read_text())
    doc["source_hash"] = "0" * 64
    doc["layout"]["listing"]["description"] = "stale"
    (folder / "manifest.json").write_text(json.dumps(doc))
    monkeypatch.setattr(build, "generated_dir", lambda m: tmp_path / "generated" / m)
    assert list_cmd.model_entry("ref_servo")["description"] != "stale"


def test_casadi_import_is_lazy_in_manifest():
    """Checking staleness (list) needs no CasADi: manifest imports it only to check the pinned version."""
    code = "import sys, ftgc_codegen.manifest as m; m.input_hash('ref_servo'); print('casadi' in sys.modules)"
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "False"


def test_scenario_index_is_the_registry():
    from ftgc_codegen.scenario_index import names
    from ftgc_codegen.scenarios import load_all

    # the shipped model folders' scenarios (tests may register throw-away ones in this process)
    builtin = sorted(n for n, s in load_all().items() if s.run.__module__.startswith("ftgc_codegen.models."))
    assert names() == builtin
    assert "b747-engine-separation" in builtin and "gtm-trim" in builtin


def test_scenario_index_reads_a_users_models_folder(tmp_path):
    """A scenario a user's model folder registers is listed (read from its source, not imported); a name that is
    not a literal sends the index to the registry."""
    from ftgc_codegen.registry import use_models
    from ftgc_codegen.scenario_index import literal_names, names

    d = tmp_path / "models" / "demo"
    d.mkdir(parents=True)
    (d / "model.py").write_text("raise RuntimeError('the index must not import the model')\n")
    (d / "scenarios.py").write_text("from ftgc_codegen.scenarios.base import Scenario, register\n"
                                    "register(Scenario('demo-hop', 'a hop', None, 1.0))\n")
    try:
        use_models(tmp_path / "models")
        assert "demo-hop" in names() and "b747-approach" in names()
    finally:
        use_models(None)
    (d / "scenarios.py").write_text("NAME = 'x'\nregister(Scenario(NAME, 'a hop', None, 1.0))\n")
    assert literal_names(d / "scenarios.py") is None


def test_csv_in_one_call_is_the_csv_modules(tmp_path):
    from ftgc_codegen.scenarios.base import write_csv

    rng = np.random.default_rng(3)
    series = {"t_s": np.arange(50) * 0.02, "x": rng.standard_normal(50) * 1e6, "tiny": rng.standard_normal(50) * 1e-9,
              "n": np.arange(50), "z": np.r_[np.zeros(25), -np.zeros(25)], "nan": np.r_[np.nan, np.inf, np.ones(48)]}
    write_csv(tmp_path / "a.csv", series)
    with open(tmp_path / "b.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(series))
        for k in range(50):
            w.writerow([f"{series[c][k]:.10g}" for c in series])
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def cli(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "ftgc_codegen.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def test_sim_no_plots(tmp_path):
    p = cli("sim", "ref-servo-step", "--duration", "4", "--out", str(tmp_path), "--no-plots")
    assert p.returncode == 0, p.stderr
    assert sorted(f.name for f in tmp_path.iterdir()) == ["metrics.json", "run.json", "timeseries.csv"]


def test_plot_process_draws_what_render_draws(tmp_path):
    from ftgc_codegen.plots import PlotProcess, render
    from ftgc_codegen.scenarios.base import SimResult

    t = np.linspace(0, 10, 200)
    res = SimResult({"t_s": t, "a": np.sin(t), "a_cmd": np.cos(t), "xe": t * 10, "ye": 0 * t, "h": 100 - t},
                    {}, [{"file": "a.png", "title": "A", "y": ["a", "a_cmd"], "ylabel": "a"},
                         {"file": "b.png", "title": "B", "y": ["a"], "ylabel": "a"}], trajectory=("xe", "ye", "h"))
    from ftgc_codegen.plots import plot_job

    with PlotProcess(n=2) as pp:
        pp.submit(plot_job("demo", res, tmp_path / "proc"))
        files = pp.wait()
    here = render(plot_job("demo", res, tmp_path / "here"))
    assert sorted(f.name for f in files) == sorted(f.name for f in here) == ["a.png", "b.png", "trajectory.png"]
    for f in here:  # the same drawing (PNG bytes can differ only in metadata)
        assert abs(f.stat().st_size - (tmp_path / "proc" / f.name).stat().st_size) < 0.02 * f.stat().st_size


def test_plot_process_failure_is_one_error(tmp_path):
    from ftgc_codegen.errors import FtgcError
    from ftgc_codegen.plots import PlotProcess

    with PlotProcess() as pp:
        pp.submit({"name": "x", "out": str(tmp_path), "figures": [{"file": "a.png", "title": "", "y": ["missing"],
                                                                    "ylabel": ""}],
                   "trajectory": None, "series": {"t_s": np.zeros(3)}})
        with pytest.raises(FtgcError, match="the plot process failed: KeyError: 'missing'"):
            pp.wait()
    with PlotProcess() as pp:  # leaving the block before submitting: the process is stopped, not left running
        proc = pp._procs[0]
    assert proc.poll() is not None
    assert not list(Path(tmp_path).glob("*.png"))
