"""The numpy reference of the implicit time stepper (what ``fmu_src/engine/march.c`` mirrors).

The scheme is :mod:`flexbeam.timedomain.integrate`'s (BDF2 or trapezoid, modified Newton with
the last two factors kept, step halving, the reference node's kinematics by
:func:`flexbeam.system.kernels.kinematics_step`), decision for decision.
:class:`flexbeam.timedomain.integrate.Stepper` steps with the compiled engine; this class is the
reference the tests hold it to and what runs without a C compiler.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from ..system.kernels import kinematics_step
from .integrate import N_FACTORS, IntegrationError, MarchState, StepStats, start_state


class ReferenceStepper:
    """The numpy reference of the compiled stepper (``fmu_src/engine/march.c``, which mirrors it
    decision for decision): the tests hold the engine to it, and it steps where the engine is
    unavailable (no C compiler) or not used (full Newton, ``reuse=False``).

    Parameters
    ----------
    system : flexbeam.System or flexbeam.system.system.ReferenceSystem
        Its residual and Jacobians (the engine's or the numpy reference's).
    method, tol, max_iter, reuse, max_halvings
        As :class:`flexbeam.timedomain.integrate.Stepper`.
    """

    def __init__(self, system, method: str = "bdf2", tol: float = 1e-6, max_iter: int = 10,
                 reuse: bool = True, max_halvings: int = 6):
        if method not in ("bdf2", "trapezoid"):
            raise ValueError(f"method must be 'bdf2' or 'trapezoid', got {method!r}")
        self.s = system
        self.method = method
        self.tol = tol
        self.max_iter = max_iter
        self.reuse = reuse
        self.max_halvings = max_halvings
        self.stats = StepStats()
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
        """A state at rest in the scheme's history (:func:`flexbeam.timedomain.integrate.start_state`)."""
        return start_state(self.s, x, u, t, position, attitude, xdot)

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
        hold = getattr(self.s, "hold_lifting_line", None)  # (a ReferenceSystem's)
        if hold is not None:
            hold(st.x, u)
        try:
            x_new, iters, res = self._solve(st, u, dt, restart)
        finally:
            if hold is not None:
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
        return MarchState(t=st.t + dt, x=x_new, xdot=xdot, x_prev=st.x, dt_prev=dt, u=u.copy(),
                          position=pos, quaternion=q)
