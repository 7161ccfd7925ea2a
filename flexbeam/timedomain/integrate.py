"""Implicit time marching of the aircraft DAE R(xdot, x, u(t)) = E(u) xdot + f(x, u) = 0.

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

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse.linalg as spla

from ..errors import FlexbeamError
from ..system.kernels import kinematics_step, matrix_quat, quat_matrix
from ..system.system import System

#: Newton factors a Stepper keeps (as the compiled march, fmu_src/engine/march.c N_FACTORS).
N_FACTORS = 2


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
    inertial).  The kinematics kernel's own (:mod:`flexbeam.system.kernels`)."""
    return quat_matrix(np.asarray(q, dtype=float))


def matrix_to_quat(C: np.ndarray) -> np.ndarray:
    """Unit quaternion [w, x, y, z] of a rotation matrix (Shepperd's method); the kinematics
    kernel's own (:mod:`flexbeam.system.kernels`)."""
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


class Stepper:
    """Implicit stepper for one system, with the factorisation cache of modified Newton.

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
        at every iteration (full Newton, for comparison).
    max_halvings : int
        Sub-step halvings of a failing step before giving up.
    engine : {"native", "python"}
        "native" (default): a :class:`flexbeam.engine.native.NativeStepper`, the same step
        done by the compiled engine (Python's own for recorded traces and full Newton); without a
        C compiler a one-line warning and this Python stepper.  "python": this stepper.
    """

    def __new__(cls, system=None, *args, engine: str = "native", **kwargs):
        # ---- dispatch to the compiled engine (flexbeam.engine.native); copy and pickle call
        # __new__ without arguments and get the class they ask for
        if cls is Stepper and engine == "native" and system is not None:
            from ..engine.native import NativeStepper, available

            if available():
                return super().__new__(NativeStepper)
        return super().__new__(cls)

    def __init__(self, system: System, method: str = "bdf2", tol: float = 1e-6, max_iter: int = 10,
                 reuse: bool = True, max_halvings: int = 6, engine: str = "native"):
        if engine not in ("native", "python"):
            raise ValueError(f"engine must be 'native' or 'python', got {engine!r}")
        if method not in ("bdf2", "trapezoid"):
            raise ValueError(f"method must be 'bdf2' or 'trapezoid', got {method!r}")
        self.s = system
        self.method = method
        self.tol = tol
        self.max_iter = max_iter
        self.reuse = reuse
        self.max_halvings = max_halvings
        self.stats = StepStats()
        self.trace = None  # a list to record accepted steps into (for sensitivities), or None
        # the Newton factors kept, (key, LU) with the one in use first: two, so that after an
        # input jump the implicit Euler restart (a = 1 / dt) and the BDF2 steps after it
        # (a = 3 / (2 dt)) each find theirs again instead of refactorising twice per restart
        self._factors: list = []
        self._E_key = None
        self._E = None
        u0 = system.default_inputs()
        self.x_scale, self.r_scale = system.scales(u0)
        self._ref_cols = system.layout.node_vars()[system.root, 0:6]
        self._dir_cols = system.layout.node_vars()[system.root, 6:]

    # ---------------------------------------------------------------- helpers
    def _rate_matrix(self, u):
        L = self.s.layout
        key = (float(u[L.u_density]), *map(float, u[L.u_wind]))
        if key != self._E_key:
            self._E, self._E_key = self.s.rate_jacobian(u), key
        return self._E

    def initial_state(self, x: np.ndarray, u: np.ndarray, t: float = 0.0, position=None,
                      attitude: np.ndarray | None = None, xdot: np.ndarray | None = None) -> MarchState:
        """A state at rest in the scheme's history (a steady start, or after a restart).

        ``attitude`` is the reference node frame's orientation C^{iB} (default identity times
        the node frame, i.e. the file frame is inertial).
        """
        C = self.s.mesh.node_frame[self.s.root] if attitude is None else attitude
        return MarchState(t=float(t), x=np.array(x, float), xdot=np.zeros_like(x) if xdot is None else xdot,
                          x_prev=None, dt_prev=0.0, u=np.array(u, float),
                          position=np.zeros(3) if position is None else np.array(position, float),
                          quaternion=matrix_to_quat(C))

    def _coefficients(self, st: MarchState, dt: float, first: bool):
        """xdot_new = a x_new + c (and for the trapezoid, the old rate enters c)."""
        if self.method == "trapezoid":
            a = 2.0 / dt
            return a, -a * st.x - st.xdot
        w = dt / st.dt_prev if st.dt_prev > 0 else np.inf
        if first or st.x_prev is None or w > 1 + np.sqrt(2):
            # (re)start, or a step ratio beyond variable-step BDF2's zero-stability bound
            return 1.0 / dt, -st.x / dt
        a = (1 + 2 * w) / ((1 + w) * dt)
        c = (-(1 + w) * st.x + w * w / (1 + w) * st.x_prev) / dt
        return a, c

    def history_weights(self, st: MarchState, dt: float, first: bool) -> tuple[float, float, float]:
        """BDF weights (a, w0, w1) with xdot_new = a x_new + w0 x_n + w1 x_{n-1} for a step of
        ``dt`` from ``st`` (the same choice of BDF1/BDF2 as :meth:`step`)."""
        if self.method != "bdf2":
            raise ValueError("sensitivities are available for the bdf2 method only")
        w = dt / st.dt_prev if st.dt_prev > 0 else np.inf
        if first or st.x_prev is None or w > 1 + np.sqrt(2):
            return 1.0 / dt, -1.0 / dt, 0.0
        return (1 + 2 * w) / ((1 + w) * dt), -(1 + w) / dt, w * w / ((1 + w) * dt)

    def sensitivity(self, trace, du_steps, x_end: np.ndarray) -> list:
        """Derivative of the final state of the recorded steps along an input direction.

        Parameters
        ----------
        trace : list
            The steps recorded in :attr:`trace` (state before, inputs, dt, restart), in order.
        du_steps : list of ndarray
            The input-vector direction for each step (inputs held or ramped over the steps).
        x_end : ndarray
            The state after the last recorded step.

        Returns
        -------
        list of ndarray
            dx after each step along the direction (the last is dx_end): the steps' implicit
            equations differentiated,
            (a E + dR/dx) dx_k = -(E (w0 dx_{k-1} + w1 dx_{k-2}) + dR/du du_k), with the analytic
            Jacobians at each step's solution; the history before the first step is held fixed.
        """
        s = self.s
        d1 = np.zeros(s.layout.n_x)
        d2 = np.zeros(s.layout.n_x)
        out = []
        for k, ((st, u, dt, restart), du) in enumerate(zip(trace, du_steps)):
            a, w0, w1 = self.history_weights(st, dt, restart)
            x_new = trace[k + 1][0].x if k + 1 < len(trace) else x_end
            xdot = a * x_new + w0 * st.x + (w1 * st.x_prev if st.x_prev is not None and w1 else 0.0)
            E = s.rate_jacobian(u)
            s.hold_lifting_line(st.x, u)  # as the step held it
            try:
                A = (a * E + s.jacobian(np.zeros_like(x_new), x_new, u)).tocsc()
                rhs = E @ (w0 * d1 + w1 * d2) + s.input_jacobian(xdot, x_new, u) @ du
            finally:
                s.release_lifting_line()
            d_new = spla.spsolve(A, -rhs)
            d2, d1 = d1, d_new
            out.append(d_new)
        return out

    def replay_kinematics(self, trace, x_end: np.ndarray, dx: list, eps: float) -> MarchState:
        """The final state of the recorded steps with each step's solution moved by eps dx_k,
        the reference node's position and attitude integrated again along the moved states."""
        st0 = trace[0][0]
        pos, q, x_prev = st0.position, st0.quaternion, st0.x
        for k, (st, _u, dt, restart) in enumerate(trace):
            xk = (trace[k + 1][0].x if k + 1 < len(trace) else x_end) + eps * dx[k]
            pos, q = self._advance_kinematics(replace(st, x=x_prev, position=pos, quaternion=q), xk, dt,
                                              first=restart or st.x_prev is None)
            x_prev = xk
        return replace(trace[-1][0], x=x_prev, position=pos, quaternion=q)

    def _factor(self, key):
        """The kept factor of ``key``, moved first (in use), or None."""
        for i, (k, lu) in enumerate(self._factors):
            if k == key:
                if i:
                    self._factors.insert(0, self._factors.pop(i))
                return lu
        return None

    def _solve(self, st: MarchState, u, dt, first):
        s = self.s
        a, c = self._coefficients(st, dt, first)
        E = self._rate_matrix(u)
        x = st.x + dt * st.xdot if not first else st.x.copy()  # predictor
        zeros = np.zeros_like(x)
        rate = 0.0  # contraction of the last iteration
        dx_prev = None
        for it in range(self.max_iter):
            xd = a * x + c
            r = E @ xd + s.f(x, u)
            if not np.all(np.isfinite(r)):
                return None, it, np.inf
            key = (a, self.method)
            lu = self._factor(key)
            if lu is None or not self.reuse or rate > 0.3:
                A = (a * E + s.jacobian(zeros, x, u)).tocsc()
                self.stats.jacobians += 1
                if lu is not None:
                    self._factors.pop(0)  # refactorised in place
                try:
                    lu = spla.splu(A)
                except RuntimeError:
                    return None, it, np.inf
                self._factors = [(key, lu)] + self._factors[:N_FACTORS - 1]
                self.stats.factorizations += 1
                rate = 0.0
            dx = lu.solve(-r)
            x = x + dx
            self.stats.iterations += 1
            norm = float(np.max(np.abs(dx) / self.x_scale))
            if dx_prev is not None and dx_prev > 0:
                rate = norm / dx_prev
            dx_prev = norm
            if norm < self.tol:
                return x, it + 1, norm
            if not np.isfinite(norm) or norm > 1e6:
                return None, it + 1, norm
        self._factors = []  # force a fresh factorisation next time
        return None, self.max_iter, dx_prev if dx_prev is not None else np.inf

    def _advance_kinematics(self, st: MarchState, x_new, dt, first: bool = False):
        """Position and attitude of the reference node at the end of a step.

        The trapezoidal rule on the rates, except that the implicit Euler (re)start uses the new
        rates only, as the carried directions do: across an input jump the angular velocity
        jumps (its alternating, rate-free part), and averaging across the jump would leave the
        attitude off the directions for good.  The attitude is then made consistent with the
        carried inertial directions: the dynamics see it only through them, integrated by the
        scheme, while a quaternion integrated on its own drifts from them after fast transients
        (BDF2 and the trapezoidal rule part ways there).  So the directions decide what they
        can: the whole attitude with three axes, the tilt with gravity alone (the heading then
        stays the quaternion's).
        """
        vw = self._ref_cols
        s = self.s
        nd = s.directions.n_dir
        return kinematics_step(st.quaternion, st.position, st.x[vw[0:3]], st.x[vw[3:6]], x_new[vw[0:3]],
                               x_new[vw[3:6]], dt, 0.0 if first else 0.5, x_new[self._dir_cols].reshape(nd, 3),
                               s.directions.axes, not s.clamped)

    def step(self, st: MarchState, u: np.ndarray, dt: float, restart: bool = False) -> MarchState:
        """Advance ``st`` by ``dt`` with inputs ``u`` (their values at the end of the step).

        The implicit scheme solves every equation, algebraic ones included, at the new time, so
        the algebraic unknowns follow input changes consistently; ``restart=True`` (after an
        input jump) also drops the BDF2 history, restarting with an implicit Euler step.  A
        failing step is split into halves, recursively, up to ``max_halvings`` times.
        """
        u = np.asarray(u, dtype=float)
        if not np.all(np.isfinite(u)):
            raise IntegrationError(f"inputs are not finite at t = {st.t:g} s", st.t, dt, np.inf)
        return self._step(st, u, dt, restart, 0)

    def _step(self, st, u, dt, restart, depth):
        # the lifting line's influence coefficients are held at the step's start geometry
        self.s.hold_lifting_line(st.x, u)
        try:
            x_new, iters, res = self._solve(st, u, dt, restart)
        finally:
            self.s.release_lifting_line()
        if x_new is None:
            self.stats.rejected += 1
            self._factors = []
            if depth >= self.max_halvings:
                raise IntegrationError(
                    f"time step from t = {st.t:.6g} s failed after {depth} halvings (step {dt:.3g} s, "
                    f"scaled Newton step {res:.3g}); the motion may be diverging, or the inputs too abrupt",
                    st.t, dt, float(res))
            half = self._step(st, u, 0.5 * dt, restart, depth + 1)
            return self._step(half, u, 0.5 * dt, False, depth + 1)
        a, c = self._coefficients(st, dt, restart)
        xdot = a * x_new + c
        pos, q = self._advance_kinematics(st, x_new, dt, first=restart or st.x_prev is None)
        self.stats.steps += 1
        if self.trace is not None:
            self.trace.append((st, u, dt, restart))
        return MarchState(t=st.t + dt, x=x_new, xdot=xdot, x_prev=st.x, dt_prev=dt, u=u.copy(),
                          position=pos, quaternion=q)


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

