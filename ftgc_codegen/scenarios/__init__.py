"""Named scenarios: `ftgc-gen sim NAME` runs one and writes its time series, plots and metrics."""

from __future__ import annotations

from . import b747, b747_failures, b747_landing, gtm, reference, uav  # noqa: F401  (registers the scenarios)
from .base import SCENARIOS, Scenario, SimResult, get_scenario, scenario_names

__all__ = ["SCENARIOS", "Scenario", "SimResult", "get_scenario", "scenario_names"]
