"""Build the self-contained FMU of an aircraft file: FMI 2.0 or 3.0 co-simulation, no Python inside.

The FMU's binary is the compiled engine (``fmu_src/engine``) with the FMI wrapper
(``fmu_src/fmi``), compiled here for this platform (and, with MinGW-w64, for Windows x86-64)
with only the FMI functions exported; it needs nothing beyond the C library (libc and libm;
on Windows KERNEL32 and msvcrt).  Its parts:

* ``modelDescription.xml``: variables from :mod:`flexbeam.system.signals` (inputs and outputs with
  units and descriptions), the parameters below and the build-time trim's values as constant
  outputs; value reference ``k + 1`` for the ``k``-th variable (0 is time in FMI 3.0).
* ``resources/flexbeam_model.fbd``: the engine's model data image
  (:func:`flexbeam.engine.data.engine_arrays` at the build-time trim) plus the wrapper's
  ``fmu.*`` variable table (names, kinds, limits, start values, the GUID); the aircraft file
  goes next to it as ``aircraft.toml`` for reference.
* ``sources/``: the C sources of the binary (``engine/``, ``fmi/``), listed in the model
  description's ``SourceFiles`` (FMI 2.0) or ``sources/buildDescription.xml`` (FMI 3.0), so an
  importer on another platform can compile the FMU with the standard FMI headers.
* ``binaries/<platform>/``: the binaries built: this machine's by default, and Windows x86-64's
  (``win64`` / ``x86_64-windows``) cross-compiled with MinGW-w64 when asked
  (:mod:`flexbeam.fmu.platforms`).

Parameters: ``internal_step_s`` (largest internal step), ``initial_altitude_m`` (offsets the
``altitude_m`` output), and ``trim_airspeed_m_s``, ``trim_density_kg_m3``,
``trim_flight_path_angle_rad``: the flight condition of the trim the run starts from.  Their
defaults are the trim computed at build time (the aircraft file's ``[flight]`` table, or the
``build_fmu`` arguments); other values make the FMU trim again in C at initialisation from that
trim (``fmu_src/engine/trim.c``, the "trim.*" arrays of :mod:`flexbeam.engine.trim_data`); a trim
that fails is an error with the reason logged.  The trim's values (``trim_thrust_N``,
``trim_<trim control>_rad``, ``trim_alpha_rad``, ``trim_pitch_rad``; a glider's
``trim_flight_path_angle_rad``, solved for) are calculated parameters.

A clamped file with aerodynamics is a wind-tunnel model: the FMU starts from the static
aeroelastic equilibrium in the tunnel flow (``flexbeam.solve_static``), its parameters are
``internal_step_s`` and ``tunnel_airspeed_m_s`` (in the trim airspeed's parameter slot of the
wrapper: another value re-solves the equilibrium in C at initialisation, from the "trim.*"
arrays of :func:`flexbeam.engine.trim_data.static_arrays`), its wind inputs are gusts added to
the tunnel flow, and it has no trim constants.
"""
from __future__ import annotations

import hashlib
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np

from ..engine.build import ENGINE_DIR, SOURCE_DIR
from .platforms import Target, resolve, targets

FMI_DIR = SOURCE_DIR / "fmi"
DATA_FILE = "flexbeam_model.fbd"
AIRCRAFT_FILE = "aircraft.toml"
FMU_FORMAT = 1  # FB_FMU_FORMAT of fmi_common.h

# variable kinds and parameter ids of fmi_common.h
KIND = {"parameter": 0, "input": 1, "output": 2, "constant": 3, "calculatedParameter": 4}
# entries of the engine's trim report (fb_engine_trim) the calculated parameters read
TRIM_REPORT = {"alpha": 0, "pitch": 1, "thrust": 2, "control": 3, "flight_path_angle": 4, "bank": 10, "roll": 11,
               "beta": 12, "load_factor": 13, "turn_rate": 14, "p": 15, "q": 16, "r": 17, "roll_axis": 18,
               "yaw_axis": 19}
PARAM_IDS = {"internal_step_s": 0, "initial_altitude_m": 1, "trim_airspeed_m_s": 2, "trim_density_kg_m3": 3,
             "trim_flight_path_angle_rad": 4, "trim_bank_angle_rad": 5, "trim_load_factor": 6, "trim_sideslip_rad": 7,
             "trim_turn_at_sideslip": 8}

