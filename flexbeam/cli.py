"""The ``flexbeam`` command.

Sub-commands::

    flexbeam static    FILE [--json] [--plot PNG] [--load-factor F]
    flexbeam modes     FILE [--n N] [--json] [--plot PNG] [--about-static] [--dense]
    flexbeam trim      FILE [--airspeed V] [--density RHO] [--gamma-rad GAMMA] [--json] [--plot PNG]
                       [--bank-angle-rad MU] [--load-factor N] [--sideslip-rad BETA] [--engine-out ENGINE]
                       [--trim-controls AXES]  (the maneuver flags also for stability, linearize and simulate)
    flexbeam stability FILE [--airspeed V] [--density RHO] [--gamma-rad GAMMA] [--json] [--plot PNG] [--dense]
                       [--mode-shapes PNG]
    flexbeam flutter   FILE --speeds START:STOP:N [--density RHO] [--about undeformed|static]
                       [--extend] [--max-frequency W] [--json] [--plot PNG]   (exit code 5: unstable
                       at the lowest speed)
    flexbeam simulate  FILE --t-end T [--dt DT] [--rtol TOL] [--inputs CSV] [--gust AMP:LENGTH[:START]]
                       [--out CSV] [--plot PNG] [--gif GIF] [the maneuver flags: start from that trim]
    flexbeam sweep     SWEEP_FILE [--jobs N | --local N | --scheduler ADDRESS] [--plot PNG] [--out FILE] [--json]
    flexbeam campaign  CAMPAIGN_FILE --out DIR [--local N | --scheduler ADDRESS]
    flexbeam fmu build FILE [-o OUT.fmu] [--fmi-version 2|3] [--internal-step DT] [--no-validate]
                       [--platform linux64,win64]
    flexbeam linearize FILE [--airspeed V] [--density RHO] [--gamma-rad GAMMA] [--inputs A B] [--outputs A B]
                       [--reduce modal:K|balanced:N|matchdc:N] [--band [LO:]HI] [--plot PNG] [--json]
                       -o MODEL.npz|.mat

Every command takes ``--quiet`` (no progress on stderr) and ``flexbeam --version`` prints the
version.  Angles are radians everywhere, as in the aircraft file, the FMU and the signals: a flag
that takes an angle says so in its name (``--gamma-rad``), JSON keys end in ``_rad``; the text
printed for a person adds degrees in parentheses.  Progress goes to stderr (a bar on a terminal,
one line per stage in a log), results to stdout.

Exit codes (also in ``flexbeam --help``): 0 success, 2 bad input (ConfigError and usage errors,
printed without a traceback), 3 a solver that did not converge or a failed time march, 4 a
missing optional dependency (a package of an extra, or the C compiler): the message says what
to install.
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__
from .errors import (EXIT_BAD_INPUT, EXIT_MISSING_DEPENDENCY, EXIT_NOT_CONVERGED, EXIT_UNSTABLE_AT_START, EXTRAS,
                     ConfigError, ConvergenceError, FlexbeamError, FlutterWindowError, MissingDependency)
from .io.progress import Progress
from .io.text import angle_text
from .model.config import load_aircraft
from .timedomain.integrate import IntegrationError

AIRCRAFT_FILE = "the aircraft file (TOML), e.g. examples/flying_wing.toml"

EXIT_CODES = f"""exit codes:
  0  success
  {EXIT_BAD_INPUT}  bad input: an invalid file, key or option (the message names it)
  {EXIT_NOT_CONVERGED}  a solver did not converge, or the time march failed, or a flutter sweep could not
     bring an unstable root into its followed set (the message says which --max-frequency to give)
  {EXIT_MISSING_DEPENDENCY}  an optional dependency is missing (a package of an extra, or the C compiler);
     the message says what to install
  {EXIT_UNSTABLE_AT_START}  flutter: the wing is already unstable at the lowest speed of the sweep"""


def version_text(prog: str = "flexbeam") -> str:
    """What ``--version`` prints: the program, its version, where it is installed, the Python.

    Parameters
    ----------
    prog : str
        ``"flexbeam"`` or ``"cosim"``.

    Returns
    -------
    str
    """
    return f"{prog} {__version__} (flexbeam at {Path(__file__).resolve().parent}, Python {platform.python_version()})"


def add_quiet(parser: argparse.ArgumentParser, top: bool = False) -> None:
    """Add ``-q/--quiet`` (no progress on stderr) to a parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
    top : bool
        The top-level parser (default False); a sub-command's leaves the top-level value alone
        when not given.
    """
    parser.add_argument("-q", "--quiet", action="store_true", default=False if top else argparse.SUPPRESS,
                        help="no progress on stderr (results, warnings and errors are still printed)")


def _gamma_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--gamma-rad", type=float, metavar="GAMMA",
                        help="flight-path angle, rad, climb positive (default: the file's flight_path_angle_rad; "
                             "solved, not given, for an aircraft without engines: a glide)")
    # the old flag took degrees: refused by name (else argparse would take it as --gamma-rad)
    parser.add_argument("--gamma", help=argparse.SUPPRESS)


def _maneuver_options(parser: argparse.ArgumentParser, title: str = "maneuver (default: wings-level flight)") -> None:
    """The maneuver flags of trim, stability, linearize and simulate (flexbeam.analysis.trim.trim's
    arguments; angles in radians, as the flag names say)."""
    g = parser.add_argument_group(title)
    g.add_argument("--bank-angle-rad", type=float, metavar="MU",
                   help="a coordinated turn at this wind-axis bank angle, rad, right wing down positive (0 with "
                        "--load-factor: a pull-up or push-over)")
    g.add_argument("--load-factor", type=float, metavar="N",
                   help="a coordinated turn at this load factor, or with --bank-angle-rad 0 a symmetric pull-up "
                        "(N > 1) or push-over (N < 1), the instant at the bottom")
    g.add_argument("--sideslip-rad", type=float, metavar="BETA",
                   help="straight flight at this sideslip, rad, wind from the right positive (banked as needed); "
                        "with --bank-angle-rad a turn at this sideslip (0: zero sideslip), its rate solved")
    g.add_argument("--engine-out", action="append", metavar="ENGINE", default=None,
                   help="an engine without thrust (repeat for more): straight flight at zero sideslip, or wings "
                        "level with --bank-angle-rad 0")
    g.add_argument("--trim-controls", metavar="AXES",
                   help="the trim axes instead of the file's [flight] trim_controls, in its TOML form, e.g. "
                        "'{pitch = \"elevator\", roll = \"aileron\", yaw = \"rudder\"}' or '[\"elevator\"]'")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="flexbeam", description="Flight dynamics of highly flexible aircraft "
                                "(intrinsic beams): statics, modes, trim, stability, flutter, time histories, "
                                "FMUs, linear models, sweeps and loads campaigns. Angles are radians everywhere "
                                "(flags and JSON keys say _rad); progress goes to stderr, results to stdout.",
                                epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--version", action="version", version=version_text())
    add_quiet(p, top=True)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    s = sub.add_parser("static", help="nonlinear static equilibrium under gravity and applied loads")
    s.add_argument("file", metavar="FILE", help=AIRCRAFT_FILE)
    s.add_argument("--json", action="store_true", help="print the result as JSON")
    s.add_argument("--plot", metavar="PNG", help="write a 3-D plot of the deformed shape")
    s.add_argument("--load-factor", type=float, default=1.0, help="multiply gravity and loads (default 1)")
    m = sub.add_parser("modes", help="natural frequencies and mode shapes")
    m.add_argument("file", metavar="FILE", help=AIRCRAFT_FILE)
    m.add_argument("--n", type=int, default=10, help="number of modes, rigid-body ones included (default 10)")
    m.add_argument("--json", action="store_true", help="print the result as JSON")
    m.add_argument("--plot", metavar="PNG", help="write a figure of the elastic mode shapes")
    m.add_argument("--about-static", action="store_true",
                   help="linearise about the static equilibrium under the file's loads "
                        "(default: the undeformed, unloaded structure)")
    m.add_argument("--dense", action="store_true", help="full dense eigen-solution (slow; for checks)")
    for name, text in (("trim", "steady flight, wings level or in a maneuver (turn, pull-up, sideslip, engine "
                                "out): attitude, rates, thrust, trim controls"),
                       ("stability", "trim, then the labelled eigenvalues of the linearised aircraft")):
        t = sub.add_parser(name, help=text)
        t.add_argument("file", metavar="FILE", help=AIRCRAFT_FILE + ", free, with a [flight] table")
        t.add_argument("--airspeed", type=float, help="m/s (default: the file's [flight])")
        t.add_argument("--density", type=float, help="kg/m^3 (default: the file's [flight])")
        _gamma_options(t)
        _maneuver_options(t)
        t.add_argument("--json", action="store_true", help="print the result as JSON")
        t.add_argument("--plot", metavar="PNG", help="write a plot (trimmed shape / roots)")
        if name == "stability":
            t.add_argument("--dense", action="store_true", help="full QZ spectrum instead of shift-and-invert")
            t.add_argument("--mode-shapes", metavar="PNG", help="write the shapes of the lowest modes")
    f = sub.add_parser("flutter", help="flutter and divergence of a clamped wing over an airspeed sweep",
                       description="Flutter and divergence of a clamped wing: the roots are tracked over the "
                                   "airspeed grid and each crossing into the right half-plane is located to "
                                   "1e-3 m/s between grid points.",
                       epilog="Exit codes: 0 success, 2 bad input, 3 a solver that did not converge, or an "
                              "unstable root the sweep could not bring into its followed set (the message says "
                              "which --max-frequency to give), 4 a missing dependency, 5 the wing is already "
                              "unstable at the lowest speed (the flutter or divergence speed is below the range: "
                              "lower START or pass --extend).")
    f.add_argument("file", metavar="FILE", help="the aircraft file (TOML): a clamped wing with lifting surfaces")
    f.add_argument("--speeds", required=True, metavar="START:STOP:N",
                   help="airspeed grid, m/s, e.g. 20:45:26 (roots are tracked on it; crossings are refined "
                        "between its points)")
    f.add_argument("--density", type=float, help="kg/m^3 (default: the file's [flight])")
    f.add_argument("--about", choices=("undeformed", "static"), default="undeformed",
                   help="linearise about the undeformed wing (classical linear flutter) or the static "
                        "aeroelastic equilibrium at each speed")
    f.add_argument("--extend", action="store_true",
                   help="if the wing is unstable at START, extend the range down until it is stable")
    f.add_argument("--max-frequency", type=float, default=None, metavar="W",
                   help="follow the roots with |lambda| below W, 1/s, and the structural ones below 2 W (default: "
                        "W = twice the highest of the wing's first torsion, second flatwise and first chordwise "
                        "bending frequencies; widened when an unstable root lies outside)")
    f.add_argument("--json", action="store_true", help="print the result as JSON (with the tracked branches)")
    f.add_argument("--plot", metavar="PNG", help="write the V-g and V-f diagrams of the tracked branches")
    sm = sub.add_parser("simulate", help="nonlinear time history from trim (free aircraft) or from the static "
                                         "aeroelastic equilibrium in the wind tunnel (clamped wing)")
    sm.add_argument("file", metavar="FILE", help="the aircraft file (TOML): a free aircraft with a [flight] table "
                                                 "(the run starts from its trim) or a clamped wing (a wind-tunnel "
                                                 "model: the air blows along -x at the file's airspeed, the run "
                                                 "starts from the static aeroelastic equilibrium)")
    sm.add_argument("--t-end", type=float, required=True, help="simulated time, s")
    sm.add_argument("--dt", type=float, default=0.01, help="time step, s (default 0.01)")
    sm.add_argument("--airspeed", type=float, help="trim airspeed or tunnel speed, m/s (default: the file's)")
    sm.add_argument("--inputs", metavar="CSV", help="input histories: a time_s column and one column per input, named as the FMU's "
                         "(e.g. flap_rad, thrust_motor_N, wind_down_m_s)")
    sm.add_argument("--gust", metavar="AMP:LENGTH[:START]",
                    help="1-cos vertical gust the aircraft flies through (or the tunnel flow carries past a clamped "
                         "wing): peak m/s, gust length m, time the front meets the reference node, s (default 1 s); "
                         "each strip meets it in turn")
    sm.add_argument("--out", metavar="CSV", help="write the outputs and the inputs, one row per saved time")
    sm.add_argument("--plot", metavar="PNG", help="plot the gust or wind, the main outputs and the root moments")
    sm.add_argument("--gif", metavar="GIF", help="write an animation of the deformed aircraft")
    sm.add_argument("--save-every", type=int, default=1, help="save every N steps (default 1)")
    sm.add_argument("--rtol", type=float, help="error-controlled steps with this local tolerance "
                                               "(relative to typical magnitudes); --dt is then the first step")
    _maneuver_options(sm, "the trim the run starts from (free aircraft; default: wings-level flight)")
    fm = sub.add_parser("fmu", help="self-contained FMI 2.0 / 3.0 co-simulation FMU of an aircraft (needs a C "
                        "compiler and the fmu extra)")
    fsub = fm.add_subparsers(dest="fmu_command", required=True, metavar="SUBCOMMAND")
    fbld = fsub.add_parser("build", help="build the FMU of an aircraft file")
    fbld.add_argument("file", metavar="FILE", help="the aircraft file (TOML): a free aircraft with a [flight] table "
                                                   "(the FMU starts from its trim) or a clamped wing with "
                                                   "aerodynamics (a wind-tunnel FMU: it starts from the static "
                                                   "aeroelastic equilibrium in the tunnel flow)")
    fbld.add_argument("-o", "--out", metavar="FMU", help="FMU to write (default: <file stem>.fmu)")
    fbld.add_argument("--fmi-version", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    fbld.add_argument("--internal-step", type=float, default=0.01, help="default internal step, s (default 0.01)")
    fbld.add_argument("--no-validate", action="store_true", help="skip the fmpy validation")
    fbld.add_argument("--platform", metavar="NAMES",
                      help="comma-separated platforms to compile the binary for (default: this machine's, e.g. "
                           "linux64); win64 is cross-compiled with MinGW-w64 (x86_64-w64-mingw32-gcc), e.g. "
                           "--platform linux64,win64")
    lz = sub.add_parser("linearize", help="trim, then a linear state-space model with named signals "
                        "(needs the control extra for --reduce)")
    lz.add_argument("file", metavar="FILE", help=AIRCRAFT_FILE + ", free, with a [flight] table")
    lz.add_argument("--airspeed", type=float, help="m/s (default: the file's [flight])")
    lz.add_argument("--density", type=float, help="kg/m^3 (default: the file's [flight])")
    _gamma_options(lz)
    _maneuver_options(lz)
    lz.add_argument("--inputs", nargs="+", metavar="NAME",
                    help="input names, space- or comma-separated (default: controls and thrust per engine)")
    lz.add_argument("--outputs", nargs="+", metavar="NAME",
                    help="output names, space- or comma-separated (default: speeds, angles, rates, altitude, "
                         "load factor, tip deflections)")
    lz.add_argument("--reduce", metavar="METHOD:N", help="also reduce: modal:K (rigid body + K elastic modes, "
                                                         "residualised), balanced:N or matchdc:N (N states)")
    lz.add_argument("--band", metavar="[LO:]HI", help="frequency band of the reported reduction error, rad/s "
                                                      "(default 0 up to a decade above the highest retained mode)")
    lz.add_argument("-o", "--out", metavar="MODEL", required=True, help="model file to write (.npz or .mat)")
    lz.add_argument("--plot", metavar="PNG", help="write the pole map (full and reduced)")
    lz.add_argument("--json", action="store_true", help="print a summary as JSON")
    w = sub.add_parser("sweep", help="trim and stability over a parameter (root loci); flexbeam sweep --help",
                       add_help=False)
    w.add_argument("rest", nargs=argparse.REMAINDER)
    cp = sub.add_parser("campaign", help="gust and turbulence loads, linear models (Dask); flexbeam campaign --help",
                        add_help=False)
    cp.add_argument("rest", nargs=argparse.REMAINDER)
    for name, parser in list(sub.choices.items()) + list(fsub.choices.items()):
        if name not in ("sweep", "campaign", "fmu"):
            add_quiet(parser)
    return p


def _plot_and_json(args, result, plotter: str) -> bool:
    """Write the plot if asked; print the JSON contract and return True if asked."""
    if args.plot:
        from .io import plot

        getattr(plot, plotter)(result, args.plot)
    if args.json:
        print(json.dumps(result.to_json()))
        return True
    return False


def _static(args) -> int:
    from .analysis.static import solve_static

    ac = load_aircraft(args.file)
    t0 = time.perf_counter()
    res = solve_static(ac, load_factor=args.load_factor, verbose=not args.quiet)
    wall = time.perf_counter() - t0
    if _plot_and_json(args, res, "plot_static"):
        return 0
    print(f"{ac.name}: static equilibrium {'converged' if res.converged else 'FAILED'} in "
          f"{res.iterations} Newton iterations ({wall * 1e3:.1f} ms), residual {res.residual_norm:.2e}")
    if res.supported:
        print(f"  free structure solved supported at its reference node {ac.boundary.at}; "
              f"support reaction F = {np.round(res.reaction[:3], 3).tolist()} N, "
              f"M = {np.round(res.reaction[3:], 3).tolist()} N m (node frame)")
    else:
        print(f"  root reaction F = {np.round(res.reaction[:3], 3).tolist()} N, "
              f"M = {np.round(res.reaction[3:], 3).tolist()} N m (node frame)")
    for name, ms in res.members.items():
        und = res.system.mesh.node_pos[res.system.mesh.member_nodes[name]]
        d = np.linalg.norm(ms.positions - und, axis=1)
        k = int(np.argmax(d))
        tip = res.tip_node(name)
        print(f"  {name}: largest displacement {d[k]:.4f} m at node {k + 1}, "
              f"position {np.round(ms.positions[k], 4).tolist()} m; tip twist {ms.twist[tip]:.5f} rad "
              f"(node {tip + 1}, about b1)")
    if args.plot:
        print(f"  plot written to {args.plot}")
    return 0


def _modes(args) -> int:
    from .analysis.modes import modes
    from .analysis.static import solve_static

    ac = load_aircraft(args.file)
    if args.n < 1:
        raise ConfigError(f"--n must be a positive number of modes, got {args.n}", source="command line",
                          key="--n")
    t0 = time.perf_counter()
    about = solve_static(ac) if args.about_static else None
    res = modes(ac, n=args.n, about=about, method="dense" if args.dense else "sparse")
    wall = time.perf_counter() - t0
    if _plot_and_json(args, res, "plot_modes"):
        return 0
    state = "the static equilibrium" if about is not None else "the undeformed, unloaded structure"
    print(f"{ac.name}: {len(res.modes)} modes about {state} ({wall * 1e3:.1f} ms)")
    print(f"  {'#':>3} {'omega [rad/s]':>14} {'f [Hz]':>10}  description")
    for i, md in enumerate(res.modes, 1):
        print(f"  {i:>3} {md.frequency_rad_s:>14.4f} {md.frequency_rad_s / (2 * np.pi):>10.4f}  {md.description}")
    if args.plot:
        print(f"  plot written to {args.plot}")
    return 0


def _speeds(text: str) -> np.ndarray:
    try:
        start, stop, n = text.split(":")
        speeds = np.linspace(float(start), float(stop), int(n))
    except ValueError:
        raise ConfigError(f"--speeds must be START:STOP:N (m/s, m/s, count), got {text!r}", source="command line",
                          key="--speeds", hint="e.g. --speeds 20:45:26") from None
    if len(speeds) < 2 or speeds[0] <= 0 or speeds[-1] <= speeds[0]:
        raise ConfigError(f"--speeds needs 0 < START < STOP and N >= 2, got {text!r}", source="command line",
                          key="--speeds")
    return speeds


def _trim_controls(text: str | None):
    """--trim-controls: a TOML value (an array of names or an inline table of axes)."""
    if text is None:
        return None
    import tomllib

    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"--trim-controls must be a TOML array or inline table, got {text!r} ({exc})",
                          source="command line", key="--trim-controls",
                          hint="e.g. --trim-controls '{pitch = \"elevator\", roll = \"aileron\", yaw = \"rudder\"}'"
                          ) from None


def _maneuver_args(args) -> dict:
    """The maneuver flags as flexbeam.trim's keyword arguments."""
    return {"bank_angle": args.bank_angle_rad, "load_factor": args.load_factor, "sideslip": args.sideslip_rad,
            "engine_out": tuple(args.engine_out or ()), "trim_controls": _trim_controls(args.trim_controls)}


