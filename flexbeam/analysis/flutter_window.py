"""Which roots a flutter sweep follows: a window derived from the clamped wing's own modes.

The fast path follows every root with |lambda| below the window's radius R that is not in the
core of an inflow cluster, and every structural root below the guard radius 2 R
(docs/flutter_tracking.md).  By default R is WINDOW_FACTOR times the highest natural
frequency among the wing's first torsion, second flatwise bending and first chordwise
bending modes (clamped, in vacuo, undeformed): :func:`structural_window`.  Those are the
modes that flutter couples in the wings this tool is for: bending-torsion coalescence
(first torsion with the first or second flatwise mode; Goland 1945, Patil, Hodges &
Cesnik 2001 for the HALE wing) and, on very flexible wings bent by their lift, torsion
with chordwise bending through the flatwise deflection (Patil, Hodges & Cesnik 2001).  An
aeroelastic root stays near the frequencies of the modes it is made of (the aerodynamic
stiffness lowers the torsion frequency, the apparent mass lowers all), so the factor 2
leaves a margin of one octave above the highest of them; on the HALE wing it gives
63.4 1/s, the 60 1/s of the fixed window it replaces.

The window is a starting point, not an assumption the answer rests on: the sweep widens it
when an unstable root outside the followed set turns up (:meth:`FlutterWindow.extended`).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse.linalg as spla

from ..engine.system import System

WINDOW_FACTOR = 2.0  # R = this times the highest reference frequency
GUARD_FACTOR = 2.0   # structural roots are followed up to this times R
EXTEND_MARGIN = 1.25  # an extended window reaches this times the root that asked for it
# the reference modes: (kind of motion that dominates the kinetic energy, order within that kind)
REFERENCE_MODES = (("torsion", 1), ("flatwise", 2), ("chordwise", 1))
_LABELS = {"torsion": "torsion", "flatwise": "flatwise bending", "chordwise": "chordwise bending"}


@dataclass(frozen=True)
class FlutterWindow:
    """The followed set of a flutter sweep.

    Attributes
    ----------
    radius_rad_s : float
        R, 1/s: every root with |lambda| < R that is not an inflow-cluster core is followed.
    source : {"structure", "max_frequency"}
        Derived from the wing's modes (:func:`structural_window`), or given.
    reference_rad_s : dict of str -> float
        With ``source="structure"``: the frequencies of the reference modes ("1st torsion",
        "2nd flatwise bending", "1st chordwise bending"), rad/s.
    initial_radius_rad_s : float
        R before the sweep widened it (equal to ``radius_rad_s`` when it did not).
    extensions : tuple of str
        Why it was widened, one sentence per extension.
    """

    radius_rad_s: float
    source: str = "max_frequency"
    reference_rad_s: dict = field(default_factory=dict)
    initial_radius_rad_s: float = 0.0
    extensions: tuple = ()

    @property
    def guard_rad_s(self) -> float:
        """The guard radius 2 R, 1/s: structural roots below it are followed too."""
        return GUARD_FACTOR * self.radius_rad_s

    def extended(self, lam: complex, why: str) -> "FlutterWindow":
        """The window widened to EXTEND_MARGIN |lambda| for an unfollowed root ``lam``."""
        radius = max(EXTEND_MARGIN * abs(lam), EXTEND_MARGIN * self.radius_rad_s)
        return replace(self, radius_rad_s=float(radius), extensions=self.extensions + (
            f"{why}: followed set widened from {self.radius_rad_s:.4g} to {radius:.4g} 1/s",))

    def describe(self) -> str:
        """One line: the radius and where it comes from."""
        text = f"|lambda| < {self.radius_rad_s:.4g} 1/s, structural roots < {self.guard_rad_s:.4g} 1/s"
        if self.source == "structure" and self.reference_rad_s:
            name, w = max(self.reference_rad_s.items(), key=lambda kv: kv[1])
            text += f" ({WINDOW_FACTOR:g} x the {name}, {w:.4g} rad/s)"
        if self.extensions:
            text += f", widened from {self.initial_radius_rad_s:.4g} 1/s"
        return text

    def to_json(self) -> dict:
        """Radius, guard, source, reference modes, extensions."""
        return {"radius_rad_s": self.radius_rad_s, "guard_rad_s": self.guard_rad_s, "source": self.source,
                "reference_rad_s": dict(self.reference_rad_s),
                "initial_radius_rad_s": self.initial_radius_rad_s, "extensions": list(self.extensions)}


def reference_modes(system: System, max_modes: int = 48) -> dict:
    """The clamped structure's first torsion, second flatwise and first chordwise bending
    frequencies in vacuo about the undeformed state, rad/s.

    The structural block of the pencil at zero density and no wind, gravity and loads (with
    no air the strip loads and their derivatives vanish, so the structure does not see the
    aerodynamic states): its lowest modes by shift-and-invert Arnoldi, each classified by
    the motion that dominates its kinetic energy (:func:`flexbeam.analysis.modes._energy_split`).
    More modes are computed until each reference mode is found or ``max_modes`` is
    reached; a kind not found among them is left out.

    Returns
    -------
    dict
        E.g. ``{"1st torsion": 31.05, "2nd flatwise bending": 14.06, "1st chordwise bending": 31.72}``.
    """
    from .modes import _energy_split, _ordinal

    L = system.layout
    n_s = 12 * L.n_elements + L.node_width * L.n_nodes  # element and node unknowns (= their equations)
    u = np.zeros(L.n_u)
    x = system.initial_state()
    J = system.jacobian(np.zeros_like(x), x, u).tocsc()
    M = (-system.rate_jacobian(u)).tocsc()
    Js, Ms = J[:n_s, :n_s].tocsc(), M[:n_s, :n_s].tocsc()
    lu = spla.splu((Js + 1e-2 * Ms).tocsc())  # shift -0.01: regular also with a root at zero
    op = spla.LinearOperator(Js.shape, matvec=lambda v: lu.solve(Ms @ v), dtype=float)
    v0 = np.random.default_rng(0).standard_normal(n_s)  # fixed: reproducible
    k = 8
    while True:
        kk = min(k, n_s - 2)
        # the frequencies to 1e-8 are plenty for a bound (and half the cost of full accuracy)
        nu, vec = spla.eigs(op, k=kk, which="LM", ncv=min(n_s - 1, 2 * kk + 4), tol=1e-8, v0=v0,
                            maxiter=20 * n_s)
        lam = -1e-2 + 1.0 / nu
        keep = lam.imag > 1e-9 * np.maximum(np.abs(lam), 1.0)  # one of each pair; no rigid-body modes
        lam, vec = lam[keep], vec[:, keep]
        order = np.argsort(np.abs(lam))
        counts: dict[str, int] = {}
        found = {}
        for j in order:
            full = np.zeros(L.n_x, complex)
            full[:n_s] = vec[:, j]
            energy = _energy_split(system, full)
            kind = max(energy, key=energy.get)
            counts[kind] = counts.get(kind, 0) + 1
            for want, nth in REFERENCE_MODES:
                if kind == want and counts[kind] == nth:
                    found[f"{_ordinal(nth)} {_LABELS[want]}"] = float(abs(lam[j]))
        if len(found) == len(REFERENCE_MODES) or k >= min(max_modes, n_s - 2):
            return found
        k = min(2 * k, max_modes, n_s - 2)


def structural_window(system: System) -> FlutterWindow:
    """The default window: R = WINDOW_FACTOR times the highest of :func:`reference_modes`.

    Raises
    ------
    ValueError
        When the structure has no oscillatory mode at all (nothing to derive R from).
    """
    ref = reference_modes(system)
    if not ref:
        raise ValueError("the structure has no torsion, flatwise or chordwise mode to derive the flutter "
                         "window from; give max_frequency")
    radius = WINDOW_FACTOR * max(ref.values())
    return FlutterWindow(radius_rad_s=radius, source="structure", reference_rad_s=ref, initial_radius_rad_s=radius)


def given_window(max_frequency: float) -> FlutterWindow:
    """A window of radius ``max_frequency`` (1/s), as given."""
    return FlutterWindow(radius_rad_s=float(max_frequency), source="max_frequency",
                         initial_radius_rad_s=float(max_frequency))
