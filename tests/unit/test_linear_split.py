"""The numerical pieces of linearize's eigenvalue split (flexbeam.linear.linearize), each
against a reference: the recursive Sylvester solver against scipy's solve_sylvester, the
equilibration's rounding at ties, the state selection's tie-break against LAPACK's pivoted QR."""
import numpy as np
import scipy.linalg as sla

from flexbeam.linear.linearize import EQUAL_LOG2, _power_of_two_sqrt, _select_states, _sylvester_schur


def _real_schur(rng, n):
    T, _ = sla.schur(rng.standard_normal((n, n)), output="real")
    return T


def test_recursive_sylvester_equals_scipy():
    """T1 X - X T2 = C for real Schur T1, T2 (with 2 x 2 blocks, also where the recursion
    splits): the recursion's X equals scipy.linalg.solve_sylvester's (which solves
    T1 X + X (-T2) = C from scratch) to 1e-10 relative, and its residual is at round-off."""
    rng = np.random.default_rng(5)
    for m, n, base in ((255, 147, 40), (90, 130, 16), (7, 300, 5), (40, 40, 40)):
        T1, T2 = _real_schur(rng, m), _real_schur(rng, n) + 3.0 * np.eye(n)  # separated spectra
        C = rng.standard_normal((m, n))
        X = _sylvester_schur(T1, T2, C, base=base)
        ref = sla.solve_sylvester(T1, -T2, C)
        assert np.abs(X - ref).max() <= 1e-10 * np.abs(ref).max()
        assert np.abs(T1 @ X - X @ T2 - C).max() <= 1e-12 * (np.abs(T1).max() + np.abs(T2).max()) * np.abs(X).max()


def test_equilibration_rounds_ties_alike():
    """sqrt(m) to a power of two: away from ties as numpy.round does; an odd power of two
    (sqrt exactly between two powers of two) and anything within EQUAL_LOG2 of it go to the
    even exponent, so 1e-14 noise cannot pick the scaling."""
    m = np.array([3.0, 0.3, 5e-7, 2.0, 2.0 * (1 + 1e-14), 2.0 * (1 - 1e-14), 8.0 * (1 + 1e-13), 0.5 * (1 - 1e-13), 0.0])
    got = _power_of_two_sqrt(m)
    t = 0.5 * np.log2(m[:3])
    assert np.array_equal(got[:3], np.exp2(np.round(t)))
    assert got[3] == got[4] == got[5] == 1.0  # sqrt(2): exponent 0.5 -> 0
    assert got[6] == 4.0  # sqrt(8): 1.5 -> 2
    assert got[7] == 1.0  # sqrt(0.5): -0.5 -> 0
    assert got[8] == 1.0
    assert EQUAL_LOG2 < 1e-6


def test_state_selection_breaks_ties_by_index():
    """Rows equal to round-off (mirror images) go in the order of their index, whichever of them
    round-off made larger; rows that are not tied are chosen as LAPACK's pivoted QR chooses."""
    rng = np.random.default_rng(2)
    k = 6
    Z = rng.standard_normal((20, k))
    plain = np.sort(sla.qr(Z.T, mode="economic", pivoting=True)[2][:k])
    assert np.array_equal(_select_states(Z, k), plain)
    # every row duplicated further down, the copy 1e-13 larger: round-off would pick the copy
    big = np.vstack([Z, Z * (1 + 1e-13)])
    assert np.array_equal(np.sort(sla.qr(big.T, mode="economic", pivoting=True)[2][:k]), plain + 20)
    assert np.array_equal(_select_states(big, k), plain)