def _trim_args(args, ac) -> dict:
    """The trim condition of the command line; refuses the old ``--gamma`` (degrees) and a
    flight-path angle for an aircraft that glides (without engines it is solved)."""
    if args.gamma is not None:
        try:
            hint = f"--gamma {args.gamma} was degrees: --gamma-rad {np.radians(float(args.gamma)):.6g}"
        except ValueError:
            hint = "give the angle in radians"
        raise ConfigError("--gamma is now --gamma-rad: the flight-path angle in radians, as the file's "
                          "flight_path_angle_rad, the FMU and the signals", source="command line", key="--gamma",
                          hint=hint)
    if args.gamma_rad is not None and not ac.engines:
        raise ConfigError(f"{ac.name} has no engines: its flight-path angle is the glide angle, solved by the trim, "
                          "not given", source="command line", key="--gamma-rad", hint="leave --gamma-rad out")
    return {"airspeed": args.airspeed, "density": args.density, "flight_path_angle": args.gamma_rad,
            **_maneuver_args(args)}


def glide_note(ac, tr) -> str | None:
    """The line that says the flight-path angle was solved (an aircraft without engines glides),
    and that the file's ``flight_path_angle_rad`` is then not used; None with engines.

    Parameters
    ----------
    ac : Aircraft
    tr : TrimResult

    Returns
    -------
    str or None
    """
    if ac.engines:
        return None
    text = f"glide: no engines, so the flight-path angle is solved: {angle_text(tr.flight_path_angle_rad)}"
    if ac.flight.flight_path_angle:
        text += f"; the file's flight_path_angle_rad = {ac.flight.flight_path_angle:g} is not used"
    return text


