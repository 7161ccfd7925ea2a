"""Shifted factorisations of a pencil J - s M on one sparse pattern, in the compiled engine.

Flutter's local root searches (:mod:`flexbeam.analysis.flutter_track`) factorise J - s M for
hundreds of shifts s on one pattern per sweep and take a few shift-and-invert Arnoldi steps with
each factor.  :class:`PencilLU` holds ``fmu_src/engine/pencil.c``'s object for a pattern: a
left-looking sparse LU with partial pivoting in complex arithmetic (a real shift stays real to
the last bit) that reuses the pivot order of the nearest earlier shift when its pivots stay
within a tenth of their column's largest, its solves, the whole local search (Arnoldi steps of
(J - s M)^-1 M in scaled unknowns, the Ritz pairs and their backward errors), and the sign of
det J for a real shift.  SuperLU and numpy do the same (the reference the tests hold this equal
to, :func:`flexbeam.analysis.flutter_track.local_roots` with ``ENGINE = False``) at three times
the cost.
"""
from __future__ import annotations

import ctypes as ct

import numpy as np

from . import binding
from .binding import C, F64, I32


#: Pivot orders a :class:`PencilLU` keeps by default.
SLOTS = 12


class SingularPencil(RuntimeError):
    """J - s M has a column without a non-zero pivot (s is a root, or the pattern is singular)."""


class PencilLU:
    """The compiled factorisations of J - s M on one pattern.

    Parameters
    ----------
    indptr, indices : array_like of int
        CSC pattern of the n x n matrices J and M with the columns in the factorisation's order
        (rows strictly increasing within each column).
    perm : array_like of int
        Column k of the pattern is unknown ``perm[k]`` (vectors are in the unknowns' order).
    capacity : int, optional
        Non-zeros the factors may take (default 3 times the pattern's plus 2 n); a factorisation
        that needs more creates the object again with twice as much.
    slots : int
        Pivot orders kept (pencil.h): a sweep follows about as many roots.

    Raises
    ------
    ValueError
        A malformed pattern or permutation (the engine's message).
    """

    def __init__(self, indptr, indices, perm, capacity: int | None = None, slots: int = SLOTS):
        self._lib = binding.lib()
        self.indptr = np.ascontiguousarray(indptr, dtype=np.int32)
        self.indices = np.ascontiguousarray(indices, dtype=np.int32)
        self.perm = np.ascontiguousarray(perm, dtype=np.int32)
        self.n = len(self.indptr) - 1
        nnz = int(self.indptr[-1])
        self._h = ct.c_void_p()
        self.slots = int(slots)
        self._done = ct.c_int()
        self._search = None
        self._create(3 * nnz + 2 * self.n if capacity is None else int(capacity))

    def _create(self, capacity: int):
        self._free()
        msg = ct.create_string_buffer(binding.MSG_LEN)
        rc = self._lib.fb_pencil_create(self.n, self.indptr.ctypes.data_as(I32), self.indices.ctypes.data_as(I32),
                                        self.perm.ctypes.data_as(I32), capacity, self.slots, ct.byref(self._h), msg)
        if rc:
            raise (ValueError if rc == C["FB_ERR_INPUT"] else MemoryError)(msg.value.decode())
        self.capacity = capacity

    def _free(self):
        h = getattr(self, "_h", None)
        if h:
            self._lib.fb_pencil_free(h)
            self._h = ct.c_void_p()

    def __del__(self):
        self._free()

    def factor(self, jd: np.ndarray, md: np.ndarray, shift: complex) -> None:
        """Factorise J - shift M (``jd``, ``md``: the values in pattern order, float64, contiguous).

        Raises
        ------
        SingularPencil
            No non-zero pivot in some column.
        ValueError
            A value or the shift is not finite.
        """
        jd, md = self._values(jd), self._values(md)
        s = complex(shift)
        rc = self._grown(lambda: self._lib.fb_pencil_factor(self._h, jd.ctypes.data_as(F64), md.ctypes.data_as(F64),
                                                            s.real, s.imag), s)
        if rc:
            raise ValueError(f"the pencil's values or the shift {s!r} are not finite (FB_ERR code {rc})")

    def _values(self, a) -> np.ndarray:
        """``a`` as the pattern's values: float64, contiguous, one per non-zero (ValueError)."""
        a = np.ascontiguousarray(a, dtype=float)
        if a.shape != (len(self.indices),):
            raise ValueError(f"expected {len(self.indices)} values in pattern order, got shape {a.shape}")
        return a

    def _grown(self, call, s: complex) -> int:
        """``call()``'s code, after creating the object again with twice the capacity as often as
        the fill needs it (up to a dense factor); SingularPencil for FB_ERR_SINGULAR."""
        full = self.n * self.n + self.n
        while True:
            rc = call()
            if rc != C["FB_ERR_MEMORY"] or self.capacity >= full:
                break
            self._create(min(2 * self.capacity, full))  # more fill than foreseen
        if rc == C["FB_ERR_SINGULAR"]:
            raise SingularPencil(f"J - s M is singular at s = {s:.6g} 1/s (a column without a non-zero pivot)")
        return rc

    def search(self, pointers, norms, shift: complex, v0, dim: int, target: complex | None, real: bool):
        """One local root search (pencil.h: ``fb_pencil_search``; the compiled
        :func:`flexbeam.analysis.flutter_track.local_roots`).

        Parameters
        ----------
        pointers : tuple
            ``double *`` to J's and M's values and the unknowns' and equations' scales
            (:meth:`flexbeam.analysis.flutter_track.Pencil.pointers`).
        norms : (float, float)
            The scaled norms of J and M.
        shift : complex
            1/s.
        v0 : ndarray
            Start vector (unscaled).
        dim : int
            Largest Krylov dimension (3 to FB_PENCIL_MAX_DIM).
        target : complex or None
            Stop early once the pair best correlated with ``v0`` (nearest ``target``) converged.
        real : bool
            Real arithmetic (a real shift and a real ``v0``): the results are real.

        Returns
        -------
        lam : ndarray of complex
            Ritz values, nearest the shift first.
        vec : ndarray
            Ritz vectors (columns, unscaled; real when ``real`` and every value is real).
        residual : ndarray
            Backward errors (1.0 where Arnoldi's estimate says the pair has not converged).
        """
        if self._search is None or self._search[0].shape[0] != dim:
            self._search = (np.empty(dim, complex), np.empty((dim, self.n), complex), np.empty(dim))
        lam, vec, res = self._search
        s = complex(shift)
        t = 0j if target is None else complex(target)
        v = np.ascontiguousarray(v0, dtype=complex)
        pj, pm, px, pr = pointers
        rc = self._grown(lambda: self._lib.fb_pencil_search(
            self._h, pj, pm, px, pr, norms[0], norms[1], s.real, s.imag, v.ctypes.data_as(F64), int(real), dim,
            int(target is not None), t.real, t.imag, lam.ctypes.data_as(F64), vec.ctypes.data_as(F64),
            res.ctypes.data_as(F64), ct.byref(self._done)), s)
        if rc:
            raise RuntimeError(f"fb_pencil_search failed at the shift {s:.6g} 1/s (FB_ERR code {rc})")
        k = self._done.value
        X = vec[:k].T.copy()
        if real and not np.any(lam[:k].imag):
            X = X.real.copy()
        return lam[:k].copy(), X, res[:k].copy()

    @property
    def det_sign(self) -> int:
        """Sign of det(J - shift M) of the last factor for a real shift (+1, -1; 0 otherwise)."""
        return int(self._lib.fb_pencil_det_sign(self._h))
