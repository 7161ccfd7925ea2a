"""Test-only binding (ctypes) of the compiled stepper ``fmu_src/engine/march.c`` and its sparse
solver ``lu.c``, on the library of the one binding (:func:`flexbeam.engine.binding.lib`).

:class:`CompiledMarch` has the interface of :class:`flexbeam.timedomain.integrate.Stepper` (``initial_state``,
``step`` returning a :class:`~flexbeam.timedomain.integrate.MarchState`, ``stats``) and the same arithmetic;
the time step itself (BDF2 / trapezoid, modified Newton, step halving, kinematics) runs in C.
The aircraft DAE it steps is an ``fb_dae`` (``fmu_src/engine/fb_dae.h``): by default one whose
callbacks are Python functions calling the :class:`flexbeam.System` (:class:`PythonDAE`), or
any compiled one passed as ``dae``.
"""
from __future__ import annotations

import ctypes as C
from functools import lru_cache

import numpy as np

from flexbeam.engine.binding import C as H
from flexbeam.engine.binding import lib
from flexbeam.engine.binding import MSG_LEN as FB_MSG_LEN
from flexbeam.errors import FlexbeamError
from flexbeam.timedomain.integrate import IntegrationError, MarchState, StepStats, matrix_to_quat

_dp = C.POINTER(C.c_double)
_ip = C.POINTER(C.c_int)

#: Error codes of the headers.
FB_OK, FB_ERR_DATA, FB_ERR_INPUT, FB_ERR_NEWTON, FB_ERR_NONFINITE, FB_ERR_STATE = (
    H["FB_OK"], H["FB_ERR_DATA"], H["FB_ERR_INPUT"], H["FB_ERR_NEWTON"], H["FB_ERR_NONFINITE"], H["FB_ERR_STATE"])

#: fb_dae callbacks: f(ctx, x, u, out), jac(ctx, x, u, vals), rate(ctx, u, vals).
F_CALLBACK = C.CFUNCTYPE(C.c_int, C.c_void_p, _dp, _dp, _dp)
RATE_CALLBACK = C.CFUNCTYPE(C.c_int, C.c_void_p, _dp, _dp)


class FbDae(C.Structure):
    """ctypes mirror of ``fb_dae`` (fb_dae.h)."""

    _fields_ = [("n", C.c_int), ("nu", C.c_int), ("nnz", C.c_int), ("colptr", _ip), ("rowidx", _ip),
                ("ctx", C.c_void_p), ("f", F_CALLBACK), ("jac", F_CALLBACK), ("rate", RATE_CALLBACK)]


class Kinematics(C.Structure):
    """ctypes mirror of ``fb_kinematics`` (kinematics.h)."""

    _fields_ = [("v_col", C.c_int * 3), ("w_col", C.c_int * 3), ("n_dir", C.c_int), ("d_col", C.c_int * 9),
                ("axes", C.c_double * 9), ("project", C.c_int)]


class MarchOptions(C.Structure):
    """ctypes mirror of ``fb_march_options`` (march.h)."""

    _fields_ = [("method", C.c_int), ("tol", C.c_double), ("max_iter", C.c_int), ("max_halvings", C.c_int),
                ("reuse", C.c_int), ("x_scale", _dp), ("n_rate_keys", C.c_int), ("rate_keys", _ip),
                ("kin", Kinematics)]


class MarchStats(C.Structure):
    """ctypes mirror of ``fb_march_stats`` (march.h)."""

    _fields_ = [(name, C.c_long) for name in ("steps", "iterations", "factorizations", "jacobians", "rejected")]


