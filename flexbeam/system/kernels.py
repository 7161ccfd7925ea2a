"""Compiled (numba) kernels of the numpy reference's hot residual evaluation and time marching.

The element equations' nonlinear part phi(z) (see :mod:`flexbeam.structure.beam` for the equations)
is evaluated here in one loop over elements instead of some thirty numpy calls on small
arrays, which is what limits the real-time factor.  The Jacobian stays in :mod:`flexbeam.structure.beam`
(numpy, vectorised); the tests check one against the other by complex-step differentiation
through this kernel, which numba compiles for complex input as well.

Without numba installed the numpy version in :mod:`flexbeam.structure.beam` is used.  These are
the reference implementation's (tests, and the no-compiler path): the package's production code
evaluates with the compiled engine and does not import this module; numba is in the test extra,
not a runtime dependency.
"""
from __future__ import annotations

import numpy as np

from ..structure import rotations as _rot

try:  # numba is optional (the test extra has it): without it the plain-Python loops run
    from numba import njit
except ImportError:  # pragma: no cover
    njit = None


def _phi_loop(z, k, S, Mass, c, ext, out):
    ne, nz = z.shape
    nd = (nz - 12) // 3
    for e in range(ne):
        x = z[e]
        strain = np.zeros(6, dtype=out.dtype)
        mom = np.zeros(6, dtype=out.dtype)
        for i in range(6):
            for j in range(6):
                strain[i] += S[e, i, j] * x[j]
                mom[i] += Mass[e, i, j] * x[6 + j]
        g = np.zeros(3, dtype=out.dtype)
        for jd in range(nd):
            for i in range(3):
                g[i] += c[jd] * x[12 + 3 * jd + i]
        fg = np.zeros(6, dtype=out.dtype)
        for i in range(6):
            for j in range(3):
                fg[i] += Mass[e, i, j] * g[j]
        K0, K1, K2 = k[e, 0] + strain[3], k[e, 1] + strain[4], k[e, 2] + strain[5]
        G0, G1, G2 = 1.0 + strain[0], strain[1], strain[2]
        F0, F1, F2 = x[0], x[1], x[2]
        M0, M1, M2 = x[3], x[4], x[5]
        V0, V1, V2 = x[6], x[7], x[8]
        W0, W1, W2 = x[9], x[10], x[11]
        P0, P1, P2 = mom[0], mom[1], mom[2]
        H0, H1, H2 = mom[3], mom[4], mom[5]
        o = out[e]
        # F rows: K~ F + f_g - Omega~ P + ext
        o[0] = K1 * F2 - K2 * F1 + fg[0] - (W1 * P2 - W2 * P1) + ext[e, 0]
        o[1] = K2 * F0 - K0 * F2 + fg[1] - (W2 * P0 - W0 * P2) + ext[e, 1]
        o[2] = K0 * F1 - K1 * F0 + fg[2] - (W0 * P1 - W1 * P0) + ext[e, 2]
        # M rows: K~ M + (e1 + gamma)~ F + m_g - Omega~ H - V~ P + ext
        o[3] = (K1 * M2 - K2 * M1 + G1 * F2 - G2 * F1 + fg[3] - (W1 * H2 - W2 * H1) - (V1 * P2 - V2 * P1)
                + ext[e, 3])
        o[4] = (K2 * M0 - K0 * M2 + G2 * F0 - G0 * F2 + fg[4] - (W2 * H0 - W0 * H2) - (V2 * P0 - V0 * P2)
                + ext[e, 4])
        o[5] = (K0 * M1 - K1 * M0 + G0 * F1 - G1 * F0 + fg[5] - (W0 * H1 - W1 * H0) - (V0 * P1 - V1 * P0)
                + ext[e, 5])
        # V rows: K~ V + (e1 + gamma)~ Omega
        o[6] = K1 * V2 - K2 * V1 + G1 * W2 - G2 * W1
        o[7] = K2 * V0 - K0 * V2 + G2 * W0 - G0 * W2
        o[8] = K0 * V1 - K1 * V0 + G0 * W1 - G1 * W0
        # Omega rows: K~ Omega
        o[9] = K1 * W2 - K2 * W1
        o[10] = K2 * W0 - K0 * W2
        o[11] = K0 * W1 - K1 * W0
        # direction vectors: K~ d_k
        for jd in range(nd):
            b = 12 + 3 * jd
            d0, d1, d2 = x[b], x[b + 1], x[b + 2]
            o[b] = K1 * d2 - K2 * d1
            o[b + 1] = K2 * d0 - K0 * d2
            o[b + 2] = K0 * d1 - K1 * d0