def _stages(args, total: int) -> Progress:
    """The progress of a command in ``total`` stages (stderr; silent with --quiet)."""
    name = args.command + (f" {args.fmu_command}" if args.command == "fmu" else "")
    return Progress(total, f"flexbeam {name}", unit="stage", enabled=not args.quiet)


def _load_and_trim(args, bar, verbose: bool = False):
    """The stages every trimmed command starts with: (aircraft, trim, start time of the work)."""
    from .analysis.trim import trim

    bar.stage(f"loading {args.file}")
    ac = load_aircraft(args.file)
    cond = _trim_args(args, ac)
    bar.stage("trimming")
    t0 = time.perf_counter()
    return ac, trim(ac, **cond, verbose=verbose), t0


def _trim(args) -> int:
    with _stages(args, 2) as bar:
        ac, res, t0 = _load_and_trim(args, bar, verbose=not args.quiet)
        wall = time.perf_counter() - t0
    if _plot_and_json(args, res, "plot_static"):
        return 0
    gamma = "in level flight" if res.flight_path_angle_rad == 0 else \
        f"flight-path angle {angle_text(res.flight_path_angle_rad)}"
    print(f"{ac.name}: trimmed at {res.airspeed_m_s:g} m/s, density {res.density_kg_m3:g} kg/m^3, {gamma} "
          f"({wall * 1e3:.0f} ms)")
    note = glide_note(ac, res)
    if note:
        print(f"  {note}")
    print(f"  angle of attack {angle_text(res.angle_of_attack_rad)}, pitch {angle_text(res.pitch_angle_rad)}, "
          f"thrust {res.thrust_N:.3f} N")
    for k, v in res.controls_rad.items():
        print(f"  {k}: {angle_text(v)}")
    m = res.maneuver
    if m.lateral or m.kind != "straight":
        p, q, r = res.body_rates_rad_s
        print(f"  {m.describe()}: load factor {res.load_factor:.4f}, bank {angle_text(res.bank_angle_rad)} (Euler "
              f"roll {angle_text(res.roll_angle_rad)}), sideslip {angle_text(res.sideslip_rad)}")
        print(f"  rates p {p:.6g}, q {q:.6g}, r {r:.6g} rad/s; turn rate {res.turn_rate_rad_s:.6g} rad/s, "
              f"pull-up rate {res.path_rate_rad_s:.6g} rad/s")
        if len(res.thrust_per_engine_N) > 1:
            print("  thrust per engine: " + ", ".join(f"{e.name} {t:.4g} N" for e, t in
                                                      zip(ac.engines, res.thrust_per_engine_N)))
    lat = res.lateral_residual
    what = "lateral balance" if m.lateral else "lateral imbalance"
    print(f"  {what}: side force {lat[0]:.2e} N, roll {lat[1]:.2e} N m, yaw {lat[2]:.2e} N m")
    for name, ms in res.members.items():
        z = ms.positions[:, 2]
        print(f"  {name}: vertical deflection range {z.min():.4f} .. {z.max():.4f} m")
    return 0


