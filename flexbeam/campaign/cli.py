"""Command line of campaigns: ``flexbeam campaign FILE --out DIR [--local N | --scheduler ADDRESS]``."""
from __future__ import annotations

import argparse
import sys

from ..errors import EXIT_BAD_INPUT, EXIT_MISSING_DEPENDENCY, ConfigError, FlexbeamError, MissingDependency


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="flexbeam campaign", description="Loads and models campaign: discrete gusts, "
                                "continuous turbulence and linear models over flight conditions and mass cases, "
                                "on a Dask cluster.")
    p.add_argument("file", metavar="CAMPAIGN_FILE", help="campaign description (TOML)")
    p.add_argument("--out", metavar="DIR", required=True, help="results directory (reused: finished cases are "
                                                               "skipped)")
    from .executor import add_cluster_options

    add_cluster_options(p, "the cases")
    p.add_argument("--serial", action="store_true", help="run in this process (no Dask)")
    p.add_argument("--no-resume", action="store_true", help="recompute every case")
    p.add_argument("--no-plots", action="store_true", help="do not draw the plots")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``flexbeam campaign``; returns the exit code.

    Without ``--local``, ``--scheduler`` or ``--serial`` a LocalCluster of one worker per core
    is started.

    Parameters
    ----------
    argv : list of str, optional
        Arguments after ``campaign``.

    Returns
    -------
    int
        0 if every case completed, 1 if some failed (listed in ``summary.json``), 2 for bad
        input (printed without a traceback), 3 if none completed, 4 for a missing optional
        dependency (dask.distributed, matplotlib).
    """
    args = _parser().parse_args(argv)
    from .executor import dask_client
    from .run import run_campaign
    from .spec import load_campaign

    try:
        if args.serial and (args.local is not None or args.scheduler):
            raise ConfigError("--serial excludes --local and --scheduler", source="command line", key="--serial")
        spec = load_campaign(args.file)
        kw = dict(progress=not args.quiet, resume=not args.no_resume, plots=not args.no_plots)
        if args.serial:
            res = run_campaign(spec, args.out, **kw)
        else:
            with dask_client(local=args.local or None, scheduler=args.scheduler) as client:
                res = run_campaign(spec, args.out, executor=client, **kw)
    except MissingDependency as err:  # e.g. dask.distributed or matplotlib not installed
        print(f"flexbeam: error: {err}", file=sys.stderr)
        return EXIT_MISSING_DEPENDENCY
    except FlexbeamError as err:
        print(f"flexbeam: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    s = res.summary()
    n_cases = len({w["case"] for w in res.warnings})
    print(f"{spec.name}: {s['completed']}/{s['cases']} cases completed ({len(res.computed)} computed now, "
          f"{len(s['failed'])} failed, {len(res.warnings)} warning{'s' if len(res.warnings) != 1 else ''}"
          + (f" in {n_cases} case{'s' if n_cases != 1 else ''}" if res.warnings else "")
          + f") in {res.wall_time_s:.1f} s; results in {args.out}")
    counts = res.warning_counts()
    for kind, n, in_cases in counts[:5]:
        print(f"  {n} x in {in_cases} case{'s' if in_cases != 1 else ''}: {kind[:200]}")
    if len(counts) > 5:
        print(f"  ... and {len(counts) - 5} other kinds")
    if res.warnings:
        print(f"  (every warning with its case in {args.out}/summary.json)")
    for f in s["failed"][:10]:
        print(f"  failed: {f['case']}: {f['reason'][:200]}")
    if s["completed"] == 0:
        return 3
    return 1 if s["failed"] else 0
