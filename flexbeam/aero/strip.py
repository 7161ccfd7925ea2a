"""Two-dimensional strip loads of seed Eqs. (17)-(25), vectorised over strips.

For each strip, in its aerodynamic frame a (a1 span, a2 toward the leading edge, a3 normal),
with v = (v1, v2, v3) the velocity of the mid-chord point relative to the air, omega1 = a1 . Omega,
V_T = sqrt(v2^2 + v3^2), inflow lambda_0, semichord b and effective coefficients
cl = Cl0 + Cl_delta delta, cm = Cm0 + Cm_delta delta, cd = Cd0 + Cd_delta2 delta^2:

    f_a2 = rho b [ -cl V_T v3 + Cl_a (v3 + lambda_0)^2 - cd V_T v2 ]
    f_a3 = rho b [  cl V_T v2 - Cl_a v2 (v3 + lambda_0 - omega1 b/2) - cd V_T v3 - Cl_a (b/2) v3' ]
    m_a1 = 2 rho b^2 [ cm V_T^2 - Cm_a V_T v3 - (b Cl_a / 8) v2 omega1
                       - Cl_a (b^2/32 omega1' - b/8 v3') ]

(seed Eqs. 24-25; the primed terms are apparent mass, kept only with inflow).  The force acts
at the aerodynamic centre and the moment is about it; both are moved to the host reference
point: f = R f_a, m = R m_a + r_ac x f (Eqs. 22-23), with R = C^{host,a}.

The host is an element (loads per unit length) or a node (rigid surface: loads times span).
Large angles of attack are kept: sin(alpha) = -v3 / V_T enters exactly, not linearised.

Airfoil tables (strips whose airfoil has one, :mod:`flexbeam.aero.airfoils`): with the
normalwash at the three-quarter chord w = v3 + lambda_0 - omega1 b/2 (the point where thin-
airfoil theory samples the downwash, as the linear model's f_a3 does), the angle of attack
alpha = atan2(-w, v2) and the effective speed U = sqrt(v2^2 + (v3 + lambda_0)^2),

    f_a2 = rho b U [ -Cl (v3 + lambda_0) - Cd v2 ]
    f_a3 = rho b U [  Cl v2 - Cd (v3 + lambda_0) ]
    m_a1 = 2 rho b^2 [ Cm U^2 - (b Cl_a / 8) v2 omega1 ]

with Cl = Cl(alpha) + Cl_delta delta, Cd = Cd(alpha) + Cd_delta2 delta^2, Cm = Cm(alpha) +
Cm_delta delta: lift normal and drag along the velocity seen with the inflow, any angle.  For
Cl(alpha) = Cl_a alpha it agrees with the linear model to first order in the angles
(same lift, moment and pitch damping); apparent mass keeps the table's attached slope.
"""
from __future__ import annotations

import numpy as np

from ..structure.rotations import cross
from .params import StripParams  # noqa: F401  (the strips' constant data, set-up)

N_LOCAL = 6
"""Columns of the strip-local derivatives: (v2, v3, omega1, lambda_0, delta, nu)."""


def atan2_cs(y, x):
    """atan2 that carries a complex step: the real angle plus i times its first-order change."""
    if not (np.iscomplexobj(y) or np.iscomplexobj(x)):
        return np.arctan2(y, x)
    yr, xr = np.real(y), np.real(x)
    r2 = xr * xr + yr * yr
    r2 = np.where(r2 != 0, r2, 1.0)
    return np.arctan2(yr, xr) + 1j * (xr * np.imag(y) - yr * np.imag(x)) / r2


def strip_alpha(P: StripParams, v, om, lam0, nu=None):
    """Angle of attack of every strip, rad: atan2(-(v3 + lambda_0 - omega1 b/2 - nu), v2), in (-pi, pi]
    (``nu``: the lifting line's induced normalwash at the three-quarter chord beyond the
    quarter chord's, :mod:`flexbeam.aero.lifting_line`; None: none)."""
    w = v[:, 2] + lam0 - om[:, 0] * P.b / 2
    if nu is not None:
        w = w - nu
    return atan2_cs(-w, v[:, 1])


