"""Flight-dynamic and aeroelastic stability about a trim state.

The free aircraft's residual is linearised about the trim (analytic Jacobians) and the
eigenvalues of J v = lambda (-E) v are computed; infinite ones (algebraic equations) never
appear, and roots faster than ``max_frequency`` are dropped.  Each mode is labelled by where
its motion goes:

* inflow, when the inflow states dominate the eigenvector;
* rigid body, when the velocity field is mostly the rigid motion of the reference node
  (then longitudinal or lateral by its components in body axes: phugoid and short period,
  Dutch roll; real roots: pitch subsidence, roll and spiral);
* elastic otherwise, described by its dominant deformation (flatwise, chordwise bending,
  torsion) and member; oscillatory roots are numbered by frequency per deformation ("elastic:
  2nd flatwise bending (wing)"), real (overdamped) ones are not ("elastic real root: flatwise
  bending (wing)").

Body axes: x forward, z up (the file frame of the undeformed aircraft).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .blas import limited_blas
from .eigen import dense_eig, sparse_eig
from .modes import _dominant_member, _energy_split, _ordinal
from .trim import TrimResult

SPURIOUS = 1e-7  # 1/s: roots below this from the redundancy of three carried axes are dropped


@dataclass(frozen=True, eq=False)
class StabilityMode:
    """One eigenvalue of the linearised aircraft.

    Attributes
    ----------
    eigenvalue : complex
        1/s.
    frequency_rad_s : float
        |lambda|.
    damping_ratio : float
        -Re(lambda) / |lambda|.
    label : str
        E.g. "phugoid", "Dutch roll", "elastic: 1st flatwise bending (wing)", "inflow".
    participation : dict
        Fractions: "rigid", "elastic", "inflow" (of the eigenvector), and "longitudinal",
        "lateral" (of its rigid part).
    vector : ndarray
    """

    eigenvalue: complex
    frequency_rad_s: float
    damping_ratio: float
    label: str
    participation: dict = field(default_factory=dict)
    vector: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __repr__(self) -> str:
        return f"StabilityMode({self.eigenvalue:.5g} 1/s, zeta {self.damping_ratio:.4g}, {self.label!r})"


@dataclass(frozen=True, eq=False)
class StabilityResult:
    """Outcome of :func:`stability`: modes sorted by frequency (Im >= 0 of each pair)."""

    modes: list
    trim: TrimResult

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the kept modes, 1/s."""
        return np.array([m.eigenvalue for m in self.modes])

    def summary(self, max_lines: int = 16) -> str:
        """The roots, inflow ones counted, repeated rigid-body real roots grouped (also the ``repr``).

        Parameters
        ----------
        max_lines : int

        Returns
        -------
        str
        """
        from ..io.text import angle_text

        t = self.trim
        lines = [f"StabilityResult ({t.system.aircraft.name}): {len(self.modes)} roots about the trim at "
                 f"{t.airspeed_m_s:g} m/s (alpha {angle_text(t.angle_of_attack_rad)})"]
        lines += ["  " + line for line in listing(self.modes, max_lines)]
        return "\n".join(lines)

    __repr__ = summary

    def find(self, label: str) -> list:
        """Modes whose label starts with ``label``."""
        return [m for m in self.modes if m.label.startswith(label)]

    def to_json(self) -> dict:
        """The JSON contract of ``flexbeam stability --json``."""
        return {"eigenvalues": [{"real": float(m.eigenvalue.real), "imag": float(m.eigenvalue.imag),
                                 "frequency_rad_s": m.frequency_rad_s, "damping_ratio": m.damping_ratio,
                                 "label": m.label, "participation": m.participation} for m in self.modes]}


