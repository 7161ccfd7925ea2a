"""Dynamic stall: a Beddoes-Leishman type state-space model of the strips' lift.

The model is the incompressible state-space form of Hansen, Gaunaa & Madsen (2004, Risoe-R-
1354(EN), [HGM04]) of the Leishman & Beddoes (1989, J. AHS 34(3), [LB89]) model, with its
attached-flow (Wagner) lag supplied by flexbeam's Peters inflow instead of two indicial
states: the strip's effective angle of attack alpha_E is the one its loads already use
(:func:`flexbeam.aero.strip.effective_flow`: three-quarter-chord normalwash with the inflow
lambda_0, the gust lag and the pitch rate).  Two states per strip, in semichord time
tau = U t / b (U the strip's effective speed, b its semichord):

    alpha_F' = -(U / (b T_p)) wrap(alpha_F - alpha_E)         (pressure lag, T_p)
    f'       = -(U / (b T_f)) (f - f_st(alpha_F))              (separation-point lag, T_f)

with f_st the static separation point from the airfoil table by Kirchhoff's flow,

    Cl_st(alpha) = Cl_a (alpha - alpha_0) ((1 + sqrt f_st) / 2)^2,
    i.e. f_st = (clip(2 sqrt(Cl_st / (Cl_a (alpha - alpha_0))) - 1, 0, 1))^2,

and the lift that replaces the table's Cl(alpha_E) ([HGM04] Eq. 19, without its non-
circulatory term, which flexbeam's apparent mass carries), written about the static state:

    Cl_dyn = Cl_st(alpha_E) + (Cl_inv(alpha_E) - Cl_fs(alpha_E)) (f - f_st(alpha_E)),
    Cl_inv = Cl_a (alpha - alpha_0)  (inviscid lift),
    Cl_fs = (Cl_st - Cl_inv f_st) / (1 - f_st)  (fully separated lift; Cl_st / 2 where
            f_st = 1, as [HGM04]).

Where f_st < 1 this is [HGM04]'s Cl_inv f + Cl_fs (1 - f) exactly; where the table lies above
the inviscid line (Cl_st > Cl_inv, f_st clipped to 1, as measured sections often do just below
stall) it keeps the table's lift in steady flow, which [HGM04]'s form would cap at Cl_inv.

The quarter-chord moment adds to the table's Cm(alpha_E) the shift of the centre of pressure
with the separation point of Kirchhoff's flow ([LB89], its C_M^f: x_cp - 1/4 = -(K0 + K1 (1 - f)
+ K2 sin(pi f^2)) times the normal force), taken as the difference between the lagged f and the
static f_st, so that the table's moment stays exact in steady flow:

    Cm_dyn = Cm_st(alpha_E) + Cl_dyn h(f) - Cl_st(alpha_E) h(f_st(alpha_E)),
    h(f) = K1 (1 - f) + K2 sin(pi f^2)        (h(1) = 0: attached flow adds nothing).

K1, K2 are fitted to the table itself (:func:`moment_coefficients`, least squares of
Cm_st - Cm_st(alpha_0) = Cl_st h(f_st) over |alpha - alpha_0| <= 30 deg), not taken from
[LB89]'s NACA 0012 values: the table's own post-stall moment fixes how far the centre of
pressure moves, and a table without a moment (Cm = 0) gets none.  While separation lags on the
upstroke (f > f_st) the moment stays nearer its attached value (delayed moment stall); on the
downstroke (f < f_st) it is more nose-down (moment hysteresis).

f_st and Cl_fs are evaluated at the table's angles and interpolated like the table (monotone
C1 cubics, :mod:`flexbeam.aero.airfoils`), so in steady flow (f = f_st(alpha_E)) Cl_dyn and
Cm_dyn are the table's Cl and Cm at its angles, and below stall (f_st = 1 around alpha_0) f
stays 1 and the loads are the table's: the model does nothing.  Drag stays the table's at
alpha_E; the leading-edge vortex lift of [LB89] (and its moment) is not modelled.  Defaults
T_p = 1.7, T_f = 3.0 semichords ([LB89], NACA 0012 at low Mach number).

``wrap`` maps an angle to (-pi, pi]: alpha_F follows alpha_E the short way round the circle.
"""
from __future__ import annotations

import numpy as np

from .stall_model import (LB89_TF, LB89_TP, MOMENT_FIT_RANGE_RAD, N_STATES, DynamicStall,  # noqa: F401
                          moment_coefficients, separation_table)


def wrap(a):
    """Angle to (-pi, pi] (real part; a complex step passes through)."""
    return a - 2.0 * np.pi * np.round(np.real(a) / (2.0 * np.pi))


def section_state(P, rows, alpha):
    """The static table's Cl and the separation table's f_st and Cl_fs of the strips ``rows`` at
    effective angle ``alpha``, with their d/dalpha: the table look-ups that :func:`dynamic_lift`
    and :func:`dynamic_moment` share (evaluate once, pass to both).

    Returns
    -------
    dict of str -> ndarray
        ``clst``, ``dclst``, ``fst``, ``dfst``, ``clfs``, ``dclfs`` (len(rows); zero for strips
        whose table has no separation table) and ``has`` (bool: the strip's table has one).
    """
    out = {k: np.zeros(len(rows), dtype=np.result_type(alpha, float))
           for k in ("clst", "dclst", "fst", "dfst", "clfs", "dclfs")}
    out["has"] = np.zeros(len(rows), bool)
    itab = P.itab[rows]
    for k, sep in enumerate(P.sep_tables):
        sel = itab == k
        if not np.any(sel) or sep is None:
            continue
        out["has"][sel] = True
        (out["fst"][sel], out["clfs"][sel], _), (out["dfst"][sel], out["dclfs"][sel], _) = sep.evaluate(alpha[sel])
        (out["clst"][sel], _, _), (out["dclst"][sel], _, _) = P.tables[k].evaluate(alpha[sel])
    return out


