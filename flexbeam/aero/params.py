"""The strips' constant data: section coefficients, frames and tables of every strip (set-up).

:func:`flexbeam.aero.build.build_aero` writes them from the aircraft file; the reference
strip theory (:mod:`flexbeam.aero.strip`) and the compiled engine (its "aero.*" arrays,
:mod:`flexbeam.engine.aero_data`) evaluate the loads from them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..structure.rotations import skew


@dataclass(frozen=True, eq=False)
class StripParams:
    """Constant data of n strips (arrays of length n unless stated).

    Attributes
    ----------
    R : ndarray (n, 3, 3)
        Columns a1, a2, a3 in the host frame.
    b : ndarray
        Semichord, m.
    r_mc, r_ac : ndarray (n, 3)
        Host reference point -> mid-chord and -> aerodynamic centre, host frame, m.
    Cl0, Cla, Cd0, Cm0, Cma, Cld, Cmd, Cdd2 : ndarray
        Section coefficients and control derivatives (per rad, per rad^2 for Cdd2).
    ctrl : ndarray of int
        Index of the control input acting on the strip (-1: none).
    gain : ndarray
        Deflection per unit control input.
    tables : tuple of AirfoilTable
        Coefficient tables of the strips that use one (:mod:`flexbeam.aero.airfoils`).
    itab : ndarray of int or None
        Table of each strip (-1: the linear model of seed Eqs. 24-25); None: no tables at all.
    sep_tables : tuple
        Per table, its separation table (:func:`flexbeam.aero.stall.separation_table`) or None.
    bl : ndarray of bool or None
        Strips with dynamic stall (:mod:`flexbeam.aero.stall`); None: none.
    Tp, Tf, alpha0 : ndarray or None
        Their time constants (semichords) and zero-lift angles (rad).
    K1, K2 : ndarray or None
        Their centre-of-pressure coefficients of the dynamic moment, fitted to their tables
        (:func:`flexbeam.aero.stall.moment_coefficients`; None or 0: the table's moment).
    """

    R: np.ndarray
    b: np.ndarray
    r_mc: np.ndarray
    r_ac: np.ndarray
    Cl0: np.ndarray
    Cla: np.ndarray
    Cd0: np.ndarray
    Cm0: np.ndarray
    Cma: np.ndarray
    Cld: np.ndarray
    Cmd: np.ndarray
    Cdd2: np.ndarray
    ctrl: np.ndarray
    gain: np.ndarray
    tables: tuple = ()
    itab: np.ndarray | None = None
    sep_tables: tuple = ()
    bl: np.ndarray | None = None
    Tp: np.ndarray | None = None
    Tf: np.ndarray | None = None
    alpha0: np.ndarray | None = None
    K1: np.ndarray | None = None
    K2: np.ndarray | None = None

    @property
    def has_tables(self) -> bool:
        """True if some strip uses an airfoil table."""
        return self.itab is not None and bool(np.any(self.itab >= 0))

    @property
    def n(self) -> int:
        """Number of strips."""
        return len(self.b)

    def to_host(self) -> np.ndarray:
        """(n, 6, 6) map from [f_a; m_a] to host loads [f; m] at the reference point."""
        G = np.zeros((self.n, 6, 6))
        G[:, 0:3, 0:3] = self.R
        G[:, 3:6, 3:6] = self.R
        G[:, 3:6, 0:3] = skew(self.r_ac) @ self.R
        return G

    def kin_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """(n, 3, 6) map from host [V; Omega] to (v_a, omega_a), without the wind."""
        Rt = np.swapaxes(self.R, 1, 2)
        Kv = np.concatenate([Rt, -Rt @ skew(self.r_mc)], axis=2)
        Kw = np.concatenate([np.zeros_like(Rt), Rt], axis=2)
        return Kv, Kw
