"""Linear models of a co-simulation FMU alone, from its step or pulse responses (fmpy, control).

A co-simulation FMU shows no state vector: only inputs, outputs and fmi2Get/SetFMUstate.
:func:`linearize_fmu` therefore identifies the linear model from finite-difference responses
about the FMU's initial state and realises it with the Eigensystem Realization Algorithm (ERA;
Juang & Pappa 1985, J. Guidance 8(5):620-627).  Any FMI 2.0 co-simulation FMU that can get and
set its state will do; the flexbeam aircraft FMU (:mod:`flexbeam.fmu`) trims itself at
initialisation, so its initial state is the operating point.

Sampling convention (FMI semantics; ``h`` = ``step_s``, ``t_k = k h``):

* the input ``u_k`` is set before ``doStep(t_k, h)`` and held over ``[t_k, t_k+1)`` (as the
  flexbeam FMU always holds them);
* the output ``y_k`` is read at ``t_k``, after the step that ends there (``y_0`` after
  initialisation).  It is a left limit: the FMU evaluates it with the input held over the step
  that just ended, ``y_k = C x_k + D u_(k-1)`` for a plant with feed-through D.

:attr:`FMULinearModel.markov` holds the FMU's responses ``g_k`` at ``t_k`` to a unit pulse held
over ``[t_0, t_1)``: ``g_0 = 0`` (the output at ``t_0`` does not see ``u_0``), ``g_1 = C B + D``,
``g_k = C A^(k-1) B`` for ``k >= 2``.  The model returned is the usual zero-order-hold sampling
of the plant (what ``control.sample_system(plant, h, 'zoh')`` gives): ``x_k+1 = A x_k + B u_k``,
``y_k = C x_k + D u_k`` with ``y_k`` the right limit at ``t_k``.  ERA realises A and C from the
block Hankel matrices of ``g_2, g_3, ...`` (which D does not touch); B is then fitted to every
``g_k``, ``k >= 2``, by linear least squares and ``D = g_1 - C B``.  D therefore also carries the
part of the first sample owed to modes too fast to outlive one step (a quasi-static
residualisation of them); for outputs without feed-through it is small, not zero.

Steps rather than pulses by default.  The flexbeam FMU restarts its BDF2 march with an implicit
Euler step at every input jump, and its attitude outputs (``pitch_rad``, and the position
integrated with them) keep a permanent offset of O(dt^2) per jump that the dynamics do not
share.  A pulse makes two jumps, so the pulse responses carry a spurious integrator in
``pitch_rad`` (on the flying wing a permanent 1.1e-3 rad per rad of a 0.05 s flap pulse, while
alpha and airspeed return to trim) which, summed over the samples of a step, puts the pitch
step response 4.5 % off in 10 s.  A step makes one jump: its
offset lands in ``g_1`` (thus in D) and the Markov parameters ``g_k = s_k - s_(k-1)``
(differences of the step responses s) of k >= 2 are clean.  ``excitation="pulse"`` keeps the
textbook pulse (cleaner for decaying outputs, as its perturbation dies out).
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import FlexbeamError, require
from ..fmu.fmu_slave import FMUSlave

#: Default amplitudes by the unit of the input, per excitation.  A step settles at a new trim,
#: with responses some 30 times a pulse's: a tenth of the pulse amplitude keeps the odd
#: (cubic) nonlinearity that central differences leave below the FMU's solver noise.
DEFAULT_AMPLITUDES = {"pulse": {"rad": 1e-3, "N": 1.0, "m/s": 0.01, "kg/m3": 1e-4},
                      "step": {"rad": 1e-4, "N": 0.1, "m/s": 1e-3, "kg/m3": 1e-5}}

#: Default relative threshold of the automatic order: the Hankel singular values above this
#: fraction of the largest are kept.  The flying-wing FMU's responses are repeatable to about
#: 1e-8 of their peak (Newton tolerance 1e-6 on the scaled step; the singular values level off
#: at 1e-9 to 1e-8); 1e-7 keeps every state above that floor.
ORDER_RTOL = 1e-7

_PEAK_FLOOR = 1e-10  # a channel below this fraction of the largest response (SI) is taken as silent
_HANKEL_DIM = 800  # rows and columns of the Hankel matrices at most: bounds the SVD (< 1 s)
_WEAK_MODE = 1e-3  # an unstable mode contributing less than this (relative) is not dynamics


class FMUVariableError(FlexbeamError, ValueError):
    """A name given to :func:`linearize_fmu` is not an input, output or parameter of the FMU.

    Parameters
    ----------
    message : str
        What is wrong.
    name : str
        The offending name.
    valid : list of str
        The names that would be accepted (listed in the message).
    """

    def __init__(self, message: str, name: str, valid):
        self.name = name
        self.valid = list(valid)
        super().__init__(f"{message}; valid names: {', '.join(self.valid)}")


class FMULinearizationError(FlexbeamError, RuntimeError):
    """The FMU refused a call during the linearisation, or the identified model has no
    continuous-time equivalent.

    Parameters
    ----------
    message : str
        What failed, where (which run, at which time) and what to try.
    run : str, optional
        The run that failed (e.g. ``"flap_rad +0.0001"``), when an FMU call failed.
    time_s : float, optional
        Communication point of the failed call, s.
    status : int, optional
        FMI status returned (2 discard, 3 error, 4 fatal).
    log : list of str
        The FMU's log messages during that run.
    """

    def __init__(self, message: str, *, run: str | None = None, time_s: float | None = None,
                 status: int | None = None, log=()):
        self.run = run
        self.time_s = time_s
        self.status = status
        self.log = list(log)
        super().__init__(message)


@dataclass(frozen=True, eq=False)
class FMULinearModel:
    """A linear model of an FMU about its initial (trimmed) state, from :func:`linearize_fmu`.

    Deviations from :attr:`operating_point`, SI units and the FMU's axes.

    Attributes
    ----------
    discrete : control.StateSpace
        The zero-order-hold discrete model (``dt = step_s``) with the FMU's input and output
        names; its states are ERA's (nearly balanced) coordinates.
    markov : ndarray, shape (N + 1, p, m)
        The FMU's responses at ``t_k = k step_s``, ``k = 0..N``, to a unit pulse in each input
        held over the first step (output units per input unit; from steps: the differences of
        the step responses).  See the module docstring for the sampling convention.
    hankel_singular_values : ndarray
        Singular values of the block Hankel matrix (equilibrated units), largest first.
    operating_point : dict of str to float
        Every FMU input and the requested outputs at the initial state.
    step_s : float
        Sample time, s.
    amplitudes : dict of str to float
        Perturbation amplitude used per input, in its unit.
    excitation : str
        ``"step"`` or ``"pulse"``.
    drift : dict of str to float
        Largest departure of each output from its initial value in the unperturbed run
        (a trimmed FMU shows rounding only; it is subtracted or cancels anyway).
    fit_error : float
        Relative (Frobenius) residual of the model's pulse responses against ``markov`` in the
        equilibrated units of the identification.
    """

    discrete: object
    markov: np.ndarray
    hankel_singular_values: np.ndarray
    operating_point: dict
    step_s: float
    amplitudes: dict = field(default_factory=dict)
    excitation: str = "step"
    drift: dict = field(default_factory=dict)
    fit_error: float = float("nan")

    def summary(self) -> str:
        """A few lines: order, signals, fit and the slowest poles (also the ``repr``; the matrices
        and responses stay in the attributes).

        Returns
        -------
        str
        """
        lam = self.poles_continuous
        slow = ", ".join(f"{l.real:.4g}{l.imag:+.4g}j" for l in lam[lam.imag >= 0][:4]) or "none"
        names = (lambda v: ", ".join(v[:8]) + (f", ... ({len(v)})" if len(v) > 8 else ""))
        return "\n".join([
            f"FMULinearModel: {self.order} states (ERA from {self.excitation} responses), sample time "
            f"{self.step_s:g} s, {max(len(self.markov) - 1, 0)} samples, fit error {self.fit_error:.2e}",
            f"  inputs  {names(self.inputs)}",
            f"  outputs {names(self.outputs)}",
            f"  slowest continuous poles (upper half plane) {slow} 1/s",
            "  model in .discrete (control.StateSpace), .to_continuous(); responses in .markov"])

    __repr__ = summary

    @property
    def order(self) -> int:
        """Number of states."""
        return int(self.discrete.nstates)

    @property
    def inputs(self) -> list:
        """Input names, in the model's order."""
        return list(self.discrete.input_labels)

    @property
    def outputs(self) -> list:
        """Output names, in the model's order."""
        return list(self.discrete.output_labels)

    @property
    def poles_continuous(self) -> np.ndarray:
        """Continuous-time poles ``log(z) / step_s`` of the discrete poles z, 1/s, slowest first.

        A pole on the negative real axis has no real continuous equivalent: it comes out with
        imaginary part pi / step_s (the Nyquist frequency).
        """
        z = np.linalg.eigvals(np.asarray(self.discrete.A)).astype(complex)
        lam = np.log(z) / self.step_s
        return lam[np.argsort(np.abs(lam), kind="stable")]

    def to_continuous(self):
        """The continuous-time model whose zero-order-hold sampling is :attr:`discrete`.

        ZOH sampling maps ``(Ac, Bc)`` to ``expm([[Ac, Bc], [0, 0]] dt) = [[A, B], [0, I]]``; the
        inverse is the principal matrix logarithm, ``[[Ac, Bc], [0, 0]] = logm([[A, B], [0, I]])
        / dt`` (scipy.linalg.logm), exact for any A without eigenvalues on the closed negative
        real axis.  C and D are unchanged: the discrete outputs are the plant's at the samples.

        Returns
        -------
        control.StateSpace
            Continuous, with the discrete model's signal names.

        Raises
        ------
        FMULinearizationError
            If A has an eigenvalue on the negative real axis or at zero (no real logarithm):
            identify again with a smaller ``order`` or a shorter ``step_s``.
        """
        from scipy.linalg import logm

        control = require("control", "FMULinearModel.to_continuous", "control")

        d = self.discrete
        A, B = np.asarray(d.A, float), np.asarray(d.B, float)
        n, m = B.shape
        bad = _negative_real(np.linalg.eigvals(A))
        if bad.size:
            raise FMULinearizationError(
                f"the discrete model has real eigenvalue(s) {', '.join(f'{v:.3g}' for v in bad)} <= 0, which no "
                "real continuous model samples to; identify again with a smaller order or a shorter step_s")
        M = np.zeros((n + m, n + m))
        M[:n, :n], M[:n, n:], M[n:, n:] = A, B, np.eye(m)
        L = logm(M) / self.step_s
        if np.iscomplexobj(L):
            if np.max(np.abs(L.imag)) > 1e-8 * max(1.0, float(np.max(np.abs(L.real)))):
                raise FMULinearizationError("the matrix logarithm of the discrete model is not real; "
                                            "identify again with a smaller order")
            L = L.real
        return control.StateSpace(L[:n, :n], L[:n, n:], np.asarray(d.C, float), np.asarray(d.D, float),
                                  inputs=d.input_labels, outputs=d.output_labels, states=d.state_labels,
                                  name=f"{d.name}_continuous")

    def step_response(self, T, input=None):
        """Step response of the discrete model (unit steps from t = 0).

        Parameters
        ----------
        T : float or array_like
            Final time, s, or the sample times (multiples of ``step_s``).
        input : int or str, optional
            Only this input (index or name); default every input.

        Returns
        -------
        control.TimeResponseData
            ``time`` (s) and ``outputs`` (indexed [output, input, time] for several inputs), per
            unit input; add :attr:`operating_point` for absolute values.
        """
        control = require("control", "FMULinearModel step responses", "control")

        if isinstance(input, str):
            if input not in self.inputs:
                raise FMUVariableError(f"{input!r} is not an input of the model", input, self.inputs)
            input = self.inputs.index(input)
        return control.step_response(self.discrete, T, input=input)