def effective_flow(P: StripParams, rows, v2, v3, w1, lam0, nu=None):
    """Angle of attack and speed of the table model for the strips ``rows``, with their
    derivatives on the local (v2, v3, omega1, lambda_0, delta, nu) (:data:`N_LOCAL` columns;
    delta's zero).

    ``nu`` (n,) is the lifting line's induced normalwash at the three-quarter chord beyond the
    one at the quarter chord (:mod:`flexbeam.aero.lifting_line`, m/s along a3); it enters the
    angle of attack only, not the flow direction (None: zero).

    Returns
    -------
    dict
        ``q`` = v3 + lambda_0, ``alpha`` = atan2(-(q - omega1 b/2 - nu), v2), ``U`` = |(v2, q)|,
        and ``dq``, ``dalpha``, ``dU``, ``e_v2``, ``e_w1``, ``e_delta`` (m, 6).
    """
    b = P.b[rows]
    v2, v3, w1, lam0 = v2[rows], v3[rows], w1[rows], lam0[rows]
    m = len(rows)
    q = v3 + lam0
    w = q - w1 * b / 2
    if nu is not None:
        w = w - nu[rows]
    alpha = atan2_cs(-w, v2)
    U = np.sqrt(v2 * v2 + q * q)
    Us = np.where(U != 0, U, 1.0)
    r2 = v2 * v2 + w * w
    r2 = np.where(r2 != 0, r2, 1.0)
    one, zero = np.ones(m), np.zeros(m)
    e_v2 = np.stack([one, zero, zero, zero, zero, zero], axis=1)
    dq = np.stack([zero, one, zero, one, zero, zero], axis=1)
    dw = np.stack([zero, one, -b / 2, one, zero, -one], axis=1)
    return {"q": q, "alpha": alpha, "U": U, "dq": dq, "e_v2": e_v2,
            "e_w1": np.stack([zero, zero, one, zero, zero, zero], axis=1),
            "e_delta": np.stack([zero, zero, zero, zero, one, zero], axis=1),
            "dalpha": (w / r2)[:, None] * e_v2 - (v2 / r2)[:, None] * dw,
            "dU": (v2 / Us)[:, None] * e_v2 + (q / Us)[:, None] * dq}


