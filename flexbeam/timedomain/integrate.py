"""Implicit time marching of the aircraft DAE R(xdot, x, u(t)) = E(u) xdot + f(x, u) = 0.

The step runs in the compiled engine (``fmu_src/engine/march.c``, through
:class:`flexbeam.engine.native.NativeEngine`); its numpy reference, which the tests hold it to
and which runs without a C compiler, is :class:`flexbeam.timedomain.reference.ReferenceStepper`.
The scheme is BDF2 (second order, L-stable, so it damps the stiff axial/shear and inflow
roots and handles the algebraic equations) with variable steps, started and restarted after
input jumps by the implicit Euler step; ``method="trapezoid"`` (second order, no numerical
damping: free vibration energy is conserved for linear motion) is offered for checks.
Each step solves G(x) = E(u) (a x + c) + f(x, u) = 0 by Newton's method on the analytic sparse
Jacobian a E + dR/dx, with the LU factor reused across iterations and steps (modified Newton)
and refreshed when convergence slows or the step size changes (the factors of the last two
coefficients a are kept: a restart's Euler step and the BDF2 steps after it each find theirs
again); a step that still fails is
retried with halved sub-steps, and after the retries an :class:`IntegrationError` reports the
time, the step size and the residual.

The reference node's inertial position and attitude (a unit quaternion) are integrated
alongside, from its velocity and angular velocity, by the trapezoidal rule on the converged
states (they feed back into nothing, so they do not enter the Newton system).

:meth:`Stepper.step` maps a :class:`MarchState` to the next (a march state is what an FMU
holds and can save and restore); :func:`flexbeam.timedomain.simulate.simulate` drives it over a time span.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np

from ..engine.binding import C
from ..engine.native import EngineError, NativeEngine, available
from ..errors import FlexbeamError
from ..structure.rotations import matrix_quat, quat_matrix

#: Newton factors a Stepper keeps (as the compiled march, fmu_src/engine/march.c N_FACTORS).
N_FACTORS = 2
ERR_NEWTON, ERR_NONFINITE = C["FB_ERR_NEWTON"], C["FB_ERR_NONFINITE"]


class IntegrationError(FlexbeamError, RuntimeError):
    """A time step failed after all retries.

    Attributes
    ----------
    time : float
        Start of the failed step, s.
    dt : float
        Smallest step size tried, s.
    residual : float
        Scaled residual norm at the last attempt.
    """

    def __init__(self, message: str, time: float, dt: float, residual: float):
        super().__init__(message)
        self.time, self.dt, self.residual = time, dt, residual


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of the quaternion q = [w, x, y, z] (normalised first; node frame ->
    inertial), the formula of the engine's kinematics (kinematics.c)."""
    return quat_matrix(np.asarray(q, dtype=float))


def matrix_to_quat(C: np.ndarray) -> np.ndarray:
    """Unit quaternion [w, x, y, z] of a rotation matrix (Shepperd's method), as the engine's
    kinematics (kinematics.c)."""
    return matrix_quat(np.ascontiguousarray(C, dtype=float))


@dataclass(frozen=True, eq=False)
class MarchState:
    """Everything a step needs: the time, the unknowns and the history of the scheme.

    Attributes
    ----------
    t : float
        s.
    x : ndarray
        The unknowns (see :mod:`flexbeam.structure.state`).
    xdot : ndarray
        Their rates at ``t`` (from the last step; zeros at a steady start).
    x_prev : ndarray or None
        Unknowns one step back (BDF2 history), None after a (re)start.
    dt_prev : float
        Size of the last step, s.
    u : ndarray
        Inputs in force at ``t``.
    position : ndarray (3,)
        Reference node position in the inertial frame, m.
    quaternion : ndarray (4,)
        Attitude of the reference node's frame, node frame -> inertial, [w, x, y, z].
    """

    t: float
    x: np.ndarray
    xdot: np.ndarray
    x_prev: np.ndarray | None
    dt_prev: float
    u: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray

    def copy(self) -> "MarchState":
        """A deep copy (states are shared read-only otherwise)."""
        return replace(self, x=self.x.copy(), xdot=self.xdot.copy(),
                       x_prev=None if self.x_prev is None else self.x_prev.copy(), u=self.u.copy(),
                       position=self.position.copy(), quaternion=self.quaternion.copy())