# SI base-unit exponents of the units used (BaseUnit attributes, FMI 2.0 and 3.0)
UNITS = {
    "m": {"m": 1},
    "s": {"s": 1},
    "m/s": {"m": 1, "s": -1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "kg/m3": {"kg": 1, "m": -3},
}
LOG_CATEGORIES = (("logStatusWarning", "Warnings"), ("logStatusError", "Errors (always logged)"),
                  ("logAll", "Everything else, with logging on"))


def fmi_headers() -> Path:
    """FMPy's folder of the standard FMI 2.0 / 3.0 headers (fmi2Functions.h, fmi3Functions.h)."""
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def platform_folder(fmi_version: int) -> tuple[str, str]:
    """(binaries sub-folder, shared library suffix) of this platform for ``fmi_version``.

    Raises
    ------
    RuntimeError
        On a platform the builder does not compile for natively (Linux and macOS, x86-64 and arm64).
    """
    t = targets()[0]
    return t.folder(fmi_version), t.suffix


def source_files(fmi_version: int) -> list[str]:
    """The C files of the binary, relative to the FMU's ``sources`` folder."""
    engine = [f"engine/{p.name}" for p in sorted(ENGINE_DIR.glob("*.c"))]
    return engine + ["fmi/fmi_common.c", f"fmi/fmi{fmi_version}Functions.c"]


def _stage_sources(dest: Path) -> None:
    for sub, src in (("engine", ENGINE_DIR), ("fmi", FMI_DIR)):
        (dest / sub).mkdir(parents=True, exist_ok=True)
        for f in sorted(src.iterdir()):
            if f.suffix in (".c", ".h"):
                shutil.copy2(f, dest / sub / f.name)


def variables(system, tr, internal_step_s: float) -> list[dict]:
    """The FMU's variable table, in value-reference order (the ``k``-th has reference ``k + 1``).

    Parameters
    ----------
    system : flexbeam.System
        With the inertial axes (the wind inputs act).
    tr : flexbeam.analysis.trim.TrimResult or flexbeam.analysis.static.StaticResult
        The build-time trim (start values, the trim constants), or the static aeroelastic
        equilibrium of a clamped wing (a wind-tunnel FMU: no trim variables).
    internal_step_s : float
        Default internal step, s.

    Returns
    -------
    list of dict
        ``name``, ``causality`` (parameter, input, output, constant), ``unit``, ``description``,
        ``start``, ``min``, ``max`` and ``engine`` (the engine input/output name or parameter).
    """
    from ..analysis.static import StaticResult
    from ..system.signals import identifier, input_signals, output_signals, validity_signals

    ac = system.aircraft
    inf = float("inf")
    step = dict(name="internal_step_s", causality="parameter", unit="s", start=float(internal_step_s), min=1e-9,
                max=inf, description="Largest internal time step; a communication step is split evenly into such steps")
    if isinstance(tr, StaticResult):
        return _tunnel_variables(system, tr, step)
    v = [
        step,
        dict(name="initial_altitude_m", causality="parameter", unit="m", start=0.0, min=-inf, max=inf,
             description="Altitude at the start (offsets the altitude_m output only)"),
        dict(name="trim_airspeed_m_s", causality="parameter", unit="m/s", start=float(tr.airspeed_m_s), min=0.0,
             max=inf, description="Airspeed of the trim the run starts from: at initialisation the FMU trims at "
                                  "this airspeed, trim_density_kg_m3 and trim_flight_path_angle_rad, starting from "
                                  "the trim computed at build time (the default); a trim that fails is an error"),
        dict(name="trim_density_kg_m3", causality="parameter", unit="kg/m3", start=float(tr.density_kg_m3), min=0.0,
             max=inf, description="Air density of the trim the run starts from (trimmed at initialisation); the "
                                  "density_kg_m3 input starts at it unless set"),
    ]
    glide = system.layout.n_engines == 0
    gamma = dict(name="trim_flight_path_angle_rad", unit="rad", start=float(tr.flight_path_angle_rad),
                 min=-np.pi / 2, max=np.pi / 2)
    if glide:  # no engines: the glide angle is solved for
        gamma.update(causality="calculatedParameter", report=TRIM_REPORT["flight_path_angle"], min=-inf, max=inf,
                     description="Flight-path angle (climb positive) of the glide the run starts from (no engines: "
                                 "solved by the trim at trim_airspeed_m_s, trim_density_kg_m3)")
    else:
        gamma.update(causality="parameter", description="Flight-path angle (climb positive) of the trim the run "
                                                         "starts from (trimmed at initialisation)")
    v.append(gamma)
    v += _maneuver_parameters(ac)
    limits = {f"{identifier(c.name)}_rad": tuple(map(float, c.limits)) for c in ac.controls}
    for s in input_signals(system, tr.u):
        lo, hi = limits.get(s["name"], (0.0, inf) if s["kind"] == "density" else (-inf, inf))
        v.append(dict(name=s["name"], causality="input", unit=s["unit"], start=float(s["start"]), min=lo, max=hi,
                      description=s["description"]))
    for o in output_signals(system) + validity_signals(system):
        v.append(dict(name=o["name"], causality="output", unit=o["unit"], description=o["description"],
                      start=0.0, min=-inf, max=inf))
    # the trim's values: calculated parameters (the trim at initialisation), other controls 0
    axis_of = _single_control_axes(ac)
    consts = [("trim_thrust_N", "N", float(tr.thrust_N), "Total trim thrust (engines share it equally)", "thrust")]
    consts += [(f"trim_{identifier(c.name)}_rad", "rad", float(tr.controls_rad[c.name]),
                f"Trim deflection of control {c.name!r}" + ("" if c.name in axis_of or not _in_an_axis(ac, c.name) else
                                                           " (at the build-time trim: the trim at initialisation "
                                                           f"mixes it; read the input {identifier(c.name)}_rad)"),
                axis_of.get(c.name)) for c in ac.controls]
    consts += [("trim_alpha_rad", "rad", float(tr.angle_of_attack_rad), "Trim angle of attack", "alpha"),
               ("trim_pitch_rad", "rad", float(tr.pitch_angle_rad), "Trim pitch angle (Euler)", "pitch"),
               ("trim_roll_rad", "rad", float(tr.roll_angle_rad), "Trim roll angle (Euler)", "roll"),
               ("trim_bank_rad", "rad", float(tr.bank_angle_rad), "Trim wind-axis bank angle (given or solved)",
                "bank"),
               ("trim_beta_rad", "rad", float(tr.sideslip_rad), "Trim sideslip (given or solved)", "beta"),
               ("trim_normal_load_factor", "", float(tr.load_factor), "Trim load factor: the specific force normal to "
                "the flight path in the plane of symmetry over g", "load_factor"),
               ("trim_turn_rate_rad_s", "rad/s", float(tr.turn_rate_rad_s), "Trim turn rate (heading of the flight "
                "path)", "turn_rate"),
               ("trim_p_rad_s", "rad/s", 0.0, "Trim roll rate (body x)", "p"),
               ("trim_q_rad_s", "rad/s", 0.0, "Trim pitch rate (body y, right)", "q"),
               ("trim_r_rad_s", "rad/s", 0.0, "Trim yaw rate (body z, down)", "r")]
    for name, unit, value, desc, rep in consts:
        entry = dict(name=name, causality="constant", unit=unit, start=value, min=-inf, max=inf, description=desc)
        if rep is not None:
            entry.update(causality="calculatedParameter", report=TRIM_REPORT[rep],
                         description=desc + " (of the trim at initialisation)")
        v.append(entry)
    names = [x["name"] for x in v]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"variable names clash after making them identifiers: {dup}; rename the controls, "
                         "engines or members of the aircraft file")
    return v


