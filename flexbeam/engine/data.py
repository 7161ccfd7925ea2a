"""The whole model data image of the compiled engine (``fmu_src/engine/engine.c``).

:func:`engine_arrays` gathers, for a :class:`flexbeam.System` and a start state, every array
the engine reads: the residual ("sys.*", "mesh.*", "pattern.*", "aero.*" of
:func:`flexbeam.engine.model_data.model_arrays`), the outputs and stations ("out.*", "gust.*" of
:func:`flexbeam.engine.output_data.output_arrays`) and its own "engine.*" arrays:

========================  =======  ==========================================================
name                      dtype    meaning
========================  =======  ==========================================================
engine.format             int32    :data:`FORMAT` (checked by engine.c)
engine.x0                 f64 n    start unknowns (the trim, plus any perturbation)
engine.u0                 f64 nu   start input vector (layout of System.input_names())
engine.quaternion0        f64 4    start attitude of the reference node's frame, [w, x, y, z]
                                   (node frame -> inertial file frame)
engine.position0          f64 3    start position of the reference node, inertial, m
engine.x_scale            f64 n    typical magnitude of every unknown (System.scales), for the
                                   Newton convergence test, as flexbeam.timedomain.integrate.Stepper
engine.dir_axes           f64 d,3  the carried inertial directions' file-frame axes
engine.project            int32    1: attitude made consistent with the carried directions
engine.ref_cols           int32 6  indices of the reference node's V, W in x
engine.dir_cols           int32 3d indices of its carried directions in x
engine.in_names           int32    input names, bytes, each NUL-terminated
engine.in_slot            int32 ni index in u of each named input
engine.in_sign            f64 ni   u[slot] = sign * value
engine.in_start           f64 ni   start values (physical units: u0[slot] * sign; 0 for winds, gusts on u0)
engine.out_names          int32    output names, bytes, each NUL-terminated
engine.options            f64 6    defaults of internal_step_s, method (0 BDF2, 1 trapezoid),
                                   tol, max_iter, max_halvings, initial_altitude_m
========================  =======  ==========================================================

Named inputs are those of :func:`flexbeam.system.signals.input_signals` (controls, thrust per engine,
density, NED wind), then ``gravity_factor`` and per applied load ``load_<name>_Fx_N``, ``_Fy_N``,
``_Fz_N``, ``_Mx_Nm``, ``_My_Nm``, ``_Mz_Nm`` (the load's 6-vector, in its own frame convention,
as simulate's ``load_<name>`` input and System.input_names).  Named outputs are those of
:class:`flexbeam.timedomain.outputs.OutputEvaluator` (the signals of :func:`flexbeam.system.signals.output_signals`
plus the quaternion ``node_quat_w/x/y/z``), then the validity outputs ``max_alpha_<surface>_rad``
(:func:`flexbeam.system.signals.validity_signals`), computed by outputs.c.
"""
from __future__ import annotations

import numpy as np

from ..structure.rotations import matrix_quat
from . import datafile
from .binding import C, METHODS, OPTIONS  # noqa: F401  (METHODS, OPTIONS: part of this API)
from .model_data import model_arrays
from .output_data import output_arrays
from .output_data import signal_table as output_table

#: Version of the "engine.*" array set (FB_DATA_ENGINE_FORMAT, checked by engine.c).
FORMAT = C["FB_DATA_ENGINE_FORMAT"]
LOAD_COMPONENTS = ("Fx_N", "Fy_N", "Fz_N", "Mx_Nm", "My_Nm", "Mz_Nm")  # as System.input_names


def load_inputs(system) -> dict[str, list[str]]:
    """Per applied load, simulate's name for it (``load_<name>``; unnamed loads ``load_0``,
    ``load_1``, ... by their place in the file) -> the six scalar engine inputs of its [F, M]."""
    from ..system.signals import identifier

    bases = [f"load_{identifier(ld.name) if ld.name else i}" for i, ld in enumerate(system.aircraft.loads)]
    return {base: [f"{base}_{c}" for c in LOAD_COMPONENTS] for base in bases}


def load_input_names(system) -> list[list[str]]:
    """Per applied load, the six scalar engine inputs of its [F, M] vector."""
    return list(load_inputs(system).values())


def input_table(system, u0: np.ndarray) -> list[dict]:
    """The engine's named inputs: name, slot in u, sign, start value.

    Parameters
    ----------
    system : flexbeam.System
    u0 : ndarray
        The start input vector.

    Returns
    -------
    list of dict
    """
    from ..system.signals import input_signals, input_slot

    L = system.layout
    table = []
    for spec in input_signals(system, u0):
        slot, sign = input_slot(spec, L)
        # a wind input is a gust added to the start's wind (engine.c compose_inputs): it starts at 0
        start = 0.0 if spec["kind"] == "wind" else sign * float(u0[slot])
        table.append({"name": spec["name"], "slot": slot, "sign": sign, "start": start})
    table.append({"name": "gravity_factor", "slot": 0, "sign": 1.0, "start": float(u0[0])})
    for j, names in enumerate(load_input_names(system)):
        for c, name in enumerate(names):
            slot = 1 + 6 * j + c
            table.append({"name": name, "slot": slot, "sign": 1.0, "start": float(u0[slot])})
    return table


