"""Node equations: force/moment balance at common nodes, point masses, boundary conditions.

At global node n, in the node frame (seed Eqs. 3, 6-8, summed over every member that
meets at the node with the constant rotations T of :mod:`flexbeam.structure.geometry`):

    sum_ends s T^T F_end + f_load + mu g - P' - Omega~ P = 0
    sum_ends s T^T M_end + m_load + mu xi~ g - H' - Omega~ H - V~ P = 0

with s = +1 for an element that starts at the node and -1 for one that ends there, and
(P, H) the point-mass momenta ``node_mass @ [V; Omega]``.  At a clamped node the six
equations are replaced by V = Omega = 0; the balance left over there is the support
reaction.
"""
from __future__ import annotations

import numpy as np

from .rotations import cross, skew


def node_inertial_terms(V, W, D, node_mass, c, with_jacobian=False):
    """Point-mass gravity minus gyroscopic terms at every node, node frame.

    Returns ``q`` (N, 6) = [mu g - Omega~ P, mu xi~ g - Omega~ H - V~ P] and, if requested,
    its derivatives with respect to [V, Omega] (N, 6, 6) and to each d_k (N, 6, n_dir, 3).
    """
    nd = D.shape[1]
    Y = np.concatenate([V, W], axis=1)
    mom = np.einsum("nij,nj->ni", node_mass, Y)
    P, H = mom[:, 0:3], mom[:, 3:6]
    g = np.einsum("k,nkj->nj", c, D) if nd else np.zeros_like(V)
    q = np.einsum("nij,nj->ni", node_mass[:, :, 0:3], g)
    q[:, 0:3] -= cross(W, P)
    q[:, 3:6] -= cross(W, H) + cross(V, P)
    if not with_jacobian:
        return q
    Wt, Vt, Pt, Ht = skew(W), skew(V), skew(P), skew(H)
    Mp, Mh = node_mass[:, 0:3, :], node_mass[:, 3:6, :]
    dY = np.zeros((len(V), 6, 6), dtype=q.dtype)
    dY[:, 0:3, :] = -Wt @ Mp
    dY[:, 0:3, 3:6] += Pt
    dY[:, 3:6, :] = -Wt @ Mh - Vt @ Mp
    dY[:, 3:6, 3:6] += Ht
    dY[:, 3:6, 0:3] += Pt
    dD = np.einsum("k,nij->nikj", c, node_mass[:, :, 0:3]) if nd else np.zeros((len(V), 6, 0, 3))
    return q, dY, dD
