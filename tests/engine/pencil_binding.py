"""Test-only calls of the compiled pencil (``fmu_src/engine/pencil.c``) on a
:class:`flexbeam.engine.pencil.PencilLU`: the solve with the last factor, the backward errors of
given pairs, the factor's fill and the count of pivot searches.  The package's search calls the
same C functions inside ``fb_pencil_search``; only the tests call them one by one.
"""
from __future__ import annotations

import ctypes as ct
from functools import lru_cache

import numpy as np

from flexbeam.engine import binding
from flexbeam.engine.binding import F64

_vp, _i, _d = ct.c_void_p, ct.c_int, ct.c_double


@lru_cache(maxsize=None)
def _lib():
    """The library with the test-only pencil functions declared."""
    lib = binding.lib()
    for name, res, args in (
            ("fb_pencil_solve", _i, [_vp, F64]),
            ("fb_pencil_residual", _i, [_vp, F64, F64, F64, F64, _d, _d, F64, F64, _i, F64]),
            ("fb_pencil_fill", _i, [_vp]),
            ("fb_pencil_counts", None, [_vp, ct.POINTER(ct.c_long), ct.POINTER(ct.c_long)])):
        f = getattr(lib, name)
        f.restype, f.argtypes = res, args
    return lib


def solve(lu, b) -> np.ndarray:
    """x with (J - shift M) x = b, the last factor of ``lu`` (complex)."""
    x = np.array(b, dtype=complex)
    if x.shape != (lu.n,):
        raise ValueError(f"expected a vector of {lu.n}, got shape {x.shape}")
    rc = _lib().fb_pencil_solve(lu._h, x.ctypes.data_as(F64))
    if rc:
        raise RuntimeError(f"fb_pencil_solve: no factor held (code {rc})")
    return x


def residual(lu, jd, md, x_scale, r_scale, norms, lam, X) -> np.ndarray:
    """Backward errors of the pairs (lam[c], X[:, c]) scaled as in pencil.h's
    ``fb_pencil_residual`` (``norms``: the scaled norms of J and M)."""
    jd, md = lu._values(jd), lu._values(md)
    x_scale, r_scale = (np.ascontiguousarray(a, dtype=float) for a in (x_scale, r_scale))
    X = np.ascontiguousarray(X, dtype=complex)
    if x_scale.shape != (lu.n,) or r_scale.shape != (lu.n,) or X.shape != (lu.n, len(lam)):
        raise ValueError(f"x_scale and r_scale must have {lu.n} values and X shape ({lu.n}, {len(lam)})")
    out = np.empty(len(lam))
    lam = np.ascontiguousarray(lam, dtype=complex)
    rc = _lib().fb_pencil_residual(lu._h, jd.ctypes.data_as(F64), md.ctypes.data_as(F64),
                                   x_scale.ctypes.data_as(F64), r_scale.ctypes.data_as(F64), norms[0], norms[1],
                                   lam.ctypes.data_as(F64), X.ctypes.data_as(F64), len(lam), out.ctypes.data_as(F64))
    if rc:
        raise ValueError(f"fb_pencil_residual refused its arguments (code {rc})")
    return out


def counts(lu) -> tuple[int, int]:
    """(factorisations with a pivot search, refactorisations on a held pivot order) since ``lu``
    was created."""
    full, ref = ct.c_long(), ct.c_long()
    _lib().fb_pencil_counts(lu._h, ct.byref(full), ct.byref(ref))
    return full.value, ref.value


def fill(lu) -> int:
    """Non-zeros of L and U of the last factor."""
    return int(_lib().fb_pencil_fill(lu._h))
