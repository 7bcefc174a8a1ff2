"""`ftgc-gen sim NAME --damage SPEC`: the option the campaign's rerun commands use."""

from __future__ import annotations

import json
from pathlib import Path

from ftgc_codegen.cli import main


def test_sim_passes_damage_to_the_scenario(tmp_path: Path, capsys) -> None:
    assert main(["sim", "b747-approach", "--duration", "31", "--damage", "elevator=0.5, thrust=0.7@10",
                 "--out", str(tmp_path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["metrics"]["damage"] == "elevator=0.5, thrust=0.7@10"
    assert json.loads((tmp_path / "run.json").read_text())["params"]["damage"] == "elevator=0.5, thrust=0.7@10"


def test_sim_damage_errors_are_one_line(tmp_path: Path, capsys) -> None:
    assert main(["sim", "ref-servo-step", "--damage", "elevator=0.5", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "takes no --damage" in err and "b747-approach" in err and "\n" not in err
    assert main(["sim", "b747-approach", "--duration", "31", "--damage", "elevator=1.5", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "effectiveness 1.5 outside" in err and "\n" not in err