def dynamic_lift(P, rows, alpha, f, sec=None):
    """Cl_dyn of the strips ``rows`` at effective angle ``alpha`` and separation state ``f``,
    with d/dalpha and d/df (the table's Cl, Cl_fs and f_st at ``alpha``; module docstring).
    ``sec``: :func:`section_state` of the same strips and angles, if already evaluated."""
    sec = section_state(P, rows, alpha) if sec is None else sec
    fst, dfst, clst, dclst = sec["fst"], sec["dfst"], sec["clst"], sec["dclst"]
    gap = P.Cla[rows] * (alpha - P.alpha0[rows]) - sec["clfs"]  # Cl_inv - Cl_fs
    has = sec["has"]
    cl = np.where(has, clst + gap * (f - fst), 0.0)
    da = np.where(has, dclst + (P.Cla[rows] - sec["dclfs"]) * (f - fst) - gap * dfst, 0.0)
    df = np.where(has, gap, 0.0)
    return cl, da, df


def moment_shape(f, K1, K2):
    """h(f) = K1 (1 - f) + K2 sin(pi f^2) and dh/df (the [LB89] centre-of-pressure terms)."""
    return K1 * (1 - f) + K2 * np.sin(np.pi * f * f), -K1 + 2 * np.pi * f * K2 * np.cos(np.pi * f * f)


def dynamic_moment(P, rows, alpha, f, cl, dcl_da, dcl_df, sec=None):
    """The moment change Cl_dyn h(f) - Cl_st h(f_st(alpha)) of the strips ``rows`` at effective
    angle ``alpha`` and separation state ``f``, given their Cl_dyn ``cl`` and its derivatives
    (:func:`dynamic_lift`), with d/dalpha and d/df (zero for strips without K1, K2).
    ``sec``: :func:`section_state` of the same strips and angles, if already evaluated."""
    dtype = np.result_type(alpha, f, cl)
    if P.K1 is None:
        z = np.zeros(len(rows), dtype=dtype)
        return z, z.copy(), z.copy()
    sec = section_state(P, rows, alpha) if sec is None else sec
    fst, dfst, clst, dclst = sec["fst"], sec["dfst"], sec["clst"], sec["dclst"]
    K1, K2 = P.K1[rows], P.K2[rows]
    h, dh = moment_shape(f, K1, K2)
    hs, dhs = moment_shape(fst, K1, K2)
    dcm = np.asarray(cl * h - clst * hs, dtype=dtype)
    da = np.asarray(dcl_da * h - dclst * hs - clst * dhs * dfst, dtype=dtype)
    df = np.asarray(dcl_df * h + cl * dh, dtype=dtype)
    return dcm, da, df


def stall_equations(P, ef: dict, s):
    """Non-rate parts of the dynamic-stall equations of every strip (n, 2) (their rate part is
    s'), with derivatives on the local strip variables (n, 2, 6) and on the
    states (n, 2, 2).  ``ef`` is :func:`flexbeam.aero.strip.effective_flow` of all strips
    (its columns: (v2, v3, omega1, lambda_0, delta, nu)).
    Strips without the model carry s' + s = 0 (their states stay zero)."""
    n = P.n
    dtype = np.result_type(s, ef["alpha"], ef["U"])
    r = np.array(s, dtype=dtype, copy=True)
    dloc = np.zeros((n, 2, ef["dU"].shape[1]), dtype=dtype)
    ds = np.zeros((n, 2, 2), dtype=dtype)
    ds[:, 0, 0] = ds[:, 1, 1] = 1.0
    bl = np.nonzero(P.bl)[0] if P.bl is not None else np.zeros(0, int)
    if not len(bl):
        return r, dloc, ds
    aF, f = s[bl, 0], s[bl, 1]
    U, aE = ef["U"][bl], ef["alpha"][bl]
    b, Tp, Tf = P.b[bl], P.Tp[bl], P.Tf[bl]
    fst = np.zeros(len(bl), dtype=np.result_type(aF, float))
    dfst = np.zeros_like(fst)
    itab = P.itab[bl]
    for k, sep in enumerate(P.sep_tables):
        sel = itab == k
        if np.any(sel) and sep is not None:
            (fv, _, _), (dv, _, _) = sep.evaluate(aF[sel])
            fst[sel], dfst[sel] = fv, dv
    kp, kf = U / (b * Tp), U / (b * Tf)
    dev = wrap(aF - aE)
    r[bl, 0] = kp * dev
    r[bl, 1] = kf * (f - fst)
    dU, da = ef["dU"][bl], ef["dalpha"][bl]
    dloc[bl, 0] = (dev / (b * Tp))[:, None] * dU - kp[:, None] * da
    dloc[bl, 1] = ((f - fst) / (b * Tf))[:, None] * dU
    ds[bl, 0, 0] = kp
    ds[bl, 1, 0] = -kf * dfst
    ds[bl, 1, 1] = kf
    return r, dloc, ds


__all__ = ["DynamicStall", "LB89_TF", "LB89_TP", "MOMENT_FIT_RANGE_RAD", "N_STATES", "dynamic_lift",
           "dynamic_moment", "moment_coefficients", "moment_shape", "section_state", "separation_table",
           "stall_equations",
           "wrap"]