def _table_loads(P: StripParams, rows, v2, v3, w1, lam0, delta, stall=None, nu=None):
    """Table loads per unit density of the strips ``rows``: fa (m, 6) in the a frame, its
    derivatives (m, 6, 6) with respect to the local (v2, v3, omega1, lambda_0, delta, nu) and,
    with dynamic stall, (m, 6) with respect to each strip's separation state f (zero
    elsewhere); then the circulation b U Cl (m,) and its derivatives (m, 6) and (m,)."""
    b, Cla = P.b[rows], P.Cla[rows]
    ef = effective_flow(P, rows, v2, v3, w1, lam0, nu)
    dtype = np.result_type(v2, v3, w1, lam0, delta)
    v2, w1, delta = v2[rows], w1[rows], delta[rows]
    q, alpha, U = ef["q"], ef["alpha"], ef["U"]
    m = len(rows)
    val = np.zeros((3, m), dtype=dtype)
    der = np.zeros((3, m), dtype=dtype)
    itab = P.itab[rows]
    for k, tab in enumerate(P.tables):
        sel = itab == k
        if np.any(sel):
            val[:, sel], der[:, sel] = tab.evaluate(alpha[sel])
    dCl_df = np.zeros(m, dtype=np.result_type(dtype, float if stall is None else stall))
    dCm_df = np.zeros_like(dCl_df)
    if stall is not None and P.bl is not None:  # Beddoes-Leishman lift and moment (flexbeam.aero.stall)
        from .stall import dynamic_lift, dynamic_moment, section_state

        bl = P.bl[rows]
        if np.any(bl):
            sec = section_state(P, rows[bl], alpha[bl])  # the table look-ups both terms use, once
            cl, dcl_da, dcl_df = dynamic_lift(P, rows[bl], alpha[bl], stall[rows[bl], 1], sec)
            dcm, dcm_da, dcm_df = dynamic_moment(P, rows[bl], alpha[bl], stall[rows[bl], 1], cl, dcl_da, dcl_df,
                                                 sec)
            val = val.astype(np.result_type(val, cl, dcm))
            der = der.astype(val.dtype)
            val[0, bl], der[0, bl] = cl, dcl_da
            val[2, bl] += dcm
            der[2, bl] += dcm_da
            dCl_df = dCl_df.astype(val.dtype)
            dCm_df = dCm_df.astype(val.dtype)
            dCl_df[bl] = dcl_df
            dCm_df[bl] = dcm_df
    Cl = val[0] + P.Cld[rows] * delta
    Cd = val[1] + P.Cdd2[rows] * delta * delta
    Cm = val[2] + P.Cmd[rows] * delta
    c2 = 2 * b * b
    fa = np.zeros((m, 6), dtype=np.result_type(val, U))
    fa[:, 1] = b * U * (-Cl * q - Cd * v2)
    fa[:, 2] = b * U * (Cl * v2 - Cd * q)
    fa[:, 3] = c2 * (Cm * U * U - b * Cla / 8 * v2 * w1)
    da, dU, dq, e_v2, e_w1, e_dl = ef["dalpha"], ef["dU"], ef["dq"], ef["e_v2"], ef["e_w1"], ef["e_delta"]
    dCl = der[0][:, None] * da + P.Cld[rows][:, None] * e_dl
    dCd = der[1][:, None] * da + (2 * P.Cdd2[rows] * delta)[:, None] * e_dl
    dCm = der[2][:, None] * da + P.Cmd[rows][:, None] * e_dl
    col = lambda x: x[:, None]  # noqa: E731
    d = np.zeros((m, 6, N_LOCAL), dtype=fa.dtype)
    d[:, 1] = col(b) * (dU * col(-Cl * q - Cd * v2)
                        + col(U) * (-dCl * col(q) - col(Cl) * dq - dCd * col(v2) - col(Cd) * e_v2))
    d[:, 2] = col(b) * (dU * col(Cl * v2 - Cd * q)
                        + col(U) * (dCl * col(v2) + col(Cl) * e_v2 - dCd * col(q) - col(Cd) * dq))
    d[:, 3] = col(c2) * (dCm * col(U * U) + col(2 * Cm * U) * dU
                         - col(b * Cla / 8) * (col(w1) * e_v2 + col(v2) * e_w1))
    dstall = np.zeros((m, 6), dtype=np.result_type(fa, dCl_df, dCm_df))
    dstall[:, 1] = -b * U * q * dCl_df
    dstall[:, 2] = b * U * v2 * dCl_df
    dstall[:, 3] = c2 * U * U * dCm_df
    circ = (b * U * Cl, col(b) * (dU * col(Cl) + col(U) * dCl), b * U * dCl_df)
    return fa, d, dstall, circ


def strip_velocity(P: StripParams, V, W, wind):
    """Mid-chord velocity relative to the air and angular velocity, both in a: (v, omega)."""
    Rt = np.swapaxes(P.R, 1, 2)
    v = np.einsum("nij,nj->ni", Rt, V - wind + cross(W, P.r_mc))
    om = np.einsum("nij,nj->ni", Rt, W)
    return v, om