def _maneuver_parameters(ac) -> list[dict]:
    """The maneuver of the trim at initialisation (fb_engine_trim_maneuver): the load factor of a
    pull-up always, the bank angle and sideslip with a lateral trim axis, the turn-at-sideslip
    switch with both."""
    axes = ac.flight.axes()
    n_lat = sum(a in axes for a in ("roll", "yaw"))
    out = [dict(name="trim_load_factor", causality="parameter", unit="", start=1.0, min=-3.0, max=10.0,
                description="Load factor of the trim the run starts from: with trim_bank_angle_rad = 0, the instant "
                            "at the bottom of a pull-up (> 1) or push-over (< 1) (trimmed at initialisation)")]
    if n_lat:
        out.insert(0, dict(name="trim_bank_angle_rad", causality="parameter", unit="rad", start=0.0,
                           min=-np.radians(80), max=np.radians(80),
                           description="Wind-axis bank angle (right wing down positive) of the trim the run starts "
                                       "from: not 0, a turn (coordinated: no lateral acceleration, its sideslip "
                                       "solved" + (")" if n_lat == 2 else "; held at the rate of a coordinated turn "
                                                   "with one lateral trim axis)")))
    if n_lat == 2:
        out += [dict(name="trim_sideslip_rad", causality="parameter", unit="rad", start=0.0, min=-np.radians(80),
                     max=np.radians(80), description="Sideslip (wind from the right positive) of the trim the run "
                     "starts from: at zero bank straight flight in sideslip (its bank solved); with "
                     "trim_turn_at_sideslip = 1 the sideslip of a turn (its rate solved)"),
                dict(name="trim_turn_at_sideslip", causality="parameter", unit="", start=0.0, min=0.0, max=1.0,
                     description="0: a turn at trim_bank_angle_rad is coordinated; 1: it holds trim_sideslip_rad "
                                 "(0: a zero-sideslip turn) and its rate is solved")]
    return out