def _stability(args) -> int:
    from .analysis.stability import stability

    with _stages(args, 3 + bool(args.mode_shapes or args.plot)) as bar:
        ac, tr, t0 = _load_and_trim(args, bar)
        bar.stage("eigenvalues of the linearised aircraft")
        res = stability(ac, tr, method="dense" if args.dense else "sparse")
        wall = time.perf_counter() - t0
        if args.mode_shapes or args.plot:
            bar.stage("plotting")
        if args.mode_shapes:
            from .io.plot import plot_stability_modes

            plot_stability_modes(res, args.mode_shapes)
        if _plot_and_json(args, res, "plot_stability"):
            return 0
    from .analysis.stability import listing

    print(f"{ac.name}: {len(res.modes)} roots about the trim at {tr.airspeed_m_s:g} m/s "
          f"(alpha {angle_text(tr.angle_of_attack_rad)}; {wall * 1e3:.0f} ms)")
    note = glide_note(ac, tr)
    if note:
        print(f"  {note}")
    for line in listing(res.modes):
        print("  " + line)
    return 0


def _flutter(args) -> int:
    from .analysis.flutter import flutter

    ac = load_aircraft(args.file)
    speeds = _speeds(args.speeds)
    if args.max_frequency is not None and not args.max_frequency > 0:
        raise ConfigError(f"--max-frequency must be a positive number of 1/s, got {args.max_frequency}",
                          source="command line", key="--max-frequency")
    t0 = time.perf_counter()
    res = flutter(ac, speeds, density=args.density, about=args.about, progress=not args.quiet,
                  extend=args.extend, max_frequency=args.max_frequency)
    wall = time.perf_counter() - t0
    code = 0
    low = res.unstable_at_lowest_speed
    below = {"flutter": [l for l in low if abs(l.imag) > 1e-6 * abs(l)],
             "divergence": [l for l in low if abs(l.imag) <= 1e-6 * abs(l)]}
    if low:
        roots = "; ".join(f"{'an oscillatory' if kind == 'flutter' else 'a real'} root {l[0].real:.4g}"
                          f"{l[0].imag:+.4g}j 1/s ({kind} speed below the range)"
                          for kind, l in below.items() if l)
        print(f"flexbeam: {ac.name} is already unstable at the lowest speed {res.speeds_m_s[0]:g} m/s: {roots}; "
              f"lower START of --speeds or pass --extend", file=sys.stderr)
        code = EXIT_UNSTABLE_AT_START
    for w in res.warnings:
        print(f"flexbeam: warning: {w}", file=sys.stderr)
    if args.plot:
        from .analysis.flutter_plot import plot_vg

        plot_vg(res, args.plot)
    if args.json:
        print(json.dumps(res.to_json()))
        return code

    def fmt(v, unit, kind):
        if v is None:
            return "below the range (unstable at the lowest speed)" if below[kind] else "none in the sweep"
        return f"{v:.3f} {unit}"

    sp = res.speeds_m_s
    print(f"{ac.name}: {len(sp)} speeds, {sp[0]:g}..{sp[-1]:g} m/s, density {res.density_kg_m3:g} kg/m^3, "
          f"about the {res.about} state, {len(res.branches)} tracked branches ({wall:.2f} s)")
    print(f"  followed roots    {res.window.describe()}")
    for why in res.window.extensions:
        print(f"  {why}")
    if res.extended_from_m_s is not None:
        print(f"  range extended down from {res.extended_from_m_s:g} m/s (unstable there)")
    print(f"  flutter speed     {fmt(res.flutter_speed_m_s, 'm/s', 'flutter')}")
    print(f"  flutter frequency {fmt(res.flutter_frequency_rad_s, 'rad/s', 'flutter')}")
    print(f"  divergence speed  {fmt(res.divergence_speed_m_s, 'm/s', 'divergence')}")
    if args.plot:
        print(f"  V-g / V-f diagram written to {args.plot}")
    return code


