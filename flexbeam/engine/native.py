"""ctypes binding of the compiled engine (``fmu_src/engine/fb_engine.h``) and the native stepper.

The library is compiled on first use from ``fmu_src/engine/*.c`` with the system's C compiler
and cached per source hash (:func:`flexbeam.engine.build.library`); :func:`available` says
whether that works here.  :class:`NativeEngine` owns one ``fb_engine`` built from the model data
image of :func:`flexbeam.engine.data.engine_image` (a System and its start state);
:class:`NativeStepper` is :class:`flexbeam.timedomain.integrate.Stepper` with its step done by the engine
(what ``Stepper(system)`` returns by default).  :class:`flexbeam.engine.march.NativeStepper` is
the lower-level binding of the stepper alone (march.c over any fb_dae), for its tests.
"""
from __future__ import annotations

import ctypes as ct
import warnings

import numpy as np

from . import build
from .clib import F64, MSG_LEN, EngineError, f64  # noqa: F401  (EngineError: part of this API)
from .data import METHODS, engine_image, input_table, output_table

_LIB = None
_UNAVAILABLE: str | None = None


def lib():
    """The loaded engine library (compiled and cached on first use).

    Raises
    ------
    flexbeam.engine.build.CompilerNotFound
        No C compiler.
    """
    global _LIB
    if _LIB is None:
        L = ct.CDLL(str(build.library()))
        vp, i, d, s = ct.c_void_p, ct.c_int, ct.c_double, ct.c_char_p
        sig = {
            "fb_engine_create": ([ct.c_char_p, ct.c_size_t, s], vp),
            "fb_engine_free": ([vp], None),
            "fb_engine_message": ([vp], s),
            "fb_engine_n_inputs": ([vp], i), "fb_engine_n_outputs": ([vp], i),
            "fb_engine_input_name": ([vp, i], s), "fb_engine_output_name": ([vp, i], s),
            "fb_engine_input_index": ([vp, s], i), "fb_engine_output_index": ([vp, s], i),
            "fb_engine_set_option": ([vp, s, d], i),
            "fb_engine_reset": ([vp], i),
            "fb_engine_set_input": ([vp, i, d], i), "fb_engine_get_input": ([vp, i], d),
            "fb_engine_set_gust": ([vp, d, d, d, F64], i),
            "fb_engine_set_gust_field": ([vp, d, d, d, F64], i),
            "fb_engine_clear_gust": ([vp], None),
            "fb_engine_step": ([vp, d, i], i), "fb_engine_time": ([vp], d),
            "fb_engine_outputs": ([vp, F64], i),
            "fb_engine_n_unknowns": ([vp], i), "fb_engine_x": ([vp], F64), "fb_engine_xdot": ([vp], F64),
            "fb_engine_state_size": ([vp], ct.c_size_t),
            "fb_engine_get_state": ([vp, ct.c_char_p, ct.c_size_t], i),
            "fb_engine_set_state": ([vp, ct.c_char_p, ct.c_size_t], i),
            "fb_engine_stats": ([vp, ct.POINTER(ct.c_long)], None),
            "fb_engine_run": ([vp, d, i, i, F64, F64], i),
            "fb_engine_step_u": ([vp, F64, d, i], i),
            "fb_engine_set_march_state": ([vp, d, F64, F64, F64, d, F64, F64, F64], i),
            "fb_engine_march_state": ([vp, F64, F64, F64, F64, F64, F64, F64], i),
            "fb_engine_n_surfaces": ([vp], i), "fb_engine_surface_name": ([vp, i], s),
            "fb_engine_validity": ([vp, F64], i),
            "fb_engine_validity_message": ([vp, ct.c_char_p, ct.c_size_t], i),
            "fb_engine_validity_pause": ([vp, i], None),
            "fb_engine_can_trim": ([vp], i),
            "fb_engine_trim": ([vp, d, d, d, F64], i),
            "fb_engine_trim_report": ([vp, F64], i),
            "fb_engine_start_reset": ([vp], i),
        }
        for name, (args, res) in sig.items():
            f = getattr(L, name)
            f.argtypes, f.restype = args, res
        _LIB = L
    return _LIB