@lru_cache(maxsize=None)
def engine_library() -> C.CDLL:
    """The engine's library (:func:`flexbeam.engine.binding.lib`) with the argument types of the
    stepper and solver functions declared."""
    L = lib()
    vp = C.c_void_p
    sigs = {
        "fb_lu_create": (C.c_int, [C.c_int, _ip, _ip, C.POINTER(vp), C.c_char_p]),
        "fb_lu_free": (None, [vp]),
        "fb_lu_factor": (C.c_int, [vp, _dp]),
        "fb_lu_solve": (C.c_int, [vp, _dp]),
        "fb_lu_bandwidth": (None, [vp, _ip, _ip]),
        "fb_lu_memory": (C.c_size_t, [vp]),
        "fb_march_create": (C.c_int, [C.POINTER(FbDae), C.POINTER(MarchOptions), C.POINTER(vp), C.c_char_p]),
        "fb_march_free": (None, [vp]),
        "fb_march_init": (C.c_int, [vp, C.c_double, _dp, _dp, _dp, _dp, _dp]),
        "fb_march_step": (C.c_int, [vp, _dp, C.c_double, C.c_int]),
        "fb_march_state_len": (C.c_size_t, [vp]),
        "fb_march_get_state": (C.c_int, [vp, _dp, C.c_size_t]),
        "fb_march_set_state": (C.c_int, [vp, _dp, C.c_size_t]),
        "fb_march_save_len": (C.c_size_t, [vp]),
        "fb_march_save": (C.c_int, [vp, _dp, C.c_size_t]),
        "fb_march_restore": (C.c_int, [vp, _dp, C.c_size_t]),
        "fb_march_message": (C.c_char_p, [vp]),
        "fb_march_failure": (None, [vp, _dp, _dp, _dp]),
        "fb_march_get_stats": (None, [vp, C.POINTER(MarchStats)]),
        "fb_march_reset_stats": (None, [vp]),
        "fb_march_solver_info": (None, [vp, _ip, _ip, C.POINTER(C.c_size_t)]),
        "fb_kinematics_step": (C.c_int, [C.POINTER(Kinematics), _dp, _dp, _dp, _dp, C.c_double, C.c_double,
                                          _dp, _dp]),
    }
    for name, (res, args) in sigs.items():
        fn = getattr(L, name)
        fn.restype, fn.argtypes = res, args
    return L


def _ptr(a: np.ndarray, kind=_dp):
    return a.ctypes.data_as(kind)


class BandLU:
    """The engine's sparse direct solver on one CSC pattern (for tests and benchmarks).

    Parameters
    ----------
    indptr, indices : array_like of int
        CSC pattern of an n x n matrix, rows strictly increasing within each column.

    Raises
    ------
    ValueError
        The pattern is malformed or structurally singular (the C message is included).
    """

    def __init__(self, indptr, indices, lib: C.CDLL | None = None):
        self._lib = lib or engine_library()
        self.indptr = np.ascontiguousarray(indptr, dtype=np.int32)
        self.indices = np.ascontiguousarray(indices, dtype=np.int32)
        self.n = len(self.indptr) - 1
        self._h = C.c_void_p()
        msg = C.create_string_buffer(512)
        rc = self._lib.fb_lu_create(self.n, _ptr(self.indptr, _ip), _ptr(self.indices, _ip), C.byref(self._h), msg)
        if rc:
            raise ValueError(f"fb_lu_create failed (code {rc}): {msg.value.decode()}")

    def __del__(self):
        h = getattr(self, "_h", None)
        if h:
            self._lib.fb_lu_free(h)
            self._h = C.c_void_p()

    @property
    def bandwidth(self) -> tuple[int, int]:
        """(kl, ku) of the ordered matrix."""
        kl, ku = C.c_int(), C.c_int()
        self._lib.fb_lu_bandwidth(self._h, C.byref(kl), C.byref(ku))
        return kl.value, ku.value

    def factor(self, values) -> int:
        """Factorise the matrix with ``values`` in pattern order; returns the C code (0 = ok)."""
        v = np.ascontiguousarray(values, dtype=float)
        if v.shape != (len(self.indices),):
            raise ValueError(f"expected {len(self.indices)} values, got {v.shape}")
        return int(self._lib.fb_lu_factor(self._h, _ptr(v)))

    def solve(self, b) -> np.ndarray:
        """x with A x = b from the last factor.

        Raises
        ------
        RuntimeError
            No valid factor.
        """
        x = np.array(b, dtype=float)
        if x.shape != (self.n,):
            raise ValueError(f"expected a vector of {self.n}, got {x.shape}")
        rc = self._lib.fb_lu_solve(self._h, _ptr(x))
        if rc:
            raise RuntimeError(f"fb_lu_solve: no valid factor (code {rc})")
        return x


