"""Python binding (ctypes) of the compiled aircraft residual ``fmu_src/engine/model.c``.

:class:`NativeModel` writes a :class:`flexbeam.System` as model data
(:mod:`flexbeam.engine.model_data`), hands the bytes to the C engine and evaluates f(x, u),
dR/dx and E(u) there.  The values equal those of ``System.f``, ``System.jacobian`` and
``System.rate_jacobian`` (tests/engine/test_model.py); layouts and units are those of
:mod:`flexbeam.structure.state`.
"""
from __future__ import annotations

import ctypes

import numpy as np
import scipy.sparse as sp

from . import build, datafile
from .clib import MSG_LEN, EngineError, FbData, f64  # noqa: F401  (EngineError: part of this API)
from .model_data import model_arrays

_LIB = None


def load_library(extra: tuple[str, ...] = ()) -> ctypes.CDLL:
    """The compiled engine (built on first use, see :func:`flexbeam.engine.build.library`), with
    the model functions' signatures declared."""
    global _LIB
    if _LIB is not None and not extra:
        return _LIB
    lib = ctypes.CDLL(str(build.library(extra=extra)))
    dp, vp, ip, cp = ctypes.POINTER(ctypes.c_double), ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p
    lib.fb_data_parse.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.POINTER(FbData), cp]
    lib.fb_data_parse.restype = ip
    lib.fb_data_free.argtypes = [ctypes.POINTER(FbData)]
    lib.fb_data_free.restype = None
    lib.fb_model_open.argtypes = [ctypes.POINTER(FbData), ctypes.POINTER(vp), cp]
    lib.fb_model_open.restype = ip
    lib.fb_model_free.argtypes = [vp]
    lib.fb_model_free.restype = None
    lib.fb_model_f.argtypes = [vp, dp, dp, dp]
    lib.fb_model_f.restype = ip
    lib.fb_model_jac.argtypes = [vp, dp, dp, dp]
    lib.fb_model_jac.restype = ip
    lib.fb_model_rate.argtypes = [vp, dp, dp]
    lib.fb_model_rate.restype = ip
    lib.fb_model_dae.argtypes = [vp]
    lib.fb_model_dae.restype = vp
    for name in ("fb_model_n", "fb_model_nu", "fb_model_nnz"):
        getattr(lib, name).argtypes = [vp]
        getattr(lib, name).restype = ip
    for name in ("fb_model_colptr", "fb_model_rowidx"):
        getattr(lib, name).argtypes = [vp]
        getattr(lib, name).restype = ctypes.POINTER(ctypes.c_int)
    lib.fb_model_message.argtypes = [vp]
    lib.fb_model_message.restype = cp
    if not extra:
        _LIB = lib
    return lib


class NativeModel:
    """The residual of ``system`` evaluated by the compiled engine.

    Parameters
    ----------
    system : flexbeam.System, optional
        The model; its data are written with :func:`flexbeam.engine.model_data.model_arrays`.
    data : bytes, optional
        A model data image instead (as :func:`flexbeam.engine.datafile.to_bytes` writes).

    Raises
    ------
    EngineError
        The engine rejected the data (code FB_ERR_DATA, with its message).
    """

    def __init__(self, system=None, data: bytes | None = None):
        if (system is None) == (data is None):
            raise ValueError("give either a System or a model data image")
        self.system = system
        self._lib = load_library()
        image = datafile.to_bytes(model_arrays(system)) if data is None else bytes(data)
        self._handle = None
        d = FbData()
        msg = ctypes.create_string_buffer(MSG_LEN)
        rc = self._lib.fb_data_parse(image, len(image), ctypes.byref(d), msg)
        if rc:
            raise EngineError(rc, msg.value.decode(errors="replace"))
        handle = ctypes.c_void_p()
        try:
            rc = self._lib.fb_model_open(ctypes.byref(d), ctypes.byref(handle), msg)
        finally:
            self._lib.fb_data_free(ctypes.byref(d))  # the model keeps copies of what it needs
        if rc:
            raise EngineError(rc, msg.value.decode(errors="replace"))
        self._handle = handle
        self.n = self._lib.fb_model_n(handle)
        self.nu = self._lib.fb_model_nu(handle)
        self.nnz = self._lib.fb_model_nnz(handle)
        self.indptr = np.ctypeslib.as_array(self._lib.fb_model_colptr(handle), (self.n + 1,)).astype(np.int32)
        self.indices = np.ctypeslib.as_array(self._lib.fb_model_rowidx(handle), (max(self.nnz, 1),))[
            :self.nnz].astype(np.int32)

    def __del__(self):
        if getattr(self, "_handle", None) is not None:
            self._lib.fb_model_free(self._handle)
            self._handle = None

    def _vec(self, v, n: int, what: str) -> np.ndarray:
        a = np.ascontiguousarray(v, dtype=float)
        if a.shape != (n,):
            raise ValueError(f"{what} has shape {a.shape}; the model expects ({n},)")
        return a

    def _check(self, rc: int):
        if rc:
            raise EngineError(rc, self._lib.fb_model_message(self._handle).decode(errors="replace"))

    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """f(x, u) (n,), as :meth:`flexbeam.System.f`."""
        x, u = self._vec(x, self.n, "x"), self._vec(u, self.nu, "u")
        out = np.empty(self.n)
        self._check(self._lib.fb_model_f(self._handle, f64(x), f64(u), f64(out)))
        return out

    def jacobian_values(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """dR/dx values (nnz,) in the CSC pattern (:attr:`indptr`, :attr:`indices`)."""
        x, u = self._vec(x, self.n, "x"), self._vec(u, self.nu, "u")
        vals = np.empty(self.nnz)
        self._check(self._lib.fb_model_jac(self._handle, f64(x), f64(u), f64(vals)))
        return vals

    def jacobian(self, x: np.ndarray, u: np.ndarray) -> sp.csc_matrix:
        """dR/dx (sparse CSC), as :meth:`flexbeam.System.jacobian`."""
        return sp.csc_matrix((self.jacobian_values(x, u), self.indices, self.indptr), shape=(self.n, self.n))

    def rate(self, u: np.ndarray) -> sp.csc_matrix:
        """E(u) = dR/dxdot (sparse CSC), as :meth:`flexbeam.System.rate_jacobian`."""
        u = self._vec(u, self.nu, "u")
        vals = np.empty(self.nnz)
        self._check(self._lib.fb_model_rate(self._handle, f64(u), f64(vals)))
        return sp.csc_matrix((vals, self.indices, self.indptr), shape=(self.n, self.n))

    def residual(self, xdot: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """R(xdot, x, u) = E(u) xdot + f(x, u)."""
        return self.rate(u) @ self._vec(xdot, self.n, "xdot") + self.f(x, u)

    def dae_pointer(self) -> int:
        """Address of the model's ``fb_dae`` (fmu_src/engine/fb_dae.h), valid while this object
        lives: for bindings of the stepper."""
        return int(self._lib.fb_model_dae(self._handle))
