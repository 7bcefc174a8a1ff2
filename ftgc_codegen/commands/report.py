"""ftgc-gen report: run (or reuse) every scenario and write one Markdown report beside the seed's claims."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "run or reuse every scenario and write out/report/report.md with figures, metrics and the seed's claims"


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("out/report"), help="report folder (scenario outputs inside)")
    p.add_argument("--rerun", action="store_true", help="run every scenario again instead of reusing its outputs")
    p.add_argument("--only", nargs="*", metavar="NAME", help="only these scenarios")
    p.add_argument("--gtm-data", metavar="PATH", type=Path,
                   help="NASA's T2_polynomial_aerodatabase.mat, a folder holding it, or a GTM_DesignSim checkout "
                        "(default: $FTGC_GTM_DATA); needed by the gtm-* scenarios")


def run(args: argparse.Namespace) -> int:
    from ..argcheck import check_out_dir
    from ..errors import FtgcError
    from ..report import write_report
    from ..scenarios import scenario_names

    bad = [n for n in (args.only or []) if n not in scenario_names()]
    if bad:
        raise FtgcError(f"unknown scenario(s) {bad}; scenarios: {', '.join(scenario_names())}")
    check_out_dir(args.out)  # before the flights
    from ._data import gtm_data

    path = write_report(args.out, reuse=not args.rerun, names=args.only or None, gtm_data=gtm_data(args.gtm_data),
                        progress=lambda n: print(f"  {n} ...", file=sys.stderr, flush=True))
    print(f"wrote {path}")
    return 0
