"""Flutter and divergence of a clamped wing over an airspeed sweep (the wind-tunnel problem).

At every airspeed U the air blows along -x (the file frame's aft direction) at U; the system is
linearised (analytic Jacobians) and the roots of the pencil J v = lambda (-E) v are followed
from speed to speed as *branches*, by the correlation of their eigenvectors.  Flutter is the
lowest speed at which an oscillatory branch crosses into the right half-plane, divergence the
lowest at which a real one does; each crossing is located between the two grid speeds that
bracket it by a secant/bisection solve on the branch's real part, to 1e-3 m/s, never read off
the grid.

Which roots are computed (docs/flutter_tracking.md has the argument and the evidence):

- The followed set (:mod:`flexbeam.analysis.flutter_window`): every root with |lambda| below a radius
  R that is not in the core of an inflow cluster (:func:`is_tracked`, plus the most structural
  member of each cluster), and every structural root below 2 R (the guard band).  By default
  R is twice the highest of the clamped wing's first torsion, second flatwise and first
  chordwise bending frequencies in vacuo; ``max_frequency`` overrides it.
- ``method="fast"`` (default): the followed set at the lowest speed, from its dense spectrum;
  from there each root is followed by a local shift-and-invert search about its predicted
  position, one sparse LU per root and speed (:func:`flexbeam.analysis.flutter_track.follow_root`);
  about the undeformed wing the pencil at each speed comes from its exact quadratic in U
  (:meth:`_Sweep.quadratic`, checked at two speeds).  An inflow-cluster root can go unstable
  only after it has turned structural (the inflow part of a vector is the stable Peters
  filter's response to the structure's motion); the checks at the highest speed (an unstable
  or a structural root in the disk that no branch explains; the sign of det J at every speed
  for real roots through zero) fall back to ``method="full"`` when it has.
- ``method="full"``: every root below 2 R at every speed (shift-and-invert Arnoldi), of which
  those below R and the structural ones are kept.

The gust-lag states are left out of every eigenproblem: their equations depend on nothing but
themselves, so their roots, -beta_k 2U/c, are stable at every speed.

The sweep checks itself.  At the lowest speed the whole spectrum is computed (dense; every
root below 100 R): if a root is already unstable there, the result says so
(``unstable_at_lowest_speed``) and gives no flutter (or divergence) speed of that kind rather
than a wrong one; ``extend=True`` lowers the range until the wing is stable.  At the highest
speed the spectrum is computed again, and an unstable root outside the followed set widens R
to 1.25 times its modulus and repeats the sweep (up to MAX_EXTENSIONS times, then
:class:`~flexbeam.errors.FlutterWindowError`): never a null answer beside a warning.  What the
sweep cannot see: a root above the guard radius 2 R (or, with the fast path, one that has
turned structural out of an inflow cluster) that goes unstable and stable again between the
two ends, or a branch that crosses twice between two grid speeds.

``about="undeformed"`` linearises about the undeformed wing, the classical linear flutter
problem (Patil, Hodges & Cesnik 2001); ``about="static"`` about the nonlinear static
aeroelastic equilibrium at each speed (continuation in U).  Applied loads in the inputs (the
model's own, or an ``inputs`` vector) pre-deflect that equilibrium: the flutter speed of a
bent wing, which Patil, Hodges & Cesnik (2001) plot against the tip displacement (nonlinear
flutter; notebooks/hale_nonlinear_flutter.ipynb, docs/flutter_large_deflection.md).
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ConfigError, FlutterWindowError
from ..model.aircraft import Aircraft
from ..engine.system import System
from ..system.setup import SystemSetup
from .blas import limited_blas
from .flutter_track import Pencil, assign, disk_roots, follow_root, is_oscillatory, is_unstable, locate_crossing, mac
from .flutter_window import GUARD_FACTOR, FlutterWindow, given_window, structural_window
from .static import solve_static


@dataclass(frozen=True, eq=False)
class FlutterBranch:
    """One root followed through the sweep.

    Attributes
    ----------
    speeds_m_s : ndarray
        The grid speeds at which the branch exists (a branch can start or end inside the
        sweep: a complex pair that splits into two real roots starts a branch, a root that
        leaves the followed set ends one).
    eigenvalues : ndarray of complex
        The root at those speeds, 1/s (Im >= 0).
    label : str
        What the root's eigenvector is mostly made of at its first speed: "inflow", or the
        dominant deformation ("flatwise bending", "chordwise bending", "torsion", "axial").
    """

    speeds_m_s: np.ndarray
    eigenvalues: np.ndarray
    label: str = ""

    @property
    def damping_g(self) -> np.ndarray:
        """Damping of the V-g diagram, g = 2 Re(lambda) / |lambda| (= -2 zeta; > 0 is unstable)."""
        lam = self.eigenvalues
        return 2.0 * lam.real / np.maximum(np.abs(lam), 1e-300)

    @property
    def frequency_rad_s(self) -> np.ndarray:
        """Im(lambda), rad/s."""
        return self.eigenvalues.imag

    def __repr__(self) -> str:
        lam = self.eigenvalues[np.argmax(self.eigenvalues.real)]
        return (f"FlutterBranch({self.label}, {len(self.speeds_m_s)} speeds {self.speeds_m_s[0]:g}.."
                f"{self.speeds_m_s[-1]:g} m/s, least stable {lam.real:.4g}{lam.imag:+.4g}j 1/s)")

    def to_json(self) -> dict:
        """Speeds, real and imaginary parts and label."""
        return {"label": self.label, "speeds_m_s": self.speeds_m_s.tolist(),
                "real": self.eigenvalues.real.tolist(), "imag": self.eigenvalues.imag.tolist()}


@dataclass(frozen=True, eq=False)
class FlutterCrossing:
    """A tracked branch crossing the imaginary axis.

    Attributes
    ----------
    speed_m_s : float
        Located to 1e-3 m/s.
    eigenvalue : complex
        The root at the crossing (real part zero to the tolerance), 1/s.
    kind : {"flutter", "divergence"}
        Oscillatory or real root.
    branch : int
        Index into :attr:`FlutterResult.branches`.
    destabilising : bool
        True when the root goes unstable with increasing speed (False: it turns stable again,
        e.g. a hump mode).
    iterations : int
        Linearisations spent locating it.
    state, inputs : ndarray
        The state linearised about at the crossing speed and the inputs.
    """

    speed_m_s: float
    eigenvalue: complex
    kind: str
    branch: int
    destabilising: bool = True
    iterations: int = 0
    state: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    inputs: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    @property
    def frequency_rad_s(self) -> float:
        """|Im(lambda)| at the crossing, rad/s (0 for divergence)."""
        return float(abs(self.eigenvalue.imag))

    def __repr__(self) -> str:
        return (f"FlutterCrossing({self.kind} at {self.speed_m_s:.3f} m/s, {self.frequency_rad_s:.3f} rad/s, "
                f"branch {self.branch}, {'destabilising' if self.destabilising else 'restabilising'})")

    def to_json(self) -> dict:
        """Speed, root, kind, branch, direction."""
        return {"speed_m_s": self.speed_m_s, "frequency_rad_s": self.frequency_rad_s, "kind": self.kind,
                "real": self.eigenvalue.real, "imag": self.eigenvalue.imag, "branch": self.branch,
                "destabilising": self.destabilising}


@dataclass(frozen=True, eq=False)
class FlutterResult:
    """Outcome of :func:`flutter`.

    Attributes
    ----------
    speeds_m_s : ndarray
        The sweep's grid (with ``extend=True``, lower speeds may have been added).
    eigenvalues : list of ndarray
        The roots (1/s) with Im >= 0 of the followed set (``window``), per speed, least
        stable first: with ``method="fast"`` the followed roots (below R all but the cores of
        the inflow clusters, below 2 R the structural ones), with ``method="full"`` every root
        below R and every structural root below 2 R; never the gust-lag roots (stable by
        construction).
    flutter_speed_m_s, flutter_frequency_rad_s, divergence_speed_m_s : float or None
        The lowest destabilising crossing of an oscillatory (real) branch.  None when there is
        none in the sweep, and also when a root of that kind is already unstable at the
        lowest speed (see ``unstable_at_lowest_speed``): the answer is then below the range.
    density_kg_m3 : float
    about : str
    states : list of ndarray
        The state linearised about at each speed: the undeformed state, or with
        ``about="static"`` the static aeroelastic equilibrium (use it for tip deflections).
    inputs : list of ndarray
        The input vector used at each speed (loads, density, wind -U along x).
    branches : list of FlutterBranch
    crossings : list of FlutterCrossing
        Every crossing of a tracked branch, by speed.
    unstable_at_lowest_speed : tuple of complex
        The unstable roots (Im >= 0) at the lowest speed; empty when the wing is stable there.
    extended_from_m_s : float or None
        With ``extend=True``, the requested lowest speed when the range had to be extended.
    warnings : tuple of str
        What the sweep could not rule out (an untracked unstable root, a branch born unstable).
    max_frequency_rad_s : float
        Radius R of the followed disk, 1/s (``window.radius_rad_s``).
    method : {"fast", "full"}
        The path that produced the result ("full" also when the fast path's checks failed;
        ``warnings`` then says why).
    window : FlutterWindow
        The followed set: its radius, where it comes from (the wing's modes or
        ``max_frequency``) and why the sweep widened it, if it did.
    """

    speeds_m_s: np.ndarray
    eigenvalues: list = field(default_factory=list)
    flutter_speed_m_s: float | None = None
    flutter_frequency_rad_s: float | None = None
    divergence_speed_m_s: float | None = None
    density_kg_m3: float = 0.0
    about: str = "undeformed"
    states: list = field(default_factory=list)
    inputs: list = field(default_factory=list)
    branches: list = field(default_factory=list)
    crossings: list = field(default_factory=list)
    unstable_at_lowest_speed: tuple = ()
    extended_from_m_s: float | None = None
    warnings: tuple = ()
    max_frequency_rad_s: float = 0.0
    method: str = "fast"
    window: FlutterWindow | None = None

    @property
    def flutter(self) -> FlutterCrossing | None:
        """The crossing that sets the flutter speed, if any."""
        return self._first("flutter")

    @property
    def divergence(self) -> FlutterCrossing | None:
        """The crossing that sets the divergence speed, if any."""
        return self._first("divergence")

    def _first(self, kind):
        if kind == "flutter" and self.flutter_speed_m_s is None or kind == "divergence" and \
                self.divergence_speed_m_s is None:
            return None
        return next(c for c in self.crossings if c.kind == kind and c.destabilising)

    def summary(self) -> str:
        """A few lines: flutter, divergence, range, branches, instabilities at the lowest speed."""
        def fmt(v, unit):
            return "none in the sweep" if v is None else f"{v:.3f} {unit}"

        sp = self.speeds_m_s
        lines = [f"flutter about the {self.about} state, density {self.density_kg_m3:g} kg/m^3, "
                 f"{len(sp)} speeds {sp[0]:g}..{sp[-1]:g} m/s, {len(self.branches)} branches "
                 f"(|lambda| < {self.max_frequency_rad_s:g} 1/s)"]
        if self.unstable_at_lowest_speed:
            lam = self.unstable_at_lowest_speed[0]
            lines.append(f"  UNSTABLE at the lowest speed {sp[0]:g} m/s: root {lam.real:.4g}{lam.imag:+.4g}j 1/s "
                         f"({len(self.unstable_at_lowest_speed)} unstable)")
        if self.extended_from_m_s is not None:
            lines.append(f"  range extended down from {self.extended_from_m_s:g} m/s")
        if self.window is not None and self.window.extensions:
            lines.append(f"  followed set widened from {self.window.initial_radius_rad_s:.4g} to "
                         f"{self.window.radius_rad_s:.4g} 1/s (unstable roots outside it)")
        lines.append(f"  flutter speed {fmt(self.flutter_speed_m_s, 'm/s')}, frequency "
                     f"{fmt(self.flutter_frequency_rad_s, 'rad/s')}")
        lines.append(f"  divergence speed {fmt(self.divergence_speed_m_s, 'm/s')}")
        lines.extend(f"  warning: {w}" for w in self.warnings)
        return "\n".join(lines)

    def __repr__(self) -> str:
        return "FlutterResult(" + self.summary() + ")"

    __str__ = __repr__

    def to_json(self) -> dict:
        """The JSON contract of ``flexbeam flutter --json``."""
        return {"flutter_speed_m_s": self.flutter_speed_m_s,
                "flutter_frequency_rad_s": self.flutter_frequency_rad_s,
                "divergence_speed_m_s": self.divergence_speed_m_s,
                "density_kg_m3": self.density_kg_m3, "about": self.about,
                "speeds_m_s": self.speeds_m_s.tolist(),
                "unstable_at_lowest_speed": [{"real": l.real, "imag": l.imag} for l in self.unstable_at_lowest_speed],
                "extended_from_m_s": self.extended_from_m_s, "warnings": list(self.warnings),
                "crossings": [c.to_json() for c in self.crossings],
                "branches": [b.to_json() for b in self.branches],
                "window": None if self.window is None else self.window.to_json()}


CHECK_RANGE = 100.0  # the dense checks look at |lambda| below this times the window's radius R
DENSE_SHIFT = 0.37   # the dense checks' shift, times R (real, away from the usual roots)


def _finite_roots(J, M, shift: float, radius: float | None = None):
    """Every finite root of the pencil J v = lambda M v (dense), and with ``radius`` the
    vectors of the roots with |lambda| < radius and Im >= 0.

    The standard eigenproblem of B = E^T (J - shift M)^-1 M E, with E the columns where M is
    nonzero: its eigenvalues theta are 1 / (lambda - shift) for the finite roots, zero for the
    infinite ones (M v = 0), and B is smaller than the pencil (the columns of algebraic
    unknowns go).  Three times cheaper than QZ on the pencil and as accurate for the roots
    that matter: the error in lambda grows like |lambda - shift|^2 times round-off, 1e-9 at
    |lambda| = 6000 1/s, far below the stability tolerance there.  A vector: B y = theta y
    gives v = (J - shift M)^-1 M E y / theta.

    Returns
    -------
    lam : ndarray
        All finite roots.
    (lam_disk, vec) : with ``radius``, the roots in the disk (Im >= 0) and their vectors.
    """
    Mc = M.tocsc()
    cols = np.flatnonzero(np.diff(Mc.indptr) > 0)
    cols = cols[np.abs(Mc[:, cols]).sum(axis=0).A1 > 0]
    for s in (shift, 1.43 * shift, -0.71 * shift):
        try:
            lu = spla.splu((J - s * M).tocsc())
            break
        except RuntimeError:  # exactly singular: the shift is a root
            continue
    X = lu.solve(Mc[:, cols].toarray())
    if radius is None:
        theta = np.linalg.eigvals(X[cols, :])
    else:
        theta, Y = np.linalg.eig(X[cols, :])
    ok = np.abs(theta) > 1e-13 * max(1.0, float(np.abs(theta).max()))
    lam = s + 1.0 / theta[ok]
    if radius is None:
        return lam
    Y = Y[:, ok]
    disk = (np.abs(lam) < radius) & (lam.imag >= -1e-9 * np.maximum(1.0, np.abs(lam)))
    vec = (X @ Y[:, disk]) / theta[ok][disk][None, :]
    return lam, (lam[disk], vec)


def _lagrange(nodes, U: float) -> np.ndarray:
    """The weights of the values at ``nodes`` that interpolate a polynomial at U (Lagrange)."""
    w = np.ones(len(nodes))
    for i, a in enumerate(nodes):
        for j, b in enumerate(nodes):
            if i != j:
                w[i] *= (U - b) / (a - b)
    return w


class _Sweep:
    """The linearisation of the wing at an airspeed (one place for inputs and the static state).

    The eigenproblems are solved on the pencil without the gust-lag states: their equations
    depend on nothing but themselves (the gust drives them, the structure does not), so the
    pencil is block triangular and their roots, -beta_k 2U/c, are those of their own block,
    stable for every speed (checked by :meth:`dense_roots`, which adds them back).
    """

    def __init__(self, system: System, base: np.ndarray, rho: float, about: str):
        self.system, self.base, self.rho, self.about = system, base, rho, about
        L = system.layout
        self.L = L
        self.lag_x = L.gust_vars().ravel()
        self.lag_r = L.gust_eqs().ravel()
        self.keep_x = np.setdiff1d(np.arange(L.n_x), self.lag_x)
        self.keep_r = np.setdiff1d(np.arange(L.n_x), self.lag_r)
        self.n_guard = 0
        self.perm = None
        self.checked = False
        self.poly = None

    def inputs(self, U: float) -> np.ndarray:
        u = self.base.copy()
        u[self.L.u_density] = self.rho
        u[self.L.u_wind] = [-U, 0.0, 0.0]
        return u

    def linearise(self, U: float, x0: np.ndarray):
        """(x, u, J, M) at airspeed U; the static equilibrium is continued from x0."""
        u = self.inputs(U)
        x = solve_static(self.system, u=u, x0=x0).x if self.about == "static" else x0
        J = self.system.jacobian(np.zeros(self.L.n_x), x, u)
        M = -self.system.rate_jacobian(u)
        return x, u, J, M

    def pencil(self, J, M):
        """The pencil without the gust-lag block (sparse, CSC), when that block is decoupled."""
        if not len(self.lag_x):
            return J.tocsc(), M.tocsc()
        if not self.checked:  # the block's structure is the model's: checked once
            self.checked = True
            Jc, Mc = J.tocsr(), M.tocsr()
            if Jc[self.lag_r][:, self.keep_x].count_nonzero() or Mc[self.lag_r][:, self.keep_x].count_nonzero():
                self.lag_x = self.lag_r = np.zeros(0, int)  # pragma: no cover - coupled: keep everything
                self.keep_x = self.keep_r = np.arange(self.L.n_x)
                return J.tocsc(), M.tocsc()
            self.row_map = np.full(self.L.n_x, -1)
            self.row_map[self.keep_r] = np.arange(len(self.keep_r))
        return self._sub(J), self._sub(M)

    def _sub(self, A):
        """A without the gust-lag rows and columns (CSC): columns by slicing, rows by a mask."""
        A = A.tocsc()[:, self.keep_x]
        rows = self.row_map[A.indices]
        keep = rows >= 0
        col = np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))
        counts = np.bincount(col[keep], minlength=A.shape[1])
        indptr = np.concatenate([[0], np.cumsum(counts)])
        return sp.csc_matrix((A.data[keep], rows[keep], indptr), shape=(len(self.keep_r), A.shape[1]))

    def prepared(self, J, M, sc, reduced: bool = False) -> Pencil:
        """The reduced pencil as a :class:`flexbeam.analysis.flutter_track.Pencil` (one column order for
        the whole sweep); ``reduced`` when J and M are already without the gust-lag block."""
        Jr, Mr = (J, M) if reduced else self.pencil(J, M)
        p = Pencil(Jr, Mr, *sc, perm=self.perm)
        self.perm = p.perm
        return p

    def quadratic(self, speeds, first, sc) -> bool:
        """Prepare :meth:`pencil_at`: J(U) = J0 + U J1 + U^2 J2 and likewise M(U), from the
        linearisations at the lowest, middle and highest speeds, when that is exact.

        About the undeformed state the state does not depend on the airspeed and the strip
        loads are polynomials of degree two in the wind (dynamic pressure, U times the
        motion), so the pencil is too; this is checked, not assumed: at two more speeds the
        interpolated pencil must equal the linearisation to 1e-13 of its scaled norm (round-off),
        else every speed is linearised (return False).  Keeps the highest speed's (x, u, J, M)
        as ``self.top``.
        """
        self.poly = None
        if self.about != "undeformed" or len(speeds) < 3:
            return False
        x0 = first[0]
        ua, ub = float(speeds[0]), float(speeds[-1])
        if float(-first[1][self.L.u_wind][0]) != ua:  # not the lowest speed's: linearise it
            first = self.linearise(ua, x0)
        samples = {ua: first}
        for U in (0.5 * (ua + ub), ub, ua + 0.29 * (ub - ua), ua + 0.83 * (ub - ua)):
            samples[U] = self.linearise(U, x0)
        red = {U: self.pencil(J, M) for U, (_x, _u, J, M) in samples.items()}
        union = [sum(abs(red[U][k]) for U in red) for k in (0, 1)]
        tpl = Pencil(union[0], union[1], *sc, perm=self.perm)
        self.perm = tpl.perm
        data = {U: (tpl.data_of(Jr), tpl.data_of(Mr)) for U, (Jr, Mr) in red.items()}
        nodes = np.array([ua, 0.5 * (ua + ub), ub])
        values = [np.array([data[U][k] for U in nodes]) for k in (0, 1)]  # (3, nnz) each
        self.poly = (tpl, nodes, values)
        for U in list(samples)[3:]:
            w = _lagrange(nodes, U)
            for k in (0, 1):
                err = np.linalg.norm((w @ values[k] - data[U][k]) * tpl._w)
                if err > 1e-13 * max(np.linalg.norm(data[U][k] * tpl._w), 1e-300):
                    self.poly = None
                    return False
        self.top = samples[ub]
        return True

    def pencil_at(self, U: float) -> Pencil:
        """The reduced pencil at airspeed U from :meth:`quadratic` (no linearisation): the
        quadratic through the three sample speeds, in Lagrange form (no ill-conditioned
        monomial coefficients for wide speed ranges)."""
        tpl, nodes, (vj, vm) = self.poly
        w = _lagrange(nodes, U)
        return tpl.with_data(w @ vj, w @ vm)

    def expand(self, v) -> np.ndarray:
        """A vector of the reduced pencil in the full layout (gust-lag states zero)."""
        full = np.zeros(self.L.n_x, dtype=np.result_type(v, float))
        full[self.keep_x] = v
        return full

    def dense_roots(self, J, M, x_scale, r_scale, radius: float, vectors: float | None = None):
        """Every finite root (both members of pairs) with |lambda| below CHECK_RANGE * radius:
        the dense spectrum (:func:`_finite_roots`), and the roots of the gust-lag block.  Above that are
        the stiff axial and shear roots and the round-off images of the infinite ones.  Also
        sets ``self.n_guard``, the number below GUARD_FACTOR times the radius.  ``x_scale`` and ``r_scale`` are not needed by the
        shift-and-invert form and kept for the callers' symmetry.  With ``vectors`` (a radius,
        1/s) also ``self.disk``: (roots, vectors) of the reduced pencil below it (Im >= 0)."""
        Jr, Mr = self.pencil(J, M)
        if vectors:
            lam, self.disk = _finite_roots(Jr, Mr, DENSE_SHIFT * radius, vectors)
        else:
            lam = _finite_roots(Jr, Mr, DENSE_SHIFT * radius)
        if len(self.lag_x):
            Jl = J.tocsr()[self.lag_r][:, self.lag_x].toarray()
            Ml = M.tocsr()[self.lag_r][:, self.lag_x].toarray()
            lam = np.concatenate([lam, sla.eig(Jl, Ml, right=False)])
        lam = lam[np.isfinite(lam) & (np.abs(lam) < CHECK_RANGE * radius)]
        self.n_guard = int(np.sum(np.abs(lam) < GUARD_FACTOR * radius))
        return lam

    def unstable_roots(self, J, M, u, radius: float, outside: bool = False, vectors: float | None = None) -> np.ndarray:
        """Unstable roots (Im >= 0) among :meth:`dense_roots`, or with ``outside`` only those
        with |lambda| >= radius, least stable first (``vectors``: see :meth:`dense_roots`)."""
        lam = self.dense_roots(J, M, *self.system.scales(u), radius, vectors=vectors)
        if outside:
            lam = lam[np.abs(lam) >= radius]
        lam = lam[(lam.imag >= -1e-9) & is_unstable(lam)]
        return lam[np.argsort(-lam.real)]


@limited_blas
def flutter(aircraft: Aircraft | System, speeds, density: float | None = None, about: str = "undeformed",
            max_frequency: float | None = None, progress: bool = False,
            inputs: np.ndarray | None = None, extend: bool = False, method: str = "fast") -> FlutterResult:
    """Flutter and divergence speeds of a clamped structure in a uniform airflow.

    Parameters
    ----------
    aircraft : Aircraft or System
        A clamped model with lifting surfaces.
    speeds : array_like
        Airspeeds, m/s, increasing: the grid on which roots are tracked; crossings are then
        located between grid points, so the grid only needs to be fine enough to follow the
        branches (1 m/s is ample for the HALE wing).  Where a root appears already unstable
        without continuing a branch, the step before it is halved (up to three times).
    density : float, optional
        kg/m^3; default the file's flight density.
    about : {"undeformed", "static"}
    max_frequency : float, optional
        Radius R of the followed disk, 1/s: every root with |lambda| < R that is not the
        core of an inflow cluster is followed, and every structural root below 2 R (the guard
        band).  Default: twice the highest of the clamped wing's first torsion, second
        flatwise and first chordwise bending frequencies in vacuo
        (:func:`flexbeam.analysis.flutter_window.structural_window`).  When an unstable root lies
        outside the followed set at the highest speed, R is widened to 1.25 times its modulus
        and the sweep repeated (``window.extensions`` says so).  The dense checks at the
        lowest and highest speeds look at every root below 100 R.
    progress : bool
        Print one line per speed to stderr.
    inputs : ndarray, optional
        Input vector in the system's layout (see :meth:`System.default_inputs` and
        :meth:`System.input_names`): gravity factor, applied loads, controls.  Its density and
        wind entries are overwritten at every speed.  Default ``system.default_inputs()``.
        Applied loads pre-deflect the wing only with ``about="static"``; about the undeformed
        state they enter the Jacobian but the state is not their equilibrium.
    extend : bool
        When a root is unstable at the lowest speed, add lower speeds (the grid's spacing,
        then doubling steps down to 5 % of the lowest speed) until the wing is stable there.
    method : {"fast", "full"}
        "fast": the roots that matter, followed one by one (module docstring); "full": every
        root below R and every structural root below 2 R at every speed, from all roots
        below 2 R (slower; the reference the fast path is tested against).

    Returns
    -------
    FlutterResult

    Raises
    ------
    ConfigError
        The structure is free or has no lifting surfaces.
    ValueError
        Bad speeds, density, ``about``, ``method`` or an ``inputs`` vector of the wrong length.
    ConvergenceError
        A static equilibrium (``about="static"``) was not found.
    FlutterWindowError
        An unstable root stayed outside the followed set after MAX_EXTENSIONS widenings (a
        ConvergenceError; the message says which ``max_frequency`` to give).
    """
    system = aircraft if isinstance(aircraft, SystemSetup) else System.of(aircraft)
    ac = system.aircraft
    if not system.clamped:
        raise ConfigError("flutter needs a clamped structure (a wind-tunnel wing); this one is free",
                          source=ac.source, key="boundary.type",
                          hint="for a free aircraft use trim and stability")
    if system.aero is None or not system.aero.am.strips.n:
        raise ConfigError("flutter needs lifting surfaces", source=ac.source, key="surfaces",
                          hint="add a [[surfaces]] table")
    if about not in ("undeformed", "static"):
        raise ValueError(f"about must be 'undeformed' or 'static', got {about!r}")
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or len(speeds) < 2 or np.any(np.diff(speeds) <= 0) or speeds[0] <= 0:
        raise ValueError(f"speeds must be at least two increasing positive airspeeds, got {speeds}")
    if max_frequency is not None and not (max_frequency > 0):
        raise ValueError(f"max_frequency must be a positive number of 1/s, got {max_frequency!r}")
    L = system.layout
    rho = ac.flight.density if density is None else float(density)
    if not (rho > 0 and np.isfinite(rho)):
        raise ValueError(f"density must be a positive number of kg/m^3, got {density!r}")
    if inputs is None:
        base = system.default_inputs()
    else:
        base = np.array(inputs, dtype=float)
        if base.shape != (L.n_u,) or not np.all(np.isfinite(base)):
            raise ValueError(f"inputs must be {L.n_u} finite numbers in the layout of "
                             f"System.input_names() ({', '.join(system.input_names()[:4])}, ...), "
                             f"got shape {base.shape}")
    if method not in ("fast", "full"):
        raise ValueError(f"method must be 'fast' or 'full', got {method!r}")
    sw = _Sweep(system, base, rho, about)
    window = structural_window(system) if max_frequency is None else given_window(max_frequency)
    for _ in range(MAX_EXTENSIONS + 1):
        res = _sweep_once(sw, speeds, window, progress, extend, method)
        if isinstance(res, FlutterResult):
            return res
        window = res  # an unstable root outside the followed set: again with the wider window
    raise FlutterWindowError(f"an unstable root stays outside the followed set after {MAX_EXTENSIONS} widening(s) "
                             f"({window.extensions[-1]}): give max_frequency (--max-frequency) above "
                             f"{window.radius_rad_s:.4g} 1/s, or narrow the speed range")


MAX_EXTENSIONS = 3  # widenings of the window before a sweep gives up (FlutterWindowError)


def _sweep_once(sw: _Sweep, speeds, window: FlutterWindow, progress: bool, extend: bool, method: str):
    """One sweep with the followed set of ``window``: a FlutterResult, or the widened window
    when an unstable root at the highest speed lies outside the followed set."""
    system, about, rho = sw.system, sw.about, sw.rho
    radius, guard = window.radius_rad_s, window.guard_rad_s
    # the lowest speed: the whole spectrum, and the range extended down if asked
    x0 = system.initial_state()
    lin = sw.linearise(speeds[0], x0)
    fast = method == "fast"  # then the first speed's disk comes with vectors from the dense spectrum
    vectors = guard if fast else None
    unstable = sw.unstable_roots(lin[2], lin[3], lin[1], radius=radius, vectors=vectors)
    extended_from = None
    if len(unstable) and extend:
        lower = _stable_lower_speed(sw, speeds, x0, radius)
        if lower is not None:
            extended_from = float(speeds[0])
            step = speeds[1] - speeds[0]
            n = int(np.ceil((speeds[0] - lower) / step))
            speeds = np.concatenate([speeds[0] - step * np.arange(n, 0, -1), speeds])
            speeds[0] = max(speeds[0], lower)
            lin = sw.linearise(speeds[0], x0)
            unstable = sw.unstable_roots(lin[2], lin[3], lin[1], radius=radius, vectors=vectors)

    xs = x0 if about == "undeformed" else lin[0]
    x_scale, r_scale = system.scales(lin[1])  # eigenvectors compared in typical magnitudes
    sc = (x_scale[sw.keep_x], r_scale[sw.keep_r])
    n_guard = sw.n_guard
    warn = []
    if fast:
        sw.quadratic(speeds, lin, sc)
    tr = _track(sw, speeds, lin, window, sc, progress, k=sw.n_guard + 12, method=method)
    # the highest speed: the whole spectrum again
    top = tr.last
    # (the vectors there serve check 2 of _missed, in the disk)
    dense_top = sw.dense_roots(top[2], top[3], x_scale, r_scale, radius, vectors=radius if fast else None)
    if method == "fast":
        missed = _missed(sw, top, dense_top, tr, radius, sc)
        if missed:  # a root the fast path did not follow: every root in the disk at every speed
            warn.append(f"{missed}; the sweep was recomputed with every root in the disk (method='full')")
            tr = _track(sw, speeds, lin, window, sc, progress, k=n_guard + 12, method="full")
    # an unstable root outside the followed set: the window is widened to follow it
    far = [l for l in dense_top if l.imag >= -1e-9 and is_unstable(l) and abs(l) >= radius
           and not _followed(tr.eigs[-1], l)]
    if far:
        lam = max(far, key=abs)
        return window.extended(lam, f"{len(far)} unstable root(s) outside the followed set at {tr.speeds[-1]:g} m/s "
                                    f"(e.g. {lam:.4g} 1/s)")
    speeds, states, used, eigs, branches, points = tr.speeds, tr.states, tr.inputs, tr.eigs, tr.branches, tr.points

    # crossings of every branch, located between the grid points that bracket them
    crossings = []

    def evaluate(U, guess, ref):
        near = int(np.argmin(np.abs(speeds - U)))
        if sw.poly is not None and tr.method == "fast":
            pencil = sw.pencil_at(U)
        else:
            x, _u, J, M = sw.linearise(U, states[near] if about == "static" else xs)
            pencil = sw.prepared(J, M, sc)
        lam, vec, _c, _found, _ok = follow_root(pencil, guess, ref * sc[0])
        return lam, vec / sc[0]

    for b, pts in enumerate(points):
        for (i0, l0, v0), (i1, l1, v1) in zip(pts[:-1], pts[1:]):
            s0, s1 = bool(is_unstable(l0)), bool(is_unstable(l1))
            if s0 == s1:
                continue
            if (l0.real > 0) != (l1.real > 0):
                U, lam, it = locate_crossing(evaluate, float(speeds[i0]), l0, v0, float(speeds[i1]), l1, v1)
            else:  # one end within round-off of the axis: the crossing is at that end
                U, lam, it = (float(speeds[i0]), l0, 0) if abs(l0.real) < abs(l1.real) else (float(speeds[i1]), l1, 0)
            near = int(np.argmin(np.abs(speeds - U)))
            x, u, *_ = sw.linearise(U, states[near]) if about == "static" else (xs, sw.inputs(U))
            osc = bool(is_oscillatory(l0) and is_oscillatory(l1)) or (is_oscillatory(lam) and abs(lam.imag) > 1e-3)
            crossings.append(FlutterCrossing(speed_m_s=U, eigenvalue=complex(0.0, lam.imag if osc else 0.0),
                                             kind="flutter" if osc else "divergence", branch=b,
                                             destabilising=bool(s1), iterations=it, state=x, inputs=u))
        i_first, l_first, _ = pts[0]
        if i_first > 0 and is_unstable(l_first):
            warn.append(f"branch {b} ({branches[b].label}) appears at {speeds[i_first]:g} m/s already unstable "
                        f"({l_first:.4g} 1/s): its crossing was not tracked")
    crossings.sort(key=lambda c: c.speed_m_s)

    lowest_osc = bool(np.any(is_oscillatory(unstable)))
    lowest_real = bool(np.any(~is_oscillatory(unstable)))
    fl = next((c for c in crossings if c.kind == "flutter" and c.destabilising), None)
    dv = next((c for c in crossings if c.kind == "divergence" and c.destabilising), None)
    if lowest_osc:
        fl = None
    if lowest_real:
        dv = None
    return FlutterResult(speeds_m_s=speeds, eigenvalues=eigs,
                         flutter_speed_m_s=None if fl is None else fl.speed_m_s,
                         flutter_frequency_rad_s=None if fl is None else fl.frequency_rad_s,
                         divergence_speed_m_s=None if dv is None else dv.speed_m_s,
                         density_kg_m3=rho, about=about, states=states, inputs=used, branches=branches,
                         crossings=crossings, unstable_at_lowest_speed=tuple(complex(l) for l in unstable),
                         extended_from_m_s=extended_from, warnings=tuple(warn),
                         max_frequency_rad_s=float(radius), method=tr.method, window=window)


MAX_BISECTIONS = 3  # halvings of a grid step where a root appears already unstable
SAME_ROOT = 1e-6    # relative distance below which two computed roots are one


@dataclass
class _Tracked:
    """What :func:`_track` returns."""

    speeds: np.ndarray
    states: list
    inputs: list
    eigs: list
    branches: list
    points: list
    last: tuple          # (x, u, J, M) at the highest speed
    det_signs: list      # fast: sign of det J times the tracked real roots' signs, per speed
    method: str


TRACK_SHARE = 0.01  # the fast path follows roots with at least this structural share


def is_tracked(lam: complex, share: float) -> bool:
    """Which roots the fast path follows: those whose vector is at least TRACK_SHARE
    structural (:func:`_structural_share`), i.e. all but the core of the inflow clusters.

    The leading member of each inflow cluster carries some structural motion (28 % at 20 m/s
    for the HALE wing) and becomes a structural root as the speed grows (92 % at 45 m/s), so
    it is followed from the start; the other members stay below 1 %.
    """
    return share >= TRACK_SHARE


STRUCTURAL = 0.5  # above this structural share a root is a structural root (not an inflow root)


def _followed_kind(lam: complex, share: float, window: FlutterWindow) -> bool:
    """Whether the fast path follows a root: in the window's disk when it is not an
    inflow-cluster core (:func:`is_tracked`), between the radius and the guard radius when it
    is a structural root (share above STRUCTURAL): the structural roots just outside the disk
    are followed so that one of them cannot go unstable and back unseen."""
    if not is_tracked(lam, share):
        return False
    return abs(lam) < window.radius_rad_s or (abs(lam) < window.guard_rad_s and share > STRUCTURAL)


CLUSTER_GAP = 0.15  # real roots closer than this (relative) are one inflow cluster


def _first_followed(sw: _Sweep, lam, vec, window: FlutterWindow) -> list:
    """Which of the lowest speed's roots the fast path follows: those of
    :func:`_followed_kind`, and the most structural member of every inflow cluster none of
    whose members is followed (a cluster's leading member is the one that turns structural
    as the speed grows, and the divergence root of a stiff wing can be one; a group of real
    roots whose neighbours lie within CLUSTER_GAP of each other is one cluster)."""
    share = np.array([_structural_share(sw.system, sw.expand(vec[:, j])) for j in range(len(lam))])
    real = np.flatnonzero(~is_oscillatory(lam))
    real = real[np.argsort(lam[real].real)]
    groups, cur = [], []
    for j in real:
        if cur and abs(lam[j].real - lam[cur[-1]].real) > CLUSTER_GAP * abs(lam[cur[-1]]):
            groups.append(cur)
            cur = []
        cur.append(j)
    if cur:
        groups.append(cur)
    effective = share.copy()
    for g in groups:
        if len(g) > 1 and not any(is_tracked(lam[j], share[j]) for j in g):
            lead = g[int(np.argmax(share[g]))]
            effective[lead] = max(share[lead], TRACK_SHARE)
    return [j for j in range(len(lam)) if _followed_kind(lam[j], effective[j], window)]


def _followed(tracked, lam: complex) -> bool:
    """Whether ``lam`` (or its conjugate) is one of the followed roots ``tracked``."""
    c = np.conj(lam) if lam.imag < 0 else lam
    return bool(len(tracked)) and bool(np.min(np.abs(tracked - c)) <= 1e-5 * max(1.0, abs(c)))


def _parity(perm) -> int:
    """+1 for an even permutation, -1 for an odd one: (n - number of cycles) mod 2, the cycles
    counted by pointer doubling (each index takes the smallest index of its cycle)."""
    perm = np.asarray(perm)
    n = len(perm)
    low, step = np.arange(n), perm
    for _ in range(int(np.ceil(np.log2(max(2, n)))) + 1):
        low = np.minimum(low, low[step])
        step = step[step]
    return -1 if (n - int(np.sum(low == np.arange(n)))) % 2 else 1


def _det_sign(J) -> int:
    """Sign of det J from a sparse LU (the diagonal of U and the parities of the permutations);
    J a sparse matrix or a :class:`flexbeam.analysis.flutter_track.Pencil` (then of its J)."""
    try:
        lu = J.engine_lu() if isinstance(J, Pencil) else None
        if lu is not None:  # the compiled factor's own sign (pivots, row and column orders)
            lu.factor(J.Jd, J.Md, 0.0)
            return lu.det_sign
        if isinstance(J, Pencil):
            # (the column order is the sweep's: its parity is computed once)
            lu, col = J.factor(0.0).lu, J.shared.setdefault("column_parity", None)
            if col is None:
                col = J.shared["column_parity"] = _parity(J.perm)
        else:
            lu, col = spla.splu(J.tocsc()), 1
    except RuntimeError:  # singular: a root at zero
        return 0
    d = lu.U.diagonal()
    pc = lu.perm_c
    col_lu = 1 if np.array_equal(pc, np.arange(len(pc))) else _parity(pc)  # (the identity in a Pencil)
    return (-1 if np.sum(d < 0) % 2 else 1) * col * _parity(lu.perm_r) * col_lu


def _real_sign(lam) -> int:
    """The product of sign(-lambda) over the real roots in ``lam`` (complex pairs are positive)."""
    lam = np.asarray(lam)
    return -1 if np.sum((~is_oscillatory(lam)) & (lam.real > 0)) % 2 else 1


def _track(sw: _Sweep, speeds, first, window: FlutterWindow, sc, progress: bool, k: int, method: str = "fast"):
    """Roots at every speed and their branches.

    ``method="full"``: every root in the window's disk at every speed (shift-and-invert Arnoldi
    about the origin, :func:`flexbeam.analysis.flutter_track.disk_roots`).  ``method="fast"``: the
    dense spectrum at the first speed only; from there each root of the followed set
    (:func:`_followed_kind`) is followed by a
    local search about its predicted position (:func:`flexbeam.analysis.flutter_track.follow_root`,
    one sparse LU per root and speed); the converged roots the searches meet on the way (the
    other member of a split pair, a neighbour) join as new branches when they are not inflow
    roots.  Either way roots are matched to branches by eigenvector correlation.

    Where a root appears at a speed already unstable without continuing a branch (the
    correlation was lost, or it entered the disk), the step before it is halved, up to
    MAX_BISECTIONS times, so that a crossing is not lost between two grid points.

    Returns a :class:`_Tracked`; points[b] lists (speed index, root, scaled vector) of branch b.
    """
    x, u, J, M = first
    x_scale, r_scale = sc
    scale = 1.0 / x_scale
    radius = window.radius_rad_s
    grid = [float(U) for U in speeds]
    depth = [0] * len(grid)
    states, used, eigs, signs = [], [], [], []
    points: list[list] = []
    open_: list[int] = []  # branch of each root at the previous speed
    prev_lam = prev_vec = None
    v0 = None
    i = 0
    while i < len(grid):
        U = grid[i]
        quick = method == "fast" and i > 0 and sw.poly is not None
        if quick:  # the pencil from its polynomial in U: exact, no linearisation
            x, u, J, M = first[0], sw.inputs(U), None, None
        else:
            if i > 0:
                x, u, J, M = sw.linearise(U, states[-1])
            Jr, Mr = sw.pencil(J, M)
        if method == "full" or i == 0:
            if method == "full":
                lam, vec, _k = disk_roots(Jr, Mr, window.guard_rad_s, k, v0=v0)
                n_all = len(lam) + int(np.sum(is_oscillatory(lam)))  # both members of each pair
                keep = [j for j in range(len(lam)) if abs(lam[j]) < radius
                        or _structural_share(sw.system, sw.expand(vec[:, j])) > STRUCTURAL]
            else:
                lam, vec = sw.disk
                keep = _first_followed(sw, lam, vec, window)
            lam, vec = lam[keep], vec[:, keep]
            vec = vec * scale[:, None]
        else:
            pencil = sw.pencil_at(U) if quick else sw.prepared(Jr, Mr, sc, reduced=True)
            lam, vec = _follow(sw, pencil, points, open_, prev_lam, prev_vec, grid, i, window)
        cur = [-1] * len(lam)
        if prev_lam is not None:
            for a, j in assign(prev_vec, prev_lam, vec, lam):
                cur[j] = open_[a]
        born_unstable = [j for j in range(len(lam)) if cur[j] < 0 and is_unstable(lam[j])]
        if i > 0 and born_unstable and depth[i] < MAX_BISECTIONS:
            depth[i] += 1  # both halves are one level deeper: at most 2^MAX_BISECTIONS points a step
            grid.insert(i, 0.5 * (grid[i - 1] + U))
            depth.insert(i, depth[i])
            continue
        if method == "full":
            # the next start vector: the span of these roots
            v0 = np.real((vec / scale[:, None]).sum(axis=1)) + np.imag((vec / scale[:, None]).sum(axis=1))
            k = n_all + 12  # every root below the guard radius (both members of pairs), and a margin
        else:
            if i == 0:
                pencil = sw.prepared(Jr, Mr, sc, reduced=True)
            signs.append(_det_sign(pencil) * _real_sign(lam))
        for j in range(len(lam)):
            if cur[j] < 0:
                points.append([])
                cur[j] = len(points) - 1
            points[cur[j]].append((i, complex(lam[j]), vec[:, j]))
        open_, prev_lam, prev_vec = cur, lam, vec
        states.append(x.copy())
        used.append(u)
        eigs.append(lam[np.argsort(-lam.real)])
        if progress:
            top = eigs[-1][0] if len(lam) else np.nan
            print(f"  U = {U:7.3f} m/s: {len(lam)} roots tracked, least stable {top:.4f}", file=sys.stderr)
        i += 1
    if J is None:  # the highest speed's linearisation, kept by the polynomial's set-up
        x, u, J, M = sw.top
    grid = np.array(grid)
    branches = [FlutterBranch(speeds_m_s=grid[[p[0] for p in pts]], eigenvalues=np.array([p[1] for p in pts]),
                              label=_label(sw.system, sw.expand(pts[0][2] / scale))) for pts in points]
    return _Tracked(speeds=grid, states=states, inputs=used, eigs=eigs, branches=branches, points=points,
                    last=(x, u, J, M), det_signs=signs, method=method)


def _follow(sw: _Sweep, pencil: Pencil, points, open_, prev_lam, prev_vec, grid, i: int, window: FlutterWindow):
    """The fast path's roots at grid[i]: each open branch followed from its last point.

    The guess is the extrapolation of the branch's last three points (a parabola; the line
    through two, the last one alone at its start); a real root is searched for in real
    arithmetic.  Every converged root met
    by the searches below the guard radius is returned once (roots closer than SAME_ROOT
    with correlated vectors are one), except new ones (continuing no branch) that are not of
    the followed set (:func:`_followed_kind`).
    """
    x_scale = pencil.x_scale
    U = grid[i]
    found = []
    for a, b in enumerate(open_):
        pts = points[b]
        l1 = pts[-1][1]
        guess = l1
        # the polynomial through the branch's last consecutive points, up to three (a parabola:
        # its error is small against OFFSET, so that the search converges in two or three solves)
        k = 1
        while k < min(3, len(pts)) and pts[-k - 1][0] == pts[-1][0] - k:
            k += 1
        if k > 1:
            last = pts[-k:]
            guess = complex(_lagrange(np.array([grid[p[0]] for p in last]), U) @ np.array([p[1] for p in last]))
            if not is_oscillatory(l1) or guess.imag < 0:
                guess = complex(guess.real, 0.0)
        ref = prev_vec[:, a] * x_scale  # unscaled
        if not is_oscillatory(l1):
            ref = np.real(ref) if np.abs(np.imag(ref)).max() <= 1e-12 * np.abs(ref).max() else ref
        lam, vec, _c, more, ok = follow_root(pencil, guess, ref)
        if not ok:  # not converged in a few rounds: this speed's whole disk instead
            lam, vec, _k = disk_roots(pencil.J, pencil.M, window.guard_rad_s, sw.n_guard + 12)
            found = [(complex(l), vec[:, j]) for j, l in enumerate(lam)]
            break
        found.extend(more)
        if is_oscillatory(l1) and not is_oscillatory(lam):
            # a pair split into two real roots: look for the other one, mirrored about the pair's centre
            mirror = 2.0 * l1.real - lam.real
            _l, _v, _c, more, _ok = follow_root(pencil, complex(mirror, 0.0), np.real(ref))
            found.extend(more)
    # one entry per root
    lam_out, vec_out = [], []
    for l, v in found:
        if abs(l) >= window.guard_rad_s:
            continue
        vs = v / x_scale
        dup = False
        for j, (lo, vo) in enumerate(zip(lam_out, vec_out)):
            if abs(l - lo) <= SAME_ROOT * max(1.0, abs(l)) and mac(vs[:, None], vo[:, None])[0, 0] > 0.9:
                dup = True
                break
        if not dup:
            lam_out.append(complex(l))
            vec_out.append(vs)
    if not lam_out:
        return np.zeros(0, complex), np.zeros((len(x_scale), 0), complex)
    lam = np.array(lam_out)
    vec = np.array(vec_out).T
    # new roots (not continuing any branch) are kept only when of the followed set
    matched = {j for _a, j in assign(prev_vec, prev_lam, vec, lam)}
    keep = [j for j in range(len(lam)) if j in matched
            or _followed_kind(lam[j], _structural_share(sw.system, sw.expand(vec[:, j] * x_scale)), window)]
    return lam[keep], vec[:, keep]


def _missed(sw: _Sweep, top, dense, tr: _Tracked, radius: float, sc) -> str:
    """What the fast path may have missed, as a sentence, or "" when nothing.

    Three checks: (1) every unstable root in the disk at the highest speed (dense QZ) is a
    followed root; (2) every non-inflow root in the disk there (Arnoldi about the origin) is a
    followed root; (3) at every speed the sign of det J times the product of sign(-lambda) over
    the followed real roots is the same: it flips when an odd number of real roots cross zero,
    so an unfollowed real root that goes unstable (divergence) between the two ends is seen.
    """
    tracked = tr.eigs[-1]

    def followed(l) -> bool:
        return _followed(tracked, l)

    uns = [l for l in dense if abs(l) < radius and l.imag >= -1e-9 and is_unstable(l) and not followed(l)]
    if uns:
        return (f"{len(uns)} unstable root(s) at {tr.speeds[-1]:g} m/s were not followed "
                f"(e.g. {uns[0]:.4g} 1/s)")
    lam, vec = sw.disk
    new = [l for j, l in enumerate(lam) if abs(l) < radius and not followed(l)
           and _structural_share(sw.system, sw.expand(vec[:, j])) > STRUCTURAL]
    if new:
        return f"{len(new)} root(s) at {tr.speeds[-1]:g} m/s were not followed (e.g. {new[0]:.4g} 1/s)"
    flips = [tr.speeds[i] for i in range(1, len(tr.det_signs)) if tr.det_signs[i] != tr.det_signs[i - 1]]
    if flips:
        return f"a real root not followed crosses zero near {flips[0]:g} m/s (sign of det J)"
    return ""


def _structural_share(system: System, v) -> float:
    """s / (s + i) with s the squared nodal velocities and i the squared inflow states of the
    (unscaled) vector: inflow states are velocities, like V (1.0 without inflow states)."""
    L = system.layout
    if not (L.n_strips and L.n_inflow):
        return 1.0
    *_, V, W, _D = L.split(v)
    s_struct = float(np.sum(np.abs(V) ** 2) + np.sum(np.abs(W) ** 2))
    s_in = float(np.sum(np.abs(L.inflow(v)) ** 2))
    return s_struct / max(s_struct + s_in, 1e-300)


def _label(system: System, v) -> str:
    """'inflow' when the inflow states dominate the (unscaled) vector, else the dominant deformation."""
    from .modes import _energy_split

    if _structural_share(system, v) < 0.5:
        return "inflow"
    energy = _energy_split(system, v)
    dom = max(energy, key=energy.get)
    return {"chordwise": "chordwise bending", "flatwise": "flatwise bending"}.get(dom, dom)


def _stable_lower_speed(sw: _Sweep, speeds, x0, radius: float) -> float | None:
    """A speed below the range at which no root is unstable, or None above 5 % of the lowest speed."""
    step = speeds[1] - speeds[0]
    n = 1
    while True:
        U = speeds[0] - n * step
        if U < 0.05 * speeds[0]:
            U = 0.05 * speeds[0]
        x, u, J, M = sw.linearise(U, x0)
        if not len(sw.unstable_roots(J, M, u, radius)):
            return float(U)
        if U <= 0.05 * speeds[0]:
            return None
        n *= 2
