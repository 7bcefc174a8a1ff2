"""ftgc-gen sim NAME: run a named scenario and write timeseries.csv, metrics.json, run.json and plots."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..errors import FtgcError

HELP = "run a named scenario; writes the time series (CSV), plots (PNG) and metrics.json into --out"


def _positive(v: str) -> float:
    try:
        f = float(v)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got '{v}'") from None
    if not f > 0:
        raise argparse.ArgumentTypeError(f"duration must be > 0 s, got {v}")
    return f


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", nargs="?", help="scenario name (omit with --list)")
    p.add_argument("--out", type=Path, help="output folder (default out/<name>)")
    p.add_argument("--duration", type=_positive, help="simulated seconds (default: the scenario's)")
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
    from ..environment import add_arguments

    add_arguments(p)


def run(args: argparse.Namespace) -> int:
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
    from ._data import gtm_data

    gtm = gtm_data(args.gtm_data)
    if gtm is not None and "gtm_data" in s.accepts:  # a path on this machine, not part of run.json
        res = s.run(**params, gtm_data=gtm)
    else:
        res = s.run(**params)
    if "disturbances" in params:
        params["disturbances"] = dist.cli_args()  # run.json: the flags that rerun it
    out = args.out or Path("out") / s.name
    files = write_outputs(s, res, out, params)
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
