"""The CLI as a new user meets it: --json documents, one-line errors, the README's snippet."""

import json
import os
import re
import subprocess
import sys

import pytest

from .repo_copy import ROOT


def cli(*args):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "ftgc_codegen.cli", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)


def test_list_json_names_models_and_loops():
    p = cli("list", "--json")
    assert p.returncode == 0
    doc = json.loads(p.stdout)
    names = {m["name"] for m in doc["models"]}
    assert {"ref_blend", "ref_scalar", "ref_servo"} <= names
    servo = next(m for m in doc["models"] if m["name"] == "ref_servo")
    assert servo["loops"][0]["tracked"] == ["theta"] and servo["loops"][0]["bias_state_z"] is True
    assert "ref-servo-step" in doc["scenarios"]


def test_check_json_is_one_document_with_margins():
    p = cli("check", "ref_servo", "--json", "--out", "out/test-check")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    rep = doc["reports"][0]
    assert doc["passed"] and rep["stabilizability_margin_min"]["value"] > 0
    assert set(rep["stabilizability_margin_min"]["point"]) == {"theta", "q", "u", "d"}


@pytest.mark.parametrize("args, message", [
    (("check", "nosuch"), "unknown model 'nosuch'; known models:"),
    (("check", "ref_servo", "noloop"), "model 'ref_servo' has no loop 'noloop'; loops: pitch"),
    (("build", "nosuch"), "unknown model 'nosuch'"),
    (("sim", "nosuch"), "unknown scenario 'nosuch'; scenarios:"),
    (("sim", "ref-servo-step", "--duration", "-3"), "argument --duration: must be in [1, 3600] s"),
    (("frobnicate",), "invalid choice: 'frobnicate'"),
    (("sim", "gtm-trim", "--gtm-data", "/nonexistent/gtm"), "--gtm-data /nonexistent/gtm: no "
                                                             "T2_polynomial_aerodatabase.mat there"),
])
def test_bad_arguments_give_one_line_and_nonzero_exit(args, message):
    p = cli(*args)
    assert p.returncode != 0
    assert message in p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith("usage:")
             and not ln.startswith(" ")]
    assert len(lines) == 1, p.stderr
    assert "Traceback" not in p.stderr


def test_readme_snippet_runs():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Five lines.*?```python\n(.*?)```", text, re.S).group(1)
    assert len([ln for ln in block.splitlines() if ln.strip()]) == 5
    p = subprocess.run([sys.executable, "-c", block], cwd=ROOT, capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert p.returncode == 0, p.stderr
    assert "['theta', 'q', 'ref_theta', 'd'] -> ['u']" in p.stdout


def test_sim_writes_all_outputs(tmp_path):
    p = cli("sim", "ref-servo-step", "--duration", "8", "--out", str(tmp_path), "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert abs(doc["metrics"]["theta_final_error_rad"]) < 1e-3
    for f in ("timeseries.csv", "metrics.json", "run.json", "theta.png", "control.png"):
        assert (tmp_path / f).exists()
