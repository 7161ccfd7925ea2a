"""The aircraft residual evaluated by the compiled engine (``fmu_src/engine/model.c``).

:class:`NativeModel` writes a system's set-up as model data (:mod:`flexbeam.engine.model_data`),
hands the bytes to the engine and evaluates there f(x, u), dR/dx, E(u) = dR/dxdot, dR/du and the
support reaction, equal to those of the numpy reference
(:class:`flexbeam.system.system.ReferenceSystem`; tests/engine/test_model.py).  Layouts and
units are those of :mod:`flexbeam.structure.state`.  It is what :class:`flexbeam.System`
evaluates with.
"""
from __future__ import annotations

import ctypes

import numpy as np
import scipy.sparse as sp

from . import binding
from .binding import EngineError, f64  # noqa: F401  (EngineError: the errors this module raises)
from .model_data import model_arrays


class NativeModel:
    """The residual of ``system`` evaluated by the compiled engine.

    Parameters
    ----------
    system : flexbeam.system.setup.SystemSetup, optional
        The model; its data are written with :func:`flexbeam.engine.model_data.model_arrays`.
    data : bytes, optional
        A model data image instead (as :func:`flexbeam.engine.datafile.to_bytes` writes).

    Attributes
    ----------
    n, nu, nnz : int
        Unknowns (= equations), inputs, entries of the CSC pattern shared by E(u) and dR/dx.
    indptr, indices : ndarray of int32
        That pattern.

    Raises
    ------
    EngineError
        The engine rejected the data (code FB_ERR_DATA, with its message).
    """

    def __init__(self, system=None, data: bytes | None = None):
        if (system is None) == (data is None):
            raise ValueError("give either a System or a model data image")
        self._lib = L = binding.lib()
        self._handle = None
        handle = ctypes.c_void_p()
        msg = ctypes.create_string_buffer(binding.MSG_LEN)
        if data is None:  # this process's arrays, as a table (the model copies what it reads)
            table = binding.Table(model_arrays(system))
            rc = L.fb_model_create(ctypes.byref(table.data), ctypes.byref(handle), msg)
        else:
            d = binding.parse(bytes(data))
            try:
                rc = L.fb_model_create(ctypes.byref(d), ctypes.byref(handle), msg)
            finally:
                L.fb_data_free(ctypes.byref(d))
        binding.check(rc, lambda: msg.value.decode(errors="replace"))
        self._handle = handle
        self.n, self.nu, self.nnz = L.fb_model_n(handle), L.fb_model_nu(handle), L.fb_model_nnz(handle)
        self.indptr = np.ctypeslib.as_array(L.fb_model_colptr(handle), (self.n + 1,)).astype(np.int32)
        self.indices = np.ctypeslib.as_array(L.fb_model_rowidx(handle), (max(self.nnz, 1),))[:self.nnz].astype(np.int32)

    def __del__(self):
        h, self._handle = getattr(self, "_handle", None), None
        if h is not None:
            self._lib.fb_model_free(h)

    def _vec(self, v, n: int, what: str) -> np.ndarray:
        if np.iscomplexobj(v):
            raise TypeError(f"{what} is complex: the compiled engine evaluates real arrays (complex-step "
                            "checks run on flexbeam.system.system.ReferenceSystem)")
        a = np.ascontiguousarray(v, dtype=float)
        if a.shape != (n,):
            raise ValueError(f"{what} has shape {a.shape}; the model expects ({n},)")
        return a

    def _check(self, rc: int):
        if rc:
            raise binding.error(rc, self._lib.fb_model_message(self._handle).decode(errors="replace"))

    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """f(x, u) (n,), the non-rate part of R = E(u) xdot + f."""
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

    def _csc(self, vals: np.ndarray) -> sp.csc_matrix:
        return sp.csc_matrix((vals, self.indices, self.indptr), shape=(self.n, self.n))

    def jacobian(self, x: np.ndarray, u: np.ndarray) -> sp.csc_matrix:
        """dR/dx (sparse CSC); independent of xdot."""
        return self._csc(self.jacobian_values(x, u))

    def rate_values(self, u: np.ndarray) -> np.ndarray:
        """E(u) = dR/dxdot values (nnz,) in the CSC pattern."""
        u = self._vec(u, self.nu, "u")
        vals = np.empty(self.nnz)
        self._check(self._lib.fb_model_rate(self._handle, f64(u), f64(vals)))
        return vals

    def rate(self, u: np.ndarray) -> sp.csc_matrix:
        """E(u) = dR/dxdot (sparse CSC)."""
        return self._csc(self.rate_values(u))

    def input_jacobian_dense(self, xdot: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """dR/du (n, nu) as a dense array (fb_model_input_jac)."""
        xd, x, u = self._vec(xdot, self.n, "xdot"), self._vec(x, self.n, "x"), self._vec(u, self.nu, "u")
        J = np.empty((self.nu, self.n))
        self._check(self._lib.fb_model_input_jac(self._handle, f64(xd), f64(x), f64(u), f64(J)))
        return J.T

    def input_jacobian(self, xdot: np.ndarray, x: np.ndarray, u: np.ndarray) -> sp.csc_matrix:
        """dR/du (sparse CSC)."""
        return sp.csc_matrix(self.input_jacobian_dense(xdot, x, u))

    def residual(self, xdot: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """R(xdot, x, u) = E(u) xdot + f(x, u)."""
        return self.rate(u) @ self._vec(xdot, self.n, "xdot") + self.f(x, u)

    def reaction(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Support reaction [F, M] (6,) at the boundary node, its node frame, N and N m."""
        x, u = self._vec(x, self.n, "x"), self._vec(u, self.nu, "u")
        out = np.empty(6)
        self._check(self._lib.fb_model_reaction(self._handle, f64(x), f64(u), f64(out)))
        return out

    def shape(self, system, x: np.ndarray):
        """Deformed shape of state ``x`` of ``system`` (the compiled outputs' shape recovery,
        :meth:`flexbeam.engine.outputs.NativeOutputs.shape`, built on first use)."""
        if getattr(self, "_outputs", None) is None:
            from .outputs import NativeOutputs

            self._outputs = NativeOutputs(system)
        return self._outputs.shape(x)

    def dae_pointer(self) -> int:
        """Address of the model's ``fb_dae`` (fmu_src/engine/fb_dae.h), valid while this object
        lives: for bindings of the stepper."""
        return int(self._lib.fb_model_dae(self._handle))
