"""Command line of sweeps: ``flexbeam sweep`` and ``python -m flexbeam.sweep``."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import EXIT_BAD_INPUT, EXIT_MISSING_DEPENDENCY, ConfigError, FlexbeamError, MissingDependency
from .run import run_sweep
from .spec import load_sweep


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="flexbeam sweep", description="Parameter sweep: trim and stability of "
                                "aircraft variants, with a root locus.")
    p.add_argument("file", metavar="SWEEP_FILE", help="sweep description (TOML)")
    p.add_argument("--jobs", type=int, default=1, help="parallel processes (default 1)")
    from ..campaign.executor import add_cluster_options

    add_cluster_options(p, "the cases")
    p.add_argument("--plot", metavar="PNG", help="write the root locus")
    p.add_argument("--out", metavar="FILE", help="write the results (.csv or .json)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``flexbeam sweep``; returns the exit code.

    Parameters
    ----------
    argv : list of str, optional
        Arguments after ``sweep`` (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 if at least one case converged (failed cases are reported), 2 for bad input
        (ConfigError, printed without a traceback), 3 if no case converged, 4 for a missing
        optional dependency (e.g. matplotlib for --plot).
    """
    args = _parser().parse_args(argv)
    try:
        if args.jobs < 1:
            raise ConfigError(f"--jobs must be a positive integer, got {args.jobs}", source="command line",
                              key="--jobs")
        if args.out and Path(args.out).suffix.lower() not in (".csv", ".json"):
            raise ConfigError(f"--out must end in .csv or .json, got {args.out!r}", source="command line",
                              key="--out")
        spec = load_sweep(args.file)
        if args.local is not None or args.scheduler:
            # the campaigns' executor path: one chunk per Dask worker
            from ..campaign.executor import dask_client, n_workers

            with dask_client(local=args.local or None, scheduler=args.scheduler) as client:
                res = run_sweep(spec, executor=client, jobs=n_workers(client), progress=not args.quiet)
        else:
            res = run_sweep(spec, jobs=args.jobs, progress=not args.quiet)
        if args.out:
            if Path(args.out).suffix.lower() == ".csv":
                res.to_csv(args.out)
            else:
                Path(args.out).write_text(json.dumps(res.to_json(), indent=1), encoding="utf-8")
        if args.plot:
            res.plot_root_locus(args.plot)
    except MissingDependency as err:  # e.g. --plot without matplotlib
        print(f"flexbeam: error: {err}", file=sys.stderr)
        return EXIT_MISSING_DEPENDENCY
    except FlexbeamError as err:  # ConfigError and every other error of the input or the solution
        print(f"flexbeam: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.json:
        print(json.dumps(res.to_json()))
    else:
        print(res.summary())
        for what, path in (("results", args.out), ("root locus", args.plot)):
            if path:
                print(f"  {what} written to {path}")
    return 0 if any(p.converged for p in res.points) else 3