def local_to_host(P: StripParams, d) -> dict:
    """Derivatives on the strip-local (v2, v3, omega1, lambda_0, delta, nu), (n, m, 6), as
    derivatives on host [V; Omega] ``dY`` (n, m, 6), host-frame wind ``dwind`` (n, m, 3),
    ``dlam0``, ``ddelta`` and ``dnu`` (n, m)."""
    Kv, Kw = P.kin_rows()
    dkin = np.stack([Kv[:, 1], Kv[:, 2], Kw[:, 0]], axis=1)  # (v2, v3, w1) per host [V; Omega]
    Rt = np.swapaxes(P.R, 1, 2)
    return {"dY": d[:, :, 0:3] @ dkin, "dwind": -(d[:, :, 0:2] @ Rt[:, 1:3, :]),
            "dlam0": d[:, :, 3], "ddelta": d[:, :, 4], "dnu": d[:, :, 5]}


def _strip_eval(P: StripParams, V, W, wind, delta, lam0, with_jacobian, stall, nu):
    """Loads per unit density in the a frame (n, 6) and the circulation (n,) of every strip,
    with (``with_jacobian``) their local derivatives (n, 6, 6), (n, 6) and those on the
    separation state f, (n, 6) and (n,)."""
    v, om = strip_velocity(P, V, W, wind)
    v2, v3, w1 = v[:, 1], v[:, 2], om[:, 0]
    b, Cla = P.b, P.Cla
    VT = np.sqrt(v2 * v2 + v3 * v3)
    cl = P.Cl0 + P.Cld * delta
    cm = P.Cm0 + P.Cmd * delta
    cd = P.Cd0 + P.Cdd2 * delta * delta
    q = v3 + lam0
    c2 = 2 * b * b
    fa = np.zeros((len(b), 6), dtype=np.result_type(v, lam0, delta, float if stall is None else stall,
                                                    float if nu is None else nu))
    if nu is None:  # seed Eqs. 24-25 as they stand
        fa[:, 1] = b * (-cl * VT * v3 + Cla * q * q - cd * VT * v2)
        fa[:, 2] = b * (cl * VT * v2 - Cla * v2 * (q - w1 * b / 2) - cd * VT * v3)
        fa[:, 3] = c2 * (cm * VT * VT - P.Cma * VT * v3 - b * Cla / 8 * v2 * w1)
        nu_ = 0.0
    else:  # the lifting line's nu joins the angle of attack (magnitude), not the flow direction
        nu_ = nu
        fa[:, 1] = b * (-cl * VT * v3 + Cla * q * (q - nu) - cd * VT * v2)
        fa[:, 2] = b * (cl * VT * v2 - Cla * v2 * (q - w1 * b / 2 - nu) - cd * VT * v3)
        fa[:, 3] = c2 * (cm * VT * VT - P.Cma * VT * (v3 - nu) - b * Cla / 8 * v2 * w1)
    circ = b * (cl * VT - Cla * (q - w1 * b / 2 - nu_))
    rows = np.nonzero(P.itab >= 0)[0] if P.has_tables else None
    if rows is not None:
        fa_t, d_t, ds_t, circ_t = _table_loads(P, rows, v2, v3, w1, lam0 + 0 * v3, delta + 0 * v3, stall, nu)
        fa[rows] = fa_t
        circ = circ.astype(np.result_type(circ, circ_t[0]))
        circ[rows] = circ_t[0]
    out = {"fa": fa, "circ": circ}
    if not with_jacobian:
        return out
    VTs = np.where(VT != 0, VT, 1.0)  # still air: V_T is not differentiable at 0, its products are
    t2, t3 = v2 / VTs, v3 / VTs  # dVT/dv2, dVT/dv3
    d = np.zeros((len(b), 6, N_LOCAL), dtype=fa.dtype)  # d fa / d (v2, v3, w1, lam0, delta, nu)
    d[:, 1, 0] = b * (-cl * v3 * t2 - cd * (VT + v2 * t2))
    d[:, 1, 1] = b * (-cl * (VT + v3 * t3) + Cla * (2 * q - nu_) - cd * v2 * t3)
    d[:, 1, 3] = b * Cla * (2 * q - nu_)
    d[:, 1, 4] = b * (-P.Cld * VT * v3 - 2 * P.Cdd2 * delta * VT * v2)
    d[:, 1, 5] = -b * Cla * q
    d[:, 2, 0] = b * (cl * (VT + v2 * t2) - Cla * (q - w1 * b / 2 - nu_) - cd * v3 * t2)
    d[:, 2, 1] = b * (cl * v2 * t3 - Cla * v2 - cd * (VT + v3 * t3))
    d[:, 2, 2] = b * Cla * v2 * b / 2
    d[:, 2, 3] = -b * Cla * v2
    d[:, 2, 4] = b * (P.Cld * VT * v2 - 2 * P.Cdd2 * delta * VT * v3)
    d[:, 2, 5] = b * Cla * v2
    d[:, 3, 0] = c2 * (2 * cm * VT * t2 - P.Cma * (v3 - nu_) * t2 - b * Cla / 8 * w1)
    d[:, 3, 1] = c2 * (2 * cm * VT * t3 - P.Cma * (VT + (v3 - nu_) * t3))
    d[:, 3, 2] = -c2 * b * Cla / 8 * v2
    d[:, 3, 4] = c2 * P.Cmd * VT * VT
    d[:, 3, 5] = c2 * P.Cma * VT
    dc = np.zeros((len(b), N_LOCAL), dtype=d.dtype)
    dc[:, 0] = b * cl * t2
    dc[:, 1] = b * (cl * t3 - Cla)
    dc[:, 2] = b * Cla * b / 2
    dc[:, 3] = -b * Cla
    dc[:, 4] = b * P.Cld * VT
    dc[:, 5] = b * Cla
    dst = np.zeros((len(b), 6, 2), dtype=fa.dtype)
    dcs = np.zeros((len(b), 2), dtype=fa.dtype)
    if rows is not None:
        d[rows] = d_t
        dst[rows, :, 1] = ds_t
        dc = dc.astype(np.result_type(dc, circ_t[1]))
        dc[rows] = circ_t[1]
        dcs = dcs.astype(np.result_type(dcs, circ_t[2]))
        dcs[rows, 1] = circ_t[2]
    out.update(d=d, dstall=dst, dcirc=dc, dcirc_stall=dcs)
    return out