def _negative_real(z: np.ndarray) -> np.ndarray:
    """The eigenvalues of ``z`` on the closed negative real axis (no real logarithm)."""
    on = (np.abs(z.imag) <= 1e-9 * np.maximum(np.abs(z), 1e-300)) & (z.real <= 0)
    return z[on].real


# ---------------------------------------------------------------------------- ERA
def _equilibrate(g: np.ndarray):
    """Output and input scales (sy, su) that bring the peak of every responding channel of
    ``g`` (N, p, m) to about 1, so that units do not decide the order (Ruiz's equilibration of
    the matrix of channel peaks).  Channels below ``_PEAK_FLOOR`` of the largest are silent
    (their rounding noise is not scaled up)."""
    P = np.max(np.abs(g), axis=0)
    if P.max() > 0:
        P = np.where(P > _PEAK_FLOOR * P.max(), P, 0.0)
    sy, su = np.ones(P.shape[0]), np.ones(P.shape[1])
    for _ in range(30):
        Q = P / np.outer(sy, su)
        r, c = Q.max(axis=1), Q.max(axis=0)
        if np.all((np.abs(r - 1) < 1e-3) | (r == 0)) and np.all((np.abs(c - 1) < 1e-3) | (c == 0)):
            break
        sy *= np.sqrt(np.where(r > 0, r, 1.0))
        su *= np.sqrt(np.where(c > 0, c, 1.0))
    return sy, su


