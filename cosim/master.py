"""The co-simulation master: JSBSim atmosphere and winds driving the flexbeam FMU.

Gauss-Seidel coupling with fixed macro steps ``H``: at ``t_k`` the master reads the FMU's
outputs, asks the coupler (:class:`cosim.coupler.Coupler`) for the inputs to hold over the step
-- JSBSim (advanced one step of ``H``) gives the density and the wind at the FMU's altitude
(steady wind, turbulence and the scenario's discrete gust, JSBSim's 1-cos "cosine gust" started
at the first macro step at or after its start time), the scenario's controllers
(:mod:`cosim.controllers`) step on the FMU outputs at ``t_k``, the command schedules and the
propulsion follow (a controller's commands override the scheduled ones, its throttle drives the
engines) -- records (:mod:`cosim.recording`), sets the FMU's inputs and calls ``doStep(t_k, H)``.
The scenario is checked against the FMU first (:mod:`cosim.checks`).  Inputs are held over the
macro step; a step the FMU refuses is redone from its saved state in sub-steps (``rollback``).

With turbulence, JSBSim's airspeed (imposed as a head wind) follows the FMU's airspeed.  With
``propulsion = "jsbsim"`` a second JSBSim instance (one motor + propeller per FMU thrust input,
stepped at the FMU's internal step) is first trimmed and spun up alone at the trim airspeed,
then, every macro step, given the FMU's airspeed and altitude and the scheduled throttle,
advanced ``H`` and its engine thrusts (``propulsion/engine[i]/thrust-lbs``) fed to the FMU's
thrust inputs.
"""
from __future__ import annotations

import hashlib
import tempfile
import time
from pathlib import Path

import numpy as np

from flexbeam.fmu import FMUSlave, report_from_outputs
from flexbeam.io import Progress, grid_times

from .atmosphere import JSBSimAtmosphere
from .checks import Ports, check_scenario
from .coupler import Coupler
from .recording import RECORDED, Recorder, Recording
from .scenario import Scenario, load_scenario

__all__ = ["RECORDED", "Recording", "cost_ratio", "fmu_for", "replay", "run", "trim_jsbsim_throttle"]


def fmu_for(aircraft, cache_dir=None, airspeed_m_s: float | None = None, density_kg_m3: float | None = None,
            progress: bool = False) -> Path:
    """Build (or reuse from a cache) the native FMU of an aircraft file.

    One FMU per aircraft serves every scenario: the FMU trims at initialisation at its
    ``trim_airspeed_m_s`` and ``trim_density_kg_m3`` parameters (set by the master from the
    scenario), starting from the trim computed when it is built.

    Parameters
    ----------
    aircraft : path-like
    cache_dir : path-like, optional
        Default: ``<tempdir>/flexbeam-cosim``.
    airspeed_m_s, density_kg_m3 : float, optional
        Condition of the build-time trim (default: the aircraft file's); part of the cache key.
    progress : bool
        Say the stages of a build on stderr (:func:`flexbeam.fmu.build_fmu`).

    Returns
    -------
    Path
    """
    from flexbeam.fmu import build_fmu

    aircraft = Path(aircraft).resolve()
    # the FMU is built by flexbeam from the engine's C sources: all are part of the key
    h = hashlib.sha1(aircraft.read_bytes() + str(aircraft).encode() + repr((airspeed_m_s, density_kg_m3)).encode())
    import flexbeam

    for src in sorted(Path(flexbeam.__file__).parent.rglob("*.py")):
        h.update(src.read_bytes())
    from flexbeam.fmu import SOURCE_DIR

    for src in sorted(SOURCE_DIR.rglob("*.[pc]*")):
        if src.suffix in (".py", ".c", ".h"):
            h.update(src.read_bytes())
    digest = h.hexdigest()[:12]
    cache = Path(cache_dir) if cache_dir else Path(tempfile.gettempdir()) / "flexbeam-cosim"
    cache.mkdir(parents=True, exist_ok=True)
    out = cache / f"{aircraft.stem}-{digest}.fmu"
    if not out.is_file():
        build_fmu(aircraft, out, airspeed_m_s=airspeed_m_s, density_kg_m3=density_kg_m3, progress=progress)
    return out