def strip_loads(P: StripParams, V, W, wind, rho, delta, lam0, with_jacobian=False, stall=None, nu=None):
    """Strip loads [f; m] (n, 6) at the host reference point, host frame (per unit length).

    Parameters
    ----------
    P : StripParams
    V, W, wind : ndarray (n, 3)
        Host velocity (m/s), angular velocity (rad/s) and wind velocity (m/s), host frame.
    rho : float
        Air density, kg/m^3.
    delta : ndarray (n,)
        Effective control deflection of each strip, rad.
    lam0 : ndarray (n,)
        Inflow velocity lambda_0, m/s (zeros for quasi-steady aerodynamics).
    with_jacobian : bool
    stall : ndarray (n, 2), optional
        Dynamic-stall states (alpha_F, f) of the strips (:mod:`flexbeam.aero.stall`); used
        by the strips with ``P.bl``.
    nu : ndarray (n,), optional
        The lifting line's induced normalwash at the three-quarter chord beyond the quarter
        chord's, m/s along a3 (:mod:`flexbeam.aero.lifting_line`): it changes the angle of
        attack, not the direction of the flow.  None: strip theory (seed Eqs. 24-25 as they are).

    Returns
    -------
    loads : ndarray (n, 6)
    jac : dict, only if ``with_jacobian``
        ``dY`` (n, 6, 6) with respect to host [V; Omega], ``dwind`` (n, 6, 3),
        ``dlam0``, ``drho``, ``ddelta``, ``dnu`` (n, 6), ``dstall`` (n, 6, 2).
    """
    ev = _strip_eval(P, V, W, wind, delta, lam0, with_jacobian, stall, nu)
    G = P.to_host()
    unit = np.einsum("nij,nj->ni", G, ev["fa"])
    loads = rho * unit
    if not with_jacobian:
        return loads
    out = local_to_host(P, rho * (G @ ev["d"]))
    out.update(drho=unit, dstall=rho * (G @ ev["dstall"]))
    return loads, out