def _simulate_start(args, bar):
    """The aircraft and the state a ``simulate`` run starts from: (aircraft, trim or static
    result, airspeed m/s, the case's description)."""
    from .analysis.trim import trim

    ac = load_aircraft(args.file)
    if ac.boundary.kind != "clamped":
        bar.stage("trimming")
        tr = trim(ac, airspeed=args.airspeed, **_maneuver_args(args))
        m = tr.maneuver
        start = f"from the trim of a {m.describe()}" if m.lateral or m.kind != "straight" else "from trim"
        return ac, tr, tr.airspeed_m_s, f"{start} at {tr.airspeed_m_s:g} m/s"
    flags = [f for f, v in (("--bank-angle-rad", args.bank_angle_rad), ("--load-factor", args.load_factor),
                            ("--sideslip-rad", args.sideslip_rad), ("--engine-out", args.engine_out),
                            ("--trim-controls", args.trim_controls)) if v is not None]
    if flags:
        raise ConfigError(f"{', '.join(flags)}: a maneuver needs a free aircraft, {args.file} is clamped",
                          source="command line", key=flags[0])
    # a wind-tunnel run: start from the static aeroelastic equilibrium in the tunnel flow
    from .analysis.static import solve_static
    from .engine.system import System

    bar.stage("static aeroelastic equilibrium in the tunnel flow")
    system = System(ac)
    u = system.default_inputs()
    if args.airspeed is not None:
        if system.aero is None:
            raise ConfigError("--airspeed needs aerodynamics on the clamped structure", source=args.file,
                              key="--airspeed")
        u[system.layout.u_wind] = [-args.airspeed, 0.0, 0.0]
    tr = solve_static(system, u=u)
    airspeed = float(np.linalg.norm(u[system.layout.u_wind]))
    return ac, tr, airspeed, f"in the wind tunnel at {airspeed:g} m/s"


