"""Campaign files: the shipped ones load, runs expand reproducibly, and bad files give one clear line."""

from __future__ import annotations

from pathlib import Path

import pytest

from ftgc_codegen.campaign import CampaignError, load_campaign
from ftgc_codegen.cli import main

from .conftest import APPROACH_HEAD, CAMPAIGNS, write

HEAD = APPROACH_HEAD


def test_b747_grid_has_400_runs() -> None:
    c = load_campaign(CAMPAIGNS / "b747_approach_grid.toml")
    assert len(c.runs) == 400 and len({r.key for r in c.runs}) == 400
    assert c.swept == ["elevator", "aileron", "thrust", "onset_s"]
    r = c.runs[-1]
    assert r.params["rudder"] == r.params["aileron"]  # tied
    assert r.damage == "elevator=0.2@180, aileron=0.2@180, rudder=0.2@180, thrust=0.4@180"


def test_smoke_is_small() -> None:
    c = load_campaign(CAMPAIGNS / "smoke.toml")
    assert len(c.runs) <= 6 and c.duration_s <= 40


def test_uav_campaign_loads() -> None:
    c = load_campaign(CAMPAIGNS / "uav_thrust_loss.toml")
    assert len(c.runs) == 2 * 100 and {r.controller for r in c.runs} == {"SDRE", "DI"}
    assert c.runs[0].call_key == c.runs[1].call_key and c.runs[0].key != c.runs[1].key  # one call, two rows


def test_turbulent_landing_campaigns_fly_the_seeds_damage() -> None:
    """Both landing campaigns name the scenario's own damage: "" would fly the healthy aircraft (it did, until the
    campaign's rerun commands were made to reproduce their rows), and the air-data one pairs each seed."""
    from ftgc_codegen.models.b747.scenarios.landing import AIR_DATA_RAW_BELOW_M, APPROACH_DAMAGE

    for name in ("b747_landing_turbulence.toml", "b747_landing_turbulence_seeds_20_59.toml",
                 "b747_landing_turbulence_seeds_60_99.toml",
                 "b747_landing_air_data.toml", "b747_landing_flare_air_data.toml"):
        c = load_campaign(CAMPAIGNS / name)
        assert {r.damage for r in c.runs} == {APPROACH_DAMAGE}, name
        assert all("--damage" in c.rerun_command(r) or "--rerun" in c.rerun_command(r) for r in c.runs)
    c = load_campaign(CAMPAIGNS / "b747_landing_air_data.toml")
    pairs = {}
    for r in c.runs:
        pairs.setdefault(r.kwargs["disturbances"]["seed"], set()).add(r.kwargs["air_data_smoothing_s"])
    assert len(pairs) == 20 and all(v == {0.0, 3.0} for v in pairs.values())
    # the flare A/B pairs each seed too, and its handover arm is the scenario's default (not a near copy of it)
    c = load_campaign(CAMPAIGNS / "b747_landing_flare_air_data.toml")
    pairs = {}
    for r in c.runs:
        pairs.setdefault(r.kwargs["disturbances"]["seed"], set()).add(r.kwargs["air_data_raw_below_m"])
    assert len(pairs) == 20 and all(v == {0.0, AIR_DATA_RAW_BELOW_M} for v in pairs.values())


def test_monte_carlo_is_seeded_and_prefix_stable(tmp_path: Path) -> None:
    text = HEAD + 'sampling = "monte-carlo"\nsamples = {n}\nseed = 7\n' + """
[parameters]
elevator = { uniform = [0.3, 1.0] }
thrust = { normal = [0.8, 0.1], min = 0.5, max = 1.0 }
onset_s = { choice = [0.0, 10.0] }
"""  # HEAD ends inside [campaign], where the sampling keys belong
    a = load_campaign(write(tmp_path, text.replace("{n}", "20"), "a.toml"))
    b = load_campaign(write(tmp_path, text.replace("{n}", "20"), "b.toml"))
    c = load_campaign(write(tmp_path, text.replace("{n}", "30"), "c.toml"))
    assert [r.params for r in a.runs] == [r.params for r in b.runs]
    assert [r.key for r in a.runs] == [r.key for r in c.runs[:20]]  # more samples extend, never reshuffle
    assert all(0.3 <= r.params["elevator"] <= 1.0 and 0.5 <= r.params["thrust"] <= 1.0 for r in c.runs)
    d = load_campaign(write(tmp_path, text.replace("{n}", "20").replace("seed = 7", "seed = 8"), "d.toml"))
    assert [r.key for r in d.runs] != [r.key for r in a.runs]


