"""The ``flexbeam`` command.

Sub-commands::

    flexbeam static    FILE [--json] [--plot PNG] [--load-factor F]
    flexbeam modes     FILE [--n N] [--json] [--plot PNG] [--about-static] [--dense]
    flexbeam trim      FILE [--airspeed V] [--density RHO] [--gamma DEG] [--json] [--plot PNG]
                       [--bank-angle-rad MU] [--load-factor N] [--sideslip-rad BETA] [--engine-out ENGINE]
                       [--trim-controls AXES]  (the maneuver flags also for stability, linearize and simulate)
    flexbeam stability FILE [--airspeed V] [--density RHO] [--gamma DEG] [--json] [--plot PNG] [--dense]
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
    flexbeam linearize FILE [--airspeed V] [--density RHO] [--gamma DEG] [--inputs A B] [--outputs A B]
                       [--reduce modal:K|balanced:N|matchdc:N] [--plot PNG] [--json] -o MODEL.npz|.mat

Exit codes (also in ``flexbeam --help``): 0 success, 2 bad input (ConfigError and usage errors,
printed without a traceback), 3 a solver that did not converge or a failed time march, 4 a
missing optional dependency (a package of an extra, or the C compiler): the message says what
to install.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from .errors import (EXIT_BAD_INPUT, EXIT_MISSING_DEPENDENCY, EXIT_NOT_CONVERGED, EXIT_UNSTABLE_AT_START, EXTRAS,
                     ConfigError, ConvergenceError, FlexbeamError, FlutterWindowError, MissingDependency)
from .model.config import load_aircraft
from .timedomain.integrate import IntegrationError

EXIT_CODES = f"""exit codes:
  0  success
  {EXIT_BAD_INPUT}  bad input: an invalid file, key or option (the message names it)
  {EXIT_NOT_CONVERGED}  a solver did not converge, or the time march failed, or a flutter sweep could not
     bring an unstable root into its followed set (the message says which --max-frequency to give)
  {EXIT_MISSING_DEPENDENCY}  an optional dependency is missing (a package of an extra, or the C compiler);
     the message says what to install
  {EXIT_UNSTABLE_AT_START}  flutter: the wing is already unstable at the lowest speed of the sweep"""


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
                                "(intrinsic beams): statics, modes, trim, stability, flutter, sweeps.",
                                epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("static", help="nonlinear static equilibrium under gravity and applied loads")
    s.add_argument("file", help="aircraft description (TOML)")
    s.add_argument("--json", action="store_true", help="print the result as JSON")
    s.add_argument("--plot", metavar="PNG", help="write a 3-D plot of the deformed shape")
    s.add_argument("--load-factor", type=float, default=1.0, help="multiply gravity and loads (default 1)")
    m = sub.add_parser("modes", help="natural frequencies and mode shapes")
    m.add_argument("file", help="aircraft description (TOML)")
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
        t.add_argument("file", help="aircraft description (TOML)")
        t.add_argument("--airspeed", type=float, help="m/s (default: the file's [flight])")
        t.add_argument("--density", type=float, help="kg/m^3 (default: the file's [flight])")
        t.add_argument("--gamma", type=float, help="flight-path angle, deg, climb positive")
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
    f.add_argument("file", help="aircraft description (TOML), clamped, with lifting surfaces")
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
    sm.add_argument("file", help="aircraft description (TOML): free, with trim data, or clamped (a wind-tunnel "
                                 "model: the air blows along -x at the file's airspeed)")
    sm.add_argument("--t-end", type=float, required=True, help="simulated time, s")
    sm.add_argument("--dt", type=float, default=0.01, help="time step, s (default 0.01)")
    sm.add_argument("--airspeed", type=float, help="trim airspeed or tunnel speed, m/s (default: the file's)")
    sm.add_argument("--inputs", metavar="CSV", help="input histories: a time_s column and one column per input, named as the FMU's "
                         "(e.g. flap_rad, thrust_motor_N, wind_down_m_s)")
    sm.add_argument("--gust", metavar="AMP:LENGTH[:START]",
                    help="1-cos vertical gust the aircraft flies through (or the tunnel flow carries past a clamped "
                         "wing): peak m/s, gust length m, time the front meets the reference node, s (default 1 s); "
                         "each strip meets it in turn")
    sm.add_argument("--out", metavar="CSV", help="write the outputs")
    sm.add_argument("--plot", metavar="PNG", help="plot the main outputs")
    sm.add_argument("--gif", metavar="GIF", help="write an animation of the deformed aircraft")
    sm.add_argument("--save-every", type=int, default=1, help="save every N steps (default 1)")
    sm.add_argument("--rtol", type=float, help="error-controlled steps with this local tolerance "
                                               "(relative to typical magnitudes); --dt is then the first step")
    _maneuver_options(sm, "the trim the run starts from (free aircraft; default: wings-level flight)")
    fm = sub.add_parser("fmu", help="self-contained FMI 2.0 / 3.0 co-simulation FMU of an aircraft (needs a C "
                        "compiler and the fmu extra)")
    fsub = fm.add_subparsers(dest="fmu_command", required=True)
    fbld = fsub.add_parser("build", help="build the FMU of an aircraft file")
    fbld.add_argument("file", help="aircraft description (TOML), free, with trim data")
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
    lz.add_argument("file", help="aircraft description (TOML)")
    lz.add_argument("--airspeed", type=float, help="m/s (default: the file's [flight])")
    lz.add_argument("--density", type=float, help="kg/m^3 (default: the file's [flight])")
    lz.add_argument("--gamma", type=float, help="flight-path angle, deg, climb positive")
    _maneuver_options(lz)
    lz.add_argument("--inputs", nargs="+", metavar="NAME",
                    help="input names, space- or comma-separated (default: controls and thrust per engine)")
    lz.add_argument("--outputs", nargs="+", metavar="NAME",
                    help="output names, space- or comma-separated (default: speeds, angles, rates, altitude, "
                         "load factor, tip deflections)")
    lz.add_argument("--reduce", metavar="METHOD:N", help="also reduce: modal:K (rigid body + K elastic modes, "
                                                         "residualised), balanced:N or matchdc:N (N states)")
    lz.add_argument("-o", "--out", metavar="MODEL", required=True, help="model file to write (.npz or .mat)")
    lz.add_argument("--plot", metavar="PNG", help="write the pole map (full and reduced)")
    lz.add_argument("--json", action="store_true", help="print a summary as JSON")
    w = sub.add_parser("sweep", help="trim and stability over a parameter (root loci)", add_help=False)
    w.add_argument("rest", nargs=argparse.REMAINDER)
    cp = sub.add_parser("campaign", help="gust and turbulence loads, linear models (Dask)", add_help=False)
    cp.add_argument("rest", nargs=argparse.REMAINDER)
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
    res = solve_static(ac, load_factor=args.load_factor, verbose=not args.json)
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


def _trim_args(args):
    gamma = None if args.gamma is None else np.radians(args.gamma)
    return {"airspeed": args.airspeed, "density": args.density, "flight_path_angle": gamma, **_maneuver_args(args)}


def _trim(args) -> int:
    from .analysis.trim import trim

    ac = load_aircraft(args.file)
    t0 = time.perf_counter()
    res = trim(ac, **_trim_args(args), verbose=not args.json)
    wall = time.perf_counter() - t0
    if _plot_and_json(args, res, "plot_static"):
        return 0
    print(f"{ac.name}: trimmed at {res.airspeed_m_s:g} m/s, density {res.density_kg_m3:g} kg/m^3, "
          f"flight-path angle {np.degrees(res.flight_path_angle_rad):.3f} deg ({wall * 1e3:.0f} ms)")
    print(f"  angle of attack {res.angle_of_attack_deg:.4f} deg, pitch {np.degrees(res.pitch_angle_rad):.4f} deg, "
          f"thrust {res.thrust_N:.3f} N")
    for k, v in res.controls_rad.items():
        print(f"  {k}: {np.degrees(v):.4f} deg")
    m = res.maneuver
    if m.lateral or m.kind != "straight":
        p, q, r = res.body_rates_rad_s
        print(f"  {m.describe()}: load factor {res.load_factor:.4f}, bank {res.bank_angle_rad:.6g} rad (Euler roll "
              f"{res.roll_angle_rad:.6g} rad), sideslip {res.sideslip_rad:.6g} rad")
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
    from .analysis.trim import trim

    ac = load_aircraft(args.file)
    t0 = time.perf_counter()
    tr = trim(ac, **_trim_args(args))
    res = stability(ac, tr, method="dense" if args.dense else "sparse")
    wall = time.perf_counter() - t0
    if args.mode_shapes:
        from .io.plot import plot_stability_modes

        plot_stability_modes(res, args.mode_shapes)
    if _plot_and_json(args, res, "plot_stability"):
        return 0
    from .analysis.stability import listing

    print(f"{ac.name}: {len(res.modes)} roots about the trim at {tr.airspeed_m_s:g} m/s "
          f"(alpha {tr.angle_of_attack_deg:.3f} deg; {wall * 1e3:.0f} ms)")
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
    res = flutter(ac, speeds, density=args.density, about=args.about, progress=not args.json, extend=args.extend,
                  max_frequency=args.max_frequency)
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


def _simulate(args) -> int:
    from .analysis.trim import trim
    from .timedomain.simulate import DiscreteGust, inputs_from_csv, simulate

    ac = load_aircraft(args.file)
    if not (args.t_end > 0 and args.dt > 0):
        raise ConfigError(f"--t-end and --dt must be positive, got {args.t_end}, {args.dt}", source="command line",
                          key="--t-end")
    clamped = ac.boundary.kind == "clamped"
    flags = [f for f, v in (("--bank-angle-rad", args.bank_angle_rad), ("--load-factor", args.load_factor),
                            ("--sideslip-rad", args.sideslip_rad), ("--engine-out", args.engine_out),
                            ("--trim-controls", args.trim_controls)) if v is not None]
    if clamped and flags:
        raise ConfigError(f"{', '.join(flags)}: a maneuver needs a free aircraft, {args.file} is clamped",
                          source="command line", key=flags[0])
    if clamped:
        # a wind-tunnel run: start from the static aeroelastic equilibrium in the tunnel flow
        from .analysis.static import solve_static
        from .engine.system import System

        system = System(ac)
        u = system.default_inputs()
        if args.airspeed is not None:
            if system.aero is None:
                raise ConfigError("--airspeed needs aerodynamics on the clamped structure", source=args.file,
                                  key="--airspeed")
            u[system.layout.u_wind] = [-args.airspeed, 0.0, 0.0]
        tr = solve_static(system, u=u)
        airspeed = float(np.linalg.norm(u[system.layout.u_wind]))
    else:
        tr = trim(ac, airspeed=args.airspeed, **_maneuver_args(args))
        airspeed = tr.airspeed_m_s
    inputs = inputs_from_csv(args.inputs) if args.inputs else {}
    if args.gust:
        try:
            parts = [float(p) for p in args.gust.split(":")]
            amp, length = parts[0], parts[1]
            start = parts[2] if len(parts) > 2 else 1.0
        except (ValueError, IndexError):
            raise ConfigError(f"--gust must be AMP:LENGTH[:START] (m/s, m, s), got {args.gust!r}",
                              source="command line", key="--gust") from None
        # the gust front meets the reference node at the start time; each station meets it in turn
        if clamped:  # the tunnel flow carries the field past the wing (along -x at the airspeed)
            if airspeed <= 0:
                raise ConfigError("--gust on a clamped structure needs a tunnel flow", source=args.file,
                                  key="flight.airspeed_m_s", hint="give the structure aerodynamics and an airspeed")
            inputs["gust"] = DiscreteGust(amp, length, front=airspeed * start)  # (x relative to the root)
        else:
            inputs["gust"] = DiscreteGust(amp, length, front=tr.airspeed_m_s * start * np.cos(tr.flight_path_angle_rad))
    h = simulate(ac, initial=tr, t_end=args.t_end, dt=args.dt, inputs=inputs, progress=True,
                 save_every=args.save_every, adaptive=args.rtol is not None,
                 rtol=args.rtol if args.rtol is not None else 1e-4)
    if args.out:
        h.to_csv(args.out)
    if args.plot:
        h.plot(args.plot)
    if args.gif:
        h.animate(args.gif, every=max(1, int(round(0.1 / (args.dt * args.save_every)))))
    o = h.outputs
    print(f"{ac.name}: {args.t_end:g} s simulated in {h.wall_time_s:.2f} s (real-time factor "
          f"{h.real_time_factor:.1f}; {h.stats['iterations'] / max(h.stats['steps'], 1):.2f} Newton iterations "
          f"per step, {h.stats['factorizations']} factorisations, {h.stats['rejected']} rejected steps)")
    if not clamped and (tr.maneuver.lateral or tr.maneuver.kind != "straight"):
        print(f"  from the trim of a {tr.maneuver.describe()}")
    for k in ("airspeed_m_s", "alpha_rad", "pitch_rad", "roll_rad", "load_factor") if not clamped else \
            [k for k in o if k.startswith("root_M")]:
        print(f"  {k:>14}: min {o[k].min():9.4f}  max {o[k].max():9.4f}  final {o[k][-1]:9.4f}")
    for k in (k for k in o if k.startswith("tip_dz")):
        print(f"  {k:>14}: min {o[k].min():9.4f}  max {o[k].max():9.4f}")
    if args.out:
        print(f"  outputs written to {args.out}")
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
                     validate=not args.no_validate, platforms=args.platform)
    print(f"FMU written to {path}" + ("" if args.no_validate else " (fmpy validation: no problems)"))
    return 0


def _linearize(args) -> int:
    from .analysis.trim import trim
    from .linear.linearize import linearize

    ac = load_aircraft(args.file)
    t0 = time.perf_counter()
    tr = trim(ac, **_trim_args(args))
    split = (lambda v: [x.strip() for item in v for x in item.split(",") if x.strip()] if v else None)
    lm = linearize(ac, tr, inputs=split(args.inputs), outputs=split(args.outputs))
    wall = time.perf_counter() - t0
    red = None
    if args.reduce:
        method, _, num = args.reduce.partition(":")
        if method not in ("modal", "balanced", "matchdc") or not num.isdigit():
            raise ConfigError(f"--reduce expects modal:K, balanced:N or matchdc:N, got {args.reduce!r}",
                              source="command line", key="--reduce")
        red = lm.reduce(method=method, elastic_modes=int(num)) if method == "modal" else \
            lm.reduce(method=method, order=int(num))
    path = lm.save(args.out)
    red_path = None
    if red is not None:
        red_path = lm.with_statespace(red.system, note=red.summary().splitlines()[0]).save(
            path.with_name(path.stem + "_reduced" + path.suffix))
    if args.plot:
        from .io.plot import plot_poles

        plot_poles(lm, args.plot, reduced=None if red is None else red.system)
    summary = {"states": lm.n_states, "inputs": lm.input_names, "outputs": lm.output_names,
               "poles": [{"real": float(l.real), "imag": float(l.imag), "label": lab}
                         for l, lab in lm.describe_poles(20.0)],
               "file": str(path)}
    if red is not None:
        summary["reduced"] = {"states": red.order, "method": red.method, "error_hinf": red.error_hinf,
                              "error_bound": red.error_bound, "file": str(red_path)}
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"{ac.name}: linear model about the trim at {tr.airspeed_m_s:g} m/s in {wall:.2f} s: "
          f"{lm.n_states} states, inputs {', '.join(lm.input_names)}")
    print(f"  outputs {', '.join(lm.output_names)}")
    from .analysis.stability import listing

    print("  poles with |lambda| <= 20 rad/s (upper half plane):")
    for line in listing(lm.describe_poles(20.0)):
        print("    " + line)
    print(f"  model written to {path}")
    if red is not None:
        print("  " + red.summary().replace("\n", "\n  "))
        print("  " + _relative_error(lm, red))
        print(f"  reduced model written to {red_path}")
    if args.plot:
        print(f"  pole map written to {args.plot}")
    return 0


def _relative_error(lm, red) -> str:
    """The reduction error relative to the full model's gain at the error's peak frequency."""
    from .linear.reduce import frequency_response

    w = red.error_peak_frequency_rad_s
    gain = float(np.linalg.norm(frequency_response(lm.to_statespace(), [w])[0], 2))
    if not np.isfinite(gain) or gain <= 0:
        return f"(the full model's gain at {w:.4g} rad/s is not finite: no relative error)"
    return (f"relative to the full model's largest gain at {w:.4g} rad/s, {gain:.3e}, the error is "
            f"{red.error_hinf / gain:.2%}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``flexbeam`` command; returns the exit code."""
    rest = sys.argv[1:] if argv is None else [str(a) for a in argv]
    # sweep and campaign are delegated whole (argparse's REMAINDER drops a leading --help)
    if rest[:1] == ["campaign"]:
        from .campaign.cli import main as campaign_main

        return campaign_main(rest[1:])
    if rest[:1] == ["sweep"]:
        from .sweep import main as sweep_main

        return sweep_main(rest[1:])
    args = _parser().parse_args(argv)
    try:
        return {"static": _static, "modes": _modes, "trim": _trim, "stability": _stability,
                "flutter": _flutter, "simulate": _simulate, "fmu": _fmu,
                "linearize": _linearize}[args.command](args)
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