def available(warn: bool = True) -> bool:
    """Whether the compiled engine can be used (a C compiler built it); with ``warn``, a one-line
    warning when it cannot (callers then take the Python path)."""
    global _UNAVAILABLE
    if _LIB is not None:
        return True
    if _UNAVAILABLE is None:
        try:
            lib()
            return True
        except build.CompilerNotFound as exc:
            _UNAVAILABLE = str(exc)
        except (RuntimeError, OSError) as exc:
            _UNAVAILABLE = f"the flexbeam engine could not be built or loaded: {str(exc).splitlines()[0]}"
    if warn:
        warnings.warn(f"{_UNAVAILABLE}; using the Python engine (engine='python')", RuntimeWarning, stacklevel=3)
    return False


class NativeEngine:
    """One compiled engine instance: an aircraft, its march state, named inputs and outputs.

    Parameters
    ----------
    system : flexbeam.System
    x0, u0 : ndarray
        Start unknowns and inputs.
    trim : flexbeam.analysis.trim.TrimResult or flexbeam.analysis.static.StaticResult, optional
        A converged trim of ``system`` (or the static equilibrium of a clamped wing in its tunnel
        flow): its "trim.*" arrays (:mod:`flexbeam.engine.trim_data`) go into the model data, so
        :meth:`trim` can re-trim (re-solve) at other conditions from it.
    **kwargs
        Passed to :func:`flexbeam.engine.data.engine_arrays` (attitude, position, method,
        internal_step_s, tol, max_iter, max_halvings, initial_altitude_m).

    Raises
    ------
    EngineError
        The engine refused the data (the reason is in the message).
    """

    def __init__(self, system, x0, u0, trim=None, **kwargs):
        self.system = system
        self._lib = lib()
        if trim is None:
            self.image = engine_image(system, x0, u0, **kwargs)
        else:
            from ..analysis.static import StaticResult
            from . import datafile
            from .data import engine_arrays
            from .trim_data import static_arrays, trim_arrays

            extra = static_arrays(system, trim) if isinstance(trim, StaticResult) else trim_arrays(system, trim)
            self.image = datafile.to_bytes({**engine_arrays(system, x0, u0, **kwargs), **extra})
        msg = ct.create_string_buffer(MSG_LEN)
        self._e = self._lib.fb_engine_create(self.image, len(self.image), msg)
        if not self._e:
            raise EngineError(2, f"the engine could not be created: {msg.value.decode()}")
        L = self._lib
        self.input_names = [L.fb_engine_input_name(self._e, k).decode() for k in range(L.fb_engine_n_inputs(self._e))]
        self.output_names = [L.fb_engine_output_name(self._e, k).decode()
                             for k in range(L.fb_engine_n_outputs(self._e))]
        self._in = {n: k for k, n in enumerate(self.input_names)}
        self.n = L.fb_engine_n_unknowns(self._e)
        self.nu = system.layout.n_u
        self._y = np.zeros(len(self.output_names))

    def __del__(self):
        e, self._e = getattr(self, "_e", None), None
        if e:
            self._lib.fb_engine_free(e)

    def _check(self, rc: int, what: str):
        if rc:
            raise EngineError(rc, f"{what}: {self._lib.fb_engine_message(self._e).decode()}")

    def set_option(self, name: str, value: float):
        """Set an engine option (fb_engine_set_option)."""
        if name == "method" and isinstance(value, str):
            value = METHODS[value]
        self._check(self._lib.fb_engine_set_option(self._e, name.encode(), float(value)), f"option {name}")

    def reset(self):
        """Back to the start state (fb_engine_reset)."""
        self._check(self._lib.fb_engine_reset(self._e), "reset")

    def input_index(self, name: str) -> int:
        """Index of a named input (KeyError with the valid names otherwise)."""
        try:
            return self._in[name]
        except KeyError:
            raise KeyError(f"the engine has no input {name!r}; inputs: {', '.join(self.input_names)}") from None

    def set_input(self, name_or_index, value: float):
        """Set a named input, physical units (fb_engine_set_input)."""
        k = name_or_index if isinstance(name_or_index, int) else self.input_index(name_or_index)
        self._check(self._lib.fb_engine_set_input(self._e, k, float(value)), f"input {self.input_names[k]}")

    def get_input(self, name: str) -> float:
        """The current value of a named input."""
        return float(self._lib.fb_engine_get_input(self._e, self.input_index(name)))

    def set_gust_field(self, gust):
        """Fly through ``gust`` (a :class:`flexbeam.timedomain.simulate.DiscreteGust`)."""
        d = np.ascontiguousarray(gust.direction, float)
        self._check(self._lib.fb_engine_set_gust_field(self._e, float(gust.amplitude), float(gust.length),
                                                       float(gust.front), f64(d)), "gust")

    def clear_gust(self):
        """No gust."""
        self._lib.fb_engine_clear_gust(self._e)

    def step(self, dt: float, restart: bool = False):
        """Advance by ``dt`` (fb_engine_step)."""
        self._check(self._lib.fb_engine_step(self._e, float(dt), int(bool(restart))), "step")

    def run(self, dt: float, n_steps: int, save_every: int = 1, states: bool = True):
        """``n_steps`` steps with the inputs held (fb_engine_run).

        Returns
        -------
        (ndarray (k, n_outputs), ndarray (k, n) or None)
            Outputs and unknowns after every ``save_every``-th step and the last.
        """
        k = n_steps // save_every + (1 if n_steps % save_every else 0)
        y = np.zeros((k, len(self.output_names)))
        x = np.zeros((k, self.n)) if states else None
        rc = self._lib.fb_engine_run(self._e, float(dt), int(n_steps), int(save_every), f64(y),
                                     f64(x) if states else None)
        self._check(rc, "run")
        return y, x

    @property
    def time(self) -> float:
        """Current time, s."""
        return float(self._lib.fb_engine_time(self._e))

    def outputs(self) -> np.ndarray:
        """All outputs now, in the order of :attr:`output_names` (a fresh array)."""
        self._check(self._lib.fb_engine_outputs(self._e, f64(self._y)), "outputs")
        return self._y.copy()

    def validity(self):
        """The run's validity record since the reset (fb_engine_validity), updated by every
        output evaluation, as a :class:`flexbeam.timedomain.validity.ValidityReport`."""
        from ..timedomain.validity import SurfaceValidity, ValidityReport
        from .output_data import validity_arrays

        L, ns = self._lib, self._lib.fb_engine_n_surfaces(self._e)
        rep = np.zeros(2 * ns + 2)
        self._check(L.fb_engine_validity(self._e, f64(rep)), "validity")
        arr = validity_arrays(self.system)
        first = [None if np.isnan(v) else float(v) for v in rep[1::2]]
        out = ValidityReport(max_abs_sideslip_rad=float(rep[2 * ns]), sideslip_first_outside_s=first[ns])
        for k in range(ns):
            name = L.fb_engine_surface_name(self._e, k).decode()
            bound = ("its airfoil table's range" if arr["out.alpha_bound"][k]
                     else "the attached range alpha_stall_rad (no stall model)")
            out.surfaces[name] = SurfaceValidity(name, float(arr["out.alpha_low"][k]), float(arr["out.alpha_high"][k]),
                                                 bound, float(rep[2 * k]), first[k])
        return out

    def pause_validity(self, paused: bool = True):
        """Outputs evaluated while paused leave the validity record alone (fb_engine_validity_pause)."""
        self._lib.fb_engine_validity_pause(self._e, int(bool(paused)))

    def validity_messages(self) -> list[str]:
        """The validity events not reported before (fb_engine_validity_message), each once."""
        buf, out = ct.create_string_buffer(MSG_LEN), []
        while self._lib.fb_engine_validity_message(self._e, buf, MSG_LEN):
            out.append(buf.value.decode())
        return out

    def output_dict(self) -> dict:
        """All outputs now, by name."""
        return dict(zip(self.output_names, map(float, self.outputs())))

    @property
    def x(self) -> np.ndarray:
        """The unknowns now (a copy)."""
        return np.ctypeslib.as_array(self._lib.fb_engine_x(self._e), shape=(self.n,)).copy()

    @property
    def xdot(self) -> np.ndarray:
        """Their rates now (a copy)."""
        return np.ctypeslib.as_array(self._lib.fb_engine_xdot(self._e), shape=(self.n,)).copy()

    def stats(self) -> dict:
        """Work since the reset: steps, iterations, factorizations, jacobians, rejected."""
        c = (ct.c_long * 5)()
        self._lib.fb_engine_stats(self._e, c)
        return dict(zip(("steps", "iterations", "factorizations", "jacobians", "rejected"), map(int, c)))

    def get_state(self) -> bytes:
        """The serialised state (fb_engine_get_state)."""
        n = self._lib.fb_engine_state_size(self._e)
        buf = ct.create_string_buffer(n)
        self._check(self._lib.fb_engine_get_state(self._e, buf, n), "get_state")
        return buf.raw

    def set_state(self, state: bytes):
        """Restore a serialised state (fb_engine_set_state); EngineError (FB_ERR_STATE) if it is
        not one of this model's."""
        self._check(self._lib.fb_engine_set_state(self._e, bytes(state), len(state)), "set_state")

    # the raw march state, for NativeStepper
    def set_march_state(self, st):
        """Load a :class:`flexbeam.timedomain.integrate.MarchState` (the Newton factor is kept, as Stepper)."""
        xp = st.x_prev
        args = [np.ascontiguousarray(a, float) for a in (st.x, st.xdot, st.u, st.position, st.quaternion)]
        xpa = None if xp is None else np.ascontiguousarray(xp, float)
        rc = self._lib.fb_engine_set_march_state(self._e, float(st.t), f64(args[0]), f64(args[1]),
                                                 None if xpa is None else f64(xpa), float(st.dt_prev), f64(args[2]),
                                                 f64(args[3]), f64(args[4]))
        self._check(rc, "set_march_state")

    def march_state(self):
        """The current :class:`flexbeam.timedomain.integrate.MarchState`."""
        from ..timedomain.integrate import MarchState

        x, xdot, xp = np.zeros(self.n), np.zeros(self.n), np.zeros(self.n)
        u, pos, q, t = np.zeros(self.nu), np.zeros(3), np.zeros(4), np.zeros(2)
        has_prev = self._lib.fb_engine_march_state(self._e, f64(t), f64(x), f64(xdot), f64(xp), f64(u), f64(pos), f64(q))
        return MarchState(t=float(t[0]), x=x, xdot=xdot, x_prev=xp if has_prev else None, dt_prev=float(t[1]), u=u,
                          position=pos, quaternion=q)

    #: names of the fb_engine_trim report (fb_engine.h)
    TRIM_REPORT = ("angle_of_attack_rad", "pitch_angle_rad", "thrust_N", "control_rad", "flight_path_angle_rad",
                   "airspeed_m_s", "density_kg_m3", "residual_norm", "iterations", "steps")

    def trim(self, airspeed_m_s: float, density_kg_m3: float, flight_path_angle_rad: float = 0.0) -> dict:
        """Trim again at another flight condition from the build-time trim (fb_engine_trim); the
        trim becomes the start (the engine is reset).

        Returns
        -------
        dict
            :attr:`TRIM_REPORT` names -> values.

        Raises
        ------
        EngineError
            FB_ERR_NEWTON when the trim fails (the reason in the message), FB_ERR_STATE without
            trim data.
        """
        rep = np.zeros(len(self.TRIM_REPORT))
        self._check(self._lib.fb_engine_trim(self._e, float(airspeed_m_s), float(density_kg_m3),
                                             float(flight_path_angle_rad), f64(rep)), "trim")
        return dict(zip(self.TRIM_REPORT, map(float, rep)))

    def trim_report(self) -> dict:
        """The report of the trim the start is (fb_engine_trim_report)."""
        rep = np.zeros(len(self.TRIM_REPORT))
        self._check(self._lib.fb_engine_trim_report(self._e, f64(rep)), "trim_report")
        return dict(zip(self.TRIM_REPORT, map(float, rep)))

    def start_reset(self):
        """Back to the build-time start (fb_engine_start_reset)."""
        self._check(self._lib.fb_engine_start_reset(self._e), "start_reset")

    def step_u(self, u: np.ndarray, dt: float, restart: bool = False):
        """One step of ``dt`` with the internal input vector ``u`` (no sub-steps, no gust)."""
        ua = np.ascontiguousarray(u, float)
        self._check(self._lib.fb_engine_step_u(self._e, f64(ua), float(dt), int(bool(restart))), "step")


