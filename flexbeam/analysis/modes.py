"""Modal analysis: the generalised eigenproblem of the linearised system.

Linearising R(xdot, x, u) = 0 about a state x0 gives E dxdot + J dx = 0 with
J = dR/dx and E = dR/dxdot, so modes exp(lambda t) v solve J v = lambda (-E) v.  The
intrinsic equations are first order: an undamped structure gives lambda = +-i omega, and
every rigid-body degree of freedom of a free structure one lambda = 0 (a constant rigid
velocity).  Algebraic equations give infinite eigenvalues, which shift-and-invert never
returns (or, in the dense method, are dropped).

Mode shapes are reported as displacement amplitudes u = C V / lambda and rotation
amplitudes theta = C Omega / lambda at the nodes, in the file frame (for a rigid-body mode,
the velocity field itself), normalised so that the largest of the displacements and the
rotations times a tenth of the structure's size is 1.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.aircraft import Aircraft
from ..engine.system import System
from ..system.setup import SystemSetup
from .blas import limited_blas
from .eigen import dense_eig, sparse_eig
from .static import StaticResult

RIGID_TOL = 1e-5  # rad/s: |lambda| below which an eigenvalue counts as a rigid-body mode


@dataclass(frozen=True, eq=False)
class Mode:
    """One mode.

    Attributes
    ----------
    eigenvalue : complex
        lambda, 1/s.
    frequency_rad_s : float
        Undamped natural frequency |lambda|, rad/s (about 0 for rigid-body modes).
    damping_ratio : float
        -Re(lambda) / |lambda| (0 for a structure without damping; nan for rigid-body modes).
    kind : str
        "rigid-body" or "elastic".
    description : str
        E.g. "1st flatwise bending (wing)".
    shapes : dict of str -> dict
        Per member: "displacement" (n, 3) and "rotation" (n, 3) complex amplitudes, file frame.
    energy : dict of str -> float
        Fractions of the modal kinetic energy in axial, chordwise, flatwise and torsion motion.
    vector : ndarray
        The eigenvector in the state layout.
    """

    eigenvalue: complex
    frequency_rad_s: float
    damping_ratio: float
    kind: str
    description: str
    shapes: dict = field(default_factory=dict)
    energy: dict = field(default_factory=dict)
    vector: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __repr__(self) -> str:
        return f"Mode({self.frequency_rad_s:.6g} rad/s, {self.kind}, {self.description!r})"


@dataclass(frozen=True, eq=False)
class ModalResult:
    """Outcome of :func:`modes`.

    Attributes
    ----------
    modes : list of Mode
        Ascending frequency, rigid-body modes first.
    system : System
        The linearised system.
    x0 : ndarray
        The state linearised about.
    """

    modes: list[Mode]
    system: System
    x0: np.ndarray

    @property
    def frequencies_rad_s(self) -> np.ndarray:
        """Natural frequencies, rad/s, ascending."""
        return np.array([m.frequency_rad_s for m in self.modes])

    @property
    def n_rigid(self) -> int:
        """Number of rigid-body modes found."""
        return sum(m.kind == "rigid-body" for m in self.modes)

    def summary(self, max_lines: int = 12) -> str:
        """The modes, one line each up to ``max_lines`` (also the ``repr``).

        Parameters
        ----------
        max_lines : int

        Returns
        -------
        str
        """
        lines = [f"ModalResult ({self.system.aircraft.name}): {len(self.modes)} modes, {self.n_rigid} rigid-body",
                 f"  {'#':>3} {'omega [rad/s]':>14} {'f [Hz]':>10}  description"]
        for i, m in enumerate(self.modes[:max_lines], 1):
            lines.append(f"  {i:>3} {m.frequency_rad_s:>14.5g} {m.frequency_rad_s / (2 * np.pi):>10.4g}  "
                         f"{m.description}")
        if len(self.modes) > max_lines:
            lines.append(f"  ... and {len(self.modes) - max_lines} more in .modes")
        return "\n".join(lines)

    __repr__ = summary

    def to_json(self) -> dict:
        """The JSON contract of ``flexbeam modes --json``."""
        return {
            "frequencies_rad_s": [float(m.frequency_rad_s) for m in self.modes],
            "modes": [{"frequency_rad_s": float(m.frequency_rad_s), "frequency_Hz":
                       float(m.frequency_rad_s / (2 * np.pi)), "kind": m.kind,
                       "description": m.description, "energy": m.energy} for m in self.modes],
        }


@limited_blas
def modes(aircraft: Aircraft | System, n: int = 10, about: StaticResult | np.ndarray | None = None,
          method: str = "sparse", shift: float | None = None) -> ModalResult:
    """Natural frequencies and mode shapes.

    Parameters
    ----------
    aircraft : Aircraft or System
    n : int
        Number of modes (rigid-body modes of a free structure included).
    about : StaticResult or ndarray, optional
        None: free vibration of the undeformed, unloaded structure (gravity and applied loads
        left out).  A StaticResult (or a state vector): linearise about that loaded state,
        with the stiffening/softening of its loads.
    method : {"sparse", "dense"}
        Shift-and-invert Arnoldi on the sparse pencil (fast), or the full QZ spectrum.
    shift : float, optional
        Real shift for shift-and-invert, 1/s; default a small negative value so that
        rigid-body modes (lambda = 0) do not make the shifted matrix singular.

    Returns
    -------
    ModalResult
    """
    if isinstance(about, StaticResult):
        system, x0, u = about.system, about.x, about.u
    elif about is not None:
        system = aircraft if isinstance(aircraft, SystemSetup) else System.of(aircraft)
        x0, u = np.asarray(about, dtype=float), system.default_inputs()
    else:
        base = aircraft if isinstance(aircraft, SystemSetup) else System.of(aircraft)
        system = base.stripped()
        x0, u = system.initial_state(), system.default_inputs()
    if n < 1:
        raise ValueError(f"n must be a positive number of modes, got {n}")
    J = system.jacobian(np.zeros_like(x0), x0, u).tocsc()
    M = (-system.rate_jacobian(u)).tocsc()
    lam, vec = (dense_eig(J, M) if method == "dense" else sparse_eig(J, M, 2 * n + 8, shift))
    return ModalResult(modes=_make_modes(system, lam, vec, n), system=system, x0=x0)


def _make_modes(system: System, lam, vec, n):
    lam, vec = _one_of_each_pair(lam, vec)
    rigid = np.abs(lam) < RIGID_TOL
    order = np.lexsort((np.abs(lam), ~rigid))
    out, counters = [], {}
    for i in order[:n]:
        l, v = lam[i], vec[:, i]
        energy = _energy_split(system, v)
        if rigid[i]:
            kind, desc, freq, zeta = "rigid-body", "rigid-body mode", 0.0, float("nan")
        else:
            kind = "elastic"
            freq = float(abs(l))
            zeta = float(-l.real / abs(l))
            dom = max(energy, key=energy.get)
            counters[dom] = counters.get(dom, 0) + 1
            member = _dominant_member(system, v)
            label = {"axial": "axial", "chordwise": "chordwise bending", "flatwise": "flatwise bending",
                     "torsion": "torsion"}[dom]
            desc = f"{_ordinal(counters[dom])} {label}"
            if len(system.aircraft.members) > 1:
                desc += f" ({member})"
        out.append(Mode(eigenvalue=complex(l), frequency_rad_s=freq, damping_ratio=zeta, kind=kind,
                        description=desc, shapes=_shapes(system, v, l, rigid[i]), energy=energy,
                        vector=v))
    return out


def _one_of_each_pair(lam, vec):
    """Keep one eigenvalue of each complex-conjugate pair (the one with Im > 0).

    An eigenvalue with Im < 0 whose partner was not returned (Arnoldi may split a pair at
    the edge of the requested count) is kept as its conjugate, with the conjugate vector.
    Repeated frequencies of distinct modes are preserved (pairs are matched one to one).
    """
    tol = 1e-7 * np.maximum(np.abs(lam), 1.0)
    real = np.abs(lam.imag) <= tol
    pos = list(np.nonzero(~real & (lam.imag > 0))[0])
    used = set()
    keep = list(np.nonzero(real)[0]) + pos
    out_lam, out_vec = list(lam[keep]), [vec[:, i] for i in keep]
    for j in np.nonzero(~real & (lam.imag < 0))[0]:
        match = [i for i in pos if i not in used and abs(lam[i] - np.conj(lam[j])) <= tol[j]]
        if match:
            used.add(match[0])
        else:
            out_lam.append(np.conj(lam[j]))
            out_vec.append(np.conj(vec[:, j]))
    return np.array(out_lam), np.array(out_vec).T


def _element_velocities(system: System, v):
    L, m = system.layout, system.mesh
    *_, V, W, _D = L.split(v)
    a, b = m.elem_nodes[:, 0], m.elem_nodes[:, 1]
    Vm = 0.5 * (np.einsum("eij,ej->ei", m.T[:, 0], V[a]) + np.einsum("eij,ej->ei", m.T[:, 1], V[b]))
    Wm = 0.5 * (np.einsum("eij,ej->ei", m.T[:, 0], W[a]) + np.einsum("eij,ej->ei", m.T[:, 1], W[b]))
    return Vm, Wm, V, W


def _energy_split(system: System, v) -> dict:
    """Kinetic-energy fractions by motion type (diagonal mass terms, element and point masses)."""
    m = system.mesh
    Vm, Wm, V, W = _element_velocities(system, v)
    mu = m.mass[:, 0, 0] * m.dl
    inert = np.diagonal(m.mass[:, 3:6, 3:6], axis1=1, axis2=2) * m.dl[:, None]
    nmu = m.node_mass[:, 0, 0]
    ninert = np.diagonal(m.node_mass[:, 3:6, 3:6], axis1=1, axis2=2)
    a2, w2 = np.abs(Vm) ** 2, np.abs(Wm) ** 2
    na2, nw2 = np.abs(V) ** 2, np.abs(W) ** 2
    e = {
        "axial": np.sum(mu * a2[:, 0]) + np.sum(nmu * na2[:, 0]),
        "chordwise": np.sum(mu * a2[:, 1] + inert[:, 2] * w2[:, 2]) + np.sum(nmu * na2[:, 1] + ninert[:, 2] * nw2[:, 2]),
        "flatwise": np.sum(mu * a2[:, 2] + inert[:, 1] * w2[:, 1]) + np.sum(nmu * na2[:, 2] + ninert[:, 1] * nw2[:, 1]),
        "torsion": np.sum(inert[:, 0] * w2[:, 0]) + np.sum(ninert[:, 0] * nw2[:, 0]),
    }
    total = sum(e.values()) or 1.0
    return {k: float(val / total) for k, val in e.items()}


def _dominant_member(system: System, v) -> str:
    m = system.mesh
    Vm, Wm, *_ = _element_velocities(system, v)
    ke = m.dl * (m.mass[:, 0, 0] * np.sum(np.abs(Vm) ** 2, axis=1)
                 + np.einsum("eii,ei->e", m.mass[:, 3:6, 3:6], np.abs(Wm) ** 2))
    per = {name: float(ke[idx].sum()) for name, idx in m.member_elements.items()}
    return max(per, key=per.get)


def _shapes(system: System, v, lam, rigid) -> dict:
    m = system.mesh
    *_, V, W, _D = system.layout.split(v)
    div = 1.0 if rigid else lam
    disp = np.einsum("nij,nj->ni", m.node_frame, V) / div
    rot = np.einsum("nij,nj->ni", m.node_frame, W) / div
    # normalise by the larger of displacement and rotation times a tenth of the size, so that
    # torsion modes (no reference-line displacement) are scaled by their rotation
    arm = 0.1 * max(float(np.ptp(m.node_pos, axis=0).max()), 1e-9)
    both = np.concatenate([disp, rot * arm], axis=1)
    big = np.unravel_index(np.argmax(np.abs(both)), both.shape)
    norm = both[big] if abs(both[big]) > 0 else 1.0
    disp, rot = disp / norm, rot / norm
    return {name: {"displacement": disp[nodes], "rotation": rot[nodes]}
            for name, nodes in m.member_nodes.items()}


def _ordinal(k: int) -> str:
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"
