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

from collections import deque
from dataclasses import dataclass

import numpy as np

from ..structure.rotations import rotvec_exp, rotvec_exp_integral
from ..system.kernels import walk_tree
from ..system.system import System

E1 = np.array([1.0, 0.0, 0.0])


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


def _traversal(system: System):
    """Elements in breadth-first order from the boundary node, and whether each is walked from
    its start to its end (cached on the system: it depends on the mesh only)."""
    cached = getattr(system, "_shape_walk", None)
    if cached is not None:
        return cached
    m = system.mesh
    adj: list[list[int]] = [[] for _ in range(m.n_nodes)]
    for e, (a, b) in enumerate(m.elem_nodes):
        adj[a].append(e)
        adj[b].append(e)
    done = np.zeros(m.n_elements, dtype=bool)
    order, forward = [], []
    queue = deque([system.root])
    while queue:
        n = queue.popleft()
        for e in adj[n]:
            if done[e]:
                continue
            done[e] = True
            a, b = m.elem_nodes[e]
            order.append(e)
            forward.append(n == a)
            queue.append(b if n == a else a)
    walk = (np.array(order, dtype=np.int64), np.array(forward, dtype=np.bool_))
    system._shape_walk = walk
    return walk


def recover_shape(system: System, x: np.ndarray) -> Shape:
    """Integrate the strains of state ``x`` from the boundary node over the whole structure."""
    m = system.mesh
    gam, kap = element_strains(system, np.real(x))
    K = m.k + kap
    rot = np.ascontiguousarray(rotvec_exp(K, m.dl))
    step = np.ascontiguousarray(np.einsum("eij,ej->ei", rotvec_exp_integral(K, m.dl), E1 + gam))
    pos = np.full((m.n_nodes, 3), np.nan)
    frame = np.full((m.n_nodes, 3, 3), np.nan)
    cs = np.empty((m.n_elements, 3, 3))
    ce = np.empty((m.n_elements, 3, 3))
    root = system.root
    pos[root] = m.node_pos[root]
    frame[root] = m.node_frame[root]
    order, forward = _traversal(system)
    walk_tree(order, forward, m.elem_nodes.astype(np.int64), np.ascontiguousarray(m.T), rot, step, pos, frame, cs, ce)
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