def _open_slave(fmu_file: Path, sc: Scenario, rho0: float) -> FMUSlave:
    """The FMU instantiated and initialised at the scenario's trim conditions (the FMU trims at
    initialisation at its trim_* parameters)."""
    slave = FMUSlave(fmu_file, "aircraft")
    params = {"trim_airspeed_m_s": sc.airspeed_m_s, "trim_density_kg_m3": rho0,
              "initial_altitude_m": sc.altitude_m, "internal_step_s": sc.internal_step_s}
    try:
        slave.initialize({k: v for k, v in params.items() if k in slave.vr})
    except BaseException:
        slave.close()
        raise
    return slave


def run(scenario: Scenario | str | Path, out=None, plot=None, progress: bool = True,
        fmu_path=None) -> Recording:
    """Run a co-simulation scenario.

    Parameters
    ----------
    scenario : Scenario or path-like
        A scenario, or a scenario file to load.
    out : path-like, optional
        Write the recording as CSV here (also when the run stops early).
    plot : path-like, optional
        Write a plot of the recording here.
    progress : bool
        A progress bar on stderr when it is a terminal (:mod:`flexbeam.io.progress`).
    fmu_path : path-like, optional
        Use this FMU instead of the scenario's (or the one built from its aircraft).

    Returns
    -------
    Recording
        With ``status == "stopped"`` and the reason in ``message`` when a ``doStep`` returned
        Discard or Error (what was recorded until then is kept).

    Raises
    ------
    ConfigError
        If a name of the scenario is not a signal of the FMU (:func:`cosim.checks.check_scenario`).
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    H = sc.macro_step_s
    n_steps = int(round(sc.duration_s / H))
    atm = JSBSimAtmosphere(altitude_m=sc.altitude_m, dt=H, wind_ned_m_s=sc.wind_ned_m_s, turbulence=sc.turbulence,
                           airspeed_m_s=sc.airspeed_m_s if sc.turbulence is not None else 0.0)
    rho0 = sc.density_kg_m3 if sc.density_kg_m3 is not None else atm.density(sc.altitude_m)
    fmu_file = Path(fmu_path) if fmu_path else (sc.fmu if sc.fmu else
                                                fmu_for(sc.aircraft, progress=progress))  # trimmed at initialisation
    slave = _open_slave(fmu_file, sc, rho0)
    try:
        ports = Ports.of(slave.outputs, slave.inputs)
        check_scenario(sc, ports, sc.propulsion == "jsbsim")
        trim = {n: slave.value(f"trim_{n}") for n in ports.controls if f"trim_{n}" in slave.vr}
        trim_thrust = slave.value("trim_thrust_N")
        prop, trim_throttle = None, None
        if sc.propulsion == "jsbsim":
            prop = JSBSimAtmosphere(altitude_m=sc.altitude_m, dt=sc.internal_step_s,
                                    engines=len(ports.thrust_inputs), airspeed_m_s=sc.airspeed_m_s,
                                    substeps=max(int(round(H / sc.internal_step_s)), 1))
            trim_throttle = trim_jsbsim_throttle(prop, trim_thrust)
        y0 = dict(zip(slave.outputs, slave.get(slave.outputs)))
        coupler = Coupler(sc, ports, atm, trim, trim_thrust, y0, prop=prop, trim_throttle=trim_throttle)
        recorder = Recorder(slave.outputs, slave.inputs, coupler.setpoint_names, rows=n_steps + 1)
        # per step: one fmi2GetReal of every output and one fmi2SetReal of every input the
        # coupler gives, on arrays allocated once; the rollback state is updated in place
        out_port = slave.port(slave.outputs)
        out_names = out_port.names
        in_port = None  # the inputs the coupler gives (the same every step), known at the first
        saved = [None]
        retries: list = []
        status, message = "ok", ""
        recorded_t = grid_times(np.arange(n_steps + 1), H)  # exact decimals k H in the recording
        t_loop, c_loop = time.perf_counter(), time.thread_time()
        try:
            with Progress(n_steps, "cosim", unit="step", enabled=progress) as bar:
                for k in range(n_steps + 1):
                    t = k * H
                    y = out_port.read()
                    u, throttle, thrust, sps = coupler.inputs(t, dict(zip(out_names, y.tolist())),
                                                              final=k == n_steps)
                    recorder.add(float(recorded_t[k]), y, u, throttle, thrust, sps)
                    if k == n_steps:
                        break
                    if in_port is None:
                        in_port = slave.port([n for n in slave.inputs if n in u])
                    in_port.write([u[n] for n in in_port.names])
                    failure = _macro_step(slave, t, H, sc.rollback, retries, saved)
                    if failure:
                        status, message = "stopped", failure
                        break
                    bar.advance(1)
            stepping, stepping_cpu = time.perf_counter() - t_loop, time.thread_time() - c_loop
        finally:
            if saved[0] is not None:
                slave.fmu.freeFMUState(saved[0])
        limits = slave.validity_limits()
        validity_log = [m for _, m in slave.log if "angle of attack outside" in m or "sideslip beyond" in m]
    finally:
        slave.close()
    rec = recorder.recording(status, message, retries, sc.record, stepping, stepping_cpu)
    rec.title = case_title(sc, fmu_file)
    if limits:  # the validity monitoring of the recorded outputs (flexbeam.timedomain.validity)
        rec.validity = report_from_outputs(rec.time_s, rec.outputs, limits)
        rec.validity_log = validity_log
    if out is not None:
        rec.to_csv(out)
    if plot is not None:
        rec.plot(plot)
    return rec


def case_title(sc: Scenario, fmu_file=None) -> str:
    """The aircraft and the case of a scenario, for a plot's title and a recording's summary:
    the aircraft's name, the scenario file, the condition, the gust or turbulence, the controllers.

    Parameters
    ----------
    sc : Scenario
    fmu_file : path-like, optional
        The FMU run (named when the scenario gives no aircraft file).

    Returns
    -------
    str
    """
    name = None
    if sc.aircraft is not None:
        try:
            from flexbeam.model.config import load_aircraft

            name = load_aircraft(sc.aircraft).name
        except Exception:  # (a title is no reason to fail a finished run)
            name = None
    name = name or Path(fmu_file or sc.fmu or "aircraft").stem
    case = [f"{sc.duration_s:g} s at {sc.airspeed_m_s:g} m/s, {sc.altitude_m:g} m"]
    if sc.gust is not None:
        g = sc.gust
        case.append(f"1-cos gust {abs(g.amplitude_m_s):g} m/s {'up' if g.amplitude_m_s >= 0 else 'down'}, "
                    f"{g.length_m:g} m, at {g.start_s:g} s")
    if sc.turbulence is not None and sc.turbulence.severity:
        case.append(f"turbulence ({sc.turbulence.type}, severity {sc.turbulence.severity})")
    if sc.controllers:
        case.append(f"{len(sc.controllers)} controller(s) in the loop")
    source = Path(sc.source).stem if sc.source and sc.source != "<python>" else "scenario"
    return f"{name}: {source}, " + ", ".join(case)


def _macro_step(slave, t: float, H: float, rollback: bool, retries: list, saved: list | None = None) -> str:
    """One macro step of the FMU; with ``rollback`` a refused step is redone from the FMU state
    saved before it, in 2, 4 and 8 sub-steps (inputs held).  Returns "" or why it failed.

    ``saved`` (a one-element list) carries the state object from step to step, so it is
    updated in place (FMI 2.0) rather than allocated and freed every step; the caller frees
    ``saved[0]``.  Without it the state is freed here."""
    from fmpy.fmi1 import FMICallException

    own = saved is None
    if own:
        saved = [None]
    if rollback:
        saved[0] = slave.save_state(saved[0])
    state = saved[0] if rollback else None
    try:
        try:
            slave.do_step(t, H)
            return ""
        except FMICallException as exc:
            first = exc
            reason = "; ".join(m for m in slave.messages(3) if m) or str(exc)
        if state is not None:
            for n in (2, 4, 8):
                slave.fmu.setFMUState(state)
                try:
                    for j in range(n):
                        slave.do_step(t + j * H / n, H / n)
                    retries.append((float(t), n))
                    slave.log.append((0, f"macro step at t = {t:.6g} s refused ({reason}); redone in {n} sub-steps"))
                    return ""
                except FMICallException:
                    continue
            slave.fmu.setFMUState(state)  # leave the FMU where the recording ends
            return (f"doStep at t = {t:.6g} s returned {first}: {reason} (rolled back and retried in 2, 4 and 8 "
                    "sub-steps: refused too)")
        return f"doStep at t = {t:.6g} s returned {first}: {reason}"
    finally:
        if own and saved[0] is not None:
            slave.fmu.freeFMUState(saved[0])


def trim_jsbsim_throttle(prop: JSBSimAtmosphere, thrust_N: float, tol: float = 1e-4) -> float:
    """The throttle whose settled total JSBSim thrust equals ``thrust_N`` (bisection).

    Leaves ``prop`` spun up at that throttle.

    Parameters
    ----------
    prop : JSBSimAtmosphere
        With engines, at the wanted airspeed and altitude.
    thrust_N : float
        Wanted total thrust, N.
    tol : float
        Relative thrust tolerance.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        When full throttle gives less than ``thrust_N``.
    """
    def total(th):
        prop.set_throttle(th)
        return float(np.sum(prop.spin_up()))

    if total(1.0) < thrust_N:
        raise ValueError(f"full JSBSim throttle gives less than the trim thrust {thrust_N:.4g} N")
    lo, hi = 0.0, 1.0
    th = 0.5
    for _ in range(40):
        th = 0.5 * (lo + hi)
        f = total(th)
        if abs(f - thrust_N) <= tol * max(abs(thrust_N), 1e-6):
            break
        lo, hi = (th, hi) if f < thrust_N else (lo, th)
    return th


def replay(fmu_file, sc: Scenario, rec: Recording, rho0: float, held: bool = False) -> tuple[float, float, np.ndarray]:
    """The FMU alone through a recorded co-simulation's macro steps: per step, set the inputs
    the master set (``held``: none, they stay at their start values), ``doStep`` and read
    every output, each with one FMI call on preallocated arrays (the cheapest master).

    Parameters
    ----------
    fmu_file : path-like
    sc : Scenario
        The scenario of ``rec`` (parameters, macro step).
    rec : Recording
        A completed co-simulation run of ``sc`` on ``fmu_file``.
    rho0 : float
        Trim density, kg/m^3.
    held : bool

    Returns
    -------
    wall_s, cpu_s : float
        Wall time and this thread's CPU time of the loop (set-up excluded), s.
    outputs : ndarray, shape (steps + 1, n_outputs)
        The outputs at every macro-step boundary (those of ``rec`` unless ``held``).
    """
    H, n_steps = sc.macro_step_s, len(rec.time_s) - 1
    slave = _open_slave(Path(fmu_file), sc, rho0)
    try:
        out = slave.port(slave.outputs)
        names = [n for n in slave.inputs if n in rec.inputs]
        inp = slave.port(names)
        U = np.column_stack([rec.inputs[n] for n in names])
        Y = np.empty((n_steps + 1, len(out.names)))
        Y[0] = out.read()
        do_step, comp = slave.fmu.fmi2DoStep, slave.fmu.component
        t0, c0 = time.perf_counter(), time.thread_time()
        for k in range(n_steps):
            if not held:
                inp.write(U[k])
            do_step(comp, k * H, H, 1)
            Y[k + 1] = out.read()
        wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    finally:
        slave.close()
    return wall, cpu, Y


def cost_ratio(scenario_path, n_steps: int = 100, fmu_path=None, repeats: int = 3, details: bool = False):
    """Wall time per macro step of the co-simulation over that of the FMU stepped alone through
    the same inputs.

    The co-simulation is run (``repeats`` times); then the same FMU is stepped alone over the
    same macro steps by :func:`replay`: the inputs the master set at each step are set again
    (so the FMU does the same work: the same input changes, Newton iterations and restarts)
    and every output is read after each step.  The ratio is thus the master's own cost
    (JSBSim, coupler, controllers, recording, rollback states, Python) over the bare FMU's.
    Set-up (FMU instantiation, JSBSim loading, trim, propeller spin-up) is excluded from both:
    the co-simulation's time is the recording's
    :attr:`~cosim.recording.Recording.stepping_wall_time_s`.  Each time is the fastest of
    ``repeats`` (runs alternate), against a loaded machine; the ratio of this thread's CPU times
    (:attr:`~cosim.recording.Recording.stepping_cpu_time_s`), which preemption by other
    processes does not inflate, comes with ``details``.

    Parameters
    ----------
    scenario_path : path-like or Scenario
    n_steps : int
        Macro steps timed (the scenario's duration is replaced by ``n_steps * macro_step_s``).
    fmu_path : path-like, optional
        Use this FMU instead of the scenario's.
    repeats : int
    details : bool
        Return a dict with the times and the ratio over the FMU with its inputs held at their
        start values (trim: no input change, no restart; the figure before issue 12's
        like-with-like comparison) as well.

    Returns
    -------
    float or dict
        The ratio (target <= 1.2, issue 12), or with ``details``: ``ratio``,
        ``ratio_held_inputs``, ``cosim_step_s``, ``fmu_step_s``, ``fmu_held_step_s`` (wall time
        per macro step, s), ``ratio_cpu``, ``ratio_held_inputs_cpu``, ``cosim_cpu_step_s``,
        ``fmu_cpu_step_s``, ``fmu_held_cpu_step_s`` (the same in CPU time), ``n_steps``,
        ``repeats``.

    Raises
    ------
    RuntimeError
        If the co-simulation stops early, or the FMU alone does not reproduce its outputs.
    """
    import dataclasses

    sc = scenario_path if isinstance(scenario_path, Scenario) else load_scenario(scenario_path)
    sc = dataclasses.replace(sc, duration_s=n_steps * sc.macro_step_s)
    H = sc.macro_step_s
    rho0 = sc.density_kg_m3 if sc.density_kg_m3 is not None else JSBSimAtmosphere(sc.altitude_m).density(sc.altitude_m)
    fmu_file = Path(fmu_path) if fmu_path else (sc.fmu if sc.fmu else
                                                fmu_for(sc.aircraft))  # trimmed at initialisation
    t_cosim, t_alone, t_held, c_cosim, c_alone, c_held = [], [], [], [], [], []
    for _ in range(max(int(repeats), 1)):
        rec = run(sc, progress=False, fmu_path=fmu_file)
        if rec.status != "ok":
            raise RuntimeError(f"the co-simulation stopped: {rec.message}")
        if len(rec.time_s) != n_steps + 1 or abs(rec.time_s[-1] - n_steps * H) > 1e-9 * n_steps * H:
            # the two timings compare like with like only over the same macro steps
            raise RuntimeError(f"the co-simulation recorded {len(rec.time_s) - 1} macro steps to "
                               f"t = {rec.time_s[-1]:g} s, the FMU alone {n_steps} to {n_steps * H:g} s")
        t_cosim.append(rec.stepping_wall_time_s)
        c_cosim.append(rec.stepping_cpu_time_s)
        wall, cpu, Y = replay(fmu_file, sc, rec, rho0)
        t_alone.append(wall)
        c_alone.append(cpu)
        ref = np.column_stack(list(rec.outputs.values()))
        if not np.array_equal(Y, ref, equal_nan=True):
            raise RuntimeError("the FMU alone, given the co-simulation's inputs, did not reproduce its outputs "
                               f"(largest difference {np.nanmax(np.abs(Y - ref)):.3g}): not the same work")
        wall, cpu, _ = replay(fmu_file, sc, rec, rho0, held=True)
        t_held.append(wall)
        c_held.append(cpu)
    c, a, h = min(t_cosim) / n_steps, min(t_alone) / n_steps, min(t_held) / n_steps
    if not details:
        return c / a
    cc, ca, ch = min(c_cosim) / n_steps, min(c_alone) / n_steps, min(c_held) / n_steps
    return {"ratio": c / a, "ratio_held_inputs": c / h, "cosim_step_s": c, "fmu_step_s": a, "fmu_held_step_s": h,
            "ratio_cpu": cc / ca, "ratio_held_inputs_cpu": cc / ch, "cosim_cpu_step_s": cc, "fmu_cpu_step_s": ca,
            "fmu_held_cpu_step_s": ch, "n_steps": n_steps, "repeats": max(int(repeats), 1)}
