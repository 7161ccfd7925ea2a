"""Deformed shape recovery: node positions and orientations from the intrinsic strains.

The intrinsic unknowns carry no displacement or rotation.  Positions and orientations
follow from r' = C^{iB} (e1 + gamma) and (C^{iB})' = C^{iB} K~ (Hodges 2003, docs/references.md),
integrated exactly over each element of constant strain and curvature:
C(s + dl) = C(s) expm(K~ dl) and r(s + dl) = r(s) + C(s) int_0^dl expm(K~ s) ds (e1 + gamma).
The integration starts at the boundary node (clamped or reference node), which keeps its
undeformed position and orientation, and walks the tree of elements.

All positions and orientation matrices (C^{iB}, columns b1 b2 b3) are in the file frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..engine.system import System

@dataclass(frozen=True, eq=False)
class Shape:
    """Deformed geometry of every global node.

    Attributes
    ----------
    node_pos : ndarray (N, 3)
        Deformed node positions, file frame, m.
    node_frame : ndarray (N, 3, 3)
        Deformed node-frame orientations C^{iB}.
    elem_start, elem_end : ndarray (E, 3, 3)
        Deformed orientation of every element's start and end frames.
    """

    node_pos: np.ndarray
    node_frame: np.ndarray
    elem_start: np.ndarray
    elem_end: np.ndarray


def element_strains(system: System, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Element force strains gamma (E, 3) and elastic curvatures kappa (E, 3)."""
    L, m = system.layout, system.mesh
    Fa, Ma, Fb, Mb, *_ = L.split(x)
    X = 0.5 * np.concatenate([Fa + Fb, Ma + Mb], axis=1)
    s = np.einsum("eij,ej->ei", m.compliance, X)
    return s[:, 0:3], s[:, 3:6]


def recover_shape(system: System, x: np.ndarray) -> Shape:
    """Integrate the strains of state ``x`` from the boundary node over the whole structure
    (evaluated by the system: the compiled engine's ``fb_shape_recover``, or the numpy
    reference's walk)."""
    pos, frame, cs, ce = system.shape_arrays(np.real(x))
    return Shape(node_pos=pos, node_frame=frame, elem_start=cs, elem_end=ce)


def member_view(system: System, x: np.ndarray, shape: Shape) -> dict[str, dict[str, np.ndarray]]:
    """Per-member node arrays: positions, local frames, internal forces and moments.

    Returns
    -------
    dict
        ``{name: {"positions": (n, 3), "frames": (n, 3, 3), "forces": (n, 3),
        "moments": (n, 3)}}`` with n the member's node count.  Forces and moments are the
        internal force and moment measures F, M (N, N m) in the member's local beam frame at
        each node (the value at the start of the element that begins there; at the last node,
        the end of the last element).
    """
    L, m = system.layout, system.mesh
    Fa, Ma, Fb, Mb, *_ = L.split(x)
    out = {}
    for name, elems in m.member_elements.items():
        nodes = m.member_nodes[name]
        frames = np.concatenate([shape.elem_start[elems], shape.elem_end[elems[-1:]]])
        out[name] = {
            "positions": shape.node_pos[nodes],
            "frames": frames,
            "forces": np.concatenate([Fa[elems], Fb[elems[-1:]]]),
            "moments": np.concatenate([Ma[elems], Mb[elems[-1:]]]),
        }
    return out