def test_stuck_and_per_item_onset(tmp_path: Path) -> None:
    c = load_campaign(write(tmp_path, HEAD + """
[parameters]
rudder_stuck = [2.0, "max", "hold"]
rudder_onset_s = 3.0
engine1 = ["out"]
"""))
    assert [r.damage for r in c.runs] == ["rudder=stuck:2deg@3, engine1=out", "rudder=stuck:max@3, engine1=out",
                                          "rudder=stuck@3, engine1=out"]


BAD = [
    ('scenario = "b747-approach"', 'scenario = "no-such"', "unknown scenario 'no-such'"),
    ("[parameters]", "[parameters]\nflaps = [1.0]", "unknown parameter 'flaps' for scenario 'b747-approach'"),
    ("[parameters]", "[parameters]\nelevator = [1.0, 1.5]", "effectiveness 1.5 outside"),
    ("[parameters]", "[parameters]\nthrust = [1.2]", "thrust factor 1.2 outside"),
    ("[parameters]", "[parameters]\nonset_s = [-1.0]", "onset times must be numbers >= 0"),
    ("[parameters]", "[parameters]\nelevator = { uniform = [0.5, 1.0] }", "needs sampling = \"monte-carlo\""),
    ("[parameters]", "[parameters]\nelevator = { linspace = [1.0, 0.2, 2.5] }", "integer count"),
    ("[parameters]", "[parameters]\nelevator = []", "non-empty list"),
    ("[parameters]", "[parameters]\nrudder = { same_as = \"nope\" }", "same_as 'nope'"),
    ("[parameters]", "[parameters]\nelevator = [1.0, 1.0]", "lists a value twice"),
    ("[parameters]", "[parameters]\nduration_s = [10.0]", "set by the campaign itself"),
    ('success = "riccati_fallbacks == 0"', 'success = "__import__(\'os\')"', "not allowed"),
    ('duration_s = 35.0', 'duration_s = -3', "duration_s must be in [1, 3600] s"),
    ('duration_s = 35.0', 'duration_s = 1e308', "duration_s must be in [1, 3600] s"),
    ('duration_s = 35.0', 'duration_s = "long"', "duration_s must be a number of seconds"),
    ("[parameters]", "[parameters]\nelevator = [\"0.5, thrust=0.1\"]", "bad value '0.5, thrust=0.1' (a number)"),
    ("[parameters]", "[parameters]\nrudder_stuck = [\"max, rudder=0.1\"]", "bad value 'max, rudder=0.1'"),
    ('duration_s = 35.0', 'duration_s = 35.0\nsampels = 3', "unknown [campaign] key(s) sampels"),
    ('duration_s = 35.0', 'duration_s = 35.0\ncontrollers = ["sdre", "di"]', "takes no controller"),
    ("aileron = [1.0, 0.8]", "aileron = [1.0, 0.8]\n[report]\nmap = [\"elevator\"]", "not a swept parameter"),
    ("[parameters]", "[parameters", "not valid TOML"),
    ("aileron = [1.0, 0.8]", "aileron = [1.0, 0.8]\n[report.dispersion]\nx = [3.0, 1.0]", "dispersion.x: expected"),
    ("aileron = [1.0, 0.8]", "aileron = [1.0, 0.8]\n[report.dispersion]\nx = [-inf, inf]", "at least one of them"),
    ("aileron = [1.0, 0.8]", "aileron = [1.0, 0.8]\n[report.dispersion]\nx = [\"a\", 1]", "dispersion.x: expected"),
    ("aileron = [1.0, 0.8]", "aileron = [1.0, 0.8]\n[report]\ndispersion = 3", "must be a table"),
    ("aileron = [1.0, 0.8]", "aileron = [1.0, 0.8]\n[report]\ndispersion_by = \"elevator\"\n[report.dispersion]\n"
     "x = [0, 1]", "dispersion_by: 'elevator' is not a swept parameter"),
    ("aileron = [1.0, 0.8]", "aileron = [1.0, 0.8]\n[report]\ndispersion_by = \"aileron\"",
     "needs a [report] dispersion or criteria table"),
]


@pytest.mark.parametrize("old, new, message", BAD, ids=[b[2][:30] for b in BAD])
def test_bad_files_give_one_line(tmp_path: Path, capsys, old: str, new: str, message: str) -> None:
    text = (HEAD + "\n[parameters]\naileron = [1.0, 0.8]\n").replace(old, new, 1)
    p = write(tmp_path, text)
    with pytest.raises(CampaignError) as ei:
        load_campaign(p)
    assert message in str(ei.value) and str(p) in str(ei.value)
    assert main(["campaign", str(p), "--list"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and message in err and "Traceback" not in err


def test_missing_file(capsys) -> None:
    assert main(["campaign", "/nonexistent/c.toml"]) == 2
    assert "cannot read campaign file" in capsys.readouterr().err
