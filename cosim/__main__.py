"""Command line: ``python -m cosim run SCENARIO [--out CSV] [--plot PNG]``."""
from __future__ import annotations

import argparse
import sys

from flexbeam.errors import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_MISSING_DEPENDENCY, ConfigError, MissingDependency

EXIT_CODES = f"""exit codes:
  0  success
  {EXIT_FAILED}  the run stopped early (the FMU refused a step; the message says when and why)
  {EXIT_BAD_INPUT}  bad scenario: an invalid file, key or value (the message names it)
  {EXIT_MISSING_DEPENDENCY}  an optional dependency is missing (jsbsim, fmpy, ...): the message says what to install"""


def main(argv=None) -> int:
    """Run the co-simulation command line.

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    int
        0 on success, 1 when the run stopped early, 2 for a bad scenario, 4 for a missing
        optional dependency.
    """
    p = argparse.ArgumentParser(prog="cosim", description="JSBSim atmosphere + flexbeam FMU co-simulation",
                                epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run a scenario file")
    r.add_argument("scenario")
    r.add_argument("--out", help="CSV file for the recording")
    r.add_argument("--plot", help="PNG file for a plot of the recording")
    r.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    args = p.parse_args(argv)
    try:
        from .master import run

        rec = run(args.scenario, out=args.out, plot=args.plot, progress=not args.no_progress)
    except MissingDependency as exc:
        print(f"cosim: error: {exc}", file=sys.stderr)
        return EXIT_MISSING_DEPENDENCY
    except ConfigError as exc:
        print(f"cosim: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ModuleNotFoundError as exc:
        if exc.name not in ("jsbsim", "fmpy", "matplotlib"):
            raise
        print(f"cosim: error: {MissingDependency(exc.name, 'the co-simulation')}", file=sys.stderr)
        return EXIT_MISSING_DEPENDENCY
    if rec.validity is not None:
        for m in rec.validity.messages():  # where the aerodynamic model's range was left
            print(f"cosim: warning: {m}", file=sys.stderr)
    if rec.status != "ok":
        print(f"cosim: stopped: {rec.message}", file=sys.stderr)
        return EXIT_FAILED
    print(f"{len(rec.time_s)} samples to t = {rec.time_s[-1]:.6g} s; final airspeed {rec.airspeed_m_s[-1]:.6g} m/s, "
          f"altitude {rec.altitude_m[-1]:.6g} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