def _simulate(args) -> int:
    from .timedomain.simulate import DiscreteGust, inputs_from_csv, simulate

    if not (args.t_end > 0 and args.dt > 0):
        raise ConfigError(f"--t-end and --dt must be positive, got {args.t_end}, {args.dt}", source="command line",
                          key="--t-end")
    gust = None
    if args.gust:
        try:
            parts = [float(p) for p in args.gust.split(":")]
            amp, length = parts[0], parts[1]
            start = parts[2] if len(parts) > 2 else 1.0
            if len(parts) > 3:
                raise ValueError
        except (ValueError, IndexError):
            raise ConfigError(f"--gust must be AMP:LENGTH[:START] (m/s, m, s), got {args.gust!r}",
                              source="command line", key="--gust") from None
        gust = (amp, length, start)
    with _stages(args, 2) as bar:
        bar.stage(f"loading {args.file}")
        ac, tr, airspeed, case = _simulate_start(args, bar)
    clamped = ac.boundary.kind == "clamped"
    inputs = inputs_from_csv(args.inputs) if args.inputs else {}
    if args.inputs:
        case += f", inputs from {Path(args.inputs).name}"
    if gust is not None:
        amp, length, start = gust
        # the gust front meets the reference node at the start time; each station meets it in turn
        if clamped:  # the tunnel flow carries the field past the wing (along -x at the airspeed)
            if airspeed <= 0:
                raise ConfigError("--gust on a clamped structure needs a tunnel flow", source=args.file,
                                  key="flight.airspeed_m_s", hint="give the structure aerodynamics and an airspeed")
            inputs["gust"] = DiscreteGust(amp, length, front=airspeed * start)  # (x relative to the root)
        else:
            inputs["gust"] = DiscreteGust(amp, length, front=tr.airspeed_m_s * start * np.cos(tr.flight_path_angle_rad))
        case += f", 1-cos gust {amp:g} m/s {'up' if amp >= 0 else 'down'}, {length:g} m long, at {start:g} s"
    elif not args.inputs:
        case += ", no input"
    h = simulate(ac, initial=tr, t_end=args.t_end, dt=args.dt, inputs=inputs, progress=not args.quiet,
                 save_every=args.save_every, adaptive=args.rtol is not None,
                 rtol=args.rtol if args.rtol is not None else 1e-4)
    with _stages(args, bool(args.out) + bool(args.plot) + bool(args.gif)) as bar:
        if args.out:
            bar.stage(f"writing {args.out}")
            h.to_csv(args.out)
        if args.plot:
            bar.stage(f"plotting {args.plot}")
            h.plot(args.plot, title=f"{ac.name}: {case}")
        if args.gif:
            bar.stage(f"animating {args.gif}")
            h.animate(args.gif, every=max(1, int(round(0.1 / (args.dt * args.save_every)))), progress=not args.quiet,
                      title=case)
    o = h.outputs
    print(f"{ac.name}: {args.t_end:g} s simulated {case} in {h.wall_time_s:.2f} s (real-time factor "
          f"{h.real_time_factor:.1f}; {h.stats['iterations'] / max(h.stats['steps'], 1):.2f} Newton iterations "
          f"per step, {h.stats['factorizations']} factorisations, {h.stats['rejected']} rejected steps)")
    if not clamped:
        note = glide_note(ac, tr)
        if note:
            print(f"  {note}")
    for k in ("airspeed_m_s", "alpha_rad", "pitch_rad", "roll_rad", "load_factor") if not clamped else \
            [k for k in o if k.startswith("root_M")]:
        print(f"  {k:>14}: min {o[k].min():9.4f}  max {o[k].max():9.4f}  final {o[k][-1]:9.4f}")
    for k in (k for k in o if k.startswith("tip_dz")):
        print(f"  {k:>14}: min {o[k].min():9.4f}  max {o[k].max():9.4f}")
    if args.out:
        print(f"  outputs and inputs written to {args.out}")
    if args.plot:
        print(f"  plot written to {args.plot}")
    if args.gif:
        print(f"  animation written to {args.gif}")
    return 0


