"""Copies of members and sections with new geometry or scaled properties, and the
connectivity of the members (helpers of the parameter modifiers)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..model.aircraft import Aircraft, Member, Polyline, Section
from ..model.unionfind import UnionFind


def _frozen(a) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


def _section_scaled(sec: Section, name: str, *, compliance: float = 1.0, mass: float = 1.0) -> Section:
    """A copy of ``sec`` with its compliance and mass matrices multiplied by the factors."""
    return Section(name=name, compliance=_frozen(np.asarray(sec.compliance) * compliance),
                   mass_matrix=_frozen(np.asarray(sec.mass_matrix) * mass))


def _sections_scaled(sections, cache: dict, *, compliance: float = 1.0, mass: float = 1.0) -> tuple:
    """``sections`` scaled by :func:`_section_scaled` (names kept); a section object shared by
    several elements or members (``cache``: id -> copy, reused across calls) stays shared."""
    for sec in sections:
        if id(sec) not in cache:
            cache[id(sec)] = _section_scaled(sec, sec.name, compliance=compliance, mass=mass)
    return tuple(cache[id(sec)] for sec in sections)


def _polyline_nodes(g: Polyline) -> tuple[np.ndarray, np.ndarray]:
    """Node positions (n, 3) and twist (n,) of a polyline member, in node order."""
    pts = np.asarray(g.points, dtype=float)
    tw = np.asarray(g.twist, dtype=float)
    pos, twist = [pts[0]], [tw[0]]
    for s, n in enumerate(g.elements):
        for j in range(1, n + 1):
            f = j / n
            pos.append(pts[s] + f * (pts[s + 1] - pts[s]))
            twist.append(tw[s] + f * (tw[s + 1] - tw[s]))
    return np.array(pos), np.array(twist)


def _node_position(m: Member, node: int) -> np.ndarray:
    """Undeformed position of 1-based ``node`` of member ``m`` (file frame)."""
    if isinstance(m.geometry, Polyline):
        return _polyline_nodes(m.geometry)[0][node - 1]
    from ..structure.geometry import _member_node_position

    return np.asarray(_member_node_position(m, node), dtype=float)


def _translated(m: Member, delta: np.ndarray) -> Member:
    g = m.geometry
    if isinstance(g, Polyline):
        return replace(m, geometry=replace(g, points=_frozen(np.asarray(g.points) + delta)))
    return replace(m, geometry=replace(g, start=_frozen(np.asarray(g.start) + delta)))


def _components(ac: Aircraft, cut: str) -> list[tuple[set[str], int]]:
    """Members other than ``cut`` grouped by connectivity with ``cut`` removed, each with the
    1-based node of ``cut`` where it is attached (the structure is a tree: exactly one)."""
    others = [m.name for m in ac.members if m.name != cut]
    sets = UnionFind(others)
    for j in ac.joints:
        names = [r.member for r in j.nodes if r.member != cut]
        for b in names[1:]:
            sets.union(names[0], b)
    groups: dict[str, set[str]] = {}
    for n in others:
        groups.setdefault(sets.find(n), set()).add(n)
    out = []
    for members in groups.values():
        at = {r.node for j in ac.joints if any(r2.member in members for r2 in j.nodes)
              for r in j.nodes if r.member == cut}
        out.append((members, min(at) if at else 0))
    return out
