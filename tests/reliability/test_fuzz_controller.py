"""Fuzzing the generated controller steps (issue 7.1) and showing that the sanitizer gate bites (issue 7.2).

Every model under generated/ is driven by tests/c/fuzz_controller.c with smooth random inputs interleaved with
NaN, +-Inf, +-DBL_MAX, 1e300, subnormals and long NaN bursts: outputs and telemetry always finite, known status
codes, fallback counters monotone, and a negative status whenever an input is non-finite.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from ftgc_codegen import fuzz, paths

STEPS = 20_000
# Found by this test and fixed (docs/errors.md): the controller step now checks every input up front, so a NaN
# in an input the current mode does not use (b747: throttle_applied, t, gs_*) is flagged too.


@pytest.mark.parametrize("model", fuzz.generated_models())
def test_generated_controller_survives_adversarial_inputs(model: str) -> None:
    doc = fuzz.run_controller(model, STEPS, seed=11)
    print(f"\n{model}: {doc}")
    assert doc["returncode"] == 0, doc.get("error")
    assert doc["steps"] == STEPS and doc["nonfinite_steps"] > 0.05 * STEPS
    for k in fuzz.CONTROLLER_SAFETY:
        assert doc[k] == 0, (k, doc)
    assert doc["nonfinite_not_flagged"] == 0, doc
    assert doc["no_recovery"] == 0, doc  # nominal inputs after a burst: back to a non-negative status


def test_ref_servo_python_runtime_nan_inf_huge(controller) -> None:
    """The same contract through the Python runtime: finite outputs, negative status, then recovery."""
    ctrl = controller("ref_servo")
    ctrl.reset()
    good = [0.1, 0.0, 0.5, 0.2]
    u_good = ctrl.step(good).copy()
    assert ctrl.status >= 0
    for bad in (np.nan, np.inf, -np.inf):
        for i in range(4):
            x = list(good)
            x[i] = bad
            u = ctrl.step(x)
            assert np.all(np.isfinite(u)) and ctrl.status < 0, (i, bad)
            assert ctrl.status == -1  # FTGC_ERR_NONFINITE
            assert np.all(np.isfinite(list(ctrl.telemetry.values())))
    for huge in (1e300, -1e300, np.finfo(float).max):
        u = ctrl.step([huge, huge, 0.0, 0.0])
        assert np.all(np.isfinite(u)) and abs(u[0]) <= 5.0  # saturation limits hold
    fb = ctrl.telemetry["pitch.fallbacks"]
    ctrl.step(good)
    assert ctrl.status >= 0 and ctrl.telemetry["pitch.fallbacks"] == fb
    assert np.all(np.isfinite(u_good))


def test_sanitizer_gate_catches_injected_undefined_behaviour(tmp_path: Path) -> None:
    """A signed overflow planted in a copy of generated/ref_servo must make the sanitized driver fail, by name."""
    folder = tmp_path / "ref_servo"
    shutil.copytree(paths.SHIPPED_GENERATED / "ref_servo", folder)
    c = folder / "ref_servo_controller.c"
    src = c.read_text()
    overflow = "    { int big = 2147483647 - 3; big += (int)ws->steps; ws->dt += big * 0.0; }\n"
    planted = src.replace("    ws->steps += 1;\n", "    ws->steps += 1;\n" + overflow)
    assert planted != src
    c.write_text(planted)
    clean = fuzz.run_controller("ref_servo", 10, sanitize=True, folder=paths.SHIPPED_GENERATED / "ref_servo")
    assert clean["safe"], clean
    doc = fuzz.run_controller("ref_servo", 10, sanitize=True, folder=folder)
    assert doc["returncode"] != 0 and not doc["safe"]
    assert "signed integer overflow" in doc["error"]
