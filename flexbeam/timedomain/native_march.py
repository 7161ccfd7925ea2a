""":func:`flexbeam.simulate`'s march on the compiled engine (``engine="native"``, the default).

The same march as the Python path (the engine mirrors :class:`flexbeam.timedomain.integrate.Stepper` and
the input and gust handling of :func:`flexbeam.simulate`): the inputs given to simulate by name
(constants or functions of time, CSV series included) are set on the engine's named inputs
before each step (``thrust_N`` shared equally by the engines, ``load_<name>`` as its six
components), a :class:`flexbeam.timedomain.simulate.DiscreteGust` is the engine's gust field, input jumps
restart the history (the engine's ``auto_restart``), and every output comes from the compiled
outputs.  With every input constant the whole march is one call into the engine.
"""
from __future__ import annotations

import time as _time
import warnings

import numpy as np

from ..engine.data import load_inputs
from ..engine.native import EngineError, NativeEngine, available
from ..io.progress import Progress
from .integrate import IntegrationError
from .outputs import Signals
from .validity import engine_report, warn_left_range


def _engine_inputs(system, engine, inputs: dict) -> list[tuple[list[int], list[float], object]]:
    """Per simulate input: the engine input indices, their factors, the value (constant or
    callable)."""
    ac = system.aircraft
    loads = load_inputs(system)
    thrusts = [k for k, name in enumerate(engine.input_names) if name.startswith("thrust_") and name.endswith("_N")]
    out = []
    for name, v in inputs.items():
        if name == "thrust_N":
            out.append((thrusts, [1.0 / max(len(ac.engines), 1)] * len(thrusts), v))
        elif name in loads:
            out.append(([engine.input_index(c) for c in loads[name]], [1.0] * 6, v))
        else:
            out.append(([engine.input_index(name)], [1.0], v))
    return out


def _apply(engine, spec, t: float):
    for idx, fac, v in spec:
        val = v(t) if callable(v) else v
        vals = np.broadcast_to(np.asarray(val, float).reshape(-1), (len(idx),)) if len(idx) > 1 else \
            [float(np.asarray(val, float).reshape(-1)[0])]
        for k, f, x in zip(idx, fac, vals):
            engine.set_input(k, f * float(x))


def simulate_native(system, x0, u0, attitude, t_end: float, dt: float, inputs: dict, gust, save_every: int,
                    method: str, progress: bool):
    """The march of :func:`flexbeam.simulate` on the compiled engine.

    Parameters are simulate's, resolved (system, start state and attitude, inputs by name).

    Returns
    -------
    flexbeam.timedomain.simulate.TimeHistory or None
        None when the engine cannot run this case (no C compiler, or a model it refuses: a
        one-line warning; a gust that is not a DiscreteGust); the caller then takes the Python
        path.
    """
    from .simulate import DiscreteGust, TimeHistory  # (simulate calls this module: the classes are there)

    if gust is not None and not isinstance(gust, DiscreteGust):
        return None
    if not available():
        return None
    try:
        eng = NativeEngine(system, x0, u0, attitude=attitude, method=method, internal_step_s=dt)
    except (EngineError, ValueError) as exc:  # a model the engine cannot take
        warnings.warn(f"the compiled engine cannot take this case ({str(exc).splitlines()[0]}); using the Python "
                      "engine", RuntimeWarning, stacklevel=3)
        return None
    eng.set_option("auto_restart", 1)
    spec = _engine_inputs(system, eng, inputs)
    varying = [s for s in spec if callable(s[2])]
    _apply(eng, spec, 0.0)
    if gust is not None:
        eng.set_gust_field(gust)
    n = int(round(t_end / dt))
    y0, x_start = eng.outputs(), eng.x
    t0 = _time.perf_counter()
    try:
        if not varying and not progress:
            y, xs = eng.run(dt, n, save_every)
            t_all = np.cumsum(np.full(n, float(dt)))  # t += dt, as the engine and the Python stepper
            times = np.concatenate([[0.0], [t_all[i - 1] for i in range(1, n + 1) if i % save_every == 0 or i == n]])
            rows, states = np.vstack([y0[None, :], y]), [x_start] + list(xs)
        else:
            times, rows, states = [0.0], [y0], [x_start]
            with Progress(t_end, "simulate", unit="s", enabled=progress) as bar:
                for i in range(1, n + 1):
                    _apply(eng, varying, i * dt)
                    eng.step(dt)
                    if i % save_every == 0 or i == n:
                        times.append(eng.time)
                        rows.append(eng.outputs())
                        states.append(eng.x)
                    bar.to(eng.time)
            times, rows = np.array(times), np.vstack(rows)
    except EngineError as exc:
        if exc.code in (1, 5, 6):  # non-finite inputs, Newton failure, divergence: as the Python stepper
            raise IntegrationError(str(exc), eng.time, dt, np.inf) from None
        raise
    wall = _time.perf_counter() - t0
    outputs = Signals({name: rows[:, k].copy() for k, name in enumerate(eng.output_names)})
    st = eng.stats()
    stats = {k: st[k] for k in ("steps", "iterations", "factorizations", "rejected")}
    stats["engine"] = "native"
    validity = None
    if system.aero is not None:  # the engine's record, updated by every output evaluation
        validity = engine_report(eng, system.aircraft)
        if not validity.ok:
            warn_left_range(system.aircraft.name, validity)
    return TimeHistory(time_s=np.asarray(times, float), outputs=outputs, states=states, system=system,
                       wall_time_s=wall, stats=stats, validity=validity)
