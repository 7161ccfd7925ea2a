"""The one binding of the compiled engine's library: loading, every C signature, the C constants.

The library is compiled from ``fmu_src`` on first use and cached (:mod:`flexbeam.engine.build`);
:func:`lib` loads it once and declares the argument and result types of every function the
package calls, from the one table :data:`SIGNATURES`.  The constants the Python side shares with
the C side (status codes, message length, option names and their order, methods, formats,
report layouts) are not copied: :data:`C` holds every ``#define FB_<NAME> <number or "string">``
of the C headers, parsed from the sources (so they are there without a compiler).

Everything else in :mod:`flexbeam.engine` calls the library through :func:`lib`: the compiled
model (:mod:`~flexbeam.engine.model`), outputs and shape (:mod:`~flexbeam.engine.outputs`), the
engine with its march (:mod:`~flexbeam.engine.native`), the shifted factorisations of flutter's
pencils (:mod:`~flexbeam.engine.pencil`).  Bindings of pieces that only the tests need (the
stepper over a Python DAE, the banded LU, the gust stations, the aerodynamics alone, the
pencil's single solves, residuals and counts) live under ``tests/engine``.
"""
from __future__ import annotations

import ctypes as ct
import re
import warnings
from pathlib import Path

import numpy as np

from ..errors import FlexbeamError
from . import build

#: One constant of a C header: ``#define FB_<NAME> <value>`` with a number or a double-quoted
#: string, an optional integer suffix and an optional comment (fmu_src's headers write every
#: constant meant for other languages this way).
DEFINE = re.compile(r'^#define\s+(FB_[A-Z0-9_]+)\s+("[^"]*"|[-+]?[0-9][0-9.eE+-]*)[uUlL]*\s*(?:/\*.*)?$')


def header_constants(paths=None) -> dict:
    """Every ``#define FB_<NAME> <number or "string">`` of the engine's C headers.

    Parameters
    ----------
    paths : iterable of Path, optional
        Headers to read; default every ``.h`` of ``fmu_src/include`` and ``fmu_src/engine``.

    Returns
    -------
    dict of str -> int, float or str

    Raises
    ------
    ValueError
        Two headers give one name different values.
    """
    if paths is None:
        paths = sorted((build.SOURCE_DIR / "include").glob("*.h")) + sorted(build.ENGINE_DIR.glob("*.h"))
    out: dict = {}
    for path in paths:
        for line in Path(path).read_text().splitlines():
            m = DEFINE.match(line.strip())
            if not m:
                continue
            name, raw = m.groups()
            value = raw[1:-1] if raw.startswith('"') else (float(raw) if any(c in raw for c in ".eE") else int(raw))
            if out.get(name, value) != value:
                raise ValueError(f"{name} is {out[name]!r} in one header and {value!r} in {path}")
            out[name] = value
    return out


#: The C constants (see :func:`header_constants`).
C = header_constants()
#: FB_MSG_LEN: bytes of every message buffer.
MSG_LEN = C["FB_MSG_LEN"]
#: FB_ERR_* code -> name.
ERROR_NAMES = {v: k for k, v in C.items() if k.startswith("FB_ERR_")}
#: Engine options in the order of the model data's "engine.options" (FB_OPT_<NAME> is the index,
#: FB_OPT_<NAME>_NAME the name fb_engine_set_option takes).
OPTIONS = tuple(C[f"{k}_NAME"] for k, _ in sorted(((k, v) for k, v in C.items() if k.startswith("FB_OPT_")
                                                   and not k.endswith("_NAME") and f"{k}_NAME" in C),
                                                  key=lambda kv: kv[1]))
#: Time-marching methods by name (FB_METHOD_*).
METHODS = {k[len("FB_METHOD_"):].lower(): v for k, v in C.items() if k.startswith("FB_METHOD_")}


class EngineError(FlexbeamError, RuntimeError):
    """The compiled engine refused: bad model data, bad input, a non-finite result or a step
    that failed.

    Attributes
    ----------
    code : int
        The FB_ERR_* code (see :data:`ERROR_NAMES`).
    message : str
        The engine's message.
    """

    def __init__(self, code: int, message: str):
        self.code = int(code)
        self.message = message
        super().__init__(f"{message} [{ERROR_NAMES.get(self.code, 'code %d' % self.code)}]")