_compiled = njit(cache=True)(_phi_loop) if njit is not None else None


def element_phi_fast(z, k, S, Mass, c, ext=None):
    """phi(z) of :func:`flexbeam.structure.beam.element_phi` (no Jacobian), compiled; same arguments."""
    if _compiled is None:  # pragma: no cover
        from ..structure.beam import element_phi

        return element_phi(z, k, S, Mass, c, ext=ext)
    dtype = np.result_type(z, c, ext if ext is not None else 0.0, float)
    zz = np.ascontiguousarray(z, dtype=dtype)
    ee = np.zeros((z.shape[0], 6), dtype=dtype) if ext is None else np.ascontiguousarray(ext, dtype=dtype)
    cc = np.ascontiguousarray(c, dtype=dtype) if len(c) else np.zeros(0, dtype=dtype)
    out = np.empty(z.shape, dtype=dtype)
    _compiled(zz, np.ascontiguousarray(k, float), np.ascontiguousarray(S, float), np.ascontiguousarray(Mass, float),
              cc, ee, out)
    return out


def _strip_loop(V, W, wind, R, b, r_mc, r_ac, Cl0, Cla, Cd0, Cm0, Cma, Cld, Cmd, Cdd2, delta, lam0, rho, out):
    n = V.shape[0]
    for i in range(n):
        # mid-chord velocity relative to the air, host frame: V - wind + Omega x r_mc
        vr0 = V[i, 0] - wind[i, 0] + W[i, 1] * r_mc[i, 2] - W[i, 2] * r_mc[i, 1]
        vr1 = V[i, 1] - wind[i, 1] + W[i, 2] * r_mc[i, 0] - W[i, 0] * r_mc[i, 2]
        vr2 = V[i, 2] - wind[i, 2] + W[i, 0] * r_mc[i, 1] - W[i, 1] * r_mc[i, 0]
        v2 = R[i, 0, 1] * vr0 + R[i, 1, 1] * vr1 + R[i, 2, 1] * vr2
        v3 = R[i, 0, 2] * vr0 + R[i, 1, 2] * vr1 + R[i, 2, 2] * vr2
        w1 = R[i, 0, 0] * W[i, 0] + R[i, 1, 0] * W[i, 1] + R[i, 2, 0] * W[i, 2]
        VT = np.sqrt(v2 * v2 + v3 * v3)
        d = delta[i]
        cl = Cl0[i] + Cld[i] * d
        cm = Cm0[i] + Cmd[i] * d
        cd = Cd0[i] + Cdd2[i] * d * d
        q = v3 + lam0[i]
        bb = b[i]
        f2 = rho * bb * (-cl * VT * v3 + Cla[i] * q * q - cd * VT * v2)
        f3 = rho * bb * (cl * VT * v2 - Cla[i] * v2 * (q - w1 * bb / 2) - cd * VT * v3)
        m1 = 2 * rho * bb * bb * (cm * VT * VT - Cma[i] * VT * v3 - bb * Cla[i] / 8 * v2 * w1)
        # to the host frame: f = R (0, f2, f3), m = R (m1, 0, 0) + r_ac x f
        fx = R[i, 0, 1] * f2 + R[i, 0, 2] * f3
        fy = R[i, 1, 1] * f2 + R[i, 1, 2] * f3
        fz = R[i, 2, 1] * f2 + R[i, 2, 2] * f3
        out[i, 0] = fx
        out[i, 1] = fy
        out[i, 2] = fz
        out[i, 3] = R[i, 0, 0] * m1 + r_ac[i, 1] * fz - r_ac[i, 2] * fy
        out[i, 4] = R[i, 1, 0] * m1 + r_ac[i, 2] * fx - r_ac[i, 0] * fz
        out[i, 5] = R[i, 2, 0] * m1 + r_ac[i, 0] * fy - r_ac[i, 1] * fx


_strip_compiled = njit(cache=True)(_strip_loop) if njit is not None else None


