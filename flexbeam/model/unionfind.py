"""A small disjoint-set (union-find) used for joints: merging nodes and checking topology."""
from __future__ import annotations

from typing import Hashable


class UnionFind:
    """Disjoint sets of hashable items, created on first use, with path halving."""

    def __init__(self, items=()):
        self.parent: dict = {a: a for a in items}

    def find(self, a: Hashable) -> Hashable:
        """The representative of ``a``'s set."""
        parent = self.parent
        parent.setdefault(a, a)
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    def union(self, a: Hashable, b: Hashable) -> bool:
        """Merge the sets of ``a`` and ``b`` (``a``'s representative wins); False if already one."""
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return False
        self.parent[rb] = ra
        return True
