"""Command line: ``cosim run SCENARIO [--out CSV] [--plot PNG] [--quiet]`` (also ``python -m cosim``).

``cosim --version`` prints the version; ``--quiet`` (``-q``) silences the progress on stderr (a
bar on a terminal, one line per stage in a log: the FMU build when the aircraft's FMU is not
cached yet, then the run); ``--no-progress`` is its older spelling, kept as an alias.
"""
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
    from flexbeam.cli import add_quiet, version_text

    p = argparse.ArgumentParser(prog="cosim", description="Co-simulation of a flexbeam aircraft FMU with JSBSim's "
                                "atmosphere, turbulence and propulsion, controllers in the loop. Progress goes to "
                                "stderr, the summary to stdout.",
                                epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=version_text("cosim"))
    add_quiet(p, top=True)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    r = sub.add_parser("run", help="run a scenario file")
    r.add_argument("scenario", metavar="SCENARIO",
                   help="the scenario file (TOML), e.g. examples/scenarios/flying_wing_gust.toml")
    r.add_argument("--out", metavar="CSV", help="CSV file for the recording (outputs and inputs, one row per "
                                                "macro step)")
    r.add_argument("--plot", metavar="PNG", help="PNG file for a plot of the recording")
    add_quiet(r)
    r.add_argument("--no-progress", dest="quiet", action="store_true", default=argparse.SUPPRESS,
                   help="the same as --quiet (its older name)")
    args = p.parse_args(argv)
    try:
        from .master import run

        rec = run(args.scenario, out=args.out, plot=args.plot, progress=not args.quiet)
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
