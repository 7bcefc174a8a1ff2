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


def test_a_campaign_rerun_command_flies_the_campaigns_run(tmp_path: Path, capsys) -> None:
    """The rerun command of a run reproduces it, also when the campaign's damage is "" (healthy) and the
    scenario's own default is not (b747-approach and b747-landing fly the seed's damage): the command used to
    leave --damage out, so it flew the damaged aircraft while the campaign had flown the healthy one."""
    import shlex

    from ftgc_codegen.campaign import from_dict
    from ftgc_codegen.campaign.worker import execute

    c = from_dict({"campaign": {"name": "t", "scenario": "b747-approach", "duration_s": 31.0,
                                "success": "riccati_fallbacks == 0"},
                   "disturbances": {"crosswind": "10kt"}, "parameters": {"seed": [3]}})
    run = c.runs[0]
    cmd = shlex.split(c.rerun_command(run))
    assert cmd[:2] == ["ftgc-gen", "sim"] and cmd[cmd.index("--damage") + 1] == ""
    row = execute(run.to_dict())
    assert row["error"] == ""
    assert main(["sim", *cmd[2:], "--out", str(tmp_path), "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)["metrics"]
    assert sim["damage"] == ""
    for k in ("airspeed_max_error_after_30s_mps", "airspeed_rms_error_mps", "elevator_max_excursion_from_trim_deg"):
        assert sim[k] == row["metrics"][k], k
    # the seed's damage, which the command without --damage flew, is another flight
    assert main(["sim", *[a for a in cmd[2:] if a not in ("--damage", "")], "--out", str(tmp_path / "d"),
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["metrics"]["damage"] != ""
