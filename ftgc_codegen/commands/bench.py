"""ftgc-gen bench: the Riccati step in C (warm, cold, per call from Python) beside SciPy and slycot."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..argcheck import bounded_int, check_out_dir

HELP = "benchmark the generated Riccati step against scipy and slycot on the same drifting sequence"


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=bounded_int("--steps", 20, 100_000, "medians need a sequence; 100 000 steps "
                                                            "is minutes of SciPy"), default=400,
                   help="length of the drifting sequence (20..100000)")
    p.add_argument("--repeat", type=bounded_int("--repeat", 1, 100), default=5,
                   help="repetitions of the C sequence, best median kept (1..100)")
    p.add_argument("--native", action="store_true", help="also build the C rows with -march=native")
    p.add_argument("--out", type=Path, help="write bench.json into this folder")
    p.add_argument("--json", action="store_true", help="print one JSON document")
    p.add_argument("--riccati-only", action="store_true", help="only the Riccati figures (no builds, no closed loop)")
    p.add_argument("--readme", type=Path, help="rewrite the measured-figures table in this README (make bench does)")


def run(args: argparse.Namespace) -> int:
    from ..bench import run as measure

    if args.out:
        check_out_dir(args.out)
    measure(steps=args.steps, repeat=args.repeat, native=args.native, out=args.out, as_json=args.json,
            riccati_only=args.riccati_only, readme=args.readme)
    return 0
