"""The dynamic-stall model's data: its options, constants and the tables fitted at set-up.

The model itself (its equations and loads) is :mod:`flexbeam.aero.stall`; what is here is
constant per aircraft: the [LB89] time constants, the separation table f_st and Cl_fs of an
airfoil table and the moment coefficients K1, K2 fitted to it (written into the engine's data
by :mod:`flexbeam.engine.aero_data`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .airfoils import AirfoilTable

LB89_TP = 1.7
"""Pressure (lift) lag time constant T_p, semichords (Leishman & Beddoes 1989, NACA 0012)."""
LB89_TF = 3.0
"""Separation-point lag time constant T_f, semichords (Leishman & Beddoes 1989, NACA 0012)."""
MOMENT_FIT_RANGE_RAD = np.radians(30.0)
"""Angles |alpha - alpha_0| over which K1, K2 are fitted to the table's moment (Kirchhoff range)."""
N_STATES = 2
"""States per strip: alpha_F (rad) and f (separation point, 0..1)."""


@dataclass(frozen=True)
class DynamicStall:
    """A surface's dynamic-stall option (Beddoes-Leishman type, :mod:`flexbeam.aero.stall`).

    Attributes
    ----------
    Tp, Tf : float
        Pressure-lag and separation-lag time constants, in semichords (b / U).
    """

    Tp: float = LB89_TP
    Tf: float = LB89_TF


def separation_table(tab: AirfoilTable, Cla: float, alpha0: float) -> AirfoilTable:
    """The static separation point f_st and fully separated lift Cl_fs at the table's angles,
    as an :class:`AirfoilTable` whose ``Cl`` column is f_st and ``Cd`` column is Cl_fs (the
    same C1 interpolation as the table)."""
    a, cl = tab.alpha, tab.Cl
    lin = Cla * (a - alpha0)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(np.abs(lin) > 1e-12, cl / np.where(lin != 0, lin, 1.0), 1.0)
    root = 2.0 * np.sqrt(np.clip(r, 0.0, None)) - 1.0
    f = np.clip(root, 0.0, 1.0) ** 2
    attached = f > 1.0 - 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        fs = np.where(attached, cl / 2.0, (cl - lin * f) / np.where(attached, 1.0, 1.0 - f))
    return AirfoilTable(a, f, fs, np.zeros_like(a), source=f"separation of {tab.source}")


def moment_coefficients(tab: AirfoilTable, sep: AirfoilTable, alpha0: float) -> tuple[float, float]:
    """K1, K2 of the moment term, fitted to the table's own moment.

    Least squares of Cm_st(a) - Cm_st(alpha_0) = Cl_st(a) [K1 (1 - f_st) + K2 sin(pi f_st^2)]
    at the table's angles with |a - alpha_0| <= :data:`MOMENT_FIT_RANGE_RAD`.

    Parameters
    ----------
    tab : AirfoilTable
        The section's table.
    sep : AirfoilTable
        Its separation table (:func:`separation_table`).
    alpha0 : float
        Zero-lift angle, rad.

    Returns
    -------
    (float, float)
        K1, K2; (0, 0) if no angle in the range is separated or the table has no moment.
    """
    a = tab.alpha
    sel = np.abs(a - alpha0) <= MOMENT_FIT_RANGE_RAD + 1e-12
    (fst, _, _), _ = sep.evaluate(a[sel])
    (_, _, cm0), _ = tab.evaluate(np.array(alpha0))
    cl, cm = tab.Cl[sel], tab.Cm[sel] - float(cm0)
    M = np.column_stack([cl * (1 - fst), cl * np.sin(np.pi * fst * fst)])
    if not np.any(np.abs(M) > 1e-12) or not np.any(np.abs(cm) > 1e-12):
        return 0.0, 0.0
    k, *_ = np.linalg.lstsq(M, cm, rcond=None)
    return float(k[0]), float(k[1])
