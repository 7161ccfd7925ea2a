"""Eigenvalues of the linearised system's pencil: J v = lambda M v with M = -dR/dxdot.

Shift-and-invert Arnoldi (sparse, the few eigenvalues nearest a shift) or the full QZ
spectrum (dense).  Infinite eigenvalues (algebraic equations) are never returned.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse.linalg as spla

INFINITE = 1e10  # |lambda| above which a QZ eigenvalue counts as infinite, 1/s


def sparse_eig(J, M, k: int, shift: float | complex | None = None):
    """The k eigenvalues nearest ``shift`` (default -0.01) and their vectors.

    Parameters
    ----------
    J, M : sparse matrices
        The pencil; M may be singular.
    k : int
    shift : float or complex, optional
        Where to look, 1/s.  A small negative real default keeps (J - shift M) regular when
        the structure has rigid-body modes (lambda = 0).
    """
    size = J.shape[0]
    sigma = -1e-2 if shift is None else shift
    dtype = complex if np.iscomplexobj(sigma) and np.imag(sigma) != 0 else float
    lu = spla.splu((J - sigma * M).tocsc().astype(dtype))
    # M is stored on J's pattern; without its stored zeros each product does a fifth of the work
    # (the same sums: the dropped terms are exact zeros)
    M = M.tocsc(copy=True)
    M.eliminate_zeros()
    op = spla.LinearOperator((size, size), matvec=lambda v: lu.solve(np.asarray(M @ v, dtype=dtype)),
                             dtype=dtype)
    k = min(k, size - 2)
    # a fixed start vector makes results reproducible run to run
    v0 = np.random.default_rng(0).standard_normal(size).astype(dtype)
    for ncv in (max(2 * k + 1, 40), max(4 * k + 1, 80)):
        try:
            nu, vec = spla.eigs(op, k=k, which="LM", ncv=min(size - 1, ncv), tol=1e-11, v0=v0,
                                maxiter=20 * size)
            break
        except spla.ArpackNoConvergence:
            continue
    else:  # pragma: no cover - Arnoldi failed twice; the dense solution always works
        return dense_eig(J, M)
    return sigma + 1.0 / nu, vec


def dense_eig(J, M):
    """All finite eigenvalues of the pencil (QZ) and their vectors."""
    lam, vec = sla.eig(J.toarray(), M.toarray())
    ok = np.isfinite(lam) & (np.abs(lam) < INFINITE)
    return lam[ok], vec[:, ok]
