"""The constant rate terms of the intrinsic beam element (set-up: no state enters them).

The element residual of :mod:`flexbeam.structure.beam` contains ``-dl * (rate @ zdot)``, with
``rate`` a constant matrix of the element's compliance S and mass Mass; the System's set-up
assembles it into the constant part of dR/dxdot (:class:`flexbeam.system.setup.SystemSetup`).
"""
from __future__ import annotations

import numpy as np


def element_rate_matrix(S: np.ndarray, Mass: np.ndarray, n_dir: int) -> np.ndarray:
    """d phi_rate / d zdot: the constant (E, nz, nz) matrix of the rate terms.

    The element residual contains ``-dl * (rate @ zdot)``: P', H' in the F, M rows
    (Mass acting on Vdot, Omegadot) and gamma', kappa' in the V, Omega rows (S acting on
    Fdot, Mdot).
    """
    ne = S.shape[0]
    nz = 12 + 3 * n_dir
    rate = np.zeros((ne, nz, nz))
    rate[:, 0:6, 6:12] = Mass
    rate[:, 6:12, 0:6] = S
    return rate
