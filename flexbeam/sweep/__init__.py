"""Parameter sweeps: trim and stability of a family of aircraft variants.

A sweep is a base aircraft, a *parameter kind* and a list of values.  For every value the
kind's modifier builds a variant of the aircraft (a pure function
``(Aircraft, value, options) -> Aircraft``, see :data:`PARAMETERS`), the variant is trimmed
(:func:`flexbeam.analysis.trim.trim`), linearised and its lowest roots computed
(:func:`flexbeam.analysis.stability.stability`, sparse shift-and-invert), and the trim and the
``n_modes`` roots nearest the origin are recorded.  The result draws a root locus like the
seed paper's Figs. 3, 4 and 6 (Chang, Hodges & Patil 2008).

Sweep file (TOML; strict keys, paths relative to the sweep file)::

    [sweep]
    name = "Payload distribution (seed Eq. 29)"
    aircraft = "../flying_wing.toml"
    parameter = "payload_spread"          # a key of PARAMETERS
    values = [0.0, 0.5, 1.0]              # or: start = 0.0, stop = 1.0, count = 23
    n_modes = 4                           # roots kept per case (default 6)
    airspeed_m_s = 20.0                   # optional overrides of the file's [flight]
    density_kg_m3 = 0.0889
    flight_path_angle_rad = 0.0
    description = "..."                   # optional
    [sweep.options]                       # options of the parameter kind
    names = ["payload"]

Parameter kinds (value units in brackets):

``airspeed`` [m/s]
    The trim airspeed; the model is unchanged, so one :class:`~flexbeam.System` serves
    every case of a chunk and each trim restarts from the previous one.
``payload_spread`` [-, 0..1]
    Point masses (option ``names``, default every point mass whose name starts with
    "payload") redistributed symmetrically about node ``centre`` (default the middle node)
    of member ``member`` (default "wing"), see :func:`payload_weights` (seed Eq. 29).
``applied_moment`` [N m]
    Follower moments +value and -value about the file-frame ``axis`` (default [1, 0, 0])
    at nodes ``nodes`` (default [7, 17]) of member ``member`` (default "wing").
``stiffness_scale`` [-]
    Every stiffness of the sections of ``members`` (default all) multiplied by the value.
``tail_area`` [-, fraction of the file's]
    Chord of the lifting surfaces on ``member`` (default "horizontal_tail") times the value.
``fuselage_mass`` [index, 0-based]
    Element masses of ``member`` (default "fuselage") from ``distributions[value]`` (kg per
    element).
``fuselage_length`` [m, element length]
    Member ``member`` (default "fuselage") stretched about its joint with ``about``
    (default "wing") to this mean element length, mass kept, attached members moved.

Execution: :func:`run_sweep` splits the values into ``jobs`` contiguous chunks (restarts
work inside a chunk) and runs them in this process, in a
:class:`concurrent.futures.ProcessPoolExecutor`, or on any executor passed in (a
``ThreadPoolExecutor``, a Dask client's ``get_executor()`` ...).  A case that fails
(ConvergenceError, ConfigError, a singular linearisation) is recorded with its message.

Command line: ``python -m flexbeam.sweep SWEEP_FILE [--jobs N] [--plot PNG]
[--out FILE.csv|FILE.json] [--json] [--quiet]``.
"""
from .cli import main
from .fuselage import scale_fuselage_length, set_fuselage_mass
from .modifiers import apply_moments, payload_weights, scale_stiffness, scale_tail_area, set_airspeed, spread_payload
from .options import OPTIONS_KEY, VALUES_KEY  # noqa: F401  (the sweep-file keys of errors)
from .parameters import PARAMETERS, Parameter
from .results import SweepPoint, SweepResult
from .run import run_sweep
from .spec import SweepSpec, load_sweep

__all__ = ["PARAMETERS", "Parameter", "SweepPoint", "SweepResult", "SweepSpec", "apply_moments",
           "load_sweep", "main", "payload_weights", "run_sweep", "scale_fuselage_length",
           "scale_stiffness", "scale_tail_area", "set_airspeed", "set_fuselage_mass", "spread_payload"]