def _in_an_axis(ac, name: str) -> bool:
    return any(name in a.controls for a in ac.flight.axes().values())


def _single_control_axes(ac) -> dict[str, str]:
    """Controls whose trim deflection is one axis's value (the axis moves it alone, gain 1, and no
    other axis moves it): the report entry of that axis."""
    axes = ac.flight.axes()
    out = {}
    for axis, rep in (("pitch", "control"), ("roll", "roll_axis"), ("yaw", "yaw_axis")):
        a = axes.get(axis)
        if a is not None and len(a.mix) == 1 and a.mix[0][1] == 1.0 \
                and sum(a.mix[0][0] in b.controls for b in axes.values()) == 1:
            out[a.mix[0][0]] = rep
    return out


def _tunnel_variables(system, st, step: dict) -> list[dict]:
    """The variable table of a clamped wing in its wind tunnel (no trim: the start is the static
    aeroelastic equilibrium ``st`` in the tunnel flow, the wind inputs are gusts added to it)."""
    from ..system.signals import input_signals, output_signals, validity_signals

    inf = float("inf")
    airspeed = float(np.linalg.norm(st.u[system.layout.u_wind]))
    v = [step,
         dict(name="tunnel_airspeed_m_s", causality="parameter", unit="m/s", start=airspeed, min=0.0, max=inf,
              description="Tunnel flow speed (along -x of the file frame) of the static aeroelastic equilibrium "
                          "the run starts from: at initialisation the FMU re-solves it at this speed, starting "
                          "from the one computed at build time (the default); a solve that fails is an error",
              param_id=PARAM_IDS["trim_airspeed_m_s"])]
    for s in input_signals(system, st.u):
        lo, hi = (0.0, inf) if s["kind"] == "density" else (-inf, inf)
        v.append(dict(name=s["name"], causality="input", unit=s["unit"], start=float(s["start"]), min=lo, max=hi,
                      description=s["description"]))
    for o in output_signals(system) + validity_signals(system):  # (a clamped root's pose stays constant)
        v.append(dict(name=o["name"], causality="output", unit=o["unit"], description=o["description"],
                      start=0.0, min=-inf, max=inf))
    return v


def _names_array(names) -> np.ndarray:
    raw = b"".join(n.encode("ascii") + b"\0" for n in names)
    return np.frombuffer(raw, dtype=np.uint8).astype(np.int32)


