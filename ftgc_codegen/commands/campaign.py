"""ftgc-gen campaign FILE: run a damage campaign on Dask and write results.parquet, maps and report.md."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from ..argcheck import bounded_int
from ..errors import FtgcError

MAX_WORKERS = 4 * (os.cpu_count() or 1)
HELP = ("run a damage campaign (TOML) on Dask: results.parquet (restartable), survivability maps, histograms and "
        "worst cases in report.md")


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", type=Path, help="campaign file (TOML; see docs/campaigns.md and campaigns/)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler ([tcp:// or tls://]HOST:PORT; TLS credentials from Dask's "
                        "configuration, docs/campaigns.md \"Security\"); default: a LocalCluster with TLS on "
                        "temporary credentials that only this process holds")
    p.add_argument("--workers", type=bounded_int("--workers", 1, MAX_WORKERS, "4 per core: more only queue"),
                   default=2, metavar="N", help=f"LocalCluster worker processes, 1 thread each (default 2, at most "
                                                f"{MAX_WORKERS})")
    p.add_argument("--out", type=Path, help="output folder (default out/campaigns/<name>)")
    p.add_argument("--limit", type=bounded_int("--limit", 1, 100_000), metavar="N",
                   help="run at most N scenario calls not yet in the results, then stop")
    p.add_argument("--retry-errors", action="store_true",
                   help="run again the runs whose row is an error (e.g. a stale build); their new rows replace them")
    p.add_argument("--report-only", action="store_true", help="rewrite report.md from the stored results; run nothing")
    p.add_argument("--compare", metavar="OTHER", type=Path,
                   help="compare the results in --out (A; default out/campaigns/<name>) with those in the folder "
                        "OTHER (B), run by run: per criterion the runs won and lost and the exact McNemar p; runs "
                        "nothing")
    p.add_argument("--list", action="store_true", help="list the runs (index, key, parameters) and exit")
    p.add_argument("--rerun", metavar="KEY", help="fly one run alone in this process and write its time series")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON document")
    p.add_argument("--gtm-data", metavar="PATH", type=Path,
                   help="NASA's GTM tables for gtm-* scenarios (default: $FTGC_GTM_DATA)")


def run(args: argparse.Namespace) -> int:
    from ..argcheck import check_out_dir
    from ..campaign import load_campaign, rerun, run_campaign
    from ..campaign.runner import check_scheduler_address

    # the options first: a bad one costs nothing
    if args.scheduler is not None:
        check_scheduler_address(args.scheduler)
        if args.workers != 2:
            raise FtgcError("--workers sizes the LocalCluster; with --scheduler the scheduler's workers are used")
    if args.out is not None and not (args.list or args.rerun):
        check_out_dir(args.out)
    if args.compare is not None and (args.list or args.rerun or args.report_only):
        raise FtgcError("--compare runs nothing: it does not go with --list, --rerun or --report-only")
    c = load_campaign(args.file)
    if args.compare is not None:
        return _compare(c, args.out or Path("out") / "campaigns" / c.name, args.compare, args.json)
    if args.list:
        try:
            for r in c.runs:
                ps = ", ".join(f"{k}={v}" for k, v in r.params.items())
                print(f"{r.index:5d} {r.key} {r.controller} {ps}")
        except BrokenPipeError:  # `| head` closed the pipe: that is the reader's choice, not an error
            sys.stderr.close()
        return 0
    if args.rerun:
        r, res, out = rerun(c, args.rerun, args.out)
        from ..campaign.runner import outcome
        from ..campaign.worker import scalar_metrics

        oc, err = outcome(c.success, "", scalar_metrics(res.metrics))
        if args.json:
            print(json.dumps({"key": r.key, "outcome": oc, "error": err, "out": str(out),
                              "metrics": scalar_metrics(res.metrics)}, indent=2))
        else:
            print(f"{c.name} run {r.index} ({r.key}, {r.controller}): {oc}{': ' + err if err else ''}; wrote {out}")
        return 0
    out = args.out or Path("out") / "campaigns" / c.name
    from ._data import gtm_data

    s = run_campaign(c, out, gtm_data=gtm_data(args.gtm_data), scheduler=args.scheduler, workers=args.workers,
                     limit=0 if args.report_only else args.limit, progress=not args.no_progress,
                     retry_errors=args.retry_errors)
    if args.json:
        print(json.dumps(s.to_json(), indent=2))
        return 0
    print(f"{c.name}: {s.total} runs; {s.skipped} already done, {s.executed} run now in {s.wall_s:.1f} s "
          f"({s.runs_per_minute:.1f} runs/min on {s.workers} workers), {s.remaining} left")
    for lab, d in s.counts.items():
        n = sum(d.values())
        print(f"  {lab}: {d['success']}/{n} success, {d['failure']} failure, {d['error']} error")
    if s.report:
        print(f"wrote {out / 'results.parquet'}, {s.report}")
    return 0


def _compare(c, folder_a: Path, folder_b: Path, as_json: bool) -> int:
    from ..campaign.compare import compare, markdown
    from ..campaign.store import ResultStore

    rows = []
    for f in (folder_a, folder_b):
        if not f.is_dir():
            raise FtgcError(f"--compare: {f} is not a folder (a campaign's --out)")
        r = ResultStore(f).read()
        if not r:
            raise FtgcError(f"--compare: no results in {f} (results.parquet or parts/)")
        rows.append(r)
    if as_json:
        print(json.dumps([{"criterion": x.criterion, "controller": x.controller, "group": x.group,
                           "runs": x.pairs, "a": x.met_a,
                           "b": x.met_b, "won": x.won, "lost": x.lost, "p": x.p} for x in compare(c, *rows)],
                         indent=2))
    else:
        print("\n".join(markdown(c, rows[0], rows[1], str(folder_a), str(folder_b))))
    return 0
