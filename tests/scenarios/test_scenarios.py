"""Every named scenario runs from the CLI and writes its three outputs (shortened runs); the full approach is slow."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from ftgc_codegen.scenarios import SCENARIOS

# the project's scenarios (tests elsewhere may register throw-away ones in this process)
BUILTIN = sorted(n for n, s in SCENARIOS.items() if s.run.__module__.startswith("ftgc_codegen.scenarios."))

ROOT = Path(__file__).resolve().parents[2]
SHORT = {"ref-servo-step": 3.0, "b747-rate-doublets": 12.0, "b747-fpa-doublet": 8.0, "b747-approach": 20.0}


def _sim(name: str, out: Path, *extra: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-m", "ftgc_codegen.cli", "sim", name, "--out", str(out), "--json", *extra],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def _gtm_data_missing() -> str | None:
    from models.gtm.data import find_path

    return None if find_path() is not None else ("NASA's GTM database not found: set FTGC_GTM_DATA to "
                                                  "T2_polynomial_aerodatabase.mat (github.com/nasa/GTM_DesignSim)")


@pytest.mark.parametrize("name", BUILTIN)
def test_scenario_writes_timeseries_plots_and_metrics(name, tmp_path):
    if name.startswith("gtm-") and _gtm_data_missing():
        pytest.skip(_gtm_data_missing())
    doc = _sim(name, tmp_path, "--duration", str(SHORT.get(name, 5.0)))
    assert (tmp_path / "timeseries.csv").stat().st_size > 0
    assert json.loads((tmp_path / "metrics.json").read_text()) == doc["metrics"]
    assert json.loads((tmp_path / "run.json").read_text())["scenario"] == name
    assert list(tmp_path.glob("*.png"))


@pytest.mark.slow
def test_full_b747_approach_meets_the_seed_claims(tmp_path):
    """Seed §4.4.2 with damage and 20 % thrust loss: gamma tracking RMS < 0.5 deg after 30 s, the runway
    threshold reached, touchdown sink rate < 3 m/s, lateral offset < 10 m, no Riccati fallback unreported.
    (Airspeed is not held: see the report; the clean CR-2144 747 cannot hold 150 m/s on -4 deg at idle.)"""
    m = _sim("b747-approach", tmp_path)["metrics"]
    assert m["gamma_rms_error_after_30s_deg"] < 0.5
    assert m["reached_threshold"] and m["threshold_crossed"]
    assert m["touchdown_sink_rate_mps"] < 3.0
    assert abs(m["threshold_lateral_offset_m"]) < 10.0
    assert m["riccati_fallbacks"] == 0 and m["status_min"] >= 0
