"""Named scenarios: `ftgc-gen sim NAME` runs one and writes its time series, plots and metrics. The scenarios
themselves live beside their models (<models>/<name>/scenarios.py); base.py is the registry they fill."""

from __future__ import annotations

from .base import SCENARIOS, Scenario, SimResult, get_scenario, load_all, scenario_names

__all__ = ["SCENARIOS", "Scenario", "SimResult", "get_scenario", "load_all", "scenario_names"]
