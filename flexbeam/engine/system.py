"""The aircraft as an implicit system, evaluated by the compiled engine: :class:`flexbeam.System`.

R(xdot, x, u) = E(u) xdot + f(x, u) = 0 and its Jacobians dR/dx, dR/dxdot = E(u) and dR/du, all
evaluated by the compiled engine (:class:`flexbeam.engine.model.NativeModel`) from the data image
of the system's set-up (:class:`flexbeam.system.setup.SystemSetup`).  One residual serves every
analysis: static equilibrium and trim solve R(0, x, u) = 0, modal and stability analysis use the
pencil (dR/dx, dR/dxdot), time marching wraps R in an implicit scheme.

The numpy implementation of the same residual, :class:`flexbeam.system.system.ReferenceSystem`,
is the reference the tests hold the engine to; here it runs only where the engine cannot be
built (no C compiler), with a one-line warning, slowly.
"""
from __future__ import annotations

import weakref
from collections import OrderedDict

import numpy as np
import scipy.sparse as sp

from ..model.aircraft import Aircraft, Boundary
from ..system.setup import SystemSetup
from . import binding


class System(SystemSetup):
    """The discretised aircraft as an implicit system (evaluated by the compiled engine).

    Parameters
    ----------
    aircraft : Aircraft
        A model (validated here).
    boundary : Boundary, optional
        Overrides the model's boundary condition (``solve_static`` supports a free
        structure at its reference node this way).
    inertial_axes : bool
        Carry the three inertial axes as direction states even where gravity alone would do,
        so that a wind (an inertial vector) can act on a free aircraft.  Their redundancy adds
        roots at zero to the linearisation (dropped by :func:`flexbeam.stability`).

    Attributes
    ----------
    aircraft, mesh, layout, directions
    boundary : Boundary
        The boundary condition in force.
    clamped : bool
    root : int
        Global index of the boundary node (clamped or reference node).
    aero : flexbeam.system.setup.AeroSetup or None
    compiled : bool
        True when the engine evaluates (False: the numpy reference, no C compiler).

    Notes
    -----
    Layouts and units of x, R and u: :mod:`flexbeam.structure.state`; input names:
    :meth:`input_names`.  Evaluations take real arrays (complex-step checks run on the
    reference).  A System pickles as its aircraft and options (the compiled model is rebuilt).
    """

    def __init__(self, aircraft: Aircraft, boundary: Boundary | None = None, inertial_axes: bool = False):
        super().__init__(aircraft, boundary=boundary, inertial_axes=inertial_axes)
        self._args = (aircraft, boundary, inertial_axes)
        if binding.available():
            from .model import NativeModel

            self._eval = NativeModel(self)
            self.compiled = True
        else:  # no C compiler: the reference, slowly (available() warned once)
            from ..system.system import ReferenceSystem

            self._eval = _Reference(ReferenceSystem(aircraft, boundary=boundary, inertial_axes=inertial_axes))
            self.compiled = False

    def __reduce__(self):
        return type(self), self._args

    @classmethod
    def of(cls, aircraft: Aircraft, boundary: Boundary | None = None, inertial_axes: bool = False) -> "System":
        """The System of ``aircraft``: built on first use and kept for the few aircraft used last
        (:data:`KEPT`), so that analyses called again on the same aircraft object (a sweep of
        speeds, a trim then a simulation) share its set-up and compiled model.

        Parameters
        ----------
        aircraft : Aircraft
        boundary : Boundary, optional
        inertial_axes : bool
            As :class:`System`.

        Returns
        -------
        System
        """
        key = (id(aircraft), boundary, bool(inertial_axes))
        hit = _KEPT.get(key)
        if hit is not None and hit[0]() is aircraft:
            _KEPT.move_to_end(key)
            return hit[1]
        system = cls(aircraft, boundary=boundary, inertial_axes=inertial_axes)
        _KEPT[key] = (weakref.ref(aircraft), system)
        while len(_KEPT) > KEPT:
            _KEPT.popitem(last=False)
        return system

    # ------------------------------------------------------------------ evaluation
    def f(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The non-rate part f(x, u) of R = E(u) xdot + f (n,)."""
        return self._eval.f(x, u)

    def rate_jacobian(self, u: np.ndarray | None = None) -> sp.csc_matrix:
        """dR/dxdot = E(u) (sparse CSC): constant, except for the apparent mass and the inflow
        forcing, which depend on the density and the wind.

        Parameters
        ----------
        u : ndarray, optional
            Inputs (only density and wind are used); default :meth:`default_inputs`.
        """
        return self._eval.rate(self.default_inputs() if u is None else u)

    def residual(self, xdot: np.ndarray, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """R(xdot, x, u).  Units per equation: see :mod:`flexbeam.structure.state`."""
        return self._eval.residual(xdot, x, u)

    def jacobian(self, xdot: np.ndarray, x: np.ndarray, u: np.ndarray) -> sp.csc_matrix:
        """dR/dx (sparse CSC); independent of xdot."""
        return self._eval.jacobian(x, u)

    def input_jacobian(self, xdot: np.ndarray, x: np.ndarray, u: np.ndarray) -> sp.csc_matrix:
        """dR/du (sparse CSC)."""
        return self._eval.input_jacobian(xdot, x, u)

    def shape_arrays(self, x: np.ndarray):
        """Deformed shape of state ``x`` (the strains integrated from the boundary node,
        :func:`flexbeam.analysis.shape.recover_shape`): node positions (N, 3), node frames
        (N, 3, 3), element start and end frames (E, 3, 3), file frame."""
        return self._eval.shape(self, x)

    def trim_solver(self):
        """The compiled trim solver of this free aircraft (:class:`flexbeam.engine.trim.NativeTrim`,
        built on first use), or None without the engine."""
        if not self.compiled:
            return None
        if getattr(self, "_trim", None) is None:
            from .trim import NativeTrim
            from .trim_data import problem_arrays

            fl = self.aircraft.flight
            self._trim = NativeTrim(self._eval, problem_arrays(self, self.initial_state(), [
                fl.airspeed, fl.density, fl.flight_path_angle, 0.0, 0.0, 0.0]))
        return self._trim

    def reaction(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Support reaction [F, M] at the boundary node (node frame, N and N m).

        The force and moment the support applies to the structure, i.e. minus the nodal
        balance of the other loads; zero for a free structure in equilibrium.
        """
        return self._eval.reaction(x, u)

    def hold_lifting_line(self, x: np.ndarray, u: np.ndarray) -> None:
        """Hold the lifting line's influence coefficients at those of the geometry of ``x``
        (rounded; the engine's march does so over each step) until :meth:`release_lifting_line`;
        nothing without the lifting line (``induced_flow = "lifting-line"``).

        Parameters
        ----------
        x, u : ndarray
            The state and inputs whose geometry sets them.
        """
        self._eval.hold_lifting_line(x, u)

    def release_lifting_line(self) -> None:
        """End :meth:`hold_lifting_line`: the coefficients follow the state again."""
        self._eval.release_lifting_line()


#: Systems kept by :meth:`System.of` (the last used, by aircraft object, boundary and axes).
KEPT = 8
_KEPT: OrderedDict = OrderedDict()


class _Reference:
    """The reference system with the compiled model's interface (the no-compiler path)."""

    def __init__(self, ref):
        self.ref = ref

    def f(self, x, u):
        return self.ref.f(x, u)

    def rate(self, u):
        return self.ref.rate_jacobian(u)

    def residual(self, xdot, x, u):
        return self.ref.residual(xdot, x, u)

    def jacobian(self, x, u):
        return self.ref.jacobian(np.zeros_like(x), x, u)

    def input_jacobian(self, xdot, x, u):
        return self.ref.input_jacobian(xdot, x, u)

    def reaction(self, x, u):
        return self.ref.reaction(x, u)

    def shape(self, system, x):
        return self.ref.shape_arrays(x)

    def hold_lifting_line(self, x, u):
        self.ref.hold_lifting_line(x, u)

    def release_lifting_line(self):
        self.ref.release_lifting_line()
