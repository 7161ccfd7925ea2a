"""Inertial direction vectors carried as states: gravity and dead loads.

The intrinsic unknowns never hold the orientation, so a load that keeps its direction in the
inertial frame (gravity, a dead force) needs that direction measured in the local frames.
It is carried as a state d at every node, transported along the beams by d' + K~ d = 0
(seed Eq. 11-12) from a root node where it is known: the clamped node, or for a free
aircraft the reference node, where it obeys d' + Omega~ d = 0 in time.

With gravity alone one vector (the gravity direction) is carried; with any dead load the
three inertial axes are carried, so that a dead load of any direction is a linear
combination of states.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.aircraft import Aircraft


@dataclass(frozen=True, eq=False)
class Directions:
    """The carried inertial directions.

    Attributes
    ----------
    axes : ndarray (n_dir, 3)
        Unit vectors in the file (inertial) frame.
    gravity : ndarray (n_dir,)
        Components of the gravitational acceleration along ``axes``, m/s^2.
    """

    axes: np.ndarray
    gravity: np.ndarray

    @property
    def n_dir(self) -> int:
        """Number of carried direction vectors."""
        return len(self.axes)

    def at_nodes(self, node_frame: np.ndarray) -> np.ndarray:
        """Undeformed direction states (N, n_dir, 3): axes measured in each node frame."""
        return np.einsum("nji,kj->nki", node_frame, self.axes)


def directions_for(ac: Aircraft, clamped: bool, all_axes: bool = False) -> Directions:
    """Choose the direction vectors that ``ac`` needs (none, gravity, or three axes).

    Three axes with dead loads, with aerodynamics on a clamped structure (the wind of a wind
    tunnel is an inertial vector), or when asked (``all_axes``: a free aircraft flying
    through wind); the gravity direction alone otherwise.
    """
    g = np.asarray(ac.gravity, dtype=float)
    if all_axes or any(not ld.follower for ld in ac.loads) or (clamped and not ac.aero.empty):
        return Directions(axes=np.eye(3), gravity=g.copy())
    if ac.has_gravity:
        mag = float(np.linalg.norm(g))
        return Directions(axes=(g / mag)[None, :], gravity=np.array([mag]))
    return Directions(axes=np.zeros((0, 3)), gravity=np.zeros(0))