class EngineInputError(EngineError, ValueError):
    """The engine refused an input (FB_ERR_INPUT: non-finite, out of range, or a wind without the
    three inertial axes); a ValueError, as the numpy reference raises there."""


def error(code: int, message: str) -> EngineError:
    """The exception of an FB_ERR_* code: :class:`EngineInputError` for FB_ERR_INPUT, else
    :class:`EngineError`."""
    return (EngineInputError if code == C["FB_ERR_INPUT"] else EngineError)(code, message)


class FbEntry(ct.Structure):
    """``fb_entry`` (fb_data.h): one named array."""

    _fields_ = [("name", ct.c_char * C["FB_DATA_NAME_LEN"]), ("dtype", ct.c_int), ("ndim", ct.c_int),
                ("shape", ct.c_int64 * C["FB_DATA_MAX_NDIM"]), ("size", ct.c_int64), ("data", ct.c_void_p)]


class FbData(ct.Structure):
    """``fb_data``: a table of named arrays (filled by ``fb_data_parse``, or :func:`table`)."""

    _fields_ = [("count", ct.c_int), ("entries", ct.POINTER(FbEntry)), ("owned", ct.c_void_p)]


F64 = ct.POINTER(ct.c_double)
I32 = ct.POINTER(ct.c_int)
_vp, _i, _d, _s, _z = ct.c_void_p, ct.c_int, ct.c_double, ct.c_char_p, ct.c_size_t
_DATA = ct.POINTER(FbData)

