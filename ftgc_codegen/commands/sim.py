"""ftgc-gen sim NAME: run a named scenario and write timeseries.csv, metrics.json, run.json and plots."""

from __future__ import annotations

import argparse
import json
import warnings
from pathlib import Path

from ..argcheck import DURATION_WHY, SIM_DURATION_S, bounded, check_sim_out
from ..errors import FtgcError

HELP = "run a named scenario; writes the time series (CSV), plots (PNG) and metrics.json into --out"


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="?", help="scenario name (omit with --list)")
    p.add_argument("--out", type=Path, help="output folder (default out/<name>)")
    p.add_argument("--duration", type=bounded("--duration", *SIM_DURATION_S, unit="s", why=DURATION_WHY),
                   help=f"simulated seconds, {SIM_DURATION_S[0]:g}..{SIM_DURATION_S[1]:g} (default: the scenario's)")
    p.add_argument("--damage", metavar="SPEC",
                   help="damage string for scenarios that take one, e.g. 'elevator=0.5@5, thrust=0.8, "
                        "rudder=stuck:2deg@3' (syntax: ftgc_codegen/aircraft/damage.py)")
    p.add_argument("--list", action="store_true", help="list scenarios")
    p.add_argument("--gtm-data", metavar="PATH", type=Path,
                   help="NASA's T2_polynomial_aerodatabase.mat, a folder holding it, or a GTM_DesignSim checkout "
                        "(default: $FTGC_GTM_DATA); needed by the gtm-* scenarios")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON document")
    p.add_argument("--plant", choices=("own", "jsbsim"), default="own",
                   help="the plant flown: own (the generated model, default) or jsbsim (JSBSim's B747; B747 "
                        "scenarios only; docs/plants.md)")
    p.add_argument("--no-plots", action="store_true", help="write the CSV and the metrics only (no PNGs)")
    from ..environment import add_arguments

    add_arguments(p)


def run(args: argparse.Namespace) -> int:
    if args.no_plots or args.list or not args.name:
        return _run(args, False)
    from ..plots import PlotProcess

    with PlotProcess() as plots:  # imports matplotlib beside this process's imports and flight
        return _run(args, plots)


def _run(args: argparse.Namespace, plots) -> int:
    from ._data import gtm_data

    gtm = gtm_data(args.gtm_data)  # a wrong --gtm-data fails before any work
    from ..scenarios import get_scenario, scenario_names
    from ..scenarios.base import write_outputs

    if args.list or not args.name:
        if not args.list:
            raise FtgcError(f"give a scenario name; scenarios: {', '.join(scenario_names())}")
        for n in scenario_names():
            print(n)
        return 0
    s = get_scenario(args.name)
    duration = args.duration or s.duration_s
    params: dict = {"duration_s": duration}
    if args.damage is not None:
        # only scenarios that declare a damage parameter take one
        if "damage" not in s.accepts:
            takes = [n for n in scenario_names() if "damage" in get_scenario(n).accepts]
            raise FtgcError(f"scenario '{s.name}' takes no --damage; scenarios that do: {', '.join(takes) or 'none'}")
        from ..aircraft.damage import Damage

        Damage.parse(args.damage)  # the syntax now; the scenario checks the keywords against its aircraft
        params["damage"] = args.damage
    if args.plant != "own":
        if "plant" not in s.accepts:
            takes = [n for n in scenario_names() if "plant" in get_scenario(n).accepts]
            raise FtgcError(f"scenario '{s.name}' flies only its own plant; --plant {args.plant} is for: "
                            f"{', '.join(takes)}")
        params["plant"] = args.plant
    from ..environment import spec_from_args

    dist = spec_from_args(args)
    if not dist.is_empty:
        if "disturbances" not in s.accepts:
            takes = [n for n in scenario_names() if "disturbances" in get_scenario(n).accepts]
            raise FtgcError(f"scenario '{s.name}' takes no disturbances; scenarios that do: {', '.join(takes)}")
        params["disturbances"] = dist
    out = check_sim_out(args.out or Path("out") / s.name)  # before the flight: a bad --out loses no work
    if gtm is not None and "gtm_data" in s.accepts:  # a path on this machine, not part of run.json
        params_run = {**params, "gtm_data": gtm}
    else:
        params_run = params
    import numpy as np

    with warnings.catch_warnings(), np.errstate(all="ignore"):
        # a short flight leaves some metric windows empty: NaN metrics (null in metrics.json), not warnings
        warnings.simplefilter("ignore", RuntimeWarning)
        res = s.run(**params_run)
    if "disturbances" in params:
        params["disturbances"] = dist.cli_args()  # run.json: the flags that rerun it
    files = write_outputs(s, res, out, params, plots=plots)
    if args.json:
        from ..scenarios.base import json_safe

        print(json.dumps({"scenario": s.name, "out": str(out), "metrics": json_safe(res.metrics)}, indent=2,
                         allow_nan=False))
    else:
        print(f"{s.name}: {s.description}")
        for k, v in res.metrics.items():
            print(f"  {k:<34} {v:.6g}" if isinstance(v, float) else f"  {k:<34} {v}")
        print("wrote " + ", ".join(str(f) for f in files))
    return 0