def listing(modes, max_lines: int | None = None) -> list[str]:
    """Table lines of stability roots for a terminal: real part, imaginary part, damping, label.

    Inflow roots are counted on one line; real roots with the same label (e.g. several
    "rigid-body lateral real root" or "elastic real root: flatwise bending (wing)") are grouped on
    one line, at the place of the first, showing the least stable real part and the range.

    Parameters
    ----------
    modes : list of StabilityMode, or of (eigenvalue, label) pairs
        E.g. :attr:`StabilityResult.modes` or :meth:`LinearModel.describe_poles`.
    max_lines : int, optional
        Rows of roots at most (the rest are counted).

    Returns
    -------
    list of str
    """
    roots = [(complex(m.eigenvalue), m.label) if hasattr(m, "eigenvalue") else (complex(m[0]), str(m[1]))
             for m in modes]
    rows = [f"{'real [1/s]':>11} {'imag [rad/s]':>13} {'zeta':>8}  label"]
    inflow = [lam for lam, lab in roots if lab == "inflow"]
    groups: dict = {}
    entries = []  # a root, or the list of real roots sharing a label
    for lam, lab in roots:
        if lab == "inflow":
            continue
        if lam.imag == 0 and "real root" in lab:
            if lab not in groups:
                groups[lab] = []
                entries.append(groups[lab])
            groups[lab].append((lam, lab))
        else:
            entries.append((lam, lab))
    shown = entries if max_lines is None else entries[:max_lines]
    for e in shown:
        if isinstance(e, list) and len(e) > 1:
            re_ = sorted(lam.real for lam, _ in e)
            rows.append(f"{re_[-1]:>11.5f} {'':>13} {'':>8}  {e[0][1]} x{len(e)} (real parts "
                        f"{re_[0]:.4g} .. {re_[-1]:.4g} 1/s)")
            continue
        lam, lab = e[0] if isinstance(e, list) else e
        # the damping ratio of a root at the origin (|lambda| below 1e-9 1/s) means nothing
        zeta = f"{-lam.real / abs(lam):>8.4f}" if abs(lam) > 1e-9 else f"{'-':>8}"
        rows.append(f"{lam.real:>11.5f} {lam.imag:>13.5f} {zeta}  {lab}")
    if len(shown) < len(entries):
        rows.append(f"... and {len(entries) - len(shown)} more rows")
    if inflow:
        stable = all(lam.real < 0 for lam in inflow)
        rows.append(f"(+{len(inflow)} inflow roots{', all stable' if stable else ', SOME UNSTABLE'}, "
                    f"|lambda| {min(map(abs, inflow)):.3g} .. {max(map(abs, inflow)):.3g} 1/s)")
    return rows


@limited_blas
def stability(aircraft, trim_result: TrimResult, max_frequency: float = 60.0, method: str = "sparse",
              n: int = 60) -> StabilityResult:
    """Eigenvalues and labelled modes of the aircraft linearised about ``trim_result``.

    Parameters
    ----------
    aircraft : Aircraft or System
        The aircraft that was trimmed (its system is taken from the trim result).
    trim_result : TrimResult
    max_frequency : float
        Leave out roots with |lambda| above this, rad/s.
    method : {"sparse", "dense"}
        The ``n`` roots nearest the origin by shift-and-invert (fast; the flight-dynamic and
        low elastic roots), or the full QZ spectrum.
    n : int
        Number of roots for the sparse method, besides those of the lifting line's convected
        wake rows (slow real roots, one per row state: they are added to ``n``).

    Returns
    -------
    StabilityResult
    """
    s = trim_result.system
    x, u = trim_result.x, trim_result.u
    J = s.jacobian(np.zeros_like(x), x, u)
    M = -s.rate_jacobian(u)
    J = J + _co_moving(trim_result, M)
    n = n + s.layout.n_ll * s.layout.n_wake
    lam, vec = dense_eig(J, M) if method == "dense" else sparse_eig(J, M, n)
    keep = (np.abs(lam) < max_frequency) & (lam.imag >= -1e-9 * np.maximum(np.abs(lam), 1.0))
    if s.directions.n_dir == 3 and not s.clamped:
        # three carried axes: their lengths and angles are conserved and the heading is free,
        # which adds exact zero roots that are not modes of the aircraft (in a turn they turn
        # with it: roots at +-i times the turn rate that move the carried axes alone)
        L = s.layout
        d_cols = L.node_vars()[:, 6:].ravel()
        other = np.ones(L.n_x, bool)
        other[d_cols] = False
        moving = np.linalg.norm(vec[other], axis=0) > 1e-6 * np.linalg.norm(vec, axis=0)
        keep &= (np.abs(lam) > SPURIOUS) & moving
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    parts = _participations(s, trim_result, vec)
    labels = _labels(s, lam, vec, parts)
    modes = [StabilityMode(eigenvalue=complex(l), frequency_rad_s=float(abs(l)),
                           damping_ratio=float(-l.real / abs(l)) if abs(l) > 0 else float("nan"),
                           label=lab, participation=p, vector=v)
             for l, v, p, lab in zip(lam, vec.T, parts, labels)]
    return StabilityResult(modes=modes, trim=trim_result)