@dataclass
class StepStats:
    """Counters of the Newton work done, for benchmarks and diagnostics."""

    steps: int = 0
    iterations: int = 0
    factorizations: int = 0
    jacobians: int = 0
    rejected: int = 0


def start_state(system, x: np.ndarray, u: np.ndarray, t: float = 0.0, position=None,
                attitude: np.ndarray | None = None, xdot: np.ndarray | None = None) -> MarchState:
    """A march state at rest in the scheme's history (a steady start, or after a restart).

    Parameters
    ----------
    system : System
    x, u : ndarray
        Unknowns and inputs.
    t : float
        s.
    position : ndarray (3,), optional
        The reference node's inertial position, m (default the origin).
    attitude : ndarray (3, 3), optional
        The reference node frame's orientation C^{iB} (default identity times the node frame,
        i.e. the file frame is inertial).
    xdot : ndarray, optional
        Rates (default zero).

    Returns
    -------
    MarchState
    """
    C = system.mesh.node_frame[system.root] if attitude is None else attitude
    return MarchState(t=float(t), x=np.array(x, float), xdot=np.zeros_like(x) if xdot is None else xdot,
                      x_prev=None, dt_prev=0.0, u=np.array(u, float),
                      position=np.zeros(3) if position is None else np.array(position, float),
                      quaternion=matrix_to_quat(C))


