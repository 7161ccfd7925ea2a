"""Co-simulation scenario files (TOML, strict keys).

Layout::

    [scenario]
    aircraft = "../flying_wing.toml"   # or fmu = "path/to.fmu"; relative to this file
    duration_s = 10.0
    macro_step_s = 0.1                 # default 0.1
    internal_step_s = 0.01             # FMU sub-step, default 0.01 (must divide macro_step_s)
    altitude_m = 20000.0               # default 20000, geometric
    airspeed_m_s = 20.0                # trim airspeed, default 20
    propulsion = "fixed"               # or "jsbsim": JSBSim motor + propeller per engine
    rollback = true                    # default true: a macro step the FMU refuses is retried from
                                       # its saved state in 2, 4, 8 sub-steps (inputs held)
    record = ["q_rad_s", "flap_rad"]   # optional: FMU signals recorded besides time, altitude,
                                       # airspeed, alpha, pitch, tip deflection, thrust, density
                                       # (default: every FMU output and input)

    [atmosphere]
    wind_ned_m_s = [0.0, 0.0, 0.0]     # steady wind set in JSBSim
    density_kg_m3 = 0.0889             # optional: hold the density fixed (bypass JSBSim's)
    [atmosphere.gust]                  # optional discrete 1-cos vertical gust, added by the master
    amplitude_m_s = 1.0                # peak upward wind (wind_down = -amplitude at the peak)
    length_m = 20.0                    # gust length H (the gust lasts length / airspeed)
    start_s = 1.0
    [atmosphere.turbulence]            # optional JSBSim MIL-F-8785C turbulence
    type = "milspec"                   # or "tustin"
    severity = 5                       # probability-of-exceedance index 0..7 (above 2000 ft)
    wind_at_20ft_m_s = 0.0             # low-altitude intensity (below 1000 ft)
    seed = 1                           # JSBSim random seed, default 0

    [commands]
    interpolation = "hold"             # or "linear", between the breakpoints of every schedule
    max_thrust_N = 30.0                # needed by a throttle schedule (propulsion = "fixed")
    [commands.flap_rad]                # any FMU control input, "thrust_N" or "throttle"
    time_s = [0.0, 1.0]
    delta = [0.0, 0.01]                # added to the trim value; or value = [...] (absolute)
    [commands."setpoint:pitch_rad"]    # a controller set-point schedule (delta: on the set-point)
    time_s = [0.0, 2.0]
    delta = [0.0, 0.01]

    [[controllers]]                    # any number; applied after the command schedules
    type = "pid"                       # or "lti"
    input = "pitch_rad"                # FMU output measured (lti: a string or a list)
    setpoint = 0.09                    # optional; default: the signal's trim (t = 0) value
    output = "flap_rad"                # FMU control input commanded (lti: a string or a list);
                                       # also thrust_<engine>_N (propulsion "fixed") or "throttle"
    mode = "delta"                     # increment on the trim value (default), or "absolute"
    kp = -1.0                          # pid: kp, ki, kd (default 0), tf (derivative filter, s)
    limits = [-0.1, 0.1]               # optional, on the controller output
    # lti: A, B, C, D (lists of rows; omitted: zeros, e.g. only D for a static gain), continuous,
    # discretised at macro_step_s with the zero-order hold; the input is setpoint - measurement.
    # Or file = "controller.npz" (cosim.controllers.save_lti: matrices, signal names, and a
    # sample time when it is a discrete design, which must equal macro_step_s); input and
    # output may then be omitted.  lti limits: one [low, high] for all outputs or one per output.

Controllers see the FMU outputs at the start of each macro step (Gauss-Seidel) and override
the scheduled value of their outputs (see :mod:`cosim.controllers`).

Inputs without a schedule are held at their trim values (thrust: the trim thrust).  With
``propulsion = "jsbsim"`` a throttle schedule is JSBSim's throttle (``delta``: added to the trim
throttle, the one whose settled thrust at the trim airspeed equals the FMU's trim thrust) and
the FMU's thrust inputs are JSBSim's engine thrusts; ``max_thrust_N`` is not used.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from flexbeam.errors import ConfigError
from flexbeam.io import REQUIRED, Table, read_toml, show, suggest

from .atmosphere import TURB_TYPES, Turbulence

_SCENARIO_KEYS = tuple(sorted({"aircraft", "fmu", "duration_s", "macro_step_s", "internal_step_s", "altitude_m", "airspeed_m_s",
                  "propulsion", "rollback", "record"}))
_ATMOSPHERE_KEYS = tuple(sorted({"wind_ned_m_s", "density_kg_m3", "gust", "turbulence"}))
_TURBULENCE_KEYS = tuple(sorted({"type", "severity", "wind_at_20ft_m_s", "seed"}))
_GUST_KEYS = tuple(sorted({"amplitude_m_s", "length_m", "start_s"}))
_SCHEDULE_KEYS = tuple(sorted({"time_s", "value", "delta"}))
_TOP_KEYS = tuple(sorted({"scenario", "atmosphere", "commands", "controllers"}))
_CONTROLLER_KEYS = {"type", "input", "setpoint", "output", "mode", "limits"}
_PID_KEYS = {"kp", "ki", "kd", "tf"}
_LTI_KEYS = {"A", "B", "C", "D", "file"}
SETPOINT_PREFIX = "setpoint:"


@dataclass(frozen=True)
class Gust:
    """A discrete 1-cos vertical gust, uniform over the aircraft.

    The co-simulation has JSBSim produce it (its cosine gust, which follows
    :meth:`wind_down` at the macro-step samples when ``start_s`` is one of them).

    Parameters
    ----------
    amplitude_m_s : float
        Peak upward wind speed, m/s.
    length_m : float
        Gust length, m; it lasts ``length_m / airspeed`` seconds.
    start_s : float
        Start time, s.
    """

    amplitude_m_s: float
    length_m: float
    start_s: float

    def wind_down(self, t: float, airspeed: float) -> float:
        """Down component of the gust wind at time ``t`` (negative: upward), m/s.

        Parameters
        ----------
        t : float
            s.
        airspeed : float
            m/s, converts the gust length to a duration.

        Returns
        -------
        float
        """
        x = (t - self.start_s) * airspeed
        if x < 0.0 or x > self.length_m:
            return 0.0
        return -0.5 * self.amplitude_m_s * (1.0 - math.cos(2.0 * math.pi * x / self.length_m))


@dataclass(frozen=True)
class Schedule:
    """A command schedule: piecewise constant ("hold") or linear in time.

    Parameters
    ----------
    time_s : ndarray
        Increasing breakpoints, s.
    values : ndarray
        Values at the breakpoints.
    relative : bool
        Values are added to the trim value.
    interpolation : {"hold", "linear"}
    """

    time_s: np.ndarray
    values: np.ndarray
    relative: bool
    interpolation: str = "hold"

    def __call__(self, t: float, base: float = 0.0) -> float:
        """Value at time ``t`` (before the first breakpoint: the first value).

        Parameters
        ----------
        t : float
        base : float
            Trim value, added when the schedule is relative.

        Returns
        -------
        float
        """
        if self.interpolation == "linear":
            v = float(np.interp(t, self.time_s, self.values))
        else:
            i = int(np.searchsorted(self.time_s, t + 1e-9, side="right")) - 1
            v = float(self.values[max(i, 0)])
        return v + base if self.relative else v


@dataclass(frozen=True)
class ControllerSpec:
    """A controller of a scenario; :meth:`build` makes a fresh block for each run.

    Parameters
    ----------
    type : {"pid", "lti"}
    inputs : tuple of str
        Measured FMU outputs (one for a PID).
    outputs : tuple of str
        Commanded FMU inputs (one for a PID).
    setpoint : tuple of float or None
        Constant set-points (``None``: the trim values of the inputs).
    mode : {"delta", "absolute"}
    limits : tuple of 2 float or None
    params : dict
        PID gains (kp, ki, kd, tf) or LTI matrices (A, B, C, D).
    """

    type: str
    inputs: tuple
    outputs: tuple
    setpoint: tuple | None = None
    mode: str = "delta"
    limits: tuple | None = None
    params: dict = field(default_factory=dict)

    def build(self, base=0.0):
        """A new block (:class:`~cosim.controllers.PID` or :class:`~cosim.controllers.LTI`).

        Parameters
        ----------
        base : float or sequence of float
            Trim values of the outputs (added in ``"delta"`` mode).

        Returns
        -------
        PID or LTI
        """
        from .controllers import LTI, PID

        if self.type == "pid":
            return PID(self.inputs[0], self.outputs[0], limits=self.limits, mode=self.mode,
                       setpoint=None if self.setpoint is None else self.setpoint[0],
                       base=float(np.ravel(base)[0]), **self.params)
        p = self.params
        return LTI(list(self.inputs), list(self.outputs), p["A"], p["B"], p["C"], p["D"], limits=self.limits,
                   setpoint=self.setpoint, mode=self.mode, base=base, sample_time=p.get("dt") or None)


@dataclass
class Scenario:
    """A parsed co-simulation scenario (see the module docstring for the file layout).

    Parameters
    ----------
    duration_s, macro_step_s, internal_step_s, altitude_m, airspeed_m_s : float
    aircraft : Path or None
        Aircraft file (the master builds the FMU from it).
    fmu : Path or None
        A prebuilt FMU.
    wind_ned_m_s : tuple of 3 float
    density_kg_m3 : float or None
        Fixed density (``None``: JSBSim's at the FMU's altitude).
    gust : Gust or None
    turbulence : Turbulence or None
    propulsion : {"fixed", "jsbsim"}
    rollback : bool
        Retry a refused macro step from the FMU state saved before it, in 2, 4 and 8 sub-steps.
    record : tuple of str or None
        FMU signals to record besides the main ones (None: all).
    commands : dict of str to Schedule
    max_thrust_N : float or None
    controllers : list of ControllerSpec
    setpoints : dict of str to Schedule
        Set-point schedules by controller input name (relative: on the controller's set-point).
    source : str
        The file it came from.
    """

    duration_s: float
    macro_step_s: float = 0.1
    internal_step_s: float = 0.01
    altitude_m: float = 20000.0
    airspeed_m_s: float = 20.0
    aircraft: Path | None = None
    fmu: Path | None = None
    wind_ned_m_s: tuple = (0.0, 0.0, 0.0)
    density_kg_m3: float | None = None
    gust: Gust | None = None
    turbulence: Turbulence | None = None
    propulsion: str = "fixed"
    rollback: bool = True
    record: tuple | None = None
    commands: dict = field(default_factory=dict)
    max_thrust_N: float | None = None
    controllers: list = field(default_factory=list)
    setpoints: dict = field(default_factory=dict)
    source: str = "<python>"


def _choice(t: Table, name: str, choices, default=REQUIRED) -> str:
    """A string that must be one of ``choices``; a typo gets the closest one suggested."""
    v = t.string(name, default)
    if v not in choices:
        raise t.error(f"expected one of {', '.join(map(repr, choices))}, got {v!r}", name,
                      hint=suggest(v, choices, "choose one of them"))
    return v


def _positive(t: Table, name: str, default=REQUIRED) -> float:
    v = t.number(name, default)
    if not v > 0:
        raise t.error(f"must be positive, got {v!r}", name)
    return v


def load_scenario(path) -> Scenario:
    """Read and check a scenario file.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigError
        Naming the file and the offending key (unknown keys with the closest allowed one).
    """
    path = Path(path)
    return scenario_from_dict(read_toml(path), source=str(path), base=path.parent)


def scenario_from_dict(data: dict, source: str = "<python>", base=".") -> Scenario:
    """Build a :class:`Scenario` from the tables of a scenario file.

    Parameters
    ----------
    data : dict
    source : str
        Name used in error messages.
    base : path-like
        Directory that relative paths are resolved against.

    Returns
    -------
    Scenario

    Raises
    ------
    ConfigError
        Read with :mod:`flexbeam.io.tomlcheck`, as the aircraft files are.
    """
    base = Path(base)
    top = Table(data, "", source, _TOP_KEYS)
    sc = top.table("scenario", _SCENARIO_KEYS)
    if ("aircraft" in sc) == ("fmu" in sc):
        raise sc.error("give exactly one of 'aircraft' and 'fmu'", "aircraft",
                       hint='e.g. aircraft = "../flying_wing.toml" (relative to the scenario file)')
    paths = {}
    for k in ("aircraft", "fmu"):
        if k in sc:
            p = (base / sc.string(k)).resolve()
            if not p.is_file():
                raise sc.error(f"no such file: {p}", k, hint="paths are relative to the scenario file")
            paths[k] = p
    s = Scenario(duration_s=_positive(sc, "duration_s"), macro_step_s=_positive(sc, "macro_step_s", 0.1),
                 internal_step_s=_positive(sc, "internal_step_s", 0.01), altitude_m=sc.number("altitude_m", 20000.0),
                 airspeed_m_s=_positive(sc, "airspeed_m_s", 20.0),
                 aircraft=paths.get("aircraft"), fmu=paths.get("fmu"), source=source)
    if "record" in sc:
        r = sc.raw("record")
        if not (isinstance(r, list) and all(isinstance(x, str) and x for x in r)):
            raise sc.error(f"expected a list of signal names, got {show(r)}", "record",
                           hint='e.g. record = ["q_rad_s", "flap_rad"]')
        s.record = tuple(r)
    s.rollback = sc.boolean("rollback", True)
    s.propulsion = _choice(sc, "propulsion", ("fixed", "jsbsim"), "fixed")
    if s.internal_step_s > s.macro_step_s * (1 + 1e-12):
        raise sc.error(f"{s.internal_step_s:g} s is larger than macro_step_s ({s.macro_step_s:g} s)",
                       "internal_step_s")

    if "atmosphere" in top:
        _atmosphere(top.table("atmosphere", _ATMOSPHERE_KEYS), s)
    if "commands" in top:
        _commands(top.table("commands", None), s)

    for i, c in enumerate(top.tables("controllers", None)):
        s.controllers.append(_controller(c, base))
        dt = s.controllers[-1].params.get("dt")
        if dt and abs(dt - s.macro_step_s) > 1e-9 * dt:
            raise c.error(f"the controller is a discrete design for steps of {dt:g} s but macro_step_s is "
                          f"{s.macro_step_s:g} s", "file", hint=f"set macro_step_s = {dt:g}")
    inputs = {n for c in s.controllers for n in c.inputs}
    for name in s.setpoints:
        if name not in inputs:
            raise ConfigError(f"no controller has the input '{name}'", source=source,
                              key=f"commands.{SETPOINT_PREFIX}{name}",
                              hint=("controller inputs: " + ", ".join(sorted(inputs))) if inputs else
                              "add a [[controllers]] table with this input")
    outs = [n for c in s.controllers for n in c.outputs]
    for n in outs:
        if outs.count(n) > 1:
            raise ConfigError(f"two controllers command '{n}'", source=source, key="controllers",
                              hint="give each commanded input one controller")
    return s


def _atmosphere(at: Table, s: Scenario) -> None:
    if "wind_ned_m_s" in at:
        s.wind_ned_m_s = tuple(float(c) for c in at.array("wind_ned_m_s", (3,),
                                                            what="3 numbers [north, east, down], m/s"))
    if "density_kg_m3" in at:
        s.density_kg_m3 = _positive(at, "density_kg_m3")
    if "gust" in at:
        g = at.table("gust", _GUST_KEYS)
        s.gust = Gust(amplitude_m_s=g.number("amplitude_m_s"), length_m=_positive(g, "length_m"),
                      start_s=g.number("start_s", 0.0))
    if "turbulence" in at:
        tb = at.table("turbulence", _TURBULENCE_KEYS)
        typ = _choice(tb, "type", tuple(sorted(TURB_TYPES)), "milspec")
        ints = {}
        for k, lo, hi in (("severity", 0, 7), ("seed", 0, 2**31 - 1)):
            v = tb.integer(k, 0)
            if not lo <= v <= hi:
                raise tb.error(f"expected an integer {lo}..{hi}, got {v!r}", k)
            ints[k] = v
        w20 = tb.number("wind_at_20ft_m_s", 0.0)
        if w20 < 0:
            raise tb.error(f"must not be negative, got {w20!r}", "wind_at_20ft_m_s")
        if ints["severity"] == 0 and w20 == 0:
            raise tb.error("give severity (1..7) or wind_at_20ft_m_s", "severity")
        s.turbulence = Turbulence(type=typ, severity=ints["severity"], wind_at_20ft_m_s=w20, seed=ints["seed"])


def _commands(cm: Table, s: Scenario) -> None:
    interp = _choice(cm, "interpolation", ("hold", "linear"), "hold")
    if "max_thrust_N" in cm:
        s.max_thrust_N = _positive(cm, "max_thrust_N")
    for name in cm.data:
        if name in ("interpolation", "max_thrust_N"):
            continue
        if not isinstance(cm.data[name], dict):
            raise cm.error(f"expected a schedule table with time_s and value (or delta), got {show(cm.data[name])}",
                           name, hint=f"write [commands.{name}] with time_s = [...] and value = [...]")
        t = Table(cm.data[name], cm.sub(name), cm.source, _SCHEDULE_KEYS)
        if ("value" in t) == ("delta" in t):
            raise t.error("give exactly one of 'value' and 'delta'",
                          hint="value: absolute; delta: added to the trim value")
        vkey = "value" if "value" in t else "delta"
        times = t.array("time_s", (None,), what="a list of times, s")
        v = t.array(vkey, (None,), what="a list of numbers")
        if times.shape != v.shape or times.size == 0 or np.any(np.diff(times) <= 0):
            raise t.error("time_s must increase and match value/delta in length",
                          hint=f"time_s has {times.size} entries, {vkey} {v.size}")
        if name.startswith(SETPOINT_PREFIX):
            s.setpoints[name[len(SETPOINT_PREFIX):]] = Schedule(times, v, relative=(vkey == "delta"),
                                                                interpolation=interp)
            continue
        if name == "throttle" and s.max_thrust_N is None and s.propulsion != "jsbsim":
            raise cm.error("a throttle schedule needs max_thrust_N", "max_thrust_N",
                           hint="set max_thrust_N (the thrust at full throttle, N), or use propulsion = \"jsbsim\"")
        s.commands[name] = Schedule(times, v, relative=(vkey == "delta"), interpolation=interp)
    if "throttle" in s.commands and "thrust_N" in s.commands:
        raise cm.error("give a throttle or a thrust_N schedule, not both", "throttle")


def _names(c: Table, key: str, single: bool) -> tuple:
    v = c.raw(key)
    if isinstance(v, str) and v:
        return (v,)
    if not single and isinstance(v, list) and v and all(isinstance(x, str) and x for x in v):
        return tuple(v)
    raise c.error(f"expected a signal name{'' if single else ' or a list of names'}, got {show(v)}", key)


def _matrix(c: Table, key: str, shape) -> np.ndarray:
    if key not in c:
        return np.zeros(shape)
    try:
        m = np.atleast_2d(np.asarray(c.raw(key), dtype=float))
    except (TypeError, ValueError):
        m = None
    if m is None or m.ndim != 2 or not np.all(np.isfinite(m)) or (m.size and m.shape != shape) \
            or (not m.size and 0 not in shape):
        raise c.error(f"expected a {shape[0]} x {shape[1]} matrix (list of rows), got {show(c.raw(key))}", key)
    return m.reshape(shape)


def _lti_file(c: Table, base) -> dict:
    from .controllers import load_lti

    f = c.string("file")
    path = Path(base) / f
    if not path.is_file():
        raise c.error(f"controller file {path} not found", "file",
                      hint="write it with cosim.controllers.save_lti (paths are relative to the scenario file)")
    try:
        d = load_lti(path)
    except (OSError, KeyError, ValueError) as exc:
        raise c.error(f"cannot read controller file {path}: {exc}", "file") from None
    n, m, p = d["A"].shape[0], len(d["inputs"]), len(d["outputs"])
    if d["A"].shape != (n, n) or d["B"].shape != (n, m) or d["C"].shape != (p, n) or d["D"].shape != (p, m):
        raise c.error(f"controller file {path}: matrix shapes do not match {m} inputs and {p} outputs", "file")
    return d


def _controller(c: Table, base=".") -> ControllerSpec:
    typ = _choice(c, "type", ("pid", "lti"))
    c = Table(c.data, c.key, c.source, tuple(sorted(_CONTROLLER_KEYS | (_PID_KEYS if typ == "pid" else _LTI_KEYS))))
    single = typ == "pid"
    stored = _lti_file(c, base) if typ == "lti" and "file" in c else None
    ins = _names(c, "input", single) if stored is None or "input" in c else tuple(stored["inputs"])
    outs = _names(c, "output", single) if stored is None or "output" in c else tuple(stored["outputs"])
    if stored is not None and (list(ins) != stored["inputs"] or list(outs) != stored["outputs"]):
        raise c.error(f"the controller file has inputs {stored['inputs']} and outputs {stored['outputs']}; "
                      "leave input and output out or give the same names in the same order", "file")
    mode = _choice(c, "mode", ("delta", "absolute"), "delta")
    sp = None
    if "setpoint" in c:
        v = c.raw("setpoint")
        vals = v if isinstance(v, list) else [v]
        if len(vals) != len(ins) or any(isinstance(x, bool) or not isinstance(x, (int, float))
                                        or not math.isfinite(x) for x in vals):
            raise c.error(f"expected {len(ins)} finite number(s), got {show(v)}", "setpoint",
                          hint="one set-point per controller input")
        sp = tuple(float(x) for x in vals)
    lim = None
    if "limits" in c:
        v = c.raw("limits")

        def pair(x):
            return (isinstance(x, list) and len(x) == 2 and all(isinstance(y, (int, float)) and not isinstance(y, bool)
                                                                for y in x) and x[0] < x[1])

        if pair(v):
            lim = (float(v[0]), float(v[1]))
        elif typ == "lti" and isinstance(v, list) and len(v) == len(outs) and all(pair(x) for x in v):
            lim = tuple((float(x[0]), float(x[1])) for x in v)
        else:
            raise c.error("expected [low, high] with low < high" + (f" or {len(outs)} such pairs (one per "
                          "output)" if typ == "lti" else "") + f", got {show(v)}", "limits")
    if typ == "pid":
        params = {k: c.number(k, 0.0) for k in ("kp", "ki", "kd", "tf")}
        if params["tf"] < 0:
            raise c.error(f"must not be negative, got {params['tf']!r}", "tf")
    elif stored is not None:
        if any(k in c for k in "ABCD"):
            raise c.error("give the matrices either in the file or in the table, not both", "file")
        params = {k: stored[k] for k in ("A", "B", "C", "D")}
        params["dt"] = stored["dt"]
    else:
        m, p = len(ins), len(outs)
        a = c.raw("A", [])
        try:
            n = int(np.asarray(a, dtype=float).reshape(-1).size ** 0.5 + 0.5)
        except (TypeError, ValueError):
            raise c.error(f"expected a square matrix, got {show(a)}", "A") from None
        params = {"A": _matrix(c, "A", (n, n)), "B": _matrix(c, "B", (n, m)),
                  "C": _matrix(c, "C", (p, n)), "D": _matrix(c, "D", (p, m))}
    return ControllerSpec(type=typ, inputs=ins, outputs=outs, setpoint=sp, mode=mode, limits=lim, params=params)
