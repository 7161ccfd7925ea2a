"""Nonlinear static equilibrium: R(0, x, u) = 0 by Newton with sparse LU and load stepping.

A clamped structure is solved as it is.  A free structure has no static equilibrium of its
own (its rigid-body velocities are undetermined and unbalanced loads accelerate it), so it
is solved *supported at its reference node*; the support reaction is reported and is zero
when the loads are self-equilibrated.  Flight equilibrium of a free aircraft is trim.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..aero.data import Aerodynamics
from ..errors import ConvergenceError
from ..model.aircraft import Aircraft, Boundary
from ..engine.system import System
from ..system.setup import SystemSetup
from .newton import continuation, newton
from .shape import Shape, member_view, recover_shape


@dataclass(frozen=True, eq=False)
class MemberState:
    """One member's nodes in a solution.

    Attributes
    ----------
    positions : ndarray (n, 3)
        Deformed node positions, file frame, m.
    frames : ndarray (n, 3, 3)
        Local beam frames C^{iB} at the nodes (columns b1, b2, b3 in the file frame).
    forces, moments : ndarray (n, 3)
        Internal force (N) and moment (N m) measures in the local beam frame.
    twist : ndarray (n,)
        Elastic twist at the nodes, rad: the b1 component of the rotation vector of
        C_0^T C, the rotation from the undeformed frame C_0 to the deformed one C in the
        undeformed beam frame (exactly the twist angle for a pure twist; positive nose-up
        for a wing whose b1 points to starboard).
    """

    positions: np.ndarray
    frames: np.ndarray
    forces: np.ndarray
    moments: np.ndarray
    twist: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def __repr__(self) -> str:
        return f"MemberState({len(self.positions)} nodes: .positions, .frames, .twist, .forces, .moments)"


@dataclass(frozen=True, eq=False)
class StaticResult:
    """Outcome of :func:`solve_static`.

    Attributes
    ----------
    converged : bool
    iterations : int
        Newton iterations over all load steps.
    load_steps : list of float
        Load factors at which equilibrium was reached, ending at 1.0.
    residual_norm : float
        Scaled infinity norm of the final residual.
    residual_history : list of float
    x : ndarray
        The state vector (see :mod:`flexbeam.structure.state`).
    u : ndarray
        The inputs used (gravity factor and load components).
    system : System
        The system solved (for a free structure, the one supported at the reference node).
    shape : Shape
    members : dict of str -> MemberState
    reaction : ndarray (6,)
        Support force (N) and moment (N m) in the boundary node's frame.
    supported : bool
        True if a free structure was solved supported at its reference node.
    """

    converged: bool
    iterations: int
    load_steps: list[float]
    residual_norm: float
    residual_history: list[float]
    x: np.ndarray
    u: np.ndarray
    system: System
    shape: Shape
    members: dict[str, MemberState] = field(default_factory=dict)
    reaction: np.ndarray = field(default_factory=lambda: np.zeros(6))
    supported: bool = False

    def summary(self) -> str:
        """A few lines of the key numbers (also the ``repr``); the full data stay in the attributes.

        Returns
        -------
        str
        """
        mesh = self.system.mesh
        r = self.reaction
        lines = [f"StaticResult ({self.system.aircraft.name}): {'converged' if self.converged else 'NOT converged'} "
                 f"in {self.iterations} Newton iterations over {len(self.load_steps)} load steps, residual "
                 f"{self.residual_norm:.2e}",
                 f"  {'support' if self.supported else 'root'} reaction F = {np.round(r[:3], 3).tolist()} N, "
                 f"M = {np.round(r[3:], 3).tolist()} N m (boundary node frame)"]
        for name, ms in list(self.members.items())[:6]:
            d = np.linalg.norm(ms.positions - mesh.node_pos[mesh.member_nodes[name]], axis=1)
            k = int(np.argmax(d))
            tip = self.tip_node(name)
            lines.append(f"  {name}: largest displacement {d[k]:.4g} m at node {k + 1} of {len(d)}, "
                         f"tip twist {ms.twist[tip]:.4g} rad (node {tip + 1})")
        if len(self.members) > 6:
            lines.append(f"  ... and {len(self.members) - 6} more members")
        lines.append("  full data in .x, .u, .shape, .members, .residual_history")
        return "\n".join(lines)

    __repr__ = summary

    def tip_node(self, member: str) -> int:
        """The index (0-based) of the member's end node farther from the boundary node, in
        the undeformed structure: the tip of a wing clamped (or supported) at its root."""
        mesh = self.system.mesh
        nodes = mesh.member_nodes[member]
        root = mesh.node_pos[self.system.root]
        ends = (0, len(nodes) - 1)
        return max(ends, key=lambda k: float(np.linalg.norm(mesh.node_pos[nodes[k]] - root)))

    def to_json(self) -> dict:
        """The JSON contract of ``flexbeam static --json`` (``frame_convention`` states the
        frames' and the twist's)."""
        return {
            "converged": bool(self.converged),
            "iterations": int(self.iterations),
            "frame_convention": FRAME_CONVENTION,
            "members": {
                name: {"positions_m": ms.positions.tolist(), "frames": ms.frames.tolist(),
                       "twist_rad": ms.twist.tolist(), "tip_node": self.tip_node(name) + 1,
                       "forces_N": ms.forces.tolist(), "moments_Nm": ms.moments.tolist()}
                for name, ms in self.members.items()
            },
            "reaction": {"force_N": self.reaction[:3].tolist(), "moment_Nm": self.reaction[3:].tolist()},
            "supported_at_reference_node": bool(self.supported),
        }


def static_system(aircraft: Aircraft) -> System:
    """The system static analysis solves.

    A clamped structure as it is (with its wind-tunnel airflow if it has aerodynamics); a free
    aircraft supported at its reference node in still air, so without its aerodynamics.
    """
    b = aircraft.boundary
    if b.kind == "free":
        return System(replace(aircraft, aero=Aerodynamics()), boundary=Boundary("clamped", b.at))
    return System.of(aircraft)


def solve_static(aircraft: Aircraft | System, *, load_factor: float = 1.0, u: np.ndarray | None = None,
                 x0: np.ndarray | None = None, tol: float = 1e-10, max_iter: int = 25,
                 min_step: float = 1.0 / 1024, verbose: bool = False) -> StaticResult:
    """Nonlinear static equilibrium under gravity and the applied loads.

    Tries the full load in one Newton solve; if that fails, steps the load factor from the
    last converged value with halved increments (continuation), growing the increment
    again after successes.

    Parameters
    ----------
    aircraft : Aircraft or System
        The model (a System is used as it is).
    load_factor : float
        Multiplies gravity and every applied load.
    u : ndarray, optional
        Inputs (gravity factor and load components, see :mod:`flexbeam.structure.state`); default:
        the model's own loads with gravity factor 1, times ``load_factor``.
    x0 : ndarray, optional
        Initial guess at full load; default the undeformed state.
    tol : float
        Scaled residual tolerance.
    max_iter : int
        Newton iterations per load step.
    min_step : float
        Smallest load increment before giving up.
    verbose : bool
        Print progress per load step.

    Returns
    -------
    StaticResult

    Raises
    ------
    ConvergenceError
        With the residual history and the load factor reached.
    """
    system = aircraft if isinstance(aircraft, SystemSetup) else static_system(aircraft)
    u_full = system.default_inputs(load_factor) if u is None else np.asarray(u, dtype=float)
    x_scale, r_scale = system.scales(u_full)
    xdot0 = np.zeros(system.layout.n_x)

    def solve_at(lam, start):
        ul = lam * u_full
        return newton(lambda x: system.residual(xdot0, x, ul), lambda x: system.jacobian(xdot0, x, ul),
                      start, r_scale=r_scale, x_scale=x_scale, tol=tol, max_iter=max_iter)

    history: list[float] = []
    iterations = 0
    if x0 is not None:
        out = solve_at(1.0, x0)
        history += out.residual_history
        iterations += out.iterations
        if out.converged:
            return _result(system, out.x, u_full, iterations, [1.0], history)
    path = continuation(solve_at, system.initial_state(), min_step=min_step, verbose=verbose)
    history += path.residual_history
    iterations += path.iterations
    if not path.complete:
        lam = path.steps[-1] if path.steps else 0.0
        at, reason = path.failures[-1]
        raise ConvergenceError(
            f"static solve failed at load factor {at:.4g} after reaching {lam:.4g} with steps down to "
            f"{at - lam:.3g} ({reason}). Try a finer mesh, smaller loads, or check that the structure is "
            f"supported.", residual_history=history, load_factor=lam)
    x, steps = path.x, path.steps
    return _result(system, x, u_full, iterations, steps, history)


FRAME_CONVENTION = ("frames[k] is the rotation matrix C^iB of the beam frame at node k (1-based node k+1): "
                    "its columns are b1 (along the member, first to last node), b2 and b3 in the file frame, "
                    "frames[k][i][j] the file-frame component i of b(j+1), so that v_file = C v_beam; "
                    "twist_rad[k] is the b1 component of the rotation vector of C0^T C (C0 undeformed), rad")


def _twist(C0: np.ndarray, C: np.ndarray) -> np.ndarray:
    """The b1 component of the rotation vector of C0^T C per node (rad)."""
    from scipy.spatial.transform import Rotation

    rel = np.einsum("nji,njk->nik", C0, C)
    return Rotation.from_matrix(rel).as_rotvec()[:, 0]


def _result(system: System, x, u, iterations, steps, history) -> StaticResult:
    shape = recover_shape(system, x)
    view = member_view(system, x, shape)
    mesh = system.mesh
    members = {}
    for k, v in view.items():
        elems = mesh.member_elements[k]
        C0 = np.concatenate([mesh.C_start[elems], mesh.C_end[elems[-1:]]])
        members[k] = MemberState(**v, twist=_twist(C0, v["frames"]))
    return StaticResult(converged=True, iterations=iterations, load_steps=steps,
                        residual_norm=history[-1] if history else 0.0, residual_history=history, x=x,
                        u=u, system=system, shape=shape, members=members,
                        reaction=system.reaction(x, u),
                        supported=system.aircraft.boundary.kind == "free")
