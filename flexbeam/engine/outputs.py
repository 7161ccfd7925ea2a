"""ctypes binding of the compiled outputs, shape recovery and gust field (``fmu_src/engine/outputs.c``,
``gust.c``).

:class:`NativeOutputs` writes the "out.*" and "gust.*" arrays of a system
(:func:`flexbeam.engine.output_data.output_arrays`) to a model image, reads it with the engine's
``fb_data_parse`` and evaluates the FMU's output signals (the names and NED scales of
:func:`flexbeam.timedomain.signals.output_signals`) from a :class:`flexbeam.timedomain.integrate.MarchState`, the deformed
shape, and the per-station wind of a :class:`flexbeam.timedomain.simulate.DiscreteGust`.  It exists to test
the C code against Python and to time it; the native FMU calls the C functions directly.
"""
from __future__ import annotations

import ctypes as ct

import numpy as np

from . import build, datafile
from .clib import F64, MSG_LEN, EngineError, FbData, f64
from .output_data import output_arrays

_LIB = None


def _lib():
    """The engine library (built with -Werror), its functions typed."""
    global _LIB
    if _LIB is None:
        lib = ct.CDLL(str(build.library(extra=("-Werror",))))
        lib.fb_data_parse.argtypes = [ct.c_char_p, ct.c_size_t, ct.POINTER(FbData), ct.c_char_p]
        lib.fb_data_free.argtypes = [ct.POINTER(FbData)]
        lib.fb_outputs_sizeof.restype = ct.c_size_t
        lib.fb_stations_sizeof.restype = ct.c_size_t
        lib.fb_gust_sizeof.restype = ct.c_size_t
        lib.fb_outputs_init.argtypes = [ct.c_void_p, ct.POINTER(FbData), ct.c_char_p]
        lib.fb_outputs_free.argtypes = [ct.c_void_p]
        lib.fb_outputs_set_altitude.argtypes = [ct.c_void_p, ct.c_double]
        lib.fb_outputs_eval.argtypes = [ct.c_void_p] + [F64] * 7
        lib.fb_outputs_quantities.argtypes = [ct.c_void_p]
        lib.fb_outputs_quantities.restype = F64
        lib.fb_outputs_name.argtypes = [ct.c_void_p, ct.c_int]
        lib.fb_outputs_name.restype = ct.c_char_p
        lib.fb_outputs_index.argtypes = [ct.c_void_p, ct.c_char_p]
        lib.fb_shape_recover.argtypes = [ct.c_void_p] + [F64] * 5
        lib.fb_outputs_quat_matrix.argtypes = [F64, F64]
        lib.fb_stations_init.argtypes = [ct.c_void_p, ct.POINTER(FbData), ct.c_void_p, ct.c_char_p]
        lib.fb_stations_free.argtypes = [ct.c_void_p]
        lib.fb_stations_set_from_state.argtypes = [ct.c_void_p, ct.c_void_p, F64]
        lib.fb_stations_set_positions.argtypes = [ct.c_void_p, F64]
        lib.fb_stations_positions.argtypes = [ct.c_void_p]
        lib.fb_stations_positions.restype = F64
        lib.fb_stations_wind.argtypes = [ct.c_void_p, ct.c_void_p, F64, F64, F64]
        lib.fb_gust_discrete.argtypes = [ct.c_void_p, ct.c_double, ct.c_double, ct.c_double, F64, ct.c_char_p]
        lib.fb_gust_discrete_timed.argtypes = [ct.c_void_p] + [ct.c_double] * 6 + [F64, ct.c_char_p]
        lib.fb_gust_eval.argtypes = [ct.c_void_p, F64, F64]
        lib.fb_gust_uniform.argtypes = [ct.c_void_p] + [ct.c_double] * 4 + [F64, ct.c_char_p]
        lib.fb_gust_uniform_eval.argtypes = [ct.c_void_p, ct.c_double, F64]
        _LIB = lib
    return _LIB


def _vec(a, n=None) -> np.ndarray:
    out = np.ascontiguousarray(a, dtype=float)
    if n is not None and out.size != n:
        raise ValueError(f"expected {n} values, got {out.size}")
    return out


