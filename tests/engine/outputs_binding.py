"""Test-only binding of the gust field and the aerodynamic stations (``fmu_src/engine/gust.c``),
on the library of the one binding (:func:`flexbeam.engine.binding.lib`).

:class:`NativeGust` holds a :class:`flexbeam.timedomain.simulate.DiscreteGust` (or a uniform
1-cos gust) in C; :class:`NativeOutputs` is the package's compiled outputs
(:class:`flexbeam.engine.outputs.NativeOutputs`) with the stations of the gust field (their
positions from a state's shape and their winds), and the march-state signature the tests use.
The engine's march calls the same C functions every step.
"""
from __future__ import annotations

import ctypes as ct
from functools import lru_cache

import numpy as np

from flexbeam.engine import binding, datafile
from flexbeam.engine.binding import MSG_LEN, EngineError, f64
from flexbeam.engine.outputs import NativeOutputs as _Outputs

F64 = binding.F64


@lru_cache(maxsize=None)
def _lib():
    """The library with the gust and station functions declared."""
    lib = binding.lib()
    lib.fb_stations_sizeof.restype = ct.c_size_t
    lib.fb_gust_sizeof.restype = ct.c_size_t
    lib.fb_stations_init.argtypes = [ct.c_void_p, ct.POINTER(binding.FbData), ct.c_void_p, ct.c_char_p]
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
    return lib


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
        from flexbeam.timedomain.simulate import DiscreteGust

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


class NativeOutputs(_Outputs):
    """The compiled outputs of a system with its gust stations (parameters of the package's)."""

    def __init__(self, system, outputs=None, constants=None, initial_altitude_m: float = 0.0):
        super().__init__(system, outputs=outputs, constants=constants, initial_altitude_m=initial_altitude_m)
        lib = _lib()
        self._s = ct.create_string_buffer(lib.fb_stations_sizeof())
        self._n_st = int(self.arrays["gust.n_stations"])
        data = binding.parse(datafile.to_bytes(self.arrays))
        msg = ct.create_string_buffer(MSG_LEN)
        try:
            rc = lib.fb_stations_init(self._s, ct.byref(data), self._o, msg)
        finally:
            lib.fb_data_free(ct.byref(data))
        if rc:
            raise EngineError(rc, msg.value.decode())
        self._st_live = True

    def __del__(self):
        if getattr(self, "_st_live", False):
            self._st_live = False
            _lib().fb_stations_free(self._s)
        super().__del__()

    def vector(self, st, u, gust=None) -> np.ndarray:
        """The output vector at march state ``st`` and inputs ``u``; ``gust`` (a DiscreteGust)
        adds its wind at the reference node, as ``_Outputs``."""
        gw = None if gust is None else NativeGust.of(gust)(np.asarray(st.position, float)[None, :])[0]
        return self.values(st.x, st.xdot, st.position, st.quaternion, u, gw)

    def evaluate(self, st, u, gust=None) -> dict[str, float]:
        """The outputs as a dict name -> value (see :meth:`vector`)."""
        return dict(zip(self.names, map(float, self.vector(st, u, gust))))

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