def _fmu(args) -> int:
    from .errors import require
    from .fmu.platforms import resolve

    require("fmpy", "building an FMU", "fmu")  # the FMI headers and the validation
    # the FMU's binaries are compiled here: a missing compiler (or MinGW-w64 for win64) is a
    # missing dependency, said before the build starts rather than as a traceback from inside it
    try:
        resolve(args.platform)
    except ValueError as err:
        raise ConfigError(str(err), source="command line", key="--platform", hint="e.g. --platform linux64,win64") from None
    from .fmu import build_fmu

    path = build_fmu(args.file, args.out, fmi_version=args.fmi_version, internal_step_s=args.internal_step,
                     validate=not args.no_validate, platforms=args.platform, progress=not args.quiet)
    print(f"FMU written to {path}" + ("" if args.no_validate else " (fmpy validation: no problems)"))
    return 0


def _band(text: str | None):
    """``--band [LO:]HI`` as None, HI or (LO, HI), rad/s."""
    if text is None:
        return None
    try:
        parts = [float(p) for p in text.split(":")]
        if len(parts) not in (1, 2) or not all(np.isfinite(parts)) or (len(parts) == 2 and not 0 <= parts[0]) \
                or not parts[-1] > (parts[0] if len(parts) == 2 else 0):
            raise ValueError
    except ValueError:
        raise ConfigError(f"--band must be HI or LO:HI, rad/s, with 0 <= LO < HI, got {text!r}",
                          source="command line", key="--band", hint="e.g. --band 30 or --band 0.1:30") from None
    return parts[0] if len(parts) == 1 else tuple(parts)


def _linearize(args) -> int:
    from .linear.linearize import linearize

    band = _band(args.band)
    if band is not None and not args.reduce:
        raise ConfigError("--band sets the band of the reduction error: it needs --reduce", source="command line",
                          key="--band")
    if args.reduce:
        method, _, num = args.reduce.partition(":")
        if method not in ("modal", "balanced", "matchdc") or not num.isdigit():
            raise ConfigError(f"--reduce expects modal:K, balanced:N or matchdc:N, got {args.reduce!r}",
                              source="command line", key="--reduce")
    with _stages(args, 4 + bool(args.reduce) + bool(args.plot)) as bar:
        ac, tr, t0 = _load_and_trim(args, bar)
        bar.stage("linearising")
        split = (lambda v: [x.strip() for item in v for x in item.split(",") if x.strip()] if v else None)
        lm = linearize(ac, tr, inputs=split(args.inputs), outputs=split(args.outputs))
        wall = time.perf_counter() - t0
        red = None
        if args.reduce:
            bar.stage(f"reducing ({args.reduce})")
            red = lm.reduce(method=method, elastic_modes=int(num), band=band) if method == "modal" else \
                lm.reduce(method=method, order=int(num), band=band)
        bar.stage(f"writing {args.out}")
        path = lm.save(args.out)
        red_path = None
        if red is not None:
            red_path = lm.with_statespace(red.system, note=red.summary().splitlines()[0]).save(
                path.with_name(path.stem + "_reduced" + path.suffix))
        if args.plot:
            bar.stage(f"plotting {args.plot}")
            from .io.plot import plot_poles

            plot_poles(lm, args.plot, reduced=None if red is None else red.system)
    summary = {"states": lm.n_states, "inputs": lm.input_names, "outputs": lm.output_names,
               "poles": [{"real": float(l.real), "imag": float(l.imag), "label": lab}
                         for l, lab in lm.describe_poles(20.0)],
               "flight_path_angle_rad": tr.flight_path_angle_rad, "flight_path_angle_solved": not ac.engines,
               "file": str(path)}
    if red is not None:
        summary["reduced"] = {"states": red.order, "method": red.method, "error_hinf": red.error_hinf,
                              "error_hinf_frequency_rad_s": red.error_peak_frequency_rad_s,
                              "error_bound": red.error_bound, "band": red.band.to_json(), "file": str(red_path)}
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"{ac.name}: linear model about the trim at {tr.airspeed_m_s:g} m/s in {wall:.2f} s: "
          f"{lm.n_states} states, inputs {', '.join(lm.input_names)}")
    note = glide_note(ac, tr)
    if note:
        print(f"  {note}")
    print(f"  outputs {', '.join(lm.output_names)}")
    from .analysis.stability import listing

    print("  poles with |lambda| <= 20 rad/s (upper half plane):")
    for line in listing(lm.describe_poles(20.0)):
        print("    " + line)
    print(f"  model written to {path}")
    if red is not None:
        for line in _reduction_report(red, band is None):
            print("  " + line)
        print(f"  reduced model written to {red_path}")
    if args.plot:
        print(f"  pole map written to {args.plot}")
    return 0


