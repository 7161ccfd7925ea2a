"""The aircraft as a self-contained FMI 2.0 or 3.0 co-simulation FMU (needs a C compiler, and the
``fmu`` extra, fmpy, for the validation; the standard FMI headers are shipped in ``fmu_src/include``).

:func:`build_fmu` compiles the engine (``fmu_src/engine``) with the FMI wrapper
(``fmu_src/fmi``) into the FMU's binary, which needs only libc and libm: no Python runs inside
the FMU (the code lives in the ``fmu_src`` package next to ``flexbeam``);
:func:`fmu_step_ratio` measures what the FMU interface costs per communication step against
stepping the compiled engine directly.

Interface of the FMU (names, units; built from the aircraft file, :mod:`flexbeam.signals`):

* parameters: ``internal_step_s`` (0.01 s), ``initial_altitude_m`` and the flight condition
  of the trim the run starts from, ``trim_airspeed_m_s``, ``trim_density_kg_m3``,
  ``trim_flight_path_angle_rad`` (default: the build-time trim's; other values: the FMU trims
  in C at initialisation, a failing trim is an error with the reason logged);
* inputs: ``<control>_rad`` per control (refused outside the file's limits),
  ``thrust_<engine>_N`` per engine, ``density_kg_m3`` (>= 0), ``wind_north_m_s``,
  ``wind_east_m_s``, ``wind_down_m_s`` (north is the initial heading); inputs the master leaves
  unset keep the trim's values;
* outputs: ``north_m``, ``east_m``, ``down_m``, ``altitude_m``, ``roll_rad``, ``pitch_rad``,
  ``yaw_rad``, body (x forward, y right, z down) velocities ``u_m_s``, ``v_m_s``, ``w_m_s``
  and rates ``p_rad_s``, ``q_rad_s``, ``r_rad_s``, ``airspeed_m_s``, ``alpha_rad``,
  ``beta_rad``, ``load_factor``, ``tip_dz_<member>_m``, ``root_M1/2/3_<member>_Nm`` and the
  trim as calculated parameters: ``trim_thrust_N``, ``trim_<control>_rad``, ``trim_alpha_rad``,
  ``trim_pitch_rad`` (a glider's ``trim_flight_path_angle_rad`` too: its glide angle).

A clamped file with aerodynamics gives a wind-tunnel FMU: it starts from the static aeroelastic
equilibrium in the tunnel flow (:func:`flexbeam.solve_static` at the file's airspeed, computed
at build time), has no trim variables, the fixed parameter ``tunnel_airspeed_m_s`` (another
value re-solves the equilibrium in C at initialisation) and ``internal_step_s``, the inputs ``density_kg_m3`` and the wind components
(gusts added to the tunnel flow, start 0), and the same outputs (the position, attitude and
motion of a clamped root stay constant).
"""
from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

import numpy as np


def _fmu_src():
    """The ``fmu_src`` package: installed, or next to this package in a source tree."""
    try:
        import fmu_src
    except ImportError as exc:
        import importlib.util
        import sys

        here = Path(__file__).resolve().parents[1] / "fmu_src" / "__init__.py"
        if not here.is_file():
            raise ImportError("the FMU builder (package fmu_src, next to flexbeam) is not importable; "
                              "install flexbeam with it or run from the source tree") from exc
        spec = importlib.util.spec_from_file_location("fmu_src", here,
                                                      submodule_search_locations=[str(here.parent)])
        fmu_src = importlib.util.module_from_spec(spec)
        sys.modules["fmu_src"] = fmu_src
        spec.loader.exec_module(fmu_src)
    return fmu_src