def strip_loads_fast(P, V, W, wind, rho, delta, lam0):
    """The loads of :func:`flexbeam.aero.strip.strip_loads` (no Jacobian), compiled."""
    if _strip_compiled is None:  # pragma: no cover
        from ..aero.strip import strip_loads

        return strip_loads(P, V, W, wind, rho, delta, lam0)
    dtype = np.result_type(V, W, wind, rho, delta, lam0, float)
    cast = lambda a: np.ascontiguousarray(a, dtype=dtype)  # noqa: E731
    out = np.empty((len(P.b), 6), dtype=dtype)
    _strip_compiled(cast(V), cast(W), cast(wind), P.R, P.b, P.r_mc, P.r_ac, P.Cl0, P.Cla, P.Cd0, P.Cm0, P.Cma,
                    P.Cld, P.Cmd, P.Cdd2, cast(np.broadcast_to(delta, P.b.shape)), cast(lam0), dtype.type(rho), out)
    return out


def _node_loop(Fa, Ma, Fb, Mb, T, elem_nodes, V, W, D, node_mass, massive, c, out):
    ne = Fa.shape[0]
    nd = D.shape[1]
    for e in range(ne):
        for side in range(2):
            n = elem_nodes[e, side]
            s = 1.0 if side == 0 else -1.0
            F = Fa[e] if side == 0 else Fb[e]
            M = Ma[e] if side == 0 else Mb[e]
            for i in range(3):
                accF = 0.0 * F[0]
                accM = 0.0 * M[0]
                for j in range(3):
                    # T^T (node frame <- end frame)
                    accF += T[e, side, j, i] * F[j]
                    accM += T[e, side, j, i] * M[j]
                out[n, i] += s * accF
                out[n, 3 + i] += s * accM
    for idx in range(massive.shape[0]):
        n = massive[idx]
        y = np.empty(6, dtype=out.dtype)
        for i in range(3):
            y[i] = V[n, i]
            y[3 + i] = W[n, i]
        mom = np.zeros(6, dtype=out.dtype)
        for i in range(6):
            for j in range(6):
                mom[i] += node_mass[n, i, j] * y[j]
        g = np.zeros(3, dtype=out.dtype)
        for k in range(nd):
            for i in range(3):
                g[i] += c[k] * D[n, k, i]
        for i in range(6):
            for j in range(3):
                out[n, i] += node_mass[n, i, j] * g[j]
        P0, P1, P2, H0, H1, H2 = mom[0], mom[1], mom[2], mom[3], mom[4], mom[5]
        V0, V1, V2 = y[0], y[1], y[2]
        W0, W1, W2 = y[3], y[4], y[5]
        out[n, 0] -= W1 * P2 - W2 * P1
        out[n, 1] -= W2 * P0 - W0 * P2
        out[n, 2] -= W0 * P1 - W1 * P0
        out[n, 3] -= (W1 * H2 - W2 * H1) + (V1 * P2 - V2 * P1)
        out[n, 4] -= (W2 * H0 - W0 * H2) + (V2 * P0 - V0 * P2)
        out[n, 5] -= (W0 * H1 - W1 * H0) + (V0 * P1 - V1 * P0)


_node_compiled = njit(cache=True)(_node_loop) if njit is not None else None


def node_balance_fast(Fa, Ma, Fb, Mb, T, elem_nodes, V, W, D, node_mass, massive, c, loads):
    """Nodal balance before boundary conditions: sum of element-end forces and moments in node
    frames, plus ``loads`` (N, 6), point-mass gravity and gyroscopic terms (compiled)."""
    dtype = np.result_type(Fa, V, D, c, loads, float)
    cast = lambda a: np.ascontiguousarray(a, dtype=dtype)  # noqa: E731
    out = np.array(loads, dtype=dtype)
    _node_compiled(cast(Fa), cast(Ma), cast(Fb), cast(Mb), T, elem_nodes, cast(V), cast(W), cast(D),
                   node_mass, massive, cast(c) if len(c) else np.zeros(0, dtype=dtype), out)
    return out


def _walk_loop(order, forward, elem_nodes, T, rot, step, pos, frame, cs, ce):
    for idx in range(order.shape[0]):
        e = order[idx]
        a, b = elem_nodes[e, 0], elem_nodes[e, 1]
        if forward[idx]:
            cs[e] = frame[a] @ T[e, 0].T
            ce[e] = cs[e] @ rot[e]
            pos[b] = pos[a] + cs[e] @ step[e]
            frame[b] = ce[e] @ T[e, 1]
        else:
            ce[e] = frame[b] @ T[e, 1].T
            cs[e] = ce[e] @ rot[e].T
            pos[a] = pos[b] - cs[e] @ step[e]
            frame[a] = cs[e] @ T[e, 0]