class Stepper:
    """Implicit stepper for one system: the step of the compiled engine.

    Each :meth:`step` maps a :class:`MarchState` to the next with the engine's march
    (``fb_engine_step_u``: BDF2 or trapezoid, modified Newton on the banded LU, step halving, the
    reference node's kinematics), the factor kept across steps as the engine keeps it.  Without
    a C compiler, for full Newton (``reuse=False``) and with ``engine="python"`` the same step is
    the numpy reference's (:class:`flexbeam.timedomain.reference.ReferenceStepper`, which the
    engine mirrors decision for decision).

    Parameters
    ----------
    system : System
    method : {"bdf2", "trapezoid"}
    tol : float
        Newton tolerance on the Newton step scaled by the typical magnitude of each unknown
        (forces by the weight, velocities by the airspeed, ...): 1e-6 keeps the iteration error
        well below the O(dt^2) truncation error at dt = 0.01 s.
    max_iter : int
        Newton iterations per attempt.
    reuse : bool
        Keep the LU factor across iterations and steps (modified Newton); False refactorises
        at every iteration (full Newton, for comparison; the reference's step).
    max_halvings : int
        Sub-step halvings of a failing step before giving up.
    engine : {"native", "python"}
        "native" (default): the compiled engine's step; "python": the numpy reference's.

    Attributes
    ----------
    s : System
    stats : StepStats
        Newton work so far.
    x_scale, r_scale : ndarray
        Typical magnitudes of the unknowns and equations (:meth:`flexbeam.System.scales`).
    """

    def __init__(self, system, method: str = "bdf2", tol: float = 1e-6, max_iter: int = 10,
                 reuse: bool = True, max_halvings: int = 6, engine: str = "native"):
        if engine not in ("native", "python"):
            raise ValueError(f"engine must be 'native' or 'python', got {engine!r}")
        if method not in ("bdf2", "trapezoid"):
            raise ValueError(f"method must be 'bdf2' or 'trapezoid', got {method!r}")
        self.s = system
        self.method, self.tol, self.max_iter, self.reuse, self.max_halvings = method, tol, max_iter, reuse, max_halvings
        self.engine = engine
        self.x_scale, self.r_scale = system.scales(system.default_inputs())
        self._eng = self._ref = self._last = None
        if engine == "native" and reuse and available():
            try:
                self._eng = NativeEngine(system, system.initial_state(), system.default_inputs(), method=method,
                                         tol=tol, max_iter=max_iter, max_halvings=max_halvings)
            except (EngineError, ValueError) as exc:  # a model the engine cannot take: the reference steps
                warnings.warn(f"the compiled engine cannot take this system ({str(exc).splitlines()[0]}); "
                              "using the numpy reference stepper", RuntimeWarning, stacklevel=2)
        if self._eng is None:
            from .reference import ReferenceStepper

            self._ref = ReferenceStepper(system, method=method, tol=tol, max_iter=max_iter, reuse=reuse,
                                         max_halvings=max_halvings)
            self.stats = self._ref.stats
        else:
            self.stats = StepStats()
            self._counts = self._eng.stats()

    @property
    def compiled(self) -> bool:
        """True when the engine steps (False: the numpy reference)."""
        return self._eng is not None

    def initial_state(self, x: np.ndarray, u: np.ndarray, t: float = 0.0, position=None,
                      attitude: np.ndarray | None = None, xdot: np.ndarray | None = None) -> MarchState:
        """A state at rest in the scheme's history (a steady start, or after a restart): see
        :func:`start_state`."""
        return start_state(self.s, x, u, t, position, attitude, xdot)

    def step(self, st: MarchState, u: np.ndarray, dt: float, restart: bool = False) -> MarchState:
        """Advance ``st`` by ``dt`` with inputs ``u`` (their values at the end of the step).

        The implicit scheme solves every equation, algebraic ones included, at the new time, so
        the algebraic unknowns follow input changes consistently; ``restart=True`` (after an
        input jump) also drops the BDF2 history, restarting with an implicit Euler step.  A
        failing step is split into halves, recursively, up to ``max_halvings`` times.

        Raises
        ------
        IntegrationError
            Non-finite inputs, or the step failed after all halvings.
        """
        if self._eng is None:
            return self._ref.step(st, u, dt, restart)
        u = np.asarray(u, dtype=float)
        if not np.all(np.isfinite(u)):
            raise IntegrationError(f"inputs are not finite at t = {st.t:g} s", st.t, dt, np.inf)
        if st is not self._last:  # a state the engine does not hold: load it (its factor is kept)
            self._eng.set_march_state(st.t, st.x, st.xdot, st.x_prev, st.dt_prev, st.u, st.position, st.quaternion)
        try:
            self._eng.step_u(u, dt, restart)
        except EngineError as exc:
            self._last = None
            if exc.code in (ERR_NEWTON, ERR_NONFINITE):
                raise IntegrationError(str(exc), st.t, dt, np.inf) from None
            raise
        finally:
            c = self._eng.stats()
            for k, v in c.items():
                setattr(self.stats, k, getattr(self.stats, k) + v - self._counts[k])
            self._counts = c
        self._last = MarchState(*self._eng.march_state())
        return self._last

    def adaptive_step(self, st: MarchState, u: np.ndarray, dt: float, rtol: float = 1e-4,
                      dt_min: float = 1e-6, dt_max: float = np.inf) -> tuple[MarchState, float, float]:
        """One error-controlled step: (new state, step taken, suggested next step).

        The local error is estimated by step doubling (one step of dt against two of dt/2,
        whose difference is 3 times the error of the latter for a second-order scheme), scaled
        per unknown by its typical magnitude; the step is accepted when that error is below
        ``rtol`` and the more accurate two-half-step result is kept.
        """
        dt = min(dt, dt_max)
        while True:
            full = self.step(st, u, dt)
            half = self.step(self.step(st, u, 0.5 * dt), u, 0.5 * dt)
            err = float(np.max(np.abs(half.x - full.x) / self.x_scale)) / 3.0 / rtol
            factor = 0.9 * (err if err > 0 else 1e-12) ** (-1.0 / 3.0)
            if err <= 1.0:
                return half, dt, min(dt_max, dt * min(2.0, factor))
            if dt <= dt_min:
                raise IntegrationError(f"adaptive step at t = {st.t:.6g} s cannot meet rtol = {rtol:g} even "
                                       f"with dt = {dt:.3g} s", st.t, dt, err * rtol)
            dt = max(dt_min, dt * max(0.2, factor))

