"""ftgc-gen build [MODEL...] [--check]: generate C into generated/MODEL/ and compile it into build/."""

from __future__ import annotations

import argparse
import json
import time

HELP = "generate C for models into generated/ and compile it (--check: fail if generated/ is stale)"


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("models", nargs="*", metavar="MODEL", help="models to build (default: all)")
    p.add_argument("--check", action="store_true",
                   help="regenerate into a temporary folder and fail on any difference from generated/")
    p.add_argument("--force", action="store_true", help="regenerate even when up to date")
    p.add_argument("--json", action="store_true", help="print one JSON document")


def run(args: argparse.Namespace) -> int:
    from ..build import build, check_generated
    from ..registry import model_names

    names = args.models or model_names()
    known = set(model_names())
    from ..errors import FtgcError

    for n in names:
        if n not in known:
            raise FtgcError(f"unknown model '{n}'; known models: {', '.join(sorted(known))}")
    results = []
    for n in names:
        t0 = time.perf_counter()
        if args.check:
            check_generated(n)
            results.append({"model": n, "up_to_date": True, "seconds": time.perf_counter() - t0})
            if not args.json:
                print(f"{n}: generated/{n} matches models/{n} and templates/")
            continue
        r = build(n, force=args.force)
        dt = time.perf_counter() - t0
        results.append({"model": n, "regenerated": r.regenerated, "compiled": r.compiled,
                        "library": str(r.library), "seconds": dt})
        if not args.json:
            what = ("regenerated" if r.regenerated else "up to date") + (", compiled" if r.compiled else "")
            print(f"{n}: {what} -> {r.library} ({dt:.2f} s)")
    if args.json:
        print(json.dumps({"builds": results}, indent=2))
    return 0