def _co_moving(tr: TrimResult, M):
    """The Jacobian's correction that measures the reference node's carried directions from the
    trim's turning ones (zero in an equilibrium).

    In a pull-up (and a turn carrying the three inertial axes) the directions d_k turn at
    d_k' = -Omega x d_k.  A deviation delta d_k = d_k x theta (theta a small rotation of the
    attitude from the trim's) then changes at d_k x theta' + d_k' x theta: in the frozen
    (instantaneous) linearisation the attitude deviation theta is measured from the turning
    reference, as flexbeam.linear.linearize's states are, by J - M T' T^+ on the direction
    columns (T: theta -> delta d, T': its rate, T^+ its pseudo-inverse).
    """
    import scipy.sparse as sp

    from ..structure.rotations import skew

    s = tr.system
    L = s.layout
    xdot = tr.rates()
    nv = L.node_vars()[s.root]
    cols = nv[6:]
    Dd = xdot[cols].reshape(-1, 3)
    if not np.any(Dd):
        return sp.csc_matrix(M.shape)
    D0 = tr.x[cols].reshape(-1, 3)
    G = np.vstack([skew(d) for d in D0])  # theta -> delta d
    Gd = np.vstack([skew(d) for d in Dd])
    C = -(M[:, cols] @ (Gd @ np.linalg.pinv(G)))
    out = sp.lil_matrix(M.shape)
    out[:, cols] = C
    return out.tocsc()


