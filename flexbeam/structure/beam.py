"""Intrinsic beam element: the discretised equations of seed Eq. (2) and Eq. (12).

For element e with end values (a: start, b: end) in the end frames, the residual is

    r = (y_b - y_a) + dl * phi(z) - dl * (E_z @ zdot)

where y stacks (F, M, V, Omega, d_k), z = (y_a + y_b) / 2 the element averages (the
seed's barred variables) and

    phi_F = K~ F + f - Omega~ P
    phi_M = K~ M + (e1~ + gamma~) F + m - Omega~ H - V~ P
    phi_V = K~ V + (e1~ + gamma~) Omega
    phi_W = K~ Omega
    phi_d = K~ d_k                       (Eq. 12, each direction vector)

with K = k + kappa (read against Hodges 2003, docs/references.md: the printed "k~ + k~" is
k~ + kappa~),
[gamma; kappa] = S [F; M], [P; H] = Mass [V; Omega].  The rate terms are
P' and H' in the force/moment rows and gamma', kappa' in the velocity rows, all linear
in zdot through constant matrices (so dR/dxdot is constant).

External distributed loads (f, m) are gravity, f = mu g and m = mu xi~ g, i.e.
``Mass[:, :3] @ g`` with g = sum_k c_k d_k.  Everything is vectorised over elements and
works for complex input (complex-step tests).
"""
from __future__ import annotations

import numpy as np

from .rates import element_rate_matrix  # noqa: F401  (the constant part, set-up)
from .rotations import cross, skew

E1 = np.array([1.0, 0.0, 0.0])


def element_phi(z: np.ndarray, k: np.ndarray, S: np.ndarray, Mass: np.ndarray, c: np.ndarray,
                with_jacobian: bool = False, ext: np.ndarray | None = None, dext: np.ndarray | None = None):
    """Nonlinear part phi(z) of the element equations and optionally d phi / d z.

    Parameters
    ----------
    z : ndarray (E, 12 + 3 n_dir)
        Element averages [F, M, V, Omega, d_0, ...], element frame.
    k : ndarray (E, 3)
        Initial twist/curvature, 1/m.
    S, Mass : ndarray (E, 6, 6)
        Compliance and mass matrices.
    c : ndarray (n_dir,)
        Gravity components along the direction vectors (m/s^2, already scaled by the
        gravity factor).
    with_jacobian : bool
    ext : ndarray (E, 6), optional
        Further distributed loads [f; m] per unit length (aerodynamics), element frame.
    dext : ndarray (E, 6, 12 + 3 n_dir), optional
        Their derivatives with respect to z.

    Returns
    -------
    phi : ndarray (E, 12 + 3 n_dir)
    dphi : ndarray (E, 12 + 3 n_dir, 12 + 3 n_dir), only if ``with_jacobian``.
    """
    ne, nz = z.shape
    nd = (nz - 12) // 3
    F, M, V, W = z[:, 0:3], z[:, 3:6], z[:, 6:9], z[:, 9:12]
    D = z[:, 12:].reshape(ne, nd, 3)
    X = z[:, 0:6]
    Y = z[:, 6:12]
    strain = np.einsum("eij,ej->ei", S, X)
    gam, kap = strain[:, 0:3], strain[:, 3:6]
    mom = np.einsum("eij,ej->ei", Mass, Y)
    P, H = mom[:, 0:3], mom[:, 3:6]
    K = k + kap
    e1g = gam + E1
    g = np.einsum("k,ekj->ej", c, D) if nd else np.zeros_like(F)
    fg = np.einsum("eij,ej->ei", Mass[:, :, 0:3], g)

    phi = np.empty_like(z, dtype=np.result_type(z, S, Mass, c))
    phi[:, 0:3] = cross(K, F) + fg[:, 0:3] - cross(W, P)
    phi[:, 3:6] = cross(K, M) + cross(e1g, F) + fg[:, 3:6] - cross(W, H) - cross(V, P)
    phi[:, 6:9] = cross(K, V) + cross(e1g, W)
    phi[:, 9:12] = cross(K, W)
    if nd:
        phi[:, 12:] = cross(K[:, None, :], D).reshape(ne, 3 * nd)
    if ext is not None:
        phi[:, 0:6] += ext
    if not with_jacobian:
        return phi

    Kt, Ft, Mt, Vt, Wt = skew(K), skew(F), skew(M), skew(V), skew(W)
    Et, Pt, Ht = skew(e1g), skew(P), skew(H)
    Sg, Sk = S[:, 0:3, :], S[:, 3:6, :]
    Mp, Mh = Mass[:, 0:3, :], Mass[:, 3:6, :]
    J = np.zeros((ne, nz, nz), dtype=phi.dtype)
    # F rows
    J[:, 0:3, 0:6] = -Ft @ Sk
    J[:, 0:3, 0:3] += Kt
    J[:, 0:3, 6:12] = -Wt @ Mp
    J[:, 0:3, 9:12] += Pt
    # M rows
    J[:, 3:6, 0:6] = -Mt @ Sk - Ft @ Sg
    J[:, 3:6, 3:6] += Kt
    J[:, 3:6, 0:3] += Et
    J[:, 3:6, 6:12] = -Wt @ Mh - Vt @ Mp
    J[:, 3:6, 9:12] += Ht
    J[:, 3:6, 6:9] += Pt
    # V rows
    J[:, 6:9, 0:6] = -Vt @ Sk - Wt @ Sg
    J[:, 6:9, 6:9] = Kt
    J[:, 6:9, 9:12] = Et
    # Omega rows
    J[:, 9:12, 0:6] = -Wt @ Sk
    J[:, 9:12, 9:12] = Kt
    for j in range(nd):
        r = slice(12 + 3 * j, 15 + 3 * j)
        J[:, r, 0:6] = -skew(D[:, j]) @ Sk
        J[:, r, r] = Kt
        J[:, 0:6, r] = c[j] * Mass[:, :, 0:3]
    if dext is not None:
        J[:, 0:6, :] += dext
    return phi, J