def strip_circulation(P: StripParams, V, W, wind, delta, lam0, with_jacobian=False, stall=None, nu=None):
    """Circulation of every strip's lift, m^2/s (Kutta-Joukowski: lift per unit span = rho U Gamma).

    The circulatory part of the loads of :func:`strip_loads` (same arguments): linear model
    b (cl V_T - Cl_a (v3 + lambda_0 - omega1 b/2 - nu)), tables b U Cl(alpha) (with the dynamic
    lift on strips with dynamic stall).  Positive for lift along +a3, i.e. a bound vortex along +a1.

    Returns
    -------
    gamma : ndarray (n,)
    jac : dict, only if ``with_jacobian``
        ``dY`` (n, 6), ``dwind`` (n, 3), ``dlam0``, ``ddelta``, ``dnu`` (n,), ``dstall`` (n, 2).
    """
    ev = _strip_eval(P, V, W, wind, delta, lam0, with_jacobian, stall, nu)
    if not with_jacobian:
        return ev["circ"]
    d = local_to_host(P, ev["dcirc"][:, None, :])
    out = {k: v[:, 0] for k, v in d.items()}
    out["dstall"] = ev["dcirc_stall"]
    return ev["circ"], out


def rate_rows(P: StripParams, wind: np.ndarray, n_dir: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows mapping host rates [Vdot; Omegadot; d_0dot, ...] to v3' and omega1': (n, 6 + 3 n_dir) each.

    ``wind`` is the inertial wind, (3,) or one per strip (n, 3).

    A steady inertial wind w = sum_k w_k e_k is seen in the host frame as sum_k w_k d_k, so
    when the section rotates its relative velocity changes through d_k' too
    (v' = R^T (V' + Omega' x r_mc - sum_k w_k d_k')); without this a pitching wing in a wind
    tunnel would miss the U alpha' part of its downwash rate.
    """
    Kv, Kw = P.kin_rows()
    ncol = 6 + 3 * n_dir
    dtype = np.result_type(wind, float)
    v3 = np.zeros((P.n, ncol), dtype=dtype)
    w1 = np.zeros((P.n, ncol), dtype=dtype)
    v3[:, 0:6] = Kv[:, 2]
    w1[:, 0:6] = Kw[:, 0]
    if n_dir == 3:
        a3 = P.R[:, :, 2]  # a3 in the host frame
        wind = np.broadcast_to(wind, (P.n, 3))
        for k in range(3):
            v3[:, 6 + 3 * k:9 + 3 * k] = -wind[:, k, None] * a3
    return v3, w1


def apparent_mass(P: StripParams, v3_row: np.ndarray, w1_row: np.ndarray) -> np.ndarray:
    """Apparent-mass loads per unit density on the host rates: (n, 6, ncol), host frame.

    f_a3 += -rho b Cl_a (b/2) v3' and m_a1 += -2 rho b^2 Cl_a (b^2/32 omega1' - b/8 v3').
    """
    b, Cla = P.b, P.Cla
    rows = np.zeros((P.n, 6, v3_row.shape[1]), dtype=v3_row.dtype)
    rows[:, 2] = (-b * Cla * b / 2)[:, None] * v3_row
    rows[:, 3] = (-2 * b * b * Cla)[:, None] * ((b * b / 32)[:, None] * w1_row - (b / 8)[:, None] * v3_row)
    return P.to_host() @ rows
