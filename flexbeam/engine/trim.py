"""The compiled trim solver of a system (``fmu_src/engine/trim.c``).

:class:`NativeTrim` holds the trim problem of a free aircraft as data (the "trim.*" arrays of
:func:`flexbeam.engine.trim_data.problem_arrays`) over its compiled model and solves it by the
Newton method and weight continuation of :func:`flexbeam.analysis.trim.trim`, every Newton step
on the engine's residual and analytic Jacobians (dR/dx, dR/du) with a bordered banded LU.  It is
what :func:`flexbeam.trim` runs; the FMU re-trims with the same solver (``fb_engine_trim``).
"""
from __future__ import annotations

import ctypes as ct

import numpy as np

from . import binding
from .binding import EngineError, f64, vec


class NativeTrim:
    """The trim solver of a compiled model.

    Parameters
    ----------
    model : flexbeam.engine.model.NativeModel
        The aircraft's compiled residual (kept alive by the solver).
    arrays : dict of str -> ndarray
        Its trim problem (:func:`flexbeam.engine.trim_data.problem_arrays`).

    Raises
    ------
    EngineError
        The engine refused the data (the reason in the message).
    """

    def __init__(self, model, arrays: dict):
        self._lib = L = binding.lib()
        self.model = model
        self._t = None
        table = binding.Table(arrays)  # (the solver copies what it reads)
        t, msg = ct.c_void_p(), ct.create_string_buffer(binding.MSG_LEN)
        rc = L.fb_trim_create(ct.byref(table.data), model._handle, ct.byref(t), msg)
        binding.check(rc, lambda: msg.value.decode(errors="replace"))
        if not t:
            raise EngineError(binding.C["FB_ERR_DATA"], "the data have no trim arrays")
        self._t = t
        self.n = model.n + 9  # (wings level; a lateral maneuver has three more)

    def __del__(self):
        t, self._t = getattr(self, "_t", None), None
        if t:
            self._lib.fb_trim_free(t)

    def solve_from(self, u_base, airspeed_m_s: float, density_kg_m3: float, flight_path_angle_rad: float, z0,
                   weight_march: bool, tol: float = 1e-9, max_iter: int = 30, maneuver=None,
                   maneuver_march: bool = False) -> tuple[np.ndarray, dict]:
        """Newton's method from the trim unknowns ``z0`` (fb_trim_solve_from).

        Parameters
        ----------
        u_base : ndarray (nu,)
            Inputs in which the density, thrust, controls and weight fraction are set.
        airspeed_m_s, density_kg_m3, flight_path_angle_rad : float
        z0 : ndarray
            [x, the six multipliers, the border of the maneuver] (n + 9 in wings-level flight,
            n + 12 in a lateral maneuver: flexbeam.analysis.trim._TrimProblem's unknowns).
        weight_march : bool
            March the weight fraction from 0 to 1 (a start from scratch) instead of one solve.
        tol, max_iter
            Newton's tolerance on the scaled residual and its iterations per solve.
        maneuver : sequence of 4 float, optional
            Bank angle rad, load factor, sideslip rad, turn at sideslip (0 or 1), as
            fb_trim_solve_maneuver takes them; None: wings level.
        maneuver_march : bool
            March the maneuver from wings-level flight (z0 a wings-level trim at this condition).

        Returns
        -------
        (ndarray, dict)
            z and ``iterations``, ``residual_norm``, ``steps``, ``weight_fraction`` (the fraction
            of the march reached), ``converged`` and ``reason`` (why not).
        """
        man = None if maneuver is None else vec(maneuver, 4, "maneuver")
        n = self.model.n + 6 + (3 if man is None else (3 if _symmetric(man) else 6))
        u, z = vec(u_base, self.model.nu, "u_base"), vec(z0, n, "z0").copy()
        out, info = np.empty(n), np.zeros(4)
        msg = ct.create_string_buffer(binding.MSG_LEN)
        kind = 2 if maneuver_march else int(bool(weight_march))
        rc = self._lib.fb_trim_solve_from(self._t, f64(u), float(airspeed_m_s), float(density_kg_m3),
                                          float(flight_path_angle_rad), None if man is None else f64(man), f64(z),
                                          kind, float(tol), int(max_iter), f64(out), f64(info), msg)
        if rc and rc != binding.C["FB_ERR_NEWTON"]:
            raise EngineError(rc, msg.value.decode(errors="replace"))
        return out, {"iterations": int(info[0]), "residual_norm": float(info[1]), "steps": int(info[2]),
                     "weight_fraction": float(info[3]), "converged": rc == 0,
                     "reason": msg.value.decode(errors="replace")}


def _symmetric(man) -> bool:
    """Whether a maneuver (bank, load factor, sideslip, turn at sideslip) keeps the wings-level
    unknowns (a pull-up or push-over, or wings level): no lateral border."""
    return man[0] == 0.0 and man[2] == 0.0
