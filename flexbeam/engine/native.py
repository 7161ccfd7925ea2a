"""The compiled engine (``fmu_src/engine/fb_engine.h``): one aircraft, its march, named signals.

:class:`NativeEngine` owns one ``fb_engine`` built from the model data image of
:func:`flexbeam.engine.data.engine_image` (a System and its start state), through the one binding
(:mod:`flexbeam.engine.binding`, which compiles the library on first use and says whether that
works here: :func:`available`).  :func:`flexbeam.simulate` marches with it (named inputs, gust
field, restarts at input jumps, sub-steps, outputs and the validity record all in the engine),
:class:`flexbeam.timedomain.integrate.Stepper` steps with it (``step_u``), the FMU is it.
"""
from __future__ import annotations

import ctypes as ct
from typing import NamedTuple

import numpy as np

from . import binding
from .binding import F64, MSG_LEN, C, EngineError, available, f64, lib  # noqa: F401  (EngineError, available, F64: this API)
from .data import METHODS, engine_image, input_table, output_table


class MarchFields(NamedTuple):
    """The engine's march state (the fields of :class:`flexbeam.timedomain.integrate.MarchState`)."""

    t: float
    x: np.ndarray
    xdot: np.ndarray
    x_prev: np.ndarray | None
    dt_prev: float
    u: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray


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
            from . import datafile
            from .data import engine_arrays
            from .trim_data import static_arrays, trim_arrays

            # a TrimResult (airspeed, attitude) or a StaticResult (a clamped wing in its tunnel)
            extra = trim_arrays(system, trim) if hasattr(trim, "airspeed_m_s") else static_arrays(system, trim)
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
            raise binding.error(rc, f"{what}: {self._lib.fb_engine_message(self._e).decode()}")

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

    def validity_record(self) -> tuple[list[str], np.ndarray]:
        """The run's validity record since the reset (fb_engine_validity), updated by every
        output evaluation: the surfaces' names and per surface (max |alpha| rad, first time a
        strip was outside its range or NaN), then (max |beta| rad, first time beyond the limit or
        NaN); :func:`flexbeam.timedomain.validity.engine_report` reads it as a report."""
        L = self._lib
        ns = L.fb_engine_n_surfaces(self._e)
        rep = np.zeros(2 * ns + 2)
        self._check(L.fb_engine_validity(self._e, f64(rep)), "validity")
        return [L.fb_engine_surface_name(self._e, k).decode() for k in range(ns)], rep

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
        c = (ct.c_long * C["FB_STAT_LEN"])()
        self._lib.fb_engine_stats(self._e, c)
        names = {"FB_STAT_STEPS": "steps", "FB_STAT_ITERATIONS": "iterations",
                 "FB_STAT_FACTORIZATIONS": "factorizations", "FB_STAT_JACOBIANS": "jacobians",
                 "FB_STAT_REJECTED": "rejected"}
        return {name: int(c[C[k]]) for k, name in names.items()}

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

    # the raw march state, for flexbeam.timedomain.integrate.Stepper
    def set_march_state(self, t, x, xdot, x_prev, dt_prev, u, position, quaternion):
        """Load a march state (a :class:`flexbeam.timedomain.integrate.MarchState`'s fields;
        ``x_prev`` None: no history); the Newton factor is kept, as the stepper keeps it."""
        args = [np.ascontiguousarray(a, float) for a in (x, xdot, u, position, quaternion)]
        xpa = None if x_prev is None else np.ascontiguousarray(x_prev, float)
        rc = self._lib.fb_engine_set_march_state(self._e, float(t), f64(args[0]), f64(args[1]),
                                                 None if xpa is None else f64(xpa), float(dt_prev), f64(args[2]),
                                                 f64(args[3]), f64(args[4]))
        self._check(rc, "set_march_state")

    def march_state(self) -> MarchFields:
        """The current march state (``x_prev`` None: no history)."""
        x, xdot, xp = np.zeros(self.n), np.zeros(self.n), np.zeros(self.n)
        u, pos, q, t = np.zeros(self.nu), np.zeros(3), np.zeros(4), np.zeros(2)
        has_prev = self._lib.fb_engine_march_state(self._e, f64(t), f64(x), f64(xdot), f64(xp), f64(u), f64(pos), f64(q))
        return MarchFields(float(t[0]), x, xdot, xp if has_prev else None, float(t[1]), u, pos, q)

    #: names of the fb_engine_trim report, in the order of its FB_TRIM_* entries (fb_engine.h)
    TRIM_REPORT = tuple(name for _, name in sorted(
        (C[k], name) for k, name in (("FB_TRIM_ALPHA", "angle_of_attack_rad"), ("FB_TRIM_PITCH", "pitch_angle_rad"),
                                     ("FB_TRIM_THRUST", "thrust_N"), ("FB_TRIM_CONTROL", "control_rad"),
                                     ("FB_TRIM_GAMMA", "flight_path_angle_rad"), ("FB_TRIM_AIRSPEED", "airspeed_m_s"),
                                     ("FB_TRIM_DENSITY", "density_kg_m3"), ("FB_TRIM_RESIDUAL", "residual_norm"),
                                     ("FB_TRIM_ITERATIONS", "iterations"), ("FB_TRIM_STEPS", "steps"),
                                     ("FB_TRIM_BANK", "bank_angle_rad"), ("FB_TRIM_ROLL", "roll_angle_rad"),
                                     ("FB_TRIM_SIDESLIP", "sideslip_rad"), ("FB_TRIM_LOAD_FACTOR", "load_factor"),
                                     ("FB_TRIM_TURN_RATE", "turn_rate_rad_s"), ("FB_TRIM_P", "p_rad_s"),
                                     ("FB_TRIM_Q", "q_rad_s"), ("FB_TRIM_R", "r_rad_s"),
                                     ("FB_TRIM_ROLL_AXIS", "roll_axis"), ("FB_TRIM_YAW_AXIS", "yaw_axis"))))

    def trim(self, airspeed_m_s: float, density_kg_m3: float, flight_path_angle_rad: float = 0.0,
             bank_angle_rad: float = 0.0, load_factor: float = 1.0, sideslip_rad: float = 0.0,
             turn_at_sideslip: bool = False) -> dict:
        """Trim again at another flight condition, in wings-level flight or a maneuver, from the
        build-time trim (fb_engine_trim_maneuver); the trim becomes the start (the engine is reset).

        Parameters
        ----------
        airspeed_m_s, density_kg_m3, flight_path_angle_rad : float
        bank_angle_rad : float
            A turn at this wind-axis bank angle (coordinated, or at ``sideslip_rad`` with
            ``turn_at_sideslip``).
        load_factor : float
            With zero bank: the instant of a pull-up or push-over.
        sideslip_rad : float
            With zero bank: straight flight at this sideslip.
        turn_at_sideslip : bool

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
        self._check(self._lib.fb_engine_trim_maneuver(self._e, float(airspeed_m_s), float(density_kg_m3),
                                                      float(flight_path_angle_rad), float(bank_angle_rad),
                                                      float(load_factor), float(sideslip_rad),
                                                      float(bool(turn_at_sideslip)), f64(rep)), "trim")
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


__all__ = ["EngineError", "NativeEngine", "available", "lib", "input_table", "output_table"]