def csc_pattern(system) -> tuple[np.ndarray, np.ndarray]:
    """The unique, sorted CSC pattern (indptr, indices) shared by E(u) and dR/dx of ``system``
    (the union of the rows and columns of ``System._pattern``)."""
    P = system._pattern
    n_rows, n_cols = P.shape
    cols = np.repeat(np.arange(n_cols), np.diff(P.indptr))
    keys = np.unique(cols.astype(np.int64) * n_rows + P.indices)
    indices = (keys % n_rows).astype(np.int32)
    indptr = np.concatenate([[0], np.cumsum(np.bincount(keys // n_rows, minlength=n_cols))]).astype(np.int32)
    return indptr, indices


class PythonDAE:
    """An ``fb_dae`` whose callbacks are Python functions calling a :class:`flexbeam.System`.

    ``f`` is :meth:`System.f`; ``jac`` and ``rate`` scatter :meth:`System.jacobian` and
    :meth:`System.rate_jacobian` (scipy CSC matrices, whose explicit zeros may have been
    dropped) into the shared pattern (:func:`csc_pattern`).  An exception raised inside a
    callback is kept in :attr:`error` and the callback returns FB_ERR_DATA; the caller re-raises it.

    Attributes
    ----------
    pointer : ctypes pointer to FbDae
        What :func:`fb_march_create` takes.
    """

    def __init__(self, system):
        self.s = system
        L = system.layout
        self.n, self.nu = L.n_x, L.n_u
        self.indptr, self.indices = csc_pattern(system)
        cols = np.repeat(np.arange(self.n), np.diff(self.indptr))
        self._keys = cols.astype(np.int64) * self.n + self.indices
        self._maps = []  # (indptr, indices, slots, unique) of structures seen
        self._zeros = np.zeros(self.n)
        self.error: BaseException | None = None
        self._cb = (F_CALLBACK(self._f), F_CALLBACK(self._jac), RATE_CALLBACK(self._rate))
        self.struct = FbDae(self.n, self.nu, len(self.indices), _ptr(self.indptr, _ip), _ptr(self.indices, _ip),
                            None, *self._cb)
        self.pointer = C.pointer(self.struct)

    def _slots(self, M):
        """Positions in the pattern of the entries of the CSC matrix M, and whether they are
        unique (cached per structure: System returns few distinct ones)."""
        for indptr, indices, pos, unique in self._maps:
            if (indices is M.indices and indptr is M.indptr) or (
                    len(indices) == len(M.indices) and np.array_equal(indptr, M.indptr)
                    and np.array_equal(indices, M.indices)):
                return pos, unique
        cols = np.repeat(np.arange(M.shape[1]), np.diff(M.indptr))
        k = cols.astype(np.int64) * self.n + M.indices
        pos = np.searchsorted(self._keys, k)
        if np.any(pos >= len(self._keys)) or np.any(self._keys[np.minimum(pos, len(self._keys) - 1)] != k):
            raise FlexbeamError("a Jacobian entry lies outside the system's sparsity pattern")
        unique = len(np.unique(pos)) == len(pos)
        self._maps = [(M.indptr.copy(), M.indices.copy(), pos, unique)] + self._maps[:7]
        return pos, unique

    def _scatter(self, M, out):
        M = M.tocsc()
        pos, unique = self._slots(M)
        vals = np.ctypeslib.as_array(out, shape=(len(self.indices),))
        vals[:] = 0.0
        if unique:
            vals[pos] = M.data
        else:
            np.add.at(vals, pos, M.data)

    def _guard(self, fun, *args):
        try:
            fun(*args)
            return FB_OK
        except BaseException as exc:  # noqa: BLE001 - re-raised by the caller after the C call
            self.error = exc
            return FB_ERR_DATA

    def _f(self, _ctx, x, u, out):
        return self._guard(self._f_py, x, u, out)

    def _jac(self, _ctx, x, u, vals):
        return self._guard(self._jac_py, x, u, vals)

    def _rate(self, _ctx, u, vals):
        return self._guard(self._rate_py, u, vals)

    def _f_py(self, x, u, out):
        xv = np.ctypeslib.as_array(x, shape=(self.n,)).copy()
        uv = np.ctypeslib.as_array(u, shape=(self.nu,)).copy()
        np.ctypeslib.as_array(out, shape=(self.n,))[:] = self.s.f(xv, uv)

    def _jac_py(self, x, u, vals):
        xv = np.ctypeslib.as_array(x, shape=(self.n,)).copy()
        uv = np.ctypeslib.as_array(u, shape=(self.nu,)).copy()
        self._scatter(self.s.jacobian(self._zeros, xv, uv), vals)

    def _rate_py(self, u, vals):
        self._scatter(self.s.rate_jacobian(np.ctypeslib.as_array(u, shape=(self.nu,)).copy()), vals)


class CompiledMarch:
    """The compiled implicit stepper (``fmu_src/engine/march.c``) with the interface of
    :class:`flexbeam.timedomain.integrate.Stepper`.

    Parameters
    ----------
    system : System
    method : {"bdf2", "trapezoid"}
    tol, max_iter, reuse, max_halvings
        As for :class:`~flexbeam.timedomain.integrate.Stepper`.
    dae : optional
        A compiled model of ``system``: an object with ``dae_pointer()`` (e.g.
        ``flexbeam.engine.model.NativeModel``, kept alive by the stepper), an address (int) or a
        ctypes pointer to :class:`FbDae`; default a :class:`PythonDAE` calling ``system``.

    Raises
    ------
    ValueError
        Bad options, or the C stepper refused the model (its message is included).
    """

    def __init__(self, system, method: str = "bdf2", tol: float = 1e-6, max_iter: int = 10, reuse: bool = True,
                 max_halvings: int = 6, dae=None):
        if method not in ("bdf2", "trapezoid"):
            raise ValueError(f"method must be 'bdf2' or 'trapezoid', got {method!r}")
        self._lib = engine_library()
        self.s = system
        self.method, self.tol, self.max_iter, self.reuse, self.max_halvings = method, tol, max_iter, reuse, max_halvings
        self.python_dae = PythonDAE(system) if dae is None else None
        self._dae_owner = dae  # keeps a compiled model alive as long as the stepper
        self._dae = self.python_dae.pointer if dae is None else _as_dae_pointer(dae)
        L = system.layout
        self.x_scale, self.r_scale = system.scales(system.default_inputs())
        self._x_scale = np.ascontiguousarray(self.x_scale, dtype=float)
        self._keys = np.array([L.u_density, *range(L.u_wind.start, L.u_wind.stop)], dtype=np.int32)
        self._opts = MarchOptions(1 if method == "trapezoid" else 0, float(tol), int(max_iter), int(max_halvings),
                                  int(bool(reuse)), _ptr(self._x_scale), len(self._keys), _ptr(self._keys, _ip),
                                  reference_kinematics(system))
        self._h = C.c_void_p()
        msg = C.create_string_buffer(FB_MSG_LEN)
        rc = self._lib.fb_march_create(self._dae, C.byref(self._opts), C.byref(self._h), msg)
        if rc:
            raise ValueError(f"the compiled stepper refused the model (code {rc}): {msg.value.decode()}")
        self._n, self._nu = L.n_x, L.n_u
        self._buf = np.empty(self._lib.fb_march_state_len(self._h))
        self._save_len = self._lib.fb_march_save_len(self._h)

    def __del__(self):
        h = getattr(self, "_h", None)
        if h:
            self._lib.fb_march_free(h)
            self._h = C.c_void_p()

    # ---------------------------------------------------------------- state
    def initial_state(self, x: np.ndarray, u: np.ndarray, t: float = 0.0, position=None,
                      attitude: np.ndarray | None = None, xdot: np.ndarray | None = None) -> MarchState:
        """A state at rest in the scheme's history, as :meth:`Stepper.initial_state`."""
        C_ = self.s.mesh.node_frame[self.s.root] if attitude is None else attitude
        return MarchState(t=float(t), x=np.array(x, float), xdot=np.zeros_like(x) if xdot is None else xdot,
                          x_prev=None, dt_prev=0.0, u=np.array(u, float),
                          position=np.zeros(3) if position is None else np.array(position, float),
                          quaternion=matrix_to_quat(C_))

    def _put(self, st: MarchState):
        n, nu, b = self._n, self._nu, self._buf
        b[0:7] = (H["FB_MARCH_MAGIC"], H["FB_MARCH_VERSION"], n, nu, st.t, st.dt_prev, 0.0 if st.x_prev is None else 1.0)
        b[7:7 + n] = st.x
        b[7 + n:7 + 2 * n] = st.xdot
        b[7 + 2 * n:7 + 3 * n] = st.x if st.x_prev is None else st.x_prev
        o = 7 + 3 * n
        b[o:o + nu] = st.u
        b[o + nu:o + nu + 3] = st.position
        b[o + nu + 3:o + nu + 7] = st.quaternion
        rc = self._lib.fb_march_set_state(self._h, _ptr(b), len(b))
        if rc:
            raise ValueError(f"state not accepted by the compiled stepper: {self._message()}")

    def _take(self) -> MarchState:
        n, nu, b = self._n, self._nu, self._buf
        self._lib.fb_march_get_state(self._h, _ptr(b), len(b))
        o = 7 + 3 * n
        return MarchState(t=float(b[4]), x=b[7:7 + n].copy(), xdot=b[7 + n:7 + 2 * n].copy(),
                          x_prev=b[7 + 2 * n:o].copy() if b[6] else None, dt_prev=float(b[5]),
                          u=b[o:o + nu].copy(), position=b[o + nu:o + nu + 3].copy(),
                          quaternion=b[o + nu + 3:o + nu + 7].copy())

    def _message(self) -> str:
        return (self._lib.fb_march_message(self._h) or b"").decode()

    def _raise(self, rc: int):
        dae = self.python_dae
        if dae is not None and dae.error is not None:
            err, dae.error = dae.error, None
            raise err
        msg = self._message()
        if rc in (FB_ERR_NEWTON, FB_ERR_INPUT, FB_ERR_NONFINITE):
            t, dt, res = C.c_double(), C.c_double(), C.c_double()
            self._lib.fb_march_failure(self._h, C.byref(t), C.byref(dt), C.byref(res))
            raise IntegrationError(msg, t.value, dt.value, res.value)
        raise RuntimeError(f"the compiled stepper failed (code {rc}): {msg}")

    # ---------------------------------------------------------------- stepping
    def step(self, st: MarchState, u: np.ndarray, dt: float, restart: bool = False) -> MarchState:
        """Advance ``st`` by ``dt`` with inputs ``u`` (see :meth:`Stepper.step`).

        Raises
        ------
        IntegrationError
            Non-finite inputs, or Newton failed after all halvings (time, step, residual).
        """
        u = np.ascontiguousarray(u, dtype=float)
        if u.shape != (self._nu,):
            raise ValueError(f"expected {self._nu} inputs, got shape {u.shape}")
        self._put(st)
        rc = self._lib.fb_march_step(self._h, _ptr(u), float(dt), int(bool(restart)))
        if rc:
            self._raise(rc)
        return self._take()

    def save(self) -> np.ndarray:
        """The stepper's whole state (march state and what its caches came from), for
        :meth:`restore`; the march state is the one of the last :meth:`step`."""
        buf = np.empty(self._save_len)
        rc = self._lib.fb_march_save(self._h, _ptr(buf), len(buf))
        if rc:
            raise RuntimeError(f"nothing to save yet (code {rc}): step first")
        return buf

    def restore(self, buf: np.ndarray) -> MarchState:
        """Restore a :meth:`save`; returns its march state.  Stepping on from it repeats the
        saved run bit for bit."""
        b = np.ascontiguousarray(buf, dtype=float)
        rc = self._lib.fb_march_restore(self._h, _ptr(b), len(b))
        if rc == FB_ERR_STATE:
            raise ValueError(f"state not restored: {self._message()}")
        if rc:
            self._raise(rc)
        return self._take()

    @property
    def stats(self) -> StepStats:
        """Counters of the Newton work so far (a fresh :class:`StepStats`)."""
        s = MarchStats()
        self._lib.fb_march_get_stats(self._h, C.byref(s))
        return StepStats(s.steps, s.iterations, s.factorizations, s.jacobians, s.rejected)

    def solver_info(self) -> dict:
        """Bandwidths (kl, ku) of the ordered Newton matrix and the solver's memory, bytes."""
        kl, ku, nb = C.c_int(), C.c_int(), C.c_size_t()
        self._lib.fb_march_solver_info(self._h, C.byref(kl), C.byref(ku), C.byref(nb))
        return {"kl": kl.value, "ku": ku.value, "bytes": nb.value}


def _as_dae_pointer(dae):
    """ctypes pointer to FbDae from a model object (``dae_pointer()``), an address or a pointer."""
    if hasattr(dae, "dae_pointer"):
        dae = dae.dae_pointer()
    if isinstance(dae, int):
        if not dae:
            raise ValueError("the model's fb_dae pointer is NULL")
        return C.cast(C.c_void_p(dae), C.POINTER(FbDae))
    if isinstance(dae, PythonDAE):
        return dae.pointer
    return C.cast(dae, C.POINTER(FbDae))


def reference_kinematics(system) -> Kinematics:
    """The fb_kinematics of ``system``'s reference node: columns of V, Omega and the carried
    directions, their file-frame axes, and projection for a free structure."""
    cols = system.layout.node_vars()[system.root]
    nd = system.directions.n_dir
    k = Kinematics()
    k.v_col[:] = [int(c) for c in cols[0:3]]
    k.w_col[:] = [int(c) for c in cols[3:6]]
    k.n_dir = nd
    d = [int(c) for c in cols[6:6 + 3 * nd]]
    k.d_col[:len(d)] = d
    ax = np.asarray(system.directions.axes, float).ravel()
    k.axes[:len(ax)] = ax.tolist()
    k.project = int(not system.clamped)
    return k