#: name -> (result type, argument types) of every function the package calls.
SIGNATURES: dict = {
    # model data (data.c)
    "fb_data_parse": (_i, [_s, _z, _DATA, _s]),
    "fb_data_free": (None, [_DATA]),
    "fb_fnv1a": (ct.c_uint64, [_s, _z]),
    # the residual (model.c)
    "fb_model_create": (_i, [_DATA, ct.POINTER(_vp), _s]),
    "fb_model_free": (None, [_vp]),
    "fb_model_f": (_i, [_vp, F64, F64, F64]),
    "fb_model_jac": (_i, [_vp, F64, F64, F64]),
    "fb_model_rate": (_i, [_vp, F64, F64]),
    "fb_model_input_jac": (_i, [_vp, F64, F64, F64, F64]),
    "fb_model_reaction": (_i, [_vp, F64, F64, F64]),
    "fb_model_angles": (_i, [_vp, F64, F64, F64, F64]),
    "fb_model_n": (_i, [_vp]), "fb_model_nu": (_i, [_vp]), "fb_model_nnz": (_i, [_vp]),
    "fb_model_n_strips": (_i, [_vp]), "fb_model_n_rigid": (_i, [_vp]),
    "fb_model_colptr": (I32, [_vp]), "fb_model_rowidx": (I32, [_vp]),
    "fb_model_message": (_s, [_vp]),
    "fb_model_dae": (_vp, [_vp]),
    "fb_model_hold_ll": (_i, [_vp, F64, F64]), "fb_model_release_ll": (None, [_vp]),
    "fb_model_n_border": (_i, [_vp]),
    # outputs and shape (outputs.c)
    "fb_outputs_sizeof": (_z, []),
    "fb_outputs_init": (_i, [_vp, _DATA, _s]),
    "fb_outputs_free": (None, [_vp]),
    "fb_outputs_set_altitude": (None, [_vp, _d]),
    "fb_outputs_eval": (_i, [_vp, F64, F64, F64, F64, F64, F64, F64]),
    "fb_outputs_quantities": (F64, [_vp]),
    "fb_outputs_name": (_s, [_vp, _i]),
    "fb_outputs_index": (_i, [_vp, _s]),
    "fb_outputs_angles": (_i, [_vp, F64, F64]),
    "fb_shape_recover": (_i, [_vp, F64, F64, F64, F64, F64]),
    # the trim solver (trim.c)
    "fb_trim_create": (_i, [_DATA, _vp, ct.POINTER(_vp), _s]),
    "fb_trim_free": (None, [_vp]),
    "fb_trim_solve_from": (_i, [_vp, F64, _d, _d, _d, F64, F64, _i, _d, _i, F64, F64, _s]),
    "fb_trim_n_unknowns": (_i, [_vp]),
    # the engine (engine.c)
    "fb_engine_create": (_i, [_s, _z, ct.POINTER(_vp), _s]),
    "fb_engine_free": (None, [_vp]),
    "fb_engine_message": (_s, [_vp]),
    "fb_engine_n_inputs": (_i, [_vp]), "fb_engine_n_outputs": (_i, [_vp]),
    "fb_engine_input_name": (_s, [_vp, _i]), "fb_engine_output_name": (_s, [_vp, _i]),
    "fb_engine_input_index": (_i, [_vp, _s]), "fb_engine_output_index": (_i, [_vp, _s]),
    "fb_engine_set_option": (_i, [_vp, _s, _d]),
    "fb_engine_reset": (_i, [_vp]),
    "fb_engine_set_input": (_i, [_vp, _i, _d]), "fb_engine_get_input": (_d, [_vp, _i]),
    "fb_engine_set_gust": (_i, [_vp, _d, _d, _d, F64]),
    "fb_engine_set_gust_field": (_i, [_vp, _d, _d, _d, F64]),
    "fb_engine_clear_gust": (_i, [_vp]),
    "fb_engine_step": (_i, [_vp, _d, _i]), "fb_engine_time": (_d, [_vp]),
    "fb_engine_outputs": (_i, [_vp, F64]),
    "fb_engine_n_unknowns": (_i, [_vp]), "fb_engine_x": (F64, [_vp]), "fb_engine_xdot": (F64, [_vp]),
    "fb_engine_state_size": (_z, [_vp]),
    "fb_engine_get_state": (_i, [_vp, _s, _z]),
    "fb_engine_set_state": (_i, [_vp, _s, _z]),
    "fb_engine_stats": (None, [_vp, ct.POINTER(ct.c_long)]),
    "fb_engine_run": (_i, [_vp, _d, _i, _i, F64, F64]),
    "fb_engine_step_u": (_i, [_vp, F64, _d, _i]),
    "fb_engine_set_march_state": (_i, [_vp, _d, F64, F64, F64, _d, F64, F64, F64]),
    "fb_engine_march_state": (_i, [_vp, F64, F64, F64, F64, F64, F64, F64]),
    "fb_engine_n_surfaces": (_i, [_vp]), "fb_engine_surface_name": (_s, [_vp, _i]),
    "fb_engine_validity": (_i, [_vp, F64]),
    "fb_engine_validity_message": (_i, [_vp, _s, _z]),
    "fb_engine_validity_pause": (None, [_vp, _i]),
    "fb_engine_can_trim": (_i, [_vp]),
    "fb_engine_trim": (_i, [_vp, _d, _d, _d, F64]),
    "fb_engine_trim_maneuver": (_i, [_vp, _d, _d, _d, _d, _d, _d, _d, F64]),
    "fb_engine_trim_report": (_i, [_vp, F64]),
    "fb_engine_start_reset": (_i, [_vp]),
    # shifted factorisations of a pencil and Arnoldi steps (pencil.c)
    "fb_pencil_create": (_i, [_i, I32, I32, I32, _i, _i, ct.POINTER(_vp), _s]),
    "fb_pencil_free": (None, [_vp]),
    "fb_pencil_factor": (_i, [_vp, F64, F64, _d, _d]),
    "fb_pencil_search": (_i, [_vp, F64, F64, F64, F64, _d, _d, _d, _d, F64, _i, _i, _i, _d, _d, F64, F64, F64, I32]),
    "fb_pencil_det_sign": (_i, [_vp]),
}

_LIB: ct.CDLL | None = None
_UNAVAILABLE: str | None = None
_WARNED = False


def lib() -> ct.CDLL:
    """The engine's library (compiled and cached on first use), every function of
    :data:`SIGNATURES` declared.

    Raises
    ------
    flexbeam.engine.build.CompilerNotFound
        No C compiler.
    RuntimeError
        The sources did not compile (the compiler's messages are included).
    """
    global _LIB
    if _LIB is None:
        L = ct.CDLL(str(build.library()))
        for name, (res, args) in SIGNATURES.items():
            f = getattr(L, name)
            f.restype, f.argtypes = res, args
        _LIB = L
    return _LIB


