"""Discretisation of an :class:`~flexbeam.model.aircraft.Aircraft` into elements and common nodes.

Members are cut into elements of constant section and constant initial twist/curvature k.
Nodes shared by several members through joints become one *global node*.  Every element
end has its own beam frame; every global node has a *node frame*, the frame of the first
element end attached to it (member order, then element order: the "main beam" of the
seed's Eq. 8).  ``T[e, 0]`` and ``T[e, 1]`` rotate node-frame measures into the frames of
element e's start and end: ``V_end = T @ V_node``.  Slope discontinuities (polyline kinks)
and joint orientations C^{B1B2} are both expressed by these constant matrices.

Frames: ``C_start``, ``C_end`` and ``node_frame`` are C^{iB} (columns b1, b2, b3 in the file
frame).  Positions are in the file frame, m.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..model.aircraft import Aircraft, Arc, Member, NodeRef, Polyline, _mass_matrix
from ..model.unionfind import UnionFind
from .rotations import frame_from, rotvec_exp, rotvec_exp_integral


@dataclass(frozen=True, eq=False)
class Mesh:
    """Elements, global nodes and constant frame data of a discretised structure.

    Attributes
    ----------
    n_elements, n_nodes : int
    elem_nodes : ndarray (E, 2) of int
        Global start and end node of every element.
    elem_member : ndarray (E,) of int
        Index of the member each element belongs to.
    dl : ndarray (E,)
        Element lengths, m.
    k : ndarray (E, 3)
        Initial twist and curvature in the element frame, 1/m.
    C_start, C_end : ndarray (E, 3, 3)
        C^{iB} of the element's start and end frames (undeformed).
    T : ndarray (E, 2, 3, 3)
        Node frame -> element end frame rotations.
    compliance, mass : ndarray (E, 6, 6)
        Section flexibility and mass matrices.
    node_pos : ndarray (N, 3)
        Undeformed node positions, file frame, m.
    node_frame : ndarray (N, 3, 3)
        C^{iB} of the node frames (undeformed).
    node_mass : ndarray (N, 6, 6)
        Point-mass matrices about the node, in the node frame.
    member_nodes, member_elements : dict str -> ndarray of int
        Global node / element indices of each member, in member order.
    """

    n_elements: int
    n_nodes: int
    elem_nodes: np.ndarray
    elem_member: np.ndarray
    dl: np.ndarray
    k: np.ndarray
    C_start: np.ndarray
    C_end: np.ndarray
    T: np.ndarray
    compliance: np.ndarray
    mass: np.ndarray
    node_pos: np.ndarray
    node_frame: np.ndarray
    node_mass: np.ndarray
    member_nodes: dict
    member_elements: dict

    def node(self, ref: NodeRef) -> int:
        """Global index of a member node (1-based ``ref.node``)."""
        return int(self.member_nodes[ref.member][ref.node - 1])


def _member_elements(m: Member):
    """Yield (C_start, k, dl, section, start position) for the elements of a member."""
    g = m.geometry
    if isinstance(g, Polyline):
        pts = np.asarray(g.points, dtype=float)
        for s, n in enumerate(g.elements):
            d = pts[s + 1] - pts[s]
            length = float(np.linalg.norm(d))
            dl = length / n
            th0, th1 = float(g.twist[s]), float(g.twist[s + 1])
            k = np.array([(th1 - th0) / length, 0.0, 0.0])
            for j in range(n):
                frac = j / n
                C = frame_from(d, m.normal, th0 + (th1 - th0) * frac)
                yield C, k, dl, m.sections[s], pts[s] + frac * d
    else:
        assert isinstance(g, Arc)
        k = np.asarray(g.curvature, dtype=float)
        dl = g.length / g.elements
        C = frame_from(g.tangent, m.normal, g.twist)
        r = np.asarray(g.start, dtype=float)
        step_rot = rotvec_exp(k, dl)
        step_pos = rotvec_exp_integral(k, dl)[:, 0]
        for _ in range(g.elements):
            yield C, k, dl, m.sections[0], r
            r = r + C @ step_pos
            C = C @ step_rot


def build_mesh(ac: Aircraft) -> Mesh:
    """Discretise a validated aircraft into a :class:`Mesh`.

    Raises
    ------
    ConfigError
        If nodes joined by a joint are not at the same position.
    """
    # Global node ids: union of (member, node) pairs joined by joints.
    sets = UnionFind()
    for j in ac.joints:
        for r in j.nodes[1:]:
            sets.union((j.nodes[0].member, j.nodes[0].node), (r.member, r.node))
    find = sets.find

    node_id: dict[tuple[str, int], int] = {}
    member_nodes, member_elements = {}, {}
    C_s, C_e, ks, dls, comp, mass, emember, enodes = [], [], [], [], [], [], [], []
    pos: list[np.ndarray] = []
    frame: list[np.ndarray] = []

    def gid(member: str, node: int, position: np.ndarray, C: np.ndarray) -> int:
        root = find((member, node))
        if root not in node_id:
            node_id[root] = len(pos)
            pos.append(position)
            frame.append(C)
        return node_id[root]

    for mi, m in enumerate(ac.members):
        nodes, elems = [], []
        prev = None
        for local, (C, k, dl, sec, r0) in enumerate(_member_elements(m)):
            Cend = C @ rotvec_exp(k, dl)
            r1 = r0 + C @ rotvec_exp_integral(k, dl)[:, 0]
            a = prev if prev is not None else gid(m.name, local + 1, r0, C)
            b = gid(m.name, local + 2, r1, Cend)
            if local == 0:
                nodes.append(a)
            nodes.append(b)
            elems.append(len(dls))
            C_s.append(C), C_e.append(Cend), ks.append(k), dls.append(dl)
            comp.append(sec.compliance), mass.append(sec.mass_matrix)
            emember.append(mi), enodes.append((a, b))
            prev = b
        member_nodes[m.name] = np.array(nodes)
        member_elements[m.name] = np.array(elems)

    node_pos = np.array(pos)
    node_frame = np.array(frame)
    C_start, C_end = np.array(C_s), np.array(C_e)
    elem_nodes = np.array(enodes, dtype=int)

    # Check that joined nodes coincide (each member computes its own node positions).
    scale = max(1.0, float(np.ptp(node_pos, axis=0).max()) if len(node_pos) > 1 else 1.0)
    for ji, j in enumerate(ac.joints):
        p0 = None
        for r in j.nodes:
            m = ac.member(r.member)
            loc = _member_node_position(m, r.node)
            if p0 is None:
                p0 = loc
            elif np.linalg.norm(loc - p0) > 1e-6 * scale:
                raise ConfigError(f"joint {j.name!r}: node {r} is at {np.round(loc, 6).tolist()} m but "
                                  f"{j.nodes[0]} is at {np.round(p0, 6).tolist()} m",
                                  source=ac.source, key=f"joints[{ji}].nodes",
                                  hint="joined nodes must be at the same position")

    T = np.empty((len(dls), 2, 3, 3))
    T[:, 0] = np.einsum("eji,ejk->eik", C_start, node_frame[elem_nodes[:, 0]])
    T[:, 1] = np.einsum("eji,ejk->eik", C_end, node_frame[elem_nodes[:, 1]])

    mass_el = np.array(mass)
    node_mass = np.zeros((len(pos), 6, 6))
    alpha = float(ac.mass_lumping)
    if alpha > 0.0:
        # half of the lumped share of each element to each end, rotated into the node frame
        for side in (0, 1):
            R = np.zeros((len(dls), 6, 6))
            R[:, 0:3, 0:3] = T[:, side]
            R[:, 3:6, 3:6] = T[:, side]
            share = 0.5 * alpha * np.array(dls)[:, None, None] * mass_el
            np.add.at(node_mass, elem_nodes[:, side], np.einsum("eji,ejk,ekl->eil", R, share, R))
        mass_el = (1.0 - alpha) * mass_el
    for p in ac.point_masses:
        n = node_id[find((p.at.member, p.at.node))]
        C = node_frame[n]
        xi = C.T @ np.asarray(p.offset, dtype=float)
        inertia = C.T @ np.asarray(p.inertia, dtype=float) @ C
        node_mass[n] += _mass_matrix(float(p.mass), xi, inertia)

    return Mesh(n_elements=len(dls), n_nodes=len(pos), elem_nodes=elem_nodes,
                elem_member=np.array(emember), dl=np.array(dls), k=np.array(ks), C_start=C_start,
                C_end=C_end, T=T, compliance=np.array(comp), mass=mass_el, node_pos=node_pos,
                node_frame=node_frame, node_mass=node_mass, member_nodes=member_nodes,
                member_elements=member_elements)


def massless_nodes(mesh: Mesh, skip=()) -> list[int]:
    """Global nodes (other than those in ``skip``) that carry no translational inertia.

    A node's translational inertia is its point masses' (and the lumped share of
    ``mass_lumping``) plus half the distributed mass of every element that ends there, in
    the node frame; it must be positive definite at every node that moves, or that node's
    velocity would have no inertia at all (a model whose sections carry no mass needs a
    point mass at every such node).  Rotary inertia may be zero: bending rotations then
    follow the translations through the beam's kinematics, and a torsion without inertia is
    quasi-static.

    Parameters
    ----------
    mesh : Mesh
    skip : iterable of int
        Nodes that do not move (the clamped node).

    Returns
    -------
    list of int
        The nodes without inertia, ascending.
    """
    trans = mesh.node_mass[:, 0:3, 0:3].copy()
    for side in (0, 1):
        T = mesh.T[:, side]  # node frame -> element end frame
        share = 0.5 * mesh.dl[:, None, None] * mesh.mass[:, 0:3, 0:3]
        np.add.at(trans, mesh.elem_nodes[:, side], np.einsum("eji,ejk,ekl->eil", T, share, T))
    ev = np.linalg.eigvalsh(0.5 * (trans + np.transpose(trans, (0, 2, 1))))
    tol = 1e-12 * max(float(ev.max()), 1e-300)
    skip = set(int(n) for n in skip)
    return [n for n in range(mesh.n_nodes) if n not in skip and ev[n, 0] <= tol]


def node_names(mesh: Mesh) -> dict[int, str]:
    """``member:node`` (1-based node number) of every global node, by its first member."""
    names: dict[int, str] = {}
    for member, nodes in mesh.member_nodes.items():
        for local, n in enumerate(nodes):
            names.setdefault(int(n), f"{member}:{local + 1}")
    return names


def member_nodes_along(m: Member) -> tuple[np.ndarray, np.ndarray]:
    """The undeformed positions (file frame, m) and arc lengths (m, from the first node) of a
    member's nodes, in order."""
    pos, arc = [], [0.0]
    end = None
    for C, k, dl, _sec, r0 in _member_elements(m):
        pos.append(r0)
        arc.append(arc[-1] + dl)
        end = r0 + C @ rotvec_exp_integral(k, dl)[:, 0]
    pos.append(end)
    return np.array(pos), np.array(arc)


def _member_node_position(m: Member, node: int) -> np.ndarray:
    r = None
    for local, (C, k, dl, _, r0) in enumerate(_member_elements(m)):
        if local + 1 == node:
            return r0
        r = r0 + C @ rotvec_exp_integral(k, dl)[:, 0]
    return r