def build_fmu(aircraft_path, out_path=None, *, fmi_version: int = 2, model_identifier: str | None = None,
              internal_step_s: float = 0.01, validate: bool = True, airspeed_m_s: float | None = None,
              density_kg_m3: float | None = None, flight_path_angle_rad: float | None = None) -> Path:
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

    Returns
    -------
    Path
        The FMU written.

    Raises
    ------
    ConfigError
        If the aircraft file is invalid or cannot be trimmed at its flight condition (a
        clamped file: has no aerodynamics, or is given a flight-path angle).
    RuntimeError
        If the binary does not compile or the FMU fails validation.
    """
    return _fmu_src().build.build_fmu(aircraft_path, out_path, fmi_version=fmi_version,
                                      model_identifier=model_identifier,
                                      internal_step_s=internal_step_s, validate=validate,
                                      airspeed_m_s=airspeed_m_s, density_kg_m3=density_kg_m3,
                                      flight_path_angle_rad=flight_path_angle_rad)


def fmu_step_ratio(aircraft_path=None, fmu_path=None, n_steps: int = 100, repeats: int = 10,
                   step_size: float = 0.01, read_outputs: bool = True, details: bool = False):
    """Cost of one FMU doStep over the cost of one step of the compiled engine driven directly.

    The FMU (FMI 2.0, built here unless ``fmu_path`` is given) is loaded in this process with
    :class:`~flexbeam.fmu_slave.FMUSlave` and stepped with communication steps of
    ``step_size`` equal to its internal step; the direct loop steps a
    :class:`flexbeam.engine.native.NativeEngine` of the same system from the same trim with
    the same held inputs.  With ``read_outputs`` both read every output after each step (FMU:
    one ``fmi2GetReal`` of all outputs; engine: ``fb_engine_outputs``), into preallocated arrays.  Blocks of ``n_steps``
    steps alternate ``repeats`` times after a warm-up; the ratio is that of the fastest blocks.

    Parameters
    ----------
    aircraft_path : str or Path, optional
        Aircraft file (used for the direct loop, and to build the FMU); default the source
        tree's ``examples/flying_wing.toml``.
    fmu_path : str or Path, optional
        A built FMI 2.0 FMU of the same aircraft file.
    n_steps, repeats : int
    step_size : float
        Communication (and internal) step, s.
    read_outputs : bool
        Read every output after each step.
    details : bool
        Return a dict with the times as well.

    Returns
    -------
    float or dict
        The ratio (target <= 1.1), or with ``details`` a dict: ``ratio``, ``fmu_step_s``,
        ``engine_step_s``, ``real_time_factor`` (simulated over wall time of the FMU loop),
        ``n_steps``, ``repeats``, ``read_outputs``.
    """
    from .config import load_aircraft
    from .engine.native import NativeEngine
    from .fmu_slave import FMUSlave
    from .system import System
    from .trim import trim

    if aircraft_path is None:
        aircraft_path = Path(__file__).resolve().parents[1] / "examples" / "flying_wing.toml"
    tmp = Path(tempfile.mkdtemp(prefix="flexbeam_ratio_"))
    slave = None
    try:
        if fmu_path is None:
            fmu_path = build_fmu(aircraft_path, tmp / "aircraft.fmu", internal_step_s=step_size, validate=False)
        from fmpy.fmi2 import fmi2Real, fmi2True, fmi2ValueReference

        slave = FMUSlave(fmu_path, "ratio")
        outputs = [slave.vr[n] for n in slave.outputs]
        slave.initialize({"internal_step_s": step_size})
        fmu = slave.fmu
        # the raw FMI calls on preallocated arrays, as a compiled master makes them (the engine
        # loop below also reads into a preallocated buffer)
        comp, do_step, get_real = fmu.component, fmu.fmi2DoStep, fmu.fmi2GetReal
        n_out = len(outputs)
        vr_arr, val_arr = (fmi2ValueReference * n_out)(*outputs), (fmi2Real * n_out)()

        def fmu_block(n):
            t = slave.time_s
            t0 = time.perf_counter()
            for _ in range(n):
                do_step(comp, t, step_size, fmi2True)
                t += step_size
                if read_outputs:
                    get_real(comp, vr_arr, n_out, val_arr)
            slave.time_s = t
            return time.perf_counter() - t0

        system = System(load_aircraft(aircraft_path), inertial_axes=True)
        tr = trim(system)
        engine = NativeEngine(system, tr.x, tr.u, attitude=tr.attitude(), internal_step_s=step_size)

        def engine_block(n):
            t0 = time.perf_counter()
            for _ in range(n):
                engine.step(step_size)
                if read_outputs:
                    engine.outputs()
            return time.perf_counter() - t0

        fmu_block(max(10, n_steps // 10))
        engine_block(max(10, n_steps // 10))
        tf, te = [], []
        for _ in range(repeats):
            tf.append(fmu_block(n_steps))
            te.append(engine_block(n_steps))
        ratio = float(min(tf) / min(te))
        if not details:
            return ratio
        return {"ratio": ratio, "fmu_step_s": min(tf) / n_steps, "engine_step_s": min(te) / n_steps,
                "real_time_factor": step_size * n_steps / min(tf), "n_steps": n_steps, "repeats": repeats,
                "read_outputs": read_outputs, "fmu_blocks_s": np.array(tf), "engine_blocks_s": np.array(te)}
    finally:
        if slave is not None:
            slave.close()
        shutil.rmtree(tmp, ignore_errors=True)


__all__ = ["build_fmu", "fmu_step_ratio"]