def fmu_arrays(table: list[dict], engine_inputs: list[str], engine_outputs: list[str], guid: str) -> dict:
    """The wrapper's ``fmu.*`` arrays (see fmi_common.h) for the variable table."""
    kinds, index = [], []
    for v in table:
        c = v["causality"]
        kinds.append(KIND[c])
        if c == "parameter":
            index.append(v.get("param_id", PARAM_IDS.get(v["name"])))
        elif c == "input":
            index.append(engine_inputs.index(v["name"]))
        elif c == "output":
            index.append(engine_outputs.index(v["name"]))
        elif c == "calculatedParameter":
            index.append(v["report"])
        else:
            index.append(0)
    return {
        "fmu.format": np.int32(FMU_FORMAT),
        "fmu.guid": _names_array([guid]),
        "fmu.var_names": _names_array([v["name"] for v in table]),
        "fmu.var_kind": np.array(kinds, np.int32),
        "fmu.var_index": np.array(index, np.int32),
        "fmu.var_min": np.array([v["min"] for v in table], float),
        "fmu.var_max": np.array([v["max"] for v in table], float),
        "fmu.var_start": np.array([v["start"] for v in table], float),
    }


def _num(x: float) -> str:
    return repr(float(x))


def model_description(fmi_version: int, table: list[dict], *, model_identifier: str, guid: str, description: str,
                      version: str, internal_step_s: float) -> bytes:
    """modelDescription.xml (FMI 2.0 or 3.0 co-simulation) for the variable table."""
    if fmi_version == 2:
        root = ET.Element("fmiModelDescription", fmiVersion="2.0", modelName=model_identifier, guid=guid,
                          description=description, generationTool=f"flexbeam {version}", version=version,
                          variableNamingConvention="flat", numberOfEventIndicators="0")
        cs = ET.SubElement(root, "CoSimulation", modelIdentifier=model_identifier, needsExecutionTool="false",
                           canHandleVariableCommunicationStepSize="true", canInterpolateInputs="false",
                           maxOutputDerivativeOrder="0", canRunAsynchronuously="false",
                           canBeInstantiatedOnlyOncePerProcess="false", canNotUseMemoryManagementFunctions="true",
                           canGetAndSetFMUstate="true", canSerializeFMUstate="true",
                           providesDirectionalDerivative="true")
        files = ET.SubElement(cs, "SourceFiles")
        for f in source_files(2):
            ET.SubElement(files, "File", name=f)
    else:
        root = ET.Element("fmiModelDescription", fmiVersion="3.0", modelName=model_identifier,
                          instantiationToken=guid, description=description, generationTool=f"flexbeam {version}",
                          version=version, variableNamingConvention="flat")
        ET.SubElement(root, "CoSimulation", modelIdentifier=model_identifier, needsExecutionTool="false",
                      canBeInstantiatedOnlyOncePerProcess="false", canGetAndSetFMUState="true",
                      canSerializeFMUState="true", providesDirectionalDerivatives="true",
                      providesAdjointDerivatives="false", canHandleVariableCommunicationStepSize="true",
                      hasEventMode="false", providesIntermediateUpdate="false",
                      canReturnEarlyAfterIntermediateUpdate="false", maxOutputDerivativeOrder="0")
    used = [u for u in UNITS if any(v["unit"] == u for v in table)]
    ud = ET.SubElement(root, "UnitDefinitions")
    for u in used:
        ET.SubElement(ET.SubElement(ud, "Unit", name=u), "BaseUnit", {k: str(e) for k, e in UNITS[u].items()})
    lc = ET.SubElement(root, "LogCategories")
    for name, desc in LOG_CATEGORIES:
        ET.SubElement(lc, "Category", name=name, description=desc)
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime="10.0", stepSize=_num(internal_step_s))
    mv = ET.SubElement(root, "ModelVariables")
    if fmi_version == 3:
        ET.SubElement(mv, "Float64", name="time", valueReference="0", causality="independent",
                      variability="continuous", description="Simulation time", unit="s")
    outputs, initial = [], []
    for k, v in enumerate(table):
        vr, c = k + 1, v["causality"]
        attrs = {"name": v["name"], "valueReference": str(vr)}
        typed = {}
        if v.get("unit"):
            typed["unit"] = v["unit"]
        if c == "parameter":
            attrs.update(causality="parameter", variability="fixed")
            typed["start"] = _num(v["start"])
        elif c == "input":
            attrs.update(causality="input", variability="continuous")
            typed["start"] = _num(v["start"])
        elif c == "output":
            attrs.update(causality="output", variability="continuous")
            initial.append(vr)
        elif c == "calculatedParameter":  # computed at initialisation (the trim)
            attrs.update(causality="calculatedParameter", variability="fixed")
            if fmi_version == 2:
                attrs["initial"] = "calculated"
            initial.append(vr)
        else:
            attrs.update(causality="output", variability="constant")
            typed["start"] = _num(v["start"])
        if c in ("parameter", "input"):
            if np.isfinite(v["min"]):
                typed["min"] = _num(v["min"])
            if np.isfinite(v["max"]):
                typed["max"] = _num(v["max"])
        if c in ("output", "constant"):
            outputs.append((vr, k + 1))
        attrs["description"] = v["description"]
        if fmi_version == 2:
            if c == "parameter":
                attrs["initial"] = "exact"
            sv = ET.SubElement(mv, "ScalarVariable", attrs)
            ET.SubElement(sv, "Real", typed)
        else:
            ET.SubElement(mv, "Float64", {**attrs, **typed})
    ms = ET.SubElement(root, "ModelStructure")
    initial.sort()
    if fmi_version == 2:
        # indices are 1-based positions among the ScalarVariables (= value references here)
        # dependencies="": at a communication point no output depends directly on the inputs
        # set there (they act from the next doStep on); omitting it would declare every output
        # a direct function of every input, and hosts (OMSimulator) then see algebraic loops
        # wherever an output is fed back.  InitialUnknowns keep the default (all): in
        # initialisation mode airspeed, alpha and beta do follow the wind inputs at once.
        o = ET.SubElement(ms, "Outputs")
        for _, idx in outputs:
            ET.SubElement(o, "Unknown", index=str(idx), dependencies="")
        iu = ET.SubElement(ms, "InitialUnknowns")
        for vr in initial:
            ET.SubElement(iu, "Unknown", index=str(vr))
    else:
        for vr, _ in outputs:  # no direct feedthrough in step mode (see above)
            ET.SubElement(ms, "Output", valueReference=str(vr), dependencies="")
        for vr in initial:
            ET.SubElement(ms, "InitialUnknown", valueReference=str(vr))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_description(model_identifier: str) -> bytes:
    """sources/buildDescription.xml of an FMI 3.0 FMU."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    bc = ET.SubElement(root, "BuildConfiguration", modelIdentifier=model_identifier,
                       description="C99; link with libm")
    sfs = ET.SubElement(bc, "SourceFileSet", language="C99")
    for f in source_files(3):
        ET.SubElement(sfs, "SourceFile", name=f)
    ET.SubElement(bc, "Library", name="m", description="the C maths library (not needed on Windows)")
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def compile_binary(sources_dir: Path, fmi_version: int, out: Path, extra=(), target: Target | None = None) -> Path:
    """Compile the FMU binary from a staged ``sources`` folder, exporting only the FMI functions
    (so FMUs and instances in one process stay independent).

    Parameters
    ----------
    sources_dir : Path
        The staged ``sources`` folder.
    fmi_version : int
        2 or 3.
    out : Path
        Binary to write.
    extra : sequence of str
        Further compiler flags (e.g. ``-Werror``, sanitizers).
    target : flexbeam.fmu.platforms.Target, optional
        Platform to compile for (default: this machine's; :data:`flexbeam.fmu.platforms.WIN64`
        cross-compiles with MinGW-w64).

    Raises
    ------
    flexbeam.engine.build.CompilerNotFound
        If the target's compiler is not installed.
    RuntimeError
        If the compiler fails (its output is in the message).
    """
    target = target or targets()[0]
    files = [str(sources_dir / f) for f in source_files(fmi_version)]
    cmd = [*target.compiler().split(), *target.flags(), *extra, f"-I{fmi_headers()}", *files, "-o", str(out), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling the FMU binary for {target.fmi2} failed ({' '.join(cmd)}):\n{proc.stderr}")
    return out


def _version() -> str:
    try:
        from .. import __version__

        return str(__version__)
    except Exception:  # pragma: no cover
        return "unknown"


def build_fmu(aircraft_path, out_path=None, *, fmi_version: int = 2, model_identifier: str | None = None,
              internal_step_s: float = 0.01, validate: bool = True, airspeed_m_s: float | None = None,
              density_kg_m3: float | None = None, flight_path_angle_rad: float | None = None,
              platforms=None, progress: bool = False) -> Path:
    """Build the co-simulation FMU of an aircraft file.

    Parameters
    ----------
    aircraft_path : str or Path
        Aircraft TOML file: a free aircraft with gravity, lifting surfaces and one trim control,
        or a clamped wing with aerodynamics (a wind-tunnel FMU, see the module notes).
    out_path : str or Path, optional
        FMU to write (default ``<aircraft stem>.fmu`` in the working directory; a directory
        gets that name inside it).
    fmi_version : int
        2 (FMI 2.0, default) or 3 (FMI 3.0).
    model_identifier : str, optional
        FMI model identifier (default ``flexbeam_<aircraft stem>``).
    internal_step_s : float
        Default of the FMU's ``internal_step_s`` parameter, s.
    validate : bool
        Check the result with ``fmpy`` and raise if it reports problems.
    airspeed_m_s, density_kg_m3, flight_path_angle_rad : float, optional
        Flight condition of the trim the FMU starts from (default: the file's ``[flight]``);
        the FMU's ``trim_*`` parameters report it and refuse other values.  A clamped wing:
        the tunnel airspeed and density of its static equilibrium (no flight-path angle).
    platforms : str or sequence of str, optional
        Platforms to compile the binary for (:func:`flexbeam.fmu.platforms.targets`): this
        machine's (default) and/or ``win64``, cross-compiled with MinGW-w64, e.g.
        ``"linux64,win64"``.
    progress : bool
        Say each stage (trim, each platform's compilation, packing, validation) on stderr
        (:class:`flexbeam.io.progress.Progress`: a bar on a terminal, a line each in a log).

    Returns
    -------
    Path
        The FMU written.

    Raises
    ------
    ConfigError
        If the aircraft file is invalid or cannot be trimmed at its flight condition (a
        clamped file: has no aerodynamics, or is given a flight-path angle).
    ValueError
        For an FMI version other than 2 or 3, or a platform not built here.
    flexbeam.engine.build.CompilerNotFound
        If a platform's compiler is missing (checked before the trim: the message says what to
        install).
    RuntimeError
        If the binary does not compile or the FMU fails validation.
    """
    from ..io.progress import Progress

    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version must be 2 or 3, got {fmi_version!r}")
    builds = resolve(platforms)  # fails before the trim when a compiler is missing
    with Progress(3 + len(builds) + bool(validate), "flexbeam fmu build", unit="stage", enabled=progress) as bar:
        return _build(aircraft_path, out_path, fmi_version, model_identifier, internal_step_s, validate,
                      airspeed_m_s, density_kg_m3, flight_path_angle_rad, builds, bar)


def _build(aircraft_path, out_path, fmi_version, model_identifier, internal_step_s, validate, airspeed_m_s,
           density_kg_m3, flight_path_angle_rad, builds, bar) -> Path:
    """:func:`build_fmu`'s work, saying each stage on ``bar``."""
    from ..analysis.trim import trim
    from ..engine import datafile
    from ..engine.data import engine_arrays
    from ..engine.trim_data import static_arrays, trim_arrays
    from ..model.config import load_aircraft
    from ..engine.system import System
    from ..system.signals import identifier

    bar.stage(f"loading {aircraft_path}")
    aircraft_path = Path(aircraft_path)
    ac = load_aircraft(aircraft_path)
    stem = aircraft_path.stem
    out = Path(out_path) if out_path is not None else Path.cwd() / f"{stem}.fmu"
    if out.is_dir():
        out = out / f"{stem}.fmu"
    out.parent.mkdir(parents=True, exist_ok=True)
    ident = model_identifier or identifier(f"flexbeam_{stem}")
    system = System(ac, inertial_axes=True)
    bar.stage("static aeroelastic equilibrium in the tunnel flow" if ac.boundary.kind == "clamped" else "trimming")
    if ac.boundary.kind == "clamped":
        # a wind-tunnel model: it starts from the static aeroelastic equilibrium in the tunnel
        # flow (as flexbeam.simulate does), its wind inputs are gusts added to that flow
        tr = _tunnel_start(system, aircraft_path, airspeed_m_s, density_kg_m3, flight_path_angle_rad)
        arrays = engine_arrays(system, tr.x, tr.u, internal_step_s=internal_step_s)
        arrays.update(static_arrays(system, tr))  # re-solved at another tunnel_airspeed_m_s
    else:
        tr = trim(system, airspeed=airspeed_m_s, density=density_kg_m3, flight_path_angle=flight_path_angle_rad)
        arrays = engine_arrays(system, tr.x, tr.u, attitude=tr.attitude(), internal_step_s=internal_step_s)
        arrays.update(trim_arrays(system, tr))  # the FMU trims again at other trim_* parameters
    in_names = bytes(arrays["engine.in_names"].astype(np.uint8)).decode("ascii").split("\0")[:-1]
    out_names = bytes(arrays["engine.out_names"].astype(np.uint8)).decode("ascii").split("\0")[:-1]
    table = variables(system, tr, internal_step_s)
    digest = hashlib.sha256(datafile.to_bytes(arrays))
    digest.update(repr([(v["name"], v["causality"], v["start"], v["min"], v["max"]) for v in table]).encode())
    digest.update(f"fmi{fmi_version}".encode())
    guid = "{" + str(uuid.UUID(bytes=digest.digest()[:16], version=4)) + "}"
    arrays.update(fmu_arrays(table, in_names, out_names, guid))
    version = _version()
    description = f"flexbeam: {ac.name} ({ac.description})" if ac.description else f"flexbeam: {ac.name}"
    md = model_description(fmi_version, table, model_identifier=ident, guid=guid, description=description,
                           version=version, internal_step_s=internal_step_s)
    with tempfile.TemporaryDirectory(prefix="flexbeam_fmu_") as tmp:
        tmp = Path(tmp)
        src = tmp / "sources"
        _stage_sources(src)
        binaries = {}
        for t in builds:
            folder = t.folder(fmi_version)
            bar.stage(f"compiling the {folder} binary")
            binaries[f"binaries/{folder}/{ident}{t.suffix}"] = compile_binary(src, fmi_version,
                                                                             tmp / f"{ident}{t.suffix}", target=t)
        bar.stage(f"writing {out}")
        part = out.with_name(out.name + ".part")
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", md)
            for name, binary in binaries.items():
                z.write(binary, name)
            z.writestr(f"resources/{DATA_FILE}", datafile.to_bytes(arrays))
            z.write(aircraft_path, f"resources/{AIRCRAFT_FILE}")
            for f in sorted(src.rglob("*")):
                if f.is_file():
                    z.write(f, f"sources/{f.relative_to(src).as_posix()}")
            if fmi_version == 3:
                z.writestr("sources/buildDescription.xml", build_description(ident))
        part.replace(out)
    if validate:
        bar.stage("validating with fmpy")
        problems = validate_fmu(out)
        if problems:
            raise RuntimeError(f"{out}: the FMU fails validation: {problems}")
    return out


def _tunnel_start(system, aircraft_path, airspeed_m_s, density_kg_m3, flight_path_angle_rad):
    """The static aeroelastic equilibrium a clamped wing's FMU starts from.

    Raises
    ------
    flexbeam.ConfigError
        Without aerodynamics (nothing to run in a tunnel), or with a flight-path angle.
    """
    from ..analysis.static import solve_static
    from ..errors import ConfigError

    if system.aero is None:
        raise ConfigError("an FMU of a clamped structure is a wind-tunnel model and needs aerodynamics",
                          source=str(aircraft_path), key="surfaces",
                          hint="add lifting surfaces and a [flight] airspeed_m_s, or make the aircraft free")
    if flight_path_angle_rad is not None:
        raise ConfigError("a clamped wing has no flight-path angle", source=str(aircraft_path), key="boundary.type",
                          hint="leave flight_path_angle_rad unset for a clamped file")
    L = system.layout
    u = system.default_inputs()
    if airspeed_m_s is not None:
        u[L.u_wind] = [-float(airspeed_m_s), 0.0, 0.0]
    if density_kg_m3 is not None:
        u[L.u_density] = float(density_kg_m3)
    return solve_static(system, u=u)


def validate_fmu(path) -> list:
    """Problems ``fmpy.validate_fmu`` finds in the FMU at ``path`` (empty when it is valid)."""
    from fmpy.validation import validate_fmu as _validate

    return list(_validate(str(path)))