def _names_array(names) -> np.ndarray:
    raw = b"".join(n.encode("ascii") + b"\0" for n in names)
    return np.frombuffer(raw, dtype=np.uint8).astype(np.int32)


def engine_arrays(system, x0: np.ndarray, u0: np.ndarray, attitude: np.ndarray | None = None,
                  position: np.ndarray | None = None, method: str = "bdf2", internal_step_s: float = 0.01,
                  tol: float = 1e-6, max_iter: int = 10, max_halvings: int = 6,
                  initial_altitude_m: float = 0.0) -> dict[str, np.ndarray]:
    """Every array of the engine's model data image for ``system`` started at ``(x0, u0)``.

    Parameters
    ----------
    system : flexbeam.System
    x0 : ndarray (n,)
        Start unknowns (e.g. ``TrimResult.x``).
    u0 : ndarray (nu,)
        Start inputs (e.g. ``TrimResult.u``).
    attitude : ndarray (3, 3), optional
        Orientation C^{iB} of the reference node's frame at the start (e.g.
        ``TrimResult.attitude()``); default its undeformed frame (the file frame is inertial),
        as :meth:`flexbeam.timedomain.integrate.Stepper.initial_state`.
    position : ndarray (3,), optional
        Start position of the reference node, inertial file frame, m (default 0).
    method, internal_step_s, tol, max_iter, max_halvings, initial_altitude_m
        Default options (changeable with fb_engine_set_option); the meanings of
        :class:`flexbeam.timedomain.integrate.Stepper`.

    Returns
    -------
    dict of str -> ndarray
    """
    L = system.layout
    x0 = np.asarray(x0, float).reshape(-1)
    u0 = np.asarray(u0, float).reshape(-1)
    if x0.shape != (L.n_x,) or u0.shape != (L.n_u,):
        raise ValueError(f"start state has {x0.size} unknowns and {u0.size} inputs; the system has {L.n_x} and "
                         f"{L.n_u}")
    if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(u0))):
        raise ValueError("the start state or inputs are not finite")
    if method not in METHODS:
        raise ValueError(f"method must be 'bdf2' or 'trapezoid', got {method!r}")
    C = system.mesh.node_frame[system.root] if attitude is None else np.asarray(attitude, float)
    arrays = model_arrays(system, u0)
    arrays.update(output_arrays(system, outputs=output_table(system), initial_altitude_m=initial_altitude_m))
    inputs = input_table(system, u0)
    outs = output_table(system)
    x_scale, _ = system.scales(system.default_inputs())  # as Stepper
    nv = L.node_vars()
    nd = system.directions.n_dir
    arrays.update({
        "engine.format": np.int32(FORMAT),
        "engine.x0": x0, "engine.u0": u0,
        "engine.quaternion0": np.asarray(matrix_quat(np.ascontiguousarray(C, dtype=float)), float),
        "engine.position0": np.zeros(3) if position is None else np.asarray(position, float).reshape(3),
        "engine.x_scale": np.asarray(x_scale, float),
        "engine.dir_axes": np.asarray(system.directions.axes, float).reshape(nd, 3),
        "engine.project": np.int32(not system.clamped),
        "engine.ref_cols": np.asarray(nv[system.root, 0:6], np.int32),
        "engine.dir_cols": np.asarray(nv[system.root, 6:], np.int32).reshape(3 * nd),
        "engine.in_names": _names_array([d["name"] for d in inputs]),
        "engine.in_slot": np.array([d["slot"] for d in inputs], np.int32),
        "engine.in_sign": np.array([d["sign"] for d in inputs], float),
        "engine.in_start": np.array([d["start"] for d in inputs], float),
        "engine.out_names": _names_array([d["name"] for d in outs]),
        "engine.options": _options(internal_step_s=internal_step_s, method=METHODS[method], tol=tol,
                                   max_iter=max_iter, max_halvings=max_halvings,
                                   initial_altitude_m=initial_altitude_m),
    })
    return arrays


def _options(**values) -> np.ndarray:
    """The "engine.options" array: the values in the order of :data:`OPTIONS` (the header's)."""
    return np.array([float(values[name]) for name in OPTIONS])


def engine_image(system, x0, u0, **kwargs) -> bytes:
    """:func:`engine_arrays` as the bytes fb_engine_create reads."""
    return datafile.to_bytes(engine_arrays(system, x0, u0, **kwargs))


def write_engine(system, path, x0, u0, **kwargs):
    """Write :func:`engine_arrays` to the model data file ``path`` (returns the Path)."""
    return datafile.write(path, engine_arrays(system, x0, u0, **kwargs))
