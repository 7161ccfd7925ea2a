"""Root tracking for flutter sweeps: the roots in a disk, a root followed by a local search,
branches by eigenvector correlation, and the crossing of a branch into the right half-plane
located by a bracketing secant.

The pencil at each airspeed is J v = lambda M v (M = -dR/dxdot, see :mod:`flexbeam.analysis.eigen`).
:func:`disk_roots`: every root with |lambda| below a radius, by shift-and-invert Arnoldi about
the origin (asked for k roots nearest zero, it returns the whole disk once the farthest of them
lies outside it; k grows until it does).  :func:`follow_root`: one root, from its predicted
position and its previous vector, by a short shift-and-invert Arnoldi about the prediction
(one sparse LU of a :class:`Pencil`).  Branches are followed from speed to speed by the modal
assurance criterion (MAC) of the eigenvectors, scaled by the typical magnitude of each
unknown so that no unit dominates, with an optimal one-to-one assignment.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import linear_sum_assignment

from ..engine import binding
from .eigen import INFINITE

# A root is unstable when Re(lambda) > STABLE_TOL * max(1, |lambda|) (1/s), i.e. damping ratio
# below -1e-5: an undamped root (the chordwise-bending mode of a drag-free wing) carries a real
# part of round-off, 1e-6 of its modulus, of either sign.
STABLE_TOL = 1e-5
MIN_MAC = 0.5       # below this correlation a root does not continue a branch
SPEED_TOL = 1e-3    # m/s: a crossing is located to this airspeed


def upper(lam, vec=None):
    """Keep one root of each conjugate pair (Im >= 0); real roots once."""
    keep = lam.imag >= -1e-9 * np.maximum(np.abs(lam), 1.0)
    return (lam[keep], None) if vec is None else (lam[keep], vec[:, keep])


def is_unstable(lam) -> np.ndarray:
    """True for roots in the right half-plane beyond round-off, which is relative to |lambda|
    (the stiff axial and shear roots, 1e5 1/s and more, carry real parts of 1e-5 1/s)."""
    lam = np.asarray(lam)
    return lam.real > STABLE_TOL * np.maximum(1.0, np.abs(lam))


def is_oscillatory(lam) -> np.ndarray:
    """True for complex roots (|Im| above 1e-6 of the modulus)."""
    lam = np.asarray(lam)
    return np.abs(lam.imag) > 1e-6 * np.maximum(np.abs(lam), 1e-9)


def shift_invert(J, M, k: int, shift: float | complex = -1e-2, v0=None, tol: float = 1e-9):
    """The k roots nearest ``shift`` and their vectors (shift-and-invert Arnoldi).

    Like :func:`flexbeam.analysis.eigen.sparse_eig`, with a start vector (the previous speed's
    subspace makes Arnoldi converge in fewer steps) and a wider Krylov space, which the
    clusters of nearly equal inflow roots need.
    """
    size = J.shape[0]
    dtype = complex if np.iscomplexobj(shift) and np.imag(shift) != 0 else float
    lu = spla.splu((J - shift * M).tocsc().astype(dtype))
    op = spla.LinearOperator((size, size), matvec=lambda v: lu.solve(np.asarray(M @ v, dtype=dtype)),
                             dtype=dtype)
    k = min(k, size - 2)
    if v0 is None:  # fixed: results reproducible run to run
        v0 = np.random.default_rng(0).standard_normal(size)
    v0 = np.asarray(v0.real if dtype is float else v0, dtype=dtype)
    ncv = min(size - 1, max(2 * k + 1, 20))
    try:
        nu, vec = spla.eigs(op, k=k, which="LM", ncv=ncv, tol=tol, v0=v0, maxiter=20 * size)
    except spla.ArpackNoConvergence:
        nu, vec = spla.eigs(op, k=k, which="LM", ncv=min(size - 1, 2 * ncv), tol=tol, maxiter=20 * size)
    return shift + 1.0 / nu, vec


def disk_roots(J, M, radius: float, k: int, v0=None):
    """All roots with |lambda| < ``radius`` (Im >= 0) and their vectors.

    Parameters
    ----------
    J, M : sparse matrices
        The pencil.
    radius : float
        1/s.
    k : int
        First guess of the number of roots (both members of each pair) in the disk.
    v0 : ndarray, optional
        Arnoldi start vector.

    Returns
    -------
    lam : ndarray
    vec : ndarray
    k : int
        The number of roots computed, for the next speed's guess.
    """
    size = J.shape[0]
    k = max(8, int(k))
    while True:
        if k >= 0.4 * size:  # the disk holds much of the spectrum: dense is cheaper
            lam, vec = sla.eig(J.toarray(), M.toarray())
            ok = np.isfinite(lam) & (np.abs(lam) < min(radius, INFINITE))
            lam, vec = upper(lam[ok], vec[:, ok])
            return lam, vec, k
        # ARPACK's tolerance on 1/(lambda - shift): 1e-5 leaves the disk's roots good to 1e-9 1/s
        lam, vec = shift_invert(J, M, k, v0=v0, tol=1e-5)
        if np.abs(lam).max() >= radius:
            break
        k = int(1.5 * k) + 4
    ok = np.abs(lam) < radius
    lam, vec = upper(lam[ok], vec[:, ok])
    return lam, vec, k


LOCAL_DIM = 10       # Krylov dimension of a local shift-and-invert search
# the first shift of a search lies this far (relative) from the predicted root: it keeps
# J - shift M regular when the guess is a root (divergence: lambda = 0) and is small against
# the prediction's error, so that the search converges in two or three solves (1e-3 took one
# more on the HALE wing)
OFFSET = 1e-5
LOCAL_RESIDUAL = 1e-12  # a root is converged when its backward error is below this
#: Local searches run in the compiled engine when it is available (pencil.c: its sparse LU and
#: Arnoldi steps); False: in numpy with SuperLU, the reference the tests hold the engine to.
ENGINE = True
FB_PENCIL_MAX_DIM = binding.C["FB_PENCIL_MAX_DIM"]


def fill_order(pattern) -> np.ndarray:
    """A column order of low fill for the LU factorisations of matrices with this pattern.

    The orderings depend on the pattern only, so any regular values do (random ones, fixed
    seed: reproducible); of COLAMD and minimum degree on A^T A the one whose LU has less
    fill is kept (on the HALE wing minimum degree: a third less fill, the factorisations
    40 % faster).  The pattern's own diagonal is used as it is: adding one (to make sure the
    random matrix is regular) changes the orderings, and for the worse; it is added only when
    the random matrix is singular.
    """
    n = pattern.shape[0]
    rnd = pattern.tocsc(copy=True)
    rnd.data = 1.0 + np.random.default_rng(0).random(rnd.nnz)
    best = None
    for A in (rnd, (rnd + sp.identity(n, format="csc")).tocsc()):
        for spec in ("MMD_ATA", "COLAMD"):
            try:
                lu = spla.splu(A, permc_spec=spec)
            except RuntimeError:  # singular: the next candidate
                continue
            fill = lu.L.nnz + lu.U.nnz
            if best is None or fill < best[0]:
                best = (fill, np.argsort(lu.perm_c))
        if best is not None:
            return best[1]
    raise RuntimeError("the pencil's pattern is structurally singular")


class Pencil:
    """The pencil J v = lambda M v prepared for many shifted factorisations.

    J and M are put on one sparsity pattern with the columns in a fill-reducing order
    (COLAMD, computed once for a sweep and passed on as ``perm``), so that each factorisation
    of J - shift M is one vector operation and a SuperLU run without reordering.  The scaled
    Frobenius norms (diag(1/r_scale) J diag(x_scale), likewise M) measure backward errors.

    Parameters
    ----------
    J, M : sparse matrices
    x_scale, r_scale : ndarray
        Typical magnitudes of unknowns and equations (:meth:`System.scales`).
    perm : ndarray, optional
        Column order; default COLAMD of the pattern.
    """

    def __init__(self, J, M, x_scale, r_scale, perm=None):
        J, M = J.tocsc(copy=True), M.tocsc(copy=True)
        for A in (J, M):  # stored zeros would be missing from the pattern below
            A.eliminate_zeros()
            A.sum_duplicates()
        self._J, self._M = J, M
        n = self.n = J.shape[0]
        # (contiguous: the compiled engine reads them through pointers, :meth:`pointers`)
        self.x_scale, self.r_scale = np.ascontiguousarray(x_scale, float), np.ascontiguousarray(r_scale, float)
        pat = (abs(J) + abs(M)).tocsc()
        pat.sum_duplicates()
        if perm is None:
            perm = fill_order(pat)
        self.perm = np.asarray(perm)
        P = pat[:, self.perm].tocsc()
        P.sort_indices()
        self.indices, self.indptr = P.indices, P.indptr
        self._keys = np.repeat(np.arange(n, dtype=np.int64), np.diff(P.indptr)) * n + P.indices
        self._inv = np.argsort(self.perm)
        self.shared = {}  # what depends on the pattern and order alone, shared with with_data's pencils
        xs, rs = self.x_scale, self.r_scale
        col = np.repeat(np.arange(n), np.diff(P.indptr))
        self._w = xs[self.perm][col] / rs[P.indices]
        self._set(self.data_of(J), self.data_of(M))

    def _set(self, Jd, Md):
        """The values on the pattern: the permuted matrices (they share the pattern's index
        arrays) and the scaled norms."""
        self.Jd, self.Md = Jd, Md
        self._pointers = None
        shape = (self.n, self.n)
        self._Jp = sp.csc_matrix((Jd, self.indices, self.indptr), shape=shape)
        self._Mp = sp.csc_matrix((Md, self.indices, self.indptr), shape=shape)
        self.norms = (float(np.linalg.norm(Jd * self._w)), float(np.linalg.norm(Md * self._w)))

    def data_of(self, A) -> np.ndarray:
        """A matrix's values in the pattern's (permuted, column-major) order; its nonzeros
        must lie in the pattern (ValueError otherwise)."""
        n = self.n
        if sp.issparse(A) and A.format == "csc" and A.has_canonical_format:
            row, data = A.indices, A.data
            col = np.repeat(np.arange(n), np.diff(A.indptr))
        else:
            A = sp.coo_matrix(A)
            A.sum_duplicates()
            row, col, data = A.row, A.col, A.data
        k = self._inv[col].astype(np.int64) * n + row
        pos = np.minimum(np.searchsorted(self._keys, k), len(self._keys) - 1)
        inside = self._keys[pos] == k
        if np.any(data[~inside] != 0):
            raise ValueError(f"{int(np.sum(data[~inside] != 0))} nonzeros outside the pencil's pattern")
        d = np.zeros(len(self._keys))
        d[pos[inside]] = data[inside]  # stored zeros outside the pattern are dropped
        return d

    def with_data(self, Jd, Md) -> "Pencil":
        """A pencil on the same pattern and column order with other values (in the order of
        :meth:`data_of`): no pattern work at all."""
        other = object.__new__(Pencil)
        other.__dict__.update(self.__dict__)
        other._J = other._M = None
        other._set(np.ascontiguousarray(Jd, float), np.ascontiguousarray(Md, float))
        return other

    @property
    def J(self):
        """J (CSC, the unknowns in their own order)."""
        if self._J is None:
            self._J = self._Jp[:, self._inv].tocsc()
        return self._J

    @property
    def M(self):
        """M (CSC, the unknowns in their own order)."""
        if self._M is None:
            self._M = self._Mp[:, self._inv].tocsc()
        return self._M

    def J_times(self, X):
        """J @ X."""
        return self._Jp @ X[self.perm]

    def M_times(self, X):
        """M @ X."""
        return self._Mp @ X[self.perm]

    def pointers(self):
        """``double *`` to J's and M's values and to the unknowns' and equations' scales, for the
        compiled engine (:meth:`engine_lu`); made once per pencil."""
        p = self.__dict__.get("_pointers")
        if p is None:
            arrays = (self.Jd, self.Md, self.x_scale, self.r_scale)
            p = self._pointers = tuple(a.ctypes.data_as(binding.F64) for a in arrays)
        return p

    def engine_lu(self):
        """The compiled engine's factorisations on this pencil's pattern and column order
        (:class:`flexbeam.engine.pencil.PencilLU`, shared by the pencils of :meth:`with_data`), or
        None when :data:`ENGINE` is off or the engine is not available here (then SuperLU,
        :meth:`factor`, does the work)."""
        if not ENGINE:
            return None
        lu = self.shared.get("engine_lu", False)
        if lu is False:
            lu = None
            if binding.available(warn=False):
                from ..engine.pencil import PencilLU
                lu = PencilLU(self.indptr, self.indices, self.perm)
            self.shared["engine_lu"] = lu
        return lu

    def factor(self, shift):
        """A solver of (J - shift M) x = b (real arithmetic for a real shift), by SuperLU: the
        reference of the compiled factorisations (:meth:`engine_lu`)."""
        data = self.Jd - shift * self.Md
        lu = spla.splu(sp.csc_matrix((data, self.indices, self.indptr), shape=(self.n, self.n)),
                       permc_spec="NATURAL", panel_size=1, relax=1)  # small problems: less set-up
        perm = self.perm

        def solve(b):
            y = lu.solve(b)
            x = np.empty_like(y)
            x[perm] = y
            return x

        solve.lu = lu
        return solve

    def residual(self, lam, X) -> np.ndarray:
        """Backward error ||(J - lam M) x|| / ((||J|| + |lam| ||M||) ||x||) per column, scaled."""
        rs = self.r_scale[:, None]
        JX, MX = self.J_times(X) / rs, self.M_times(X) / rs
        num = np.linalg.norm(JX - MX * lam[None, :], axis=0)
        den = (self.norms[0] + np.abs(lam) * self.norms[1]) * np.linalg.norm(X / self.x_scale[:, None], axis=0)
        return num / np.maximum(den, 1e-300)


def local_roots(pencil: Pencil, shift, v0, dim: int = LOCAL_DIM, target: complex | None = None):
    """The roots of the pencil nearest ``shift``: a short shift-and-invert Arnoldi from ``v0``.

    One sparse LU of J - shift M and at most ``dim`` solves; the Ritz pairs of the Krylov
    space of (J - shift M)^-1 M started at ``v0`` (the previous speed's eigenvector).  The roots
    nearest the shift converge first, at the rate |lambda - shift| / |lambda' - shift| per step
    (lambda' the next nearest root), so a shift predicted from the previous speeds gives the
    tracked root to round-off in a few steps.  The space is built in scaled unknowns so that
    no unit dominates the orthogonalisation.

    Parameters
    ----------
    pencil : Pencil
    shift : complex
        1/s; a real shift with a real ``v0`` keeps the arithmetic real.
    v0 : ndarray
        Start vector (unscaled).
    dim : int
        Largest Krylov dimension.
    target : complex, optional
        Stop as soon as the Ritz pair best correlated with ``v0`` (nearest ``target`` among
        equals) has converged (backward error below LOCAL_RESIDUAL).

    Returns
    -------
    lam : ndarray of complex
        Ritz values, nearest the shift first.
    vec : ndarray
        Ritz vectors (unscaled), columns.
    residual : ndarray
        Backward errors (:meth:`Pencil.residual`); 1.0 where Arnoldi's own estimate already
        says the pair has not converged.
    """
    size, x_scale = pencil.n, pencil.x_scale
    real = np.isreal(shift) and np.isrealobj(v0)
    dtype = float if real else complex
    shift = float(np.real(shift)) if real else complex(shift)
    dim = min(dim, size - 1)
    lu = pencil.engine_lu()
    if lu is not None and 3 <= dim <= FB_PENCIL_MAX_DIM:  # the whole search, compiled
        return lu.search(pencil.pointers(), pencil.norms, shift, v0, dim, target, real)
    solve = pencil.factor(shift)
    R = np.empty((dim + 1, size), dtype)  # the basis vectors as rows (contiguous)
    H = np.zeros((dim + 1, dim), dtype)
    w = np.asarray(v0, dtype=dtype) / x_scale
    R[0] = w / np.linalg.norm(w)
    m = dim
    ritz = None  # the eigen-decomposition of H[:m, :m] when the early stop computed it
    for j in range(dim):
        w = solve(np.asarray(pencil.M_times(R[j] * x_scale), dtype=dtype)) / x_scale
        for _ in range(2):  # Gram-Schmidt twice: orthogonal to round-off
            h = R[:j + 1] @ w.conj()
            if not real:
                h = h.conj()
            w -= h @ R[:j + 1]
            H[:j + 1, j] += h
        H[j + 1, j] = np.linalg.norm(w)
        if H[j + 1, j] <= 1e-14 * np.abs(H[:j + 2, j]).max():  # an invariant subspace: exact
            m = j + 1
            break
        R[j + 1] = w / H[j + 1, j]
        if target is not None and j >= 2:
            theta, Y = np.linalg.eig(H[:j + 1, :j + 1])
            ok = np.abs(theta) > 1e-300
            theta, Y = theta[ok], Y[:, ok]
            lam = shift + 1.0 / theta
            ny = np.sqrt(np.sum(np.abs(Y) ** 2, axis=0))
            c = np.abs(Y[0]) ** 2 / ny ** 2  # MAC with v0 = R[0]
            k = int(np.argmax(c - 1e-3 * np.abs(lam - target) / (1.0 + abs(target))))
            # Arnoldi's residual of the shifted-inverted operator, then the pencil's own
            if abs(H[j + 1, j] * Y[j, k]) < 1e-9 * abs(theta[k]) * ny[k]:
                x = (Y[:, k] @ R[:j + 1]) * x_scale
                r_k = pencil.residual(lam[k:k + 1], x[:, None])[0]
                if r_k < LOCAL_RESIDUAL:
                    m = j + 1
                    ritz = theta, Y, k, r_k
                    break
    if ritz is None:
        theta, Y = np.linalg.eig(H[:m, :m])
        ok = np.abs(theta) > 1e-300
        theta, Y = theta[ok], Y[:, ok]
    else:
        theta, Y = ritz[:2]
    lam = shift + 1.0 / theta
    X = (R[:m].T @ Y) * x_scale[:, None]
    # only pairs that Arnoldi's estimate says may have converged get the true residual
    est = np.abs(H[m, m - 1] * Y[m - 1]) / (np.abs(theta) * np.sqrt(np.sum(np.abs(Y) ** 2, axis=0)))
    res = np.ones(len(lam))
    maybe = est < 1e-8
    if ritz is not None:  # the early stop's pair has its residual already
        res[ritz[2]], maybe[ritz[2]] = ritz[3], False
    if np.any(maybe):
        res[maybe] = pencil.residual(lam[maybe], X[:, maybe])
    order = np.argsort(np.abs(lam - shift))
    return lam[order], X[:, order], res[order]


def follow_root(pencil: Pencil, guess: complex, ref_vec, max_rounds: int = 4):
    """The root near ``guess`` whose vector correlates best with ``ref_vec``, and every other
    converged root found on the way.

    Local searches (:func:`local_roots`) about the guess; when the best-correlated Ritz pair
    has not converged, the search is repeated about it (a Rayleigh-quotient-like step, one LU
    each), up to ``max_rounds`` times.

    Returns
    -------
    lam : complex
        The followed root (Im >= 0).
    vec : ndarray
        Its vector (unscaled).
    mac : float
        Its correlation with ``ref_vec``.
    found : list of (complex, ndarray)
        Every converged root (Im >= 0) of the searches, the followed one included.
    converged : bool
    """
    ref = np.asarray(ref_vec)
    x_scale = pencil.x_scale
    real = abs(complex(guess).imag) <= 1e-9 * max(1.0, abs(guess)) and np.isrealobj(ref)
    shift = complex(guess) - OFFSET * (1.0 + abs(guess))  # regular also when the guess is a root
    shift = shift.real if real else shift
    v0 = ref
    found = []
    lj = vj = None
    cj, ok = 0.0, False
    for _ in range(max_rounds):
        lam, vec, res = local_roots(pencil, shift, v0, target=guess)
        conv = res < LOCAL_RESIDUAL
        for l, v, c in zip(lam, vec.T, conv):
            if c:
                found.append((np.conj(l), np.conj(v)) if l.imag < 0 else (l, v))
        c = mac((ref / x_scale)[:, None], vec / x_scale[:, None])[0]
        score = c - 1e-3 * np.abs(lam - guess) / (1.0 + abs(guess))
        j = int(np.argmax(score))
        lj, vj, cj, ok = complex(lam[j]), vec[:, j], float(c[j]), bool(conv[j])
        if ok:
            break
        # the search again about the best candidate: converges like inverse iteration with
        # that shift (a slightly perturbed shift keeps the LU regular)
        shift = lj + 1e-8 * (1.0 + abs(lj))
        if real and abs(lj.imag) <= 1e-9 * max(1.0, abs(lj)):
            shift, v0 = shift.real, np.real(vj)
        else:
            shift, v0 = complex(shift), vj
    if lj.imag < 0:  # the conjugate member: report the upper one
        lj, vj = np.conj(lj), np.conj(vj)
    return lj, vj, cj, found, ok


def mac(a, b) -> np.ndarray:
    """Modal assurance criterion |a_i^H b_j|^2 / (|a_i|^2 |b_j|^2) of two sets of columns."""
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    return num / np.maximum(den, 1e-300)


def assign(prev_vec, prev_lam, vec, lam):
    """Match previous roots to current ones: pairs (i_prev, j_cur) with MAC >= MIN_MAC.

    Maximises the total correlation; eigenvalue distance breaks ties in degenerate clusters
    (the many nearly equal inflow roots).
    """
    if not len(prev_lam) or not len(lam):
        return []
    c = mac(prev_vec, vec)
    scale = max(1.0, float(np.abs(prev_lam).max()))
    cost = -(c - 1e-3 * np.abs(prev_lam[:, None] - lam[None, :]) / scale)
    rows, cols = linear_sum_assignment(cost)
    return [(int(i), int(j)) for i, j in zip(rows, cols) if c[i, j] >= MIN_MAC]


def locate_crossing(evaluate, ua: float, la: complex, va, ub: float, lb: complex, vb,
                    tol: float = SPEED_TOL, max_iter: int = 40):
    """Airspeed where a branch's real part is zero, between two speeds that bracket it.

    Illinois (modified regula falsi) on g(U) = Re lambda(U), with bisection when a secant
    step leaves the middle of the bracket; every new point is matched to the branch by
    correlation with the vector at the nearer end of the bracket.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(U, guess, ref_vec) -> (lambda, vector)``: the branch's root at U.
    ua, la, va, ub, lb, vb : float, complex, ndarray
        Speeds, roots and vectors at the two ends; Re(la) and Re(lb) of opposite signs.
    tol : float
        Stop when the bracket is narrower than this, m/s.

    Returns
    -------
    speed : float
        m/s.
    lam : complex
        The root at that speed (interpolated between the final bracket's ends).
    iterations : int
    """
    ga, gb = la.real, lb.real
    side = 0
    it = 0
    for it in range(1, max_iter + 1):
        if ub - ua < tol:
            break
        t = ga / (ga - gb) if ga != gb else 0.5
        if not (0.05 < t < 0.95):
            t = min(max(t, 0.05), 0.95)
        u = ua + t * (ub - ua)
        guess = la + t * (lb - la)
        lam, vec = evaluate(u, guess, va if t < 0.5 else vb)
        g = lam.real
        if (g > 0) == (gb > 0):
            ub, lb, vb, gb = u, lam, vec, g
            if side == +1:
                ga *= 0.5
            side = +1
        else:
            ua, la, va, ga = u, lam, vec, g
            if side == -1:
                gb *= 0.5
            side = -1
    ga, gb = la.real, lb.real
    t = ga / (ga - gb) if ga != gb else 0.5
    return float(ua + t * (ub - ua)), complex(la + t * (lb - la)), it
