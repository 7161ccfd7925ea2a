"""Newton's method on a sparse system, shared by the static solver (and later trim).

Convergence is judged on the Newton step, scaled per unknown by ``x_scale`` (so that forces
in N and velocities in m/s are compared fairly), and on the residual, scaled per equation
by ``r_scale``.
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse.linalg as spla


@dataclass
class NewtonOutcome:
    """Result of one Newton solve (no exception: the caller decides what failure means)."""

    x: np.ndarray
    converged: bool
    iterations: int
    residual_history: list[float] = field(default_factory=list)
    reason: str = ""


def newton(fun: Callable[[np.ndarray], np.ndarray], jac: Callable[[np.ndarray], object],
           x0: np.ndarray, *, r_scale: np.ndarray, x_scale: np.ndarray, tol: float = 1e-10,
           max_iter: int = 30, divergence: float = 1e8) -> NewtonOutcome:
    """Solve fun(x) = 0 by Newton's method with a sparse LU of jac(x) at every iteration.

    Parameters
    ----------
    fun, jac : callables
        Residual and its sparse Jacobian.
    x0 : ndarray
        Starting point (not modified).
    r_scale, x_scale : ndarray
        Positive scales per equation and per unknown.
    tol : float
        Converged when the scaled residual infinity norm is below ``tol``, or the scaled
        step is below ``tol`` and the residual is below ``sqrt(tol)``.
    max_iter : int
    divergence : float
        Give up when the scaled residual exceeds ``divergence`` times its initial value.
    """
    x = np.array(x0, dtype=float)
    hist: list[float] = []
    r = fun(x)
    for it in range(max_iter + 1):
        rn = float(np.max(np.abs(r) / r_scale)) if r.size else 0.0
        hist.append(rn)
        if not np.isfinite(rn):
            return NewtonOutcome(x, False, it, hist, "the residual became NaN or infinite")
        if rn < tol:
            return NewtonOutcome(x, True, it, hist)
        if rn > divergence * max(hist[0], tol):
            return NewtonOutcome(x, False, it, hist, f"the residual grew to {rn:.3g} (diverging)")
        if it == max_iter:
            break
        try:
            dx = spla.splu(jac(x).tocsc()).solve(-r)
        except RuntimeError as exc:  # exactly singular factor
            return NewtonOutcome(x, False, it, hist, f"singular Jacobian ({exc})")
        if not np.all(np.isfinite(dx)):
            return NewtonOutcome(x, False, it, hist, "the Newton step is not finite (singular Jacobian)")
        x = x + dx
        r = fun(x)
        step = float(np.max(np.abs(dx) / x_scale))
        if step < tol:
            rn = float(np.max(np.abs(r) / r_scale))
            hist.append(rn)
            return NewtonOutcome(x, rn < np.sqrt(tol), it + 1, hist,
                                 "" if rn < np.sqrt(tol) else "the step stalled with a large residual")
    return NewtonOutcome(x, False, max_iter, hist, f"no convergence in {max_iter} iterations")


@dataclass
class Continuation:
    """Result of :func:`continuation`: the final point, the accepted parameter values, the
    failures met on the way (parameter, reason) and the residual history of all solves."""

    x: np.ndarray
    steps: list[float]
    failures: list[tuple[float, str]]
    iterations: int
    residual_history: list[float]
    complete: bool


def continuation(solve_at: Callable[[float, np.ndarray], NewtonOutcome], x0: np.ndarray, *,
                 min_step: float = 1.0 / 256, label: str = "load factor",
                 verbose: bool = False) -> Continuation:
    """March a parameter from 0 to 1, solving at each step from the previous solution.

    The full step is tried first; a failed step is halved, a successful one lets the next
    step double (up to the rest of the way).  Stops when the parameter reaches 1, or when a
    step smaller than ``min_step`` fails (``complete`` is then False).  ``verbose``: a line per
    step on stderr (progress, not a result).
    """
    x, lam, dlam = np.array(x0, dtype=float), 0.0, 1.0
    steps, failures, history, iterations = [], [], [], 0
    while lam < 1.0:
        target = min(1.0, lam + dlam)
        out = solve_at(target, x)
        history += out.residual_history
        iterations += out.iterations
        if out.converged:
            lam, x = target, out.x
            steps.append(lam)
            if verbose:
                print(f"  {label} {lam:.4f}: converged in {out.iterations} iterations", file=sys.stderr)
            dlam = min(2.0 * dlam, 1.0)
            continue
        failures.append((target, out.reason))
        if verbose:
            print(f"  {label} {target:.4f}: {out.reason}; halving the step", file=sys.stderr)
        dlam *= 0.5
        if dlam < min_step:
            return Continuation(x, steps, failures, iterations, history, False)
    return Continuation(x, steps, failures, iterations, history, True)
