"""The engine's sparse direct solver (fmu_src/engine/lu.c) against dense LAPACK.

Band LU with partial pivoting after a maximum transversal and reverse Cuthill-McKee: it must
solve unsymmetric matrices whose diagonal is structurally zero (as the aircraft DAE's is), need
row interchanges, and report structural and numerical singularity instead of producing NaNs.
The backward error of Gaussian elimination with partial pivoting is O(n eps ||A||) times the
growth factor (Golub & Van Loan, Matrix Computations, 4th ed., sec. 3.4.6), so solutions are
compared with numpy.linalg.solve to a tolerance scaled by the condition number.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from flexbeam.engine.build import CompilerNotFound

try:
    from march_binding import BandLU, engine_library

    engine_library()
except (CompilerNotFound, RuntimeError) as exc:  # pragma: no cover - no compiler on this machine
    pytest.skip(f"the C engine cannot be built here: {exc}", allow_module_level=True)


def _zero_diagonal_matrix(rng, n, density):
    """Random sparse unsymmetric n x n matrix with no diagonal entries, made nonsingular by a
    strong derangement (A[sigma(i), i] with sigma(i) != i)."""
    A = sp.random(n, n, density=density, random_state=rng, format="lil")
    A.setdiag(0.0)
    perm = rng.permutation(n)
    sigma = np.empty(n, int)
    sigma[perm] = np.roll(perm, 1)  # a single cycle: no fixed point
    for i in range(n):
        A[sigma[i], i] = 2.0 + rng.random()
    A = sp.csc_matrix(A)
    A.eliminate_zeros()
    A.sort_indices()
    assert np.all(A.diagonal() == 0)
    return A


def _check(A, rng, lu=None):
    lu = lu or BandLU(A.indptr, A.indices)
    assert lu.factor(A.data) == 0
    b = rng.normal(size=A.shape[0])
    x = lu.solve(b)
    dense = A.toarray()
    ref = np.linalg.solve(dense, b)
    cond = np.linalg.cond(dense)
    assert np.linalg.norm(x - ref) <= 1e-13 * cond * np.linalg.norm(ref)
    return lu


@pytest.mark.parametrize("n,density", [(1, 0.0), (2, 0.0), (7, 0.3), (40, 0.1), (200, 0.02)])
def test_random_zero_diagonal_matrices(rng, n, density):
    if n == 1:  # 1 x 1: no derangement; a plain nonzero
        A = sp.csc_matrix(np.array([[3.0]]))
        _check(A, rng)
        return
    for _ in range(5):
        _check(_zero_diagonal_matrix(rng, n, density), rng)


def test_refactor_with_new_values_reuses_the_ordering(rng):
    A = _zero_diagonal_matrix(rng, 60, 0.05)
    lu = _check(A, rng)
    for _ in range(3):
        A.data = rng.normal(size=A.nnz) + np.sign(rng.normal(size=A.nnz))
        if abs(np.linalg.det(A.toarray())) < 1e-8:
            continue
        _check(A, rng, lu)


def test_scrambled_band_matrix_gets_its_bandwidth_back(rng):
    """A band matrix (half-bandwidth 3) with rows and columns shuffled independently: the
    transversal + RCM ordering recovers a narrow band (not necessarily 3: the transversal may
    choose another zero-free diagonal than the original one), against ~n/2 when shuffled."""
    n = 300
    band = sp.diags([rng.normal(size=n - k) for k in (3, 2, 1)] + [4 + rng.random(n)]
                    + [rng.normal(size=n - k) for k in (1, 2, 3)], [-3, -2, -1, 0, 1, 2, 3], format="csc")
    A = sp.csc_matrix(band[rng.permutation(n)][:, rng.permutation(n)])
    A.sort_indices()
    lu = _check(A, rng)
    kl, ku = lu.bandwidth
    assert max(kl, ku) <= 12


def test_pivoting_needed():
    """A zero (and a tiny) leading pivot: solved only with row interchanges."""
    for a00 in (0.0, 1e-20):
        A = sp.csc_matrix(np.array([[a00, 1.0, 0.0], [1.0, 1.0, 1.0], [0.0, 1.0, 2.0]]))
        A.sort_indices()
        lu = BandLU(A.indptr, A.indices)
        assert lu.factor(_values(A)) == 0
        np.testing.assert_allclose(A @ lu.solve([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0], rtol=0, atol=1e-14)


def _values(A):
    """Data of a CSC matrix in pattern order, explicit zeros kept."""
    return np.asarray(A.data, float)


def test_structurally_singular_pattern_is_refused():
    # columns 0 and 1 both have entries only in row 0
    A = sp.csc_matrix((np.ones(3), ([0, 0, 2], [0, 1, 2])), shape=(3, 3))
    with pytest.raises(ValueError, match="structurally singular"):
        BandLU(A.indptr, A.indices)


def test_malformed_pattern_is_refused():
    with pytest.raises(ValueError, match="not strictly increasing"):
        BandLU([0, 2, 3], [1, 0, 1])
    with pytest.raises(ValueError, match="out of range"):
        BandLU([0, 1, 2], [0, 5])


def test_numerically_singular_matrix_reports_a_zero_pivot():
    indptr, indices = np.array([0, 2, 4]), np.array([0, 1, 0, 1])
    lu = BandLU(indptr, indices)
    assert lu.factor([0.0, 0.0, 1.0, 1.0]) == 4  # FB_ERR_SINGULAR
    with pytest.raises(RuntimeError, match="no valid factor"):
        lu.solve([1.0, 1.0])