_walk_compiled = njit(cache=True)(_walk_loop) if njit is not None else None


def walk_tree(order, forward, elem_nodes, T, rot, step, pos, frame, cs, ce):
    """Chain element rotations and position steps over a tree in the given order, in place
    (see :func:`flexbeam.analysis.shape.recover_shape`); compiled when numba is available."""
    f = _walk_compiled if _walk_compiled is not None else _walk_loop
    f(order, forward, elem_nodes, T, rot, step, pos, frame, cs, ce)


def _kinematics_loop(q0, pos0, V0, W0, V1, W1, dt, w, D, axes, project, out):
    """One step of the reference node's attitude and position (see
    :meth:`flexbeam.timedomain.integrate.Stepper._advance_kinematics`); ``out`` = [q (4), position (3)]."""
    phi = dt * (w * W0 + (1.0 - w) * W1)
    th = np.sqrt(phi[0] ** 2 + phi[1] ** 2 + phi[2] ** 2)
    r = np.zeros(4)
    if th < 1e-12:
        r[0], r[1], r[2], r[3] = 1.0, 0.5 * phi[0], 0.5 * phi[1], 0.5 * phi[2]
    else:
        sh = np.sin(0.5 * th) / th
        r[0], r[1], r[2], r[3] = np.cos(0.5 * th), sh * phi[0], sh * phi[1], sh * phi[2]
    q = np.zeros(4)
    q[0] = q0[0] * r[0] - q0[1] * r[1] - q0[2] * r[2] - q0[3] * r[3]
    q[1] = q0[0] * r[1] + q0[1] * r[0] + q0[2] * r[3] - q0[3] * r[2]
    q[2] = q0[0] * r[2] - q0[1] * r[3] + q0[2] * r[0] + q0[3] * r[1]
    q[3] = q0[0] * r[3] + q0[1] * r[2] - q0[2] * r[1] + q0[3] * r[0]
    q /= np.sqrt(q @ q)
    nd = D.shape[0]
    if project and nd > 0:
        if nd == 3:
            U, _, Vt = np.linalg.svd(axes.T @ D)
            C = U @ Vt
        else:
            C = quat_matrix(q)
            c = C.T @ axes[0]
            d = D[0] / np.sqrt(D[0] @ D[0])
            v = np.array([d[1] * c[2] - d[2] * c[1], d[2] * c[0] - d[0] * c[2], d[0] * c[1] - d[1] * c[0]])
            K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
            C = C @ (np.eye(3) + K + K @ K / (1.0 + d @ c))
        qn = matrix_quat(C)
        if qn @ q < 0:
            qn = -qn
        q = qn
    out[0:4] = q
    out[4:7] = pos0 + dt * (w * (quat_matrix(q0) @ V0) + (1.0 - w) * (quat_matrix(q) @ V1))


if njit is not None:
    quat_matrix = njit(cache=True)(_rot.quat_matrix)
    matrix_quat = njit(cache=True)(_rot.matrix_quat)
    _kinematics_compiled = njit(cache=True)(_kinematics_loop)
else:  # pragma: no cover
    quat_matrix, matrix_quat = _rot.quat_matrix, _rot.matrix_quat
    _kinematics_compiled = None


def kinematics_step(q0, pos0, V0, W0, V1, W1, dt: float, w: float, D, axes, project: bool):
    """The reference node's attitude quaternion and position after one step (compiled when
    numba is available): the rotation increment dt (w W0 + (1 - w) W1), optionally projected
    onto the carried directions ``D`` (rows, node frame) of the file-frame ``axes``; the
    position by the same weights.

    Returns
    -------
    (ndarray (3,), ndarray (4,))
        Position and quaternion.
    """
    f = _kinematics_compiled if _kinematics_compiled is not None else _kinematics_loop
    out = np.empty(7)
    f(np.asarray(q0, float), np.asarray(pos0, float), np.asarray(V0, float), np.asarray(W0, float),
      np.asarray(V1, float), np.asarray(W1, float), float(dt), float(w), np.ascontiguousarray(D, float),
      np.ascontiguousarray(axes, float), bool(project), out)
    return out[4:].copy(), out[:4].copy()
