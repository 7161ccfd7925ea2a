"""The aircraft as a self-contained FMI 2.0 or 3.0 co-simulation FMU (needs a C compiler, and the
``fmu`` extra, fmpy, for the validation; the standard FMI headers are shipped in ``fmu_src/include``).

:func:`build_fmu` compiles the engine (``fmu_src/engine``) with the FMI wrapper
(``fmu_src/fmi``) into the FMU's binary, which needs only libc and libm: no Python runs inside
the FMU (the C sources are the ``fmu_src`` package, :data:`SOURCE_DIR`; the builder is
:mod:`flexbeam.fmu.build`);
:func:`fmu_step_ratio` measures what the FMU interface costs per communication step against
stepping the compiled engine directly.

Interface of the FMU (names, units; built from the aircraft file, :mod:`flexbeam.system.signals`):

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
from ..engine.build import SOURCE_DIR
from ..timedomain.validity import ValidityReport, report_from_outputs
from .build import build_fmu, validate_fmu
from .fmu_slave import FMUSlave
from .ratio import fmu_step_ratio

# the public surface of the FMU for co-simulation masters (cosim): build, load and step it, and
# the validity report of the outputs it recorded (limits from FMUSlave.validity_limits), and the
# directory of the C sources it is built from
__all__ = ["FMUSlave", "SOURCE_DIR", "ValidityReport", "build_fmu", "fmu_step_ratio", "report_from_outputs",
           "validate_fmu"]
