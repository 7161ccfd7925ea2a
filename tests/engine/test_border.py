"""The engine's bordered solver (fmu_src/engine/border.c) against dense LAPACK.

A sparse matrix with a few dense rows and columns (the lifting line's unknowns and equations)
is solved by the band LU of lu.c on the rest and Gaussian elimination with partial pivoting on
the Schur complement.  Block elimination is backward stable when the inner block is well
conditioned (Golub & Van Loan, Matrix Computations, 4th ed., sec. 3.5.4 / Higham, Accuracy and
Stability of Numerical Algorithms, 2nd ed., sec. 13.1), so solutions are compared with
numpy.linalg.solve to a tolerance scaled by the condition number.  The Schur complements here
need row interchanges (their diagonal is zero): a solve that applied the interchanges of a
whole-row-swapping factor one at a time between the elimination steps is off by O(1).
"""
from __future__ import annotations

import ctypes as C

import numpy as np
import pytest
import scipy.sparse as sp

from flexbeam.engine.build import CompilerNotFound

try:
    from march_binding import engine_library

    LIB = engine_library()
except (CompilerNotFound, RuntimeError) as exc:  # pragma: no cover - no compiler on this machine
    pytest.skip(f"the C engine cannot be built here: {exc}", allow_module_level=True)

INT = C.POINTER(C.c_int)
F64 = C.POINTER(C.c_double)
LIB.fb_blu_create.argtypes = [C.c_int, INT, INT, C.c_int, INT, INT, C.POINTER(C.c_void_p), C.c_char_p]
LIB.fb_blu_factor.argtypes = [C.c_void_p, F64]
LIB.fb_blu_solve.argtypes = [C.c_void_p, F64]
LIB.fb_blu_free.argtypes = [C.c_void_p]
LIB.fb_blu_border.argtypes = [C.c_void_p]


class Bordered:
    """ctypes handle of one fb_blu."""

    def __init__(self, A: sp.csc_matrix, rows, cols):
        self.cp = A.indptr.astype(np.int32)
        self.ri = A.indices.astype(np.int32)
        self.rows = np.asarray(rows, np.int32)
        self.cols = np.asarray(cols, np.int32)
        self.h = C.c_void_p()
        msg = C.create_string_buffer(600)
        self.rc = LIB.fb_blu_create(A.shape[0], self.cp.ctypes.data_as(INT), self.ri.ctypes.data_as(INT),
                                    len(self.rows), self.rows.ctypes.data_as(INT), self.cols.ctypes.data_as(INT),
                                    C.byref(self.h), msg)
        self.msg = msg.value.decode()

    def factor(self, values) -> int:
        v = np.ascontiguousarray(values, float)
        return LIB.fb_blu_factor(self.h, v.ctypes.data_as(F64))

    def solve(self, b):
        x = np.array(b, float)
        assert LIB.fb_blu_solve(self.h, x.ctypes.data_as(F64)) == 0
        return x

    def __del__(self):
        if self.h:
            LIB.fb_blu_free(self.h)


def _bordered_matrix(rng, n, nb, density):
    """An n x n sparse matrix, nonsingular with a well-conditioned inner block (a strong
    derangement, no diagonal), plus nb dense rows and columns at random places whose
    border-border block has a zero diagonal (its Schur complement needs row interchanges)."""
    border = rng.choice(n, nb, replace=False)
    inner = np.setdiff1d(np.arange(n), border)
    ni = len(inner)
    A = np.zeros((n, n))
    Ai = sp.random(ni, ni, density=density, random_state=rng).toarray()
    perm = rng.permutation(ni)
    sigma = np.empty(ni, int)
    sigma[perm] = np.roll(perm, 1)
    Ai[sigma, np.arange(ni)] = 3.0 + rng.random(ni)
    A[np.ix_(inner, inner)] = Ai
    A[np.ix_(inner, border)] = rng.normal(size=(ni, nb)) * (rng.random((ni, nb)) < 0.5)
    A[np.ix_(border, inner)] = rng.normal(size=(nb, ni)) * (rng.random((nb, ni)) < 0.5)
    Abb = rng.normal(size=(nb, nb))
    np.fill_diagonal(Abb, 0.0)
    A[np.ix_(border, border)] = 5.0 * Abb
    M = sp.csc_matrix(A)
    M.sort_indices()
    return M, border, rng.permutation(border)


def _check(A, solver, rng):
    assert solver.factor(A.data) == 0
    b = rng.normal(size=A.shape[0])
    dense = A.toarray()
    ref = np.linalg.solve(dense, b)
    x = solver.solve(b)
    assert np.linalg.norm(x - ref) <= 1e-13 * np.linalg.cond(dense) * np.linalg.norm(ref)


@pytest.mark.parametrize("n,nb,density", [(8, 1, 0.2), (40, 6, 0.1), (150, 30, 0.03)])
def test_random_bordered_matrices(rng, n, nb, density):
    for _ in range(4):
        A, rows, cols = _bordered_matrix(rng, n, nb, density)
        solver = Bordered(A, rows, cols)
        assert solver.rc == 0, solver.msg
        assert LIB.fb_blu_border(solver.h) == nb
        _check(A, solver, rng)
        A.data = A.data * (1.0 + 0.3 * rng.normal(size=A.nnz))  # refactorise: same pattern, new values
        _check(A, solver, rng)


def test_no_border_is_the_band_lu(rng):
    A, _, _ = _bordered_matrix(rng, 30, 4, 0.1)
    solver = Bordered(A, [], [])
    assert solver.rc == 0 and LIB.fb_blu_border(solver.h) == 0
    _check(A, solver, rng)


def test_bad_border_refused(rng):
    A, rows, cols = _bordered_matrix(rng, 20, 3, 0.2)
    assert Bordered(A, [rows[0], rows[0], rows[1]], cols).rc != 0  # repeated
    bad = Bordered(A, rows, [cols[0], cols[1], 20])  # out of range
    assert bad.rc != 0 and "border" in bad.msg