class NativeGust:
    """A :class:`flexbeam.timedomain.simulate.DiscreteGust` (or, with ``uniform``, a
    :func:`flexbeam.timedomain.simulate.one_minus_cosine_gust`) held by the C engine.

    Parameters
    ----------
    amplitude, length : float
        m/s, m.
    front : float
        Inertial x of the gust front, m (field gust).
    direction : (3,)
        Inertial direction of the gust velocity.
    uniform : tuple of float, optional
        ``(airspeed_m_s, start_s)``: a uniform gust of time instead of a field.
    """

    def __init__(self, amplitude, length, front=0.0, direction=(0.0, 0.0, 1.0), uniform=None):
        lib = _lib()
        self._buf = ct.create_string_buffer(lib.fb_gust_sizeof())
        msg = ct.create_string_buffer(MSG_LEN)
        d = _vec(direction, 3)
        if uniform is None:
            rc = lib.fb_gust_discrete(self._buf, float(amplitude), float(length), float(front), f64(d), msg)
        else:
            rc = lib.fb_gust_uniform(self._buf, float(amplitude), float(length), float(uniform[0]),
                                     float(uniform[1]), f64(d), msg)
        if rc:
            raise ValueError(msg.value.decode())
        self.uniform = uniform is not None

    @classmethod
    def timed(cls, amplitude, length, airspeed, start_s, t_now=0.0, x_now=0.0, direction=(0.0, 0.0, 1.0)):
        """The field gust placed by time (``fb_gust_discrete_timed``): the reference node, at
        inertial x ``x_now`` at ``t_now`` and flying at ``airspeed`` along +x, meets the front at
        ``start_s`` (front = x_now + airspeed (start_s - t_now))."""
        lib = _lib()
        self = cls.__new__(cls)
        self._buf = ct.create_string_buffer(lib.fb_gust_sizeof())
        msg = ct.create_string_buffer(MSG_LEN)
        d = _vec(direction, 3)
        if lib.fb_gust_discrete_timed(self._buf, float(amplitude), float(length), float(airspeed), float(start_s),
                                      float(t_now), float(x_now), f64(d), msg):
            raise ValueError(msg.value.decode())
        self.uniform = False
        return self

    @classmethod
    def of(cls, gust) -> "NativeGust":
        """The native twin of a :class:`flexbeam.timedomain.simulate.DiscreteGust`."""
        from ..timedomain.simulate import DiscreteGust

        if isinstance(gust, NativeGust):
            return gust
        if not isinstance(gust, DiscreteGust):
            raise TypeError(f"the compiled gust field evaluates DiscreteGust only, not {type(gust).__name__}")
        return cls(gust.amplitude, gust.length, gust.front, gust.direction)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Wind (n, 3) at inertial positions X (n, 3) (field gust)."""
        X = np.ascontiguousarray(np.atleast_2d(X), dtype=float)
        out = np.empty_like(X)
        for i in range(len(X)):
            _lib().fb_gust_eval(self._buf, f64(X[i]), f64(out[i]))
        return out

    def at_time(self, t: float) -> np.ndarray:
        """Uniform wind (3,) at time t (uniform gust)."""
        out = np.empty(3)
        _lib().fb_gust_uniform_eval(self._buf, float(t), f64(out))
        return out


class NativeOutputs:
    """The compiled output evaluator of a system.

    Parameters
    ----------
    system : flexbeam.System
    outputs, constants, initial_altitude_m
        As :func:`flexbeam.engine.output_data.output_arrays`.

    Attributes
    ----------
    names : list of str
        Output names, in the order of the C output vector.
    """

    def __init__(self, system, outputs=None, constants=None, initial_altitude_m: float = 0.0):
        lib = _lib()
        self.system = system
        table = outputs
        arrays = output_arrays(system, outputs=table, constants=constants, initial_altitude_m=initial_altitude_m)
        from ..timedomain.signals import output_signals

        self.names = [o["name"] for o in (output_signals(system) if table is None else table)]
        self.n_out = len(self.names)
        self._o = ct.create_string_buffer(lib.fb_outputs_sizeof())
        self._s = ct.create_string_buffer(lib.fb_stations_sizeof())
        self._live = False
        image = datafile.to_bytes(arrays)
        data = FbData()
        msg = ct.create_string_buffer(MSG_LEN)
        rc = lib.fb_data_parse(image, len(image), ct.byref(data), msg)
        if rc:
            raise EngineError(rc, msg.value.decode())
        try:
            rc = lib.fb_outputs_init(self._o, ct.byref(data), msg)
            if rc:
                raise EngineError(rc, msg.value.decode())
            rc = lib.fb_stations_init(self._s, ct.byref(data), self._o, msg)
            if rc:
                lib.fb_outputs_free(self._o)
                raise EngineError(rc, msg.value.decode())
        finally:
            lib.fb_data_free(ct.byref(data))
        self._live = True
        L, m = system.layout, system.mesh
        self._n_x, self._n_u, self._N, self._E = L.n_x, L.n_u, m.n_nodes, m.n_elements
        self._n_st = int(arrays["gust.n_stations"])
        self._n_q = int(arrays["out.n_quantities"])
        self._y = np.empty(self.n_out)
        self._lib = lib

    def __del__(self):
        if getattr(self, "_live", False):
            self._lib.fb_stations_free(self._s)
            self._lib.fb_outputs_free(self._o)
            self._live = False

    def c_names(self) -> list[str]:
        """The output names as the C side holds them (``fb_outputs_name``)."""
        return [self._lib.fb_outputs_name(self._o, i).decode() for i in range(self.n_out)]

    def c_index(self, name: str) -> int:
        """Index of an output name on the C side (``fb_outputs_index``), -1 if absent."""
        return int(self._lib.fb_outputs_index(self._o, name.encode()))

    def set_altitude(self, initial_altitude_m: float) -> None:
        """Set the initial altitude parameter (offsets ``altitude_m``)."""
        self._lib.fb_outputs_set_altitude(self._o, float(initial_altitude_m))

    def vector(self, st, u, gust=None) -> np.ndarray:
        """The output vector (order of :attr:`names`) at march state ``st`` and inputs ``u``;
        ``gust`` (a DiscreteGust) adds its wind at the reference node, as ``_Outputs``."""
        x, xd = _vec(st.x, self._n_x), _vec(st.xdot, self._n_x)
        pos, q, uu = _vec(st.position, 3), _vec(st.quaternion, 4), _vec(u, self._n_u)
        gw = None
        if gust is not None:
            gw = NativeGust.of(gust)(pos[None, :])[0]
        rc = self._lib.fb_outputs_eval(self._o, f64(x), f64(xd), f64(pos), f64(q), f64(uu),
                                       None if gw is None else f64(gw), f64(self._y))
        if rc:
            raise EngineError(rc, "fb_outputs_eval failed")
        return self._y.copy()

    def evaluate(self, st, u, gust=None) -> dict[str, float]:
        """The outputs as a dict name -> value (see :meth:`vector`)."""
        return dict(zip(self.names, map(float, self.vector(st, u, gust))))

    def quantities(self) -> np.ndarray:
        """The C quantity vector of the last evaluation (see ``outputs.h``)."""
        p = self._lib.fb_outputs_quantities(self._o)
        return np.ctypeslib.as_array(p, shape=(self._n_q,)).copy()

    def shape(self, x) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Deformed shape of state ``x``: node positions (N, 3), node frames (N, 3, 3), element
        start and end frames (E, 3, 3), file frame (:func:`flexbeam.analysis.shape.recover_shape`)."""
        x = _vec(x, self._n_x)
        pos, frame = np.empty((self._N, 3)), np.empty((self._N, 3, 3))
        es, ee = np.empty((self._E, 3, 3)), np.empty((self._E, 3, 3))
        rc = self._lib.fb_shape_recover(self._o, f64(x), f64(pos), f64(frame), f64(es), f64(ee))
        if rc:
            raise EngineError(rc, "fb_shape_recover failed")
        return pos, frame, es, ee

    def set_stations(self, x) -> np.ndarray:
        """Set the aerodynamic station positions from the deformed shape of state ``x`` (as
        :func:`flexbeam.timedomain.simulate.simulate` does once at the start); returns them (n, 3)."""
        x = _vec(x, self._n_x)
        if self._lib.fb_stations_set_from_state(self._s, self._o, f64(x)):
            raise EngineError(1, "fb_stations_set_from_state failed")
        return self.station_positions()

    def station_positions(self) -> np.ndarray:
        """The station positions in use (n, 3), relative to the reference node, file frame."""
        p = self._lib.fb_stations_positions(self._s)
        return np.ctypeslib.as_array(p, shape=(self._n_st, 3)).copy() if self._n_st else np.zeros((0, 3))

    def station_winds(self, st, u, gust) -> np.ndarray:
        """A copy of ``u`` with the per-station winds of ``gust`` at the stations set by
        :meth:`set_stations` (simulate's ``with_gust``)."""
        g = NativeGust.of(gust)
        out = _vec(u, self._n_u).copy()
        pos, q = _vec(st.position, 3), _vec(st.quaternion, 4)
        rc = self._lib.fb_stations_wind(self._s, g._buf, f64(pos), f64(q), f64(out))
        if rc:
            raise EngineError(rc, "fb_stations_wind failed (stations not set? call set_stations first)")
        return out