def _participations(s, tr: TrimResult, vec) -> list[dict]:
    """Per eigenvector (columns of ``vec``): the fractions of its kinetic energy in the rigid
    motion of the reference node and in the elastic rest (velocity field in body axes, nodal
    masses), of its size in the inflow states, and of its rigid part in the longitudinal and
    lateral motion (all vectors at once)."""
    L, m = s.layout, s.mesh
    k = vec.shape[1]
    nv = L.node_vars()
    V = np.moveaxis(vec[nv[:, 0:3]], 2, 0)  # (k, nn, 3)
    W = np.moveaxis(vec[nv[:, 3:6]], 2, 0)
    frames = tr.shape.node_frame  # deformed node frames in body axes
    pos = tr.shape.node_pos
    r = s.root
    vb = np.einsum("nij,mnj->mni", frames, V)
    wb = np.einsum("nij,mnj->mni", frames, W)
    v_rig = vb[:, r:r + 1] + np.cross(wb[:, r:r + 1], (pos - pos[r])[None])
    # nodal masses: point masses plus half of each adjacent element
    mass = m.node_mass[:, 0, 0].copy()
    np.add.at(mass, m.elem_nodes[:, 0], 0.5 * m.mass[:, 0, 0] * m.dl)
    np.add.at(mass, m.elem_nodes[:, 1], 0.5 * m.mass[:, 0, 0] * m.dl)
    e_rig = np.sum(mass * np.sum(np.abs(v_rig) ** 2, axis=2), axis=1)
    e_el = np.sum(mass * np.sum(np.abs(vb - v_rig) ** 2, axis=2), axis=1)
    U = tr.airspeed_m_s
    s_struct = np.sqrt(np.sum(np.abs(V) ** 2, axis=(1, 2)) + np.sum(np.abs(W) ** 2, axis=(1, 2)))
    if L.n_strips:  # (the gust-lag states count as inflow)
        own = np.concatenate([L.inflow_vars().ravel()] + ([L.gust_vars().ravel()] if L.n_gust else []))
        s_in = np.sqrt(np.sum(np.abs(vec[own]) ** 2, axis=0)) / max(U, 1.0)
    else:
        s_in = np.zeros(k)
    if L.n_wake:  # the lifting line's wake rows count as inflow (a circulation pi c U alpha per U alpha)
        c = 2.0 * float(np.mean(s.aero.am.strips.b))
        s_in = np.hypot(s_in, np.sqrt(np.sum(np.abs(vec[L.wake_vars().ravel()]) ** 2, axis=0)) / (np.pi * c * max(U, 1.0)))
    tot = np.where(e_rig + e_el != 0, e_rig + e_el, 1.0)
    size = 0.5 * float(np.ptp(m.node_pos, axis=0).max()) or 1.0
    vr, wr = vb[:, r], wb[:, r]
    lon = np.abs(vr[:, 0]) ** 2 + np.abs(vr[:, 2]) ** 2 + (size * np.abs(wr[:, 1])) ** 2
    lat = np.abs(vr[:, 1]) ** 2 + (size * np.abs(wr[:, 0])) ** 2 + (size * np.abs(wr[:, 2])) ** 2
    out = []
    for i in range(k):
        both = s_in[i] + s_struct[i]
        ll = lon[i] + lat[i]
        out.append({"rigid": float(e_rig[i] / tot[i]), "elastic": float(e_el[i] / tot[i]),
                    "inflow": float(s_in[i] ** 2 / (s_in[i] ** 2 + s_struct[i] ** 2)) if both > 0 else 0.0,
                    "longitudinal": float(lon[i] / ll) if ll > 0 else 0.0,
                    "lateral": float(lat[i] / ll) if ll > 0 else 0.0})
    return out


def _labels(s, lam, vec, parts) -> list[str]:
    labels = [""] * len(lam)
    osc = np.abs(lam.imag) > 1e-6 * np.maximum(np.abs(lam), 1e-12)
    long_osc, long_real, lat_osc, lat_real = [], [], [], []
    counters: dict = {}
    for i, p in enumerate(parts):
        if p["inflow"] > 0.5:
            labels[i] = "inflow"
        elif p["rigid"] >= 0.5:
            lon = p["longitudinal"] >= 0.5
            {(True, True): long_osc, (True, False): long_real, (False, True): lat_osc,
             (False, False): lat_real}[(lon, bool(osc[i]))].append(i)
        else:
            energy = _energy_split(s, vec[:, i])
            dom = max(energy, key=energy.get)
            name = {"axial": "axial", "chordwise": "chordwise bending", "flatwise": "flatwise bending",
                    "torsion": "torsion"}[dom]
            member = _dominant_member(s, vec[:, i])
            if not osc[i]:
                # an overdamped (real) root: its eigenvector says which deformation dominates,
                # not that it is the n-th vibration mode, so it gets no ordinal and is not counted
                labels[i] = f"elastic real root: {name} ({member})"
                continue
            counters[dom] = counters.get(dom, 0) + 1
            labels[i] = f"elastic: {_ordinal(counters[dom])} {name} ({member})"

    def name(group, canonical, other):
        for j, i in enumerate(sorted(group, key=lambda i: abs(lam[i]))):
            labels[i] = canonical[j] if j < len(canonical) else other

    name(long_osc, ["phugoid", "short period"], "rigid-body longitudinal oscillation")
    name(long_real, [], "rigid-body longitudinal real root")
    name(lat_osc, ["Dutch roll"], "rigid-body lateral oscillation")
    name(lat_real, ["spiral", "roll"] if len(lat_real) > 1 else ["roll"], "rigid-body lateral real root")
    return labels