def _hankel(Y: np.ndarray, first: int, rows: int, cols: int) -> np.ndarray:
    """Block Hankel matrix [Y[first + i + j]], i < rows, j < cols, of (p, m) blocks."""
    _, p, m = Y.shape
    H = np.empty((rows * p, cols * m))
    for i in range(rows):
        H[i * p:(i + 1) * p] = Y[first + i:first + i + cols].transpose(1, 0, 2).reshape(p, cols * m)
    return H


def era(g, order: int | None = None, rtol: float = ORDER_RTOL, max_dim: int = _HANKEL_DIM):
    """Realise the zero-order-hold model from FMU pulse responses by ERA (Juang & Pappa 1985).

    Parameters
    ----------
    g : array_like, shape (N + 1, p, m)
        Responses at ``t_k`` to unit pulses held over ``[t_0, t_1)``, read as FMU outputs (left
        limits: ``g_0 = 0``, ``g_1 = C B + D``, ``g_k = C A^(k-1) B`` for k >= 2; see the module
        docstring).
    order : int, optional
        Number of states.  Default: the Hankel singular values above ``rtol`` times the largest,
        less as many as needed for A to have no eigenvalue on the closed negative real axis
        (aliased or noise states, with no continuous equivalent) and no unstable mode that
        contributes less than 1e-3 of the strongest mode to the responses (noise or the
        perturbation's nonlinearity fitted; a real instability dominates a long record).
    rtol : float
        Relative threshold of the automatic order.
    max_dim : int
        Largest number of rows, and of columns, of the Hankel matrices.  Their span (rows + cols
        blocks) need only cover a few periods of the slowest mode: B is fitted to the whole
        record.

    Returns
    -------
    A, B, C, D : ndarray
        ``x_k+1 = A x_k + B u_k``, ``y_k = C x_k + D u_k``.
    singular_values : ndarray
        Of the equilibrated Hankel matrix, largest first.
    fit_error : float
        Relative Frobenius residual of the model's responses against ``g`` (equilibrated).

    Raises
    ------
    ValueError
        If there are fewer than 6 samples, no response at all, or ``order`` is not within the
        rank of the Hankel matrix.
    """
    g = np.asarray(g, float)
    n_s, p, m = g.shape
    if n_s < 6:
        raise ValueError(f"ERA needs at least 6 samples of the pulse responses, got {n_s}")
    sy, su = _equilibrate(g)
    gs = g / sy[None, :, None] / su[None, None, :]
    if not np.any(gs[2:]):
        raise ValueError("the pulse responses are zero: the outputs do not respond to the inputs")
    # H0 = [g_(2+i+j)] and H1 = [g_(3+i+j)] need 3 + (rows - 1) + (cols - 1) <= N
    span = n_s - 2
    rows = min(max(1, span // 2), max(1, max_dim // p))
    cols = max(1, min(span - rows, max_dim // m))
    H0, H1 = _hankel(gs, 2, rows, cols), _hankel(gs, 3, rows, cols)
    U, s, Vt = np.linalg.svd(H0, full_matrices=False)
    rank = int(np.sum(s > s[0] * 1e-14))
    if order is not None:
        if not (isinstance(order, (int, np.integer)) and 1 <= order <= rank):
            raise ValueError(f"order must be an integer from 1 to {rank} (the rank of the Hankel matrix), "
                             f"got {order!r}")
        candidates = [int(order)]
    else:
        candidates = range(max(1, int(np.sum(s > rtol * s[0]))), 0, -1)
    for n in candidates:
        A, B, C, D = _realise(U, s, Vt, H1, gs, n)
        if order is not None or n == 1 or not _spurious(A, B, C, n_s):
            break
    fit = float(np.linalg.norm(_markov(A, B, C, D, n_s) - gs) / np.linalg.norm(gs))
    return A, B * su[None, :], sy[:, None] * C, sy[:, None] * D * su[None, :], s, fit


def _realise(U, s, Vt, H1, gs, n):
    """ERA's A and C of order n, then B by least squares on every g_k = C A^(k-1) B, k >= 2
    (the whole record, not only the Hankel matrix's first block column) and D = g_1 - C B."""
    n_s, p, m = gs.shape
    root = np.sqrt(s[:n])
    A = (U[:, :n].T @ H1 @ Vt[:n].T) / np.outer(root, root)
    C = U[:p, :n] * root
    Obs = np.empty(((n_s - 2) * p, n))
    M = C @ A
    for k in range(n_s - 2):
        Obs[k * p:(k + 1) * p] = M
        M = M @ A
    B = np.linalg.lstsq(Obs, gs[2:].reshape(-1, m), rcond=None)[0]
    return A, B, C, gs[1] - C @ B


def _markov(A, B, C, D, n_s):
    """FMU-convention pulse responses g_0..g_(n_s - 1) of a ZOH model (module docstring)."""
    g = np.zeros((n_s, C.shape[0], B.shape[1]))
    g[1] = C @ B + D
    M = C @ A
    for k in range(2, n_s):
        g[k] = M @ B
        M = M @ A
    return g


def _spurious(A, B, C, n_s) -> bool:
    """Whether the realisation has states that are not dynamics: an eigenvalue on the closed
    negative real axis (aliased or noise; no continuous equivalent), or an unstable mode that
    contributes less than ``_WEAK_MODE`` of the strongest one to the record (fitted noise or
    nonlinearity: a real instability grows to dominate a long record)."""
    z, V = np.linalg.eig(A)
    if _negative_real(z).size:
        return True
    unstable = np.abs(z) > 1 + 1e-6
    if not unstable.any():
        return False
    try:
        W = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        return False
    with np.errstate(over="ignore"):
        growth = np.sum(np.abs(z)[:, None] ** np.arange(n_s)[None, :], axis=1)
    r = np.linalg.norm(C @ V, axis=0) * np.linalg.norm(W @ B, axis=1) * growth
    return bool(np.any(unstable & (r < _WEAK_MODE * r.max())))


# ---------------------------------------------------------------------------- the FMU
def _names(given, valid, what):
    given = [given] if isinstance(given, str) else list(given)
    if not given:
        raise ValueError(f"at least one {what} is needed")
    for n in given:
        if n not in valid:
            raise FMUVariableError(f"{n!r} is not an {what} of the FMU", n, valid)
    if len(set(given)) != len(given):
        raise ValueError(f"the {what}s {given} repeat a name")
    return given


def _default_amplitude(var, excitation: str) -> float:
    table = DEFAULT_AMPLITUDES[excitation]
    unit = getattr(var, "unit", None) or getattr(getattr(var, "declaredType", None), "unit", None)
    if unit in table:
        return table[unit]
    for suffix, unit in (("_rad", "rad"), ("_N", "N"), ("_m_s", "m/s"), ("_kg_m3", "kg/m3")):
        if var.name.endswith(suffix):
            return table[unit]
    raise ValueError(f"no default amplitude for input {var.name!r} (unit {unit!r}); give one: "
                     f"amplitudes={{{var.name!r}: ...}}")


def _positive(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and math.isfinite(x) and x > 0


# ---------------------------------------------------------------------------- the runs
def linearize_fmu(fmu_path, inputs, outputs, *, step_s: float = 0.05, duration_s: float = 60.0,
                  amplitudes: dict | None = None, order: int | None = None, parameters: dict | None = None,
                  central: bool = True, progress: bool = False, excitation: str = "step",
                  order_rtol: float = ORDER_RTOL) -> FMULinearModel:
    """Identify a linear model of a co-simulation FMU about its initial state.

    The FMU is instantiated with fmpy, given ``parameters`` and initialised; inputs not given
    keep their start values (the flexbeam FMU trims itself at initialisation and gives the
    inputs the master did not set the trim's values), and the inputs and outputs after
    initialisation are the operating point.  The FMU state is saved once (fmi2GetFMUstate) and
    every run starts from it: one unperturbed run, and per input a perturbation ``u0 + a`` (a
    step, or with ``excitation="pulse"`` held over the first communication step only), with
    ``central`` a second one of ``-a``; ``duration_s / step_s`` steps each, the outputs read
    after every step.  The responses per unit input, ``(y+ - y-) / (2 a)`` (or
    ``(y+ - y_unperturbed) / a``; the FMU's drift cancels either way), give the Markov
    parameters, which ERA realises (module docstring, :func:`era`).

    Parameters
    ----------
    fmu_path : str or Path
        An FMI 2.0 co-simulation FMU that can get and set its state.
    inputs, outputs : str or list of str
        FMU input and output names (the model's, in this order).
    step_s : float
        Communication step and sample time of the model, s.  Dynamics faster than
        pi / step_s rad/s alias or end up in D.
    duration_s : float
        Length of each run, s: a few periods (and decay times) of the slowest mode of interest.
    amplitudes : dict of str to float, optional
        Perturbation per input name (its unit).  Defaults by unit (:data:`DEFAULT_AMPLITUDES`):
        steps 1e-4 rad, 0.1 N, 1e-3 m/s, 1e-5 kg/m3; pulses ten times those.
    order : int, optional
        Number of states; default: the Hankel singular values above ``order_rtol`` times the
        largest (fewer if needed for a model with a continuous equivalent, see :func:`era`).
    parameters : dict, optional
        FMU parameters set before initialisation (e.g. ``trim_airspeed_m_s``).
    central : bool
        Central differences (``2 m + 1`` runs, error O(a^2)) rather than one-sided
        (``m + 1`` runs, error O(a)).
    progress : bool
        A line on stderr per run.
    excitation : {"step", "pulse"}
        Steps (default; the module docstring says why) or pulses held over one step.
    order_rtol : float
        Relative singular-value threshold of the automatic order (:data:`ORDER_RTOL`).

    Returns
    -------
    FMULinearModel

    Raises
    ------
    FMUVariableError
        If an input, output, amplitude or parameter name is not the FMU's (the message lists
        the valid ones).
    ValueError
        If ``step_s``, ``duration_s`` or an amplitude is not a positive number, a run would be
        shorter than 5 steps, or ``excitation`` is unknown.
    FMULinearizationError
        If the FMU refuses a call (fmi2Discard, fmi2Error): the message says in which run and at
        what time, with the FMU's last log message.
    """
    control = require("control", "linearize_fmu", "control")
    require("fmpy", "linearize_fmu", "fmu")
    from fmpy import read_model_description
    from fmpy.fmi1 import FMICallException

    if not _positive(step_s):
        raise ValueError(f"step_s must be a positive number of seconds, got {step_s!r}")
    if not _positive(duration_s):
        raise ValueError(f"duration_s must be a positive number of seconds, got {duration_s!r}")
    if excitation not in DEFAULT_AMPLITUDES:
        raise ValueError(f"excitation must be 'step' or 'pulse', got {excitation!r}")
    n_steps = int(round(duration_s / step_s))
    if n_steps < 5:
        raise ValueError(f"duration_s = {duration_s:g} s is only {n_steps} steps of {step_s:g} s; ERA needs at "
                         "least 5 (and the run should cover a few periods of the slowest mode)")
    fmu_path = Path(fmu_path)
    if not fmu_path.is_file():
        raise FileNotFoundError(f"no FMU at {fmu_path}")
    md = read_model_description(str(fmu_path))
    if md.coSimulation is None:
        raise ValueError(f"{fmu_path} is not a co-simulation FMU")
    if not md.coSimulation.canGetAndSetFMUstate:
        raise ValueError(f"{fmu_path} cannot get and set its state (canGetAndSetFMUstate is false); every run "
                         "has to start from the same state")
    by_causality = {c: [v.name for v in md.modelVariables if v.causality == c]
                    for c in ("input", "output", "parameter")}
    in_names = _names(inputs, by_causality["input"], "input")
    out_names = _names(outputs, by_causality["output"], "output")
    parameters = dict(parameters or {})
    for k in parameters:
        if k not in by_causality["parameter"]:
            raise FMUVariableError(f"{k!r} is not a parameter of the FMU", k, by_causality["parameter"])
    amplitudes = dict(amplitudes or {})
    for k, v in amplitudes.items():
        if k not in in_names:
            raise FMUVariableError(f"an amplitude is given for {k!r}, which is not an input being linearised", k,
                                   in_names)
        if not _positive(v):
            raise ValueError(f"the amplitude of {k!r} must be a positive number, got {v!r}")
    variables = {v.name: v for v in md.modelVariables}
    amp = {n: float(amplitudes[n]) if n in amplitudes else _default_amplitude(variables[n], excitation)
           for n in in_names}
    say = (lambda msg: print(f"linearize_fmu: {msg}", file=sys.stderr, flush=True)) if progress else (lambda msg: None)

    inst = FMUSlave(fmu_path, "linearize_fmu", md=md)
    fmu, state = inst.fmu, None

    def call(what, fn, *args, run="initialisation", t=0.0):
        try:
            return fn(*args)
        except FMICallException as exc:
            label = {2: "discard", 3: "error", 4: "fatal"}.get(exc.status, f"status {exc.status}")
            raise FMULinearizationError(
                f"the FMU returned {label} from {what} in run {run!r} at t = {t:.6g} s"
                + (f" ({inst.messages(1)[-1]})" if inst.log else "")
                + "; try smaller amplitudes, another step_s or check the parameters",
                run=run, time_s=t, status=exc.status, log=inst.messages()) from exc

    try:
        t_start = time.perf_counter()
        for k, v in parameters.items():
            vr = [variables[k].valueReference]
            if variables[k].type == "Boolean":
                call(f"setBoolean({k})", fmu.setBoolean, vr, [bool(v)])
            else:
                call(f"setReal({k})", fmu.setReal, vr, [float(v)])
        call("setupExperiment", lambda: fmu.setupExperiment(startTime=0.0))
        call("enterInitializationMode", fmu.enterInitializationMode)
        call("exitInitializationMode", fmu.exitInitializationMode)
        all_in = by_causality["input"]
        op = dict(zip(all_in, map(float, fmu.getReal([inst.vr[n] for n in all_in]))))
        u0 = np.array([op[n] for n in in_names])
        in_vr, out_vr = [inst.vr[n] for n in in_names], [inst.vr[n] for n in out_names]
        y0 = np.array(fmu.getReal(out_vr))
        op.update(zip(out_names, map(float, y0)))
        state = call("getFMUstate", fmu.getFMUstate)
        say(f"initialised in {time.perf_counter() - t_start:.1f} s; {len(in_names)} input(s), {len(out_names)} "
            f"output(s), {excitation}s, {n_steps} steps of {step_s:g} s per run")

        runs = [("unperturbed", None, 0.0)]
        for j, n in enumerate(in_names):
            runs += [(f"{n} +{amp[n]:g}", j, amp[n])] + ([(f"{n} -{amp[n]:g}", j, -amp[n])] if central else [])

        def run(label, j, a):
            inst.log.clear()
            call("setFMUstate", fmu.setFMUstate, state, run=label)
            u = u0.copy()
            if j is not None:
                u[j] += a
            call("setReal", fmu.setReal, in_vr, list(u), run=label)
            Y = np.empty((n_steps + 1, len(out_names)))
            Y[0] = fmu.getReal(out_vr)
            for k in range(n_steps):
                t = k * step_s  # not accumulated: the FMU checks the communication point
                if k == 1 and j is not None and excitation == "pulse":
                    call("setReal", fmu.setReal, in_vr, list(u0), run=label, t=t)
                # fmi2False: this master does go back to earlier states
                call("doStep", fmu.doStep, t, step_s, 0, run=label, t=t)
                Y[k + 1] = fmu.getReal(out_vr)
            return Y

        results = {}
        for i, (label, j, a) in enumerate(runs, 1):
            t0 = time.perf_counter()
            results[label] = run(label, j, a)
            say(f"run {i}/{len(runs)} ({label}) in {time.perf_counter() - t0:.1f} s")
    finally:
        if state is not None:
            try:
                fmu.freeFMUstate(state)
            except Exception:  # noqa: BLE001
                pass
        inst.close()

    nominal = results["unperturbed"]
    g = np.empty((n_steps + 1, len(out_names), len(in_names)))
    for j, n in enumerate(in_names):
        plus = results[f"{n} +{amp[n]:g}"]
        if central:
            g[:, :, j] = (plus - results[f"{n} -{amp[n]:g}"]) / (2 * amp[n])
        else:
            g[:, :, j] = (plus - nominal) / amp[n]
    if excitation == "step":  # Markov parameters: differences of the step responses
        g = np.diff(g, axis=0, prepend=g[:1])
    t0 = time.perf_counter()
    A, B, C, D, s, fit = era(g, order=order, rtol=order_rtol)
    sys_d = control.StateSpace(A, B, C, D, float(step_s), inputs=in_names, outputs=out_names,
                               name=f"{md.coSimulation.modelIdentifier}_linear")
    say(f"ERA: order {A.shape[0]}, fit error {fit:.2e}, in {time.perf_counter() - t0:.1f} s")
    drift = {n: float(np.max(np.abs(nominal[:, i] - y0[i]))) for i, n in enumerate(out_names)}
    return FMULinearModel(discrete=sys_d, markov=g, hankel_singular_values=s, operating_point=op,
                          step_s=float(step_s), amplitudes=amp, excitation=excitation, drift=drift, fit_error=fit)


__all__ = ["DEFAULT_AMPLITUDES", "FMULinearModel", "FMULinearizationError", "FMUVariableError", "ORDER_RTOL",
           "era", "linearize_fmu"]