def _reduction_report(red, default_band: bool) -> list[str]:
    """What ``linearize --reduce`` says of a reduction: orders, the error over the band (overall,
    the worst channel and the table of channels), then the H-infinity error over all frequencies."""
    b = red.band
    lo, hi = b.band_rad_s
    top = float(np.max(np.abs(red.kept_eigenvalues))) if len(red.kept_eigenvalues) else 0.0
    why = f" (a decade above the highest retained mode, {top:.4g} rad/s; --band to change)" if default_band else ""
    own = red.summary().splitlines()
    own = own[:len(own) - len(b.summary().splitlines())]  # (the band's lines are said in full below)
    lines = own[:2]
    lines.append(f"error over the band {lo:.4g} .. {hi:.4g} rad/s{why}:")
    lines.append(f"  largest singular value {b.error:.3e} at {b.peak_frequency_rad_s:.4g} rad/s (absolute, output "
                 "unit per input unit)")
    w = b.worst()
    if w is not None:
        lines.append(f"  worst channel: {w[0]} from {w[1]}, {w[2]:.2%} of the channel's largest gain in the band "
                     f"(error peak at {w[3]:.4g} rad/s)")
    lines.append("  per channel, the peak error relative to the channel's largest gain in the band "
                 "(-: not coupled, gain at round-off):")
    lines += ["    " + row for row in b.table().splitlines()]
    lines.append("over all frequencies:" + (f" the peak at {red.error_peak_frequency_rad_s:.4g} rad/s is above the "
                                             "band" if red.error_peak_frequency_rad_s > hi else ""))
    lines += ["  " + line for line in own[2:]]
    return lines


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``flexbeam`` command; returns the exit code."""
    rest = sys.argv[1:] if argv is None else [str(a) for a in argv]
    # sweep and campaign are delegated whole (argparse's REMAINDER drops a leading --help), with a
    # --quiet given before them
    lead = 0
    while rest[lead:lead + 1] in (["-q"], ["--quiet"]):
        lead += 1
    if rest[lead:lead + 1] in (["campaign"], ["sweep"]):
        if rest[lead] == "campaign":
            from .campaign.cli import main as delegate
        else:
            from .sweep import main as delegate
        return delegate(rest[lead + 1:] + (["--quiet"] if lead else []))
    args = _parser().parse_args(rest)
    try:
        return {"static": _static, "modes": _modes, "trim": _trim, "stability": _stability,
                "flutter": _flutter, "simulate": _simulate, "fmu": _fmu,
                "linearize": _linearize}[args.command](args)
    except BrokenPipeError:  # stdout closed early (`flexbeam trim FILE --json | head`): not an error
        _silence_stdout()
        return 0
    except FlutterWindowError as err:
        print(f"flexbeam: error: {err}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    except ConvergenceError as err:
        print(f"flexbeam: the solver did not converge: {err}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    except IntegrationError as err:
        print(f"flexbeam: the time march failed: {err}", file=sys.stderr)
        return EXIT_NOT_CONVERGED
    except MissingDependency as err:
        print(f"flexbeam: error: {err}", file=sys.stderr)
        return EXIT_MISSING_DEPENDENCY
    except FlexbeamError as err:  # ConfigError and the other input errors
        print(f"flexbeam: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ImportError as err:
        missing = _missing_optional(err)
        if missing is None:
            raise
        print(f"flexbeam: error: {MissingDependency(missing, f'flexbeam {args.command}')}", file=sys.stderr)
        return EXIT_MISSING_DEPENDENCY
    except RuntimeError as err:
        from .engine.build import CompilerNotFound

        if not isinstance(err, CompilerNotFound):
            raise
        print(f"flexbeam: error: {err}", file=sys.stderr)
        return EXIT_MISSING_DEPENDENCY


def _silence_stdout() -> None:
    """Point stdout at the null device, so that the interpreter's final flush of a closed pipe
    raises nothing more."""
    import os

    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def _missing_optional(err: ImportError) -> str | None:
    """The optional package whose absence raised ``err`` (itself or its cause), else None."""
    while err is not None:
        name = (getattr(err, "name", None) or "").split(".")[0]
        if name in EXTRAS:
            return name
        err = err.__cause__ if isinstance(err.__cause__, ImportError) else None
    return None


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