def _make_stepper_class():
    from ..timedomain.integrate import IntegrationError, Stepper

    class NativeStepper(Stepper):
        """:class:`flexbeam.timedomain.integrate.Stepper` whose step runs in the compiled engine.

        The same scheme, decisions and factor reuse (the engine mirrors Stepper), so marches agree
        with ``engine="python"`` to round-off.  Steps recorded in :attr:`trace` (FMU directional
        derivatives) and full Newton (``reuse=False``) take Python's step.  Parameters: those of
        Stepper.
        """

        def __init__(self, system, method: str = "bdf2", tol: float = 1e-6, max_iter: int = 10,
                     reuse: bool = True, max_halvings: int = 6, engine: str = "native"):
            super().__init__(system, method=method, tol=tol, max_iter=max_iter, reuse=reuse,
                             max_halvings=max_halvings, engine=engine)
            try:
                self._eng = NativeEngine(system, system.initial_state(), system.default_inputs(), method=method,
                                         tol=tol, max_iter=max_iter, max_halvings=max_halvings)
            except (EngineError, ValueError) as exc:  # a model the engine cannot take: Python steps
                warnings.warn(f"the compiled engine cannot take this system ({str(exc).splitlines()[0]}); "
                              "using the Python stepper", RuntimeWarning, stacklevel=3)
                self._eng = None
            self._last = None
            self._counts = self._eng.stats() if self._eng is not None else None

        def step(self, st, u, dt, restart=False):
            """Advance ``st`` by ``dt`` with inputs ``u``, as :meth:`flexbeam.timedomain.integrate.Stepper.step`
            (the engine's step; Python's while a trace is recorded or for full Newton).

            Raises
            ------
            flexbeam.timedomain.integrate.IntegrationError
                Non-finite inputs, or the step failed after all halvings.
            """
            if self._eng is None or self.trace is not None or not self.reuse:
                self._last = None
                return super().step(st, u, dt, restart)
            u = np.asarray(u, dtype=float)
            if not np.all(np.isfinite(u)):
                raise IntegrationError(f"inputs are not finite at t = {st.t:g} s", st.t, dt, np.inf)
            if st is not self._last:
                self._eng.set_march_state(st)
            try:
                self._eng.step_u(u, dt, restart)
            except EngineError as exc:
                self._last = None
                if exc.code in (5, 6):
                    raise IntegrationError(str(exc), st.t, dt, np.inf) from None
                raise
            finally:
                c = self._eng.stats()
                for k, v in c.items():
                    setattr(self.stats, k, getattr(self.stats, k) + v - self._counts[k])
                self._counts = c
            self._last = self._eng.march_state()
            return self._last

    return NativeStepper


def __getattr__(name):
    if name == "NativeStepper":
        cls = _make_stepper_class()
        globals()["NativeStepper"] = cls
        return cls
    raise AttributeError(name)


__all__ = ["EngineError", "NativeEngine", "available", "lib", "input_table", "output_table"]