def available(warn: bool = True) -> bool:
    """Whether the compiled engine can be used here (a C compiler built it).

    Parameters
    ----------
    warn : bool
        When it cannot: a one-line :class:`RuntimeWarning` (once per process) saying why and that
        the slow numpy reference runs instead.

    Returns
    -------
    bool
    """
    global _UNAVAILABLE, _WARNED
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
    if warn and not _WARNED:
        _WARNED = True
        warnings.warn(f"{_UNAVAILABLE}; flexbeam runs its numpy reference implementation instead, "
                      "10 to 100 times slower", RuntimeWarning, stacklevel=3)
    return False


def unavailable_reason() -> str | None:
    """Why the engine cannot be used (None if it can, or was not tried yet)."""
    return None if _LIB is not None else _UNAVAILABLE


def f64(a: np.ndarray):
    """A ``double *`` to the data of a C-contiguous float64 array."""
    return a.ctypes.data_as(F64)


def vec(a, n: int | None = None, what: str = "array") -> np.ndarray:
    """``a`` as a C-contiguous float64 array (of ``n`` values, if given)."""
    out = np.ascontiguousarray(a, dtype=float)
    if n is not None and out.size != n:
        raise ValueError(f"{what} has {out.size} values; expected {n}")
    return out


def check(rc: int, message) -> None:
    """Raise :class:`EngineError` for a nonzero code; ``message`` is a str or a callable giving it."""
    if rc:
        raise error(rc, message() if callable(message) else message)


def parse(image: bytes) -> FbData:
    """A model data image parsed by the engine (``fb_data_parse``: magic, version, checksum and
    layout checked); free it with ``lib().fb_data_free``.

    Raises
    ------
    EngineError
        FB_ERR_DATA with the reason.
    """
    d = FbData()
    msg = ct.create_string_buffer(MSG_LEN)
    check(lib().fb_data_parse(image, len(image), ct.byref(d), msg), lambda: msg.value.decode(errors="replace"))
    return d


class Table:
    """Named arrays handed to the engine as an ``fb_data`` table in memory (no image, no
    checksum: the arrays of this process, for the objects that copy what they read at creation:
    the model, the outputs, the trim solver).  The arrays are kept alive by this object.

    Parameters
    ----------
    arrays : dict of str -> array_like
        As :func:`flexbeam.engine.datafile.to_bytes` takes them (floats as float64, integers and
        booleans as int32, C order).

    Attributes
    ----------
    data : FbData
        The table (pass ``ctypes.byref(table.data)``; never ``fb_data_free`` it).
    """

    def __init__(self, arrays: dict):
        self._keep, entries = [], (FbEntry * max(len(arrays), 1))()
        for k, (name, value) in enumerate(arrays.items()):
            a = np.asarray(value)
            if a.dtype.kind in "biu":
                a, code = np.ascontiguousarray(a, dtype=np.int32), C["FB_DTYPE_I32"]
            elif a.dtype.kind == "f":
                a, code = np.ascontiguousarray(a, dtype=np.float64), C["FB_DTYPE_F64"]
            else:
                raise ValueError(f"array {name!r} has dtype {a.dtype}; only real floats and integers are stored")
            key = name.encode("ascii")
            if not 0 < len(key) < C["FB_DATA_NAME_LEN"] or a.ndim > C["FB_DATA_MAX_NDIM"]:
                raise ValueError(f"array {name!r}: names of 1..{C['FB_DATA_NAME_LEN'] - 1} ASCII characters, "
                                 f"at most {C['FB_DATA_MAX_NDIM']} dimensions")
            e = entries[k]
            e.name, e.dtype, e.ndim, e.size = key, code, a.ndim, a.size
            for i, n in enumerate(a.shape):
                e.shape[i] = n
            e.data = a.ctypes.data
            self._keep.append(a)
        self._entries = entries
        self.data = FbData(len(arrays), ct.cast(entries, ct.POINTER(FbEntry)), None)


def fnv1a(data: bytes) -> int:
    """The FNV-1a 64-bit hash of ``data`` (the checksum of data images and states), computed by
    the engine (``fb_fnv1a``); in Python where the engine is unavailable."""
    if available(warn=False):
        return int(lib().fb_fnv1a(bytes(data), len(data)))
    h, prime = C["FB_FNV_OFFSET"], C["FB_FNV_PRIME"]
    for b in data:
        h = ((h ^ b) * prime) & 0xFFFFFFFFFFFFFFFF
    return h
