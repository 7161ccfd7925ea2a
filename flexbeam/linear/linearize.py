"""Linear models of the aircraft about a trim, for control design.

:func:`linearize` linearises the one residual R(xdot, x, u) = E(u) xdot + f(x, u) = 0 of the
aircraft (analytic Jacobians, :class:`flexbeam.System`) about a trim and returns a
:class:`LinearModel`: the descriptor system in flexbeam's own unknowns,

    E dx' = A dx + B du,        dy = C dx + D du + F dx',

(deviations from the trim; ``F`` carries outputs that depend on rates, the load factor) and the
explicit state-space model obtained by eliminating the algebraic unknowns
(:meth:`LinearModel.to_statespace`, a python-control ``StateSpace`` with named states, inputs
and outputs).

Inputs and outputs carry the names, units and NED axis conventions of the FMU
(:mod:`flexbeam.system.signals`), so a controller designed here plugs into the co-simulation
unchanged: inputs ``<control>_rad``, ``thrust_<engine>_N``, ``thrust_N`` (total, shared
equally), ``density_kg_m3``, ``wind_north_m_s``, ``wind_east_m_s``, ``wind_down_m_s``
(uniform wind, NED axes of the trim: north along the heading); outputs ``altitude_m``,
``roll_rad``, ``pitch_rad``, ``yaw_rad``, ``u_m_s``, ``v_m_s``, ``w_m_s`` (inertial velocity,
body x forward, y right, z down), ``p_rad_s``, ``q_rad_s``, ``r_rad_s``, ``airspeed_m_s``,
``alpha_rad``, ``beta_rad``, ``load_factor``, ``tip_dz_<member>_m``,
``root_M1/2/3_<member>_Nm``.

Elimination (why the state-space states are what they are).  At the reference node the carried
inertial directions can only rotate, so they are replaced by a small rotation of its frame (two
tilt angles when only gravity is carried; three angles with the inertial axes, which adds the
heading as a zero root); ``altitude_m`` as an output adds the altitude as a state (another zero
root).  The rest is the descriptor pencil's: its algebraic part (element force and moment
differences, transported directions, and alternating angular-velocity patterns that carry no
rate) and its roots faster than 1e4 rad/s (axial, shear) enter with their static gains, and the
kept invariant subspace is parametrised by a subset of flexbeam's own unknowns (chosen by a
pivoted QR), so every state is one of them (see :func:`_explicit`).  The state-space poles are
the stability eigenvalues of :func:`flexbeam.stability` plus those zero roots (and roots between
stability's cut-off and 1e4 rad/s).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..analysis.blas import limited_blas
from ..analysis.eigen import schur_eigenvalues, schur_eigenvectors
from ..analysis.trim import TrimResult
from ..errors import FlexbeamError, require
from ..structure.rotations import skew
from ..engine.system import System
from ..timedomain.integrate import MarchState, matrix_to_quat
from ..timedomain.outputs import OutputEvaluator
from ..system.signals import input_signals, output_signals

DEFAULT_OUTPUTS = ("airspeed_m_s", "alpha_rad", "beta_rad", "pitch_rad", "roll_rad", "p_rad_s", "q_rad_s",
                   "r_rad_s", "altitude_m", "load_factor")
NEEDS_AXES_IN = ("wind_north_m_s", "wind_east_m_s", "wind_down_m_s")
NEEDS_AXES_OUT = ("yaw_rad",)
_MATRICES = ("E", "A", "B", "C", "D", "F", "ss_A", "ss_B", "ss_C", "ss_D")
_NAME_LISTS = ("state_names", "state_units", "ss_state_names", "ss_state_units", "input_names", "input_units",
               "output_names", "output_units", "mode_labels")
UNSUPPORTED_OUT = {"north_m": "the horizontal position is not a state of the linear model",
                   "east_m": "the horizontal position is not a state of the linear model"}


class LinearizationError(FlexbeamError, ValueError):
    """The linearisation cannot be formed (unknown signal, not a trim, singular algebraic part)."""


@dataclass(frozen=True, eq=False)
class LinearModel:
    """A linearised aircraft: descriptor and explicit state-space forms with named signals.

    Deviations from the operating point: ``E dx' = A dx + B du``, ``dy = C dx + D du + F dx'``
    in flexbeam's unknowns (see :mod:`flexbeam.structure.state`; plus ``altitude_m`` last when it is an
    output), and ``dxs' = As dxs + Bs du``, ``dy = Cs dxs + Ds du`` after elimination.

    Attributes
    ----------
    E, A, B, C, D, F : ndarray
        Descriptor matrices (SI units of the named signals).
    state_names, state_units : list of str
        Of the descriptor unknowns.
    ss_A, ss_B, ss_C, ss_D : ndarray
        The explicit state-space model.
    ss_state_names, ss_state_units : list of str
    input_names, input_units, output_names, output_units : list of str
    operating_point : dict
        ``inputs`` and ``outputs`` (name -> trim value), ``airspeed_m_s``, ``density_kg_m3``,
        ``flight_path_angle_rad``, ``aircraft`` (name).
    mode_labels : list of str
        Label of every state-space eigenvalue (order of :attr:`poles`), from
        :func:`flexbeam.stability`'s classification where one matches, else "zero root"
        (altitude, heading) or "fast" (beyond the stability cut-off).
    trim : TrimResult or None
        The trim it was built about (None after :meth:`load`).
    note : str
        How the state-space part was obtained when it is not the full model (a reduction).
    """

    E: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    F: np.ndarray
    state_names: list
    state_units: list
    ss_A: np.ndarray
    ss_B: np.ndarray
    ss_C: np.ndarray
    ss_D: np.ndarray
    ss_state_names: list
    ss_state_units: list
    input_names: list
    input_units: list
    output_names: list
    output_units: list
    operating_point: dict = field(default_factory=dict)
    mode_labels: list = field(default_factory=list)
    trim: TrimResult | None = None
    note: str = ""
    # (ss_A, its eigenvalues as the split computed them, sorted): used while ss_A is that array
    # (a dataclasses.replace of ss_A drops them); None: numpy's eigvals of ss_A
    _poles: tuple | None = field(default=None, repr=False)

    @property
    def n_states(self) -> int:
        """Number of states of the explicit state-space model."""
        return self.ss_A.shape[0]

    def summary(self) -> str:
        """A few lines: operating point, sizes, signals, the slow poles (also the ``repr``).

        Returns
        -------
        str
        """
        op = self.operating_point
        lam = self.poles
        unstable = int(np.sum(lam.real > 1e-9))
        slow = [f"{l.real:.4g}{l.imag:+.4g}j ({lab})" for l, lab in self.describe_poles(1.0)
                if lab != "inflow"][:6]
        lines = [f"LinearModel ({op.get('aircraft', '')}) about the trim at {op.get('airspeed_m_s', float('nan')):g} "
                 f"m/s: {self.n_states} states ({len(self.state_names)} descriptor unknowns), "
                 f"{unstable} unstable pole(s)" + (f"; {self.note}" if self.note else ""),
                 f"  inputs  {', '.join(self.input_names)}",
                 f"  outputs {', '.join(self.output_names)}",
                 f"  poles with |lambda| <= 1 rad/s: {', '.join(slow) or 'none'}",
                 "  matrices in .ss_A, .ss_B, .ss_C, .ss_D (state space) and .E, .A, .B, .C, .D, .F (descriptor)"]
        return "\n".join(lines)

    __repr__ = summary

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of the state-space model, 1/s, sorted by magnitude.

        From :func:`linearize` they are the ones its eigenvalue split computed (the diagonal
        blocks of the kept Schur form, the same numbers as ``numpy.linalg.eigvals(ss_A)`` to
        their round-off); otherwise (a replaced state space, a model read back without them)
        ``numpy.linalg.eigvals(ss_A)``."""
        if self._poles is not None and self._poles[0] is self.ss_A:
            return self._poles[1].copy()
        return _sorted_poles(np.linalg.eigvals(self.ss_A))

    def to_statespace(self, name: str | None = None):
        """The explicit model as a ``control.StateSpace`` with named states, inputs, outputs.

        Parameters
        ----------
        name : str, optional
            System name (default: the aircraft's).

        Returns
        -------
        control.StateSpace
        """
        control = require("control", "LinearModel.to_statespace", "control")
        return control.ss(self.ss_A, self.ss_B, self.ss_C, self.ss_D, states=list(self.ss_state_names),
                          inputs=list(self.input_names), outputs=list(self.output_names),
                          name=name or str(self.operating_point.get("aircraft", "aircraft")))

    def response(self, t, inputs: dict | None = None, x0=None) -> dict:
        """Response of the state-space model to input deviations (exact for piecewise-linear
        inputs between the samples: first-order hold).

        Parameters
        ----------
        t : array_like
            Increasing times, s (uniform or not).
        inputs : dict, optional
            Input name -> deviation from the trim (a constant or an array over ``t``).
        x0 : ndarray, optional
            Initial state-space state (default zero: the trim).

        Returns
        -------
        dict
            Output name -> deviation array over ``t``; ``"t"`` -> the times.
        """
        t = np.asarray(t, float)
        U = np.zeros((len(t), len(self.input_names)))
        for k, v in (inputs or {}).items():
            if k not in self.input_names:
                raise LinearizationError(f"unknown input {k!r}; this model's inputs are {self.input_names}")
            U[:, self.input_names.index(k)] = np.broadcast_to(np.asarray(v, float), len(t))
        x = np.zeros(self.n_states) if x0 is None else np.asarray(x0, float)
        Y = np.empty((len(t), len(self.output_names)))
        Y[0] = self.ss_C @ x + self.ss_D @ U[0]
        n, m = self.n_states, U.shape[1]
        cache = {}
        for k in range(1, len(t)):
            h = float(t[k] - t[k - 1])
            key = round(h, 12)
            if key not in cache:
                # exact discretisation of x' = A x + B u with u linear over the step
                M = np.zeros((n + 2 * m, n + 2 * m))
                M[:n, :n], M[:n, n:n + m] = self.ss_A * h, self.ss_B * h
                M[n:n + m, n + m:] = np.eye(m)
                Phi = sla.expm(M)
                cache[key] = (Phi[:n, :n], Phi[:n, n:n + m], Phi[:n, n + m:])
            Ad, G1, G2 = cache[key]
            x = Ad @ x + (G1 - G2) @ U[k - 1] + G2 @ U[k]
            Y[k] = self.ss_C @ x + self.ss_D @ U[k]
        out = {"t": t}
        out.update({name: Y[:, j] for j, name in enumerate(self.output_names)})
        return out

    def describe_poles(self, max_frequency: float = 60.0) -> list[tuple[complex, str]]:
        """The state-space eigenvalues below ``max_frequency`` (rad/s) with their labels.

        Parameters
        ----------
        max_frequency : float

        Returns
        -------
        list of (complex, str)
        """
        lam = self.poles
        return [(complex(l), lab) for l, lab in zip(lam, self.mode_labels)
                if abs(l) <= max_frequency and l.imag >= -1e-12]

    @limited_blas
    def reduce(self, method: str = "modal", elastic_modes: int = 2, order: int | None = None,
               tolerance: float | None = None, residualize: bool = True, band=None):
        """A reduced-order model (see :mod:`flexbeam.linear.reduce`).

        Parameters
        ----------
        method : {"modal", "balanced", "matchdc"}
            Modal truncation: the rigid-body and zero roots plus the ``elastic_modes`` slowest
            elastic modes are kept, the rest residualised (``residualize``: DC gain kept) or
            dropped.  Balanced truncation (``"balanced"``) or singular perturbation
            (``"matchdc"``) to ``order`` states (or the smallest order whose error bound is
            below ``tolerance``); unstable and zero roots are kept exactly.
        elastic_modes : int
            Modal truncation only: elastic (and inflow) modes kept, by frequency.
        order : int, optional
        tolerance : float, optional
        residualize : bool
        band : float or (float, float), optional
            Frequency band of the reported error (``.band``), rad/s: upper end, or lower and upper
            end (default 0 to a decade above the highest retained mode).

        Returns
        -------
        flexbeam.linear.reduce.Reduction
            The reduced model (``.system``), its measured H-infinity error and bound, and its
            error over the band, overall and per channel (``.band``).
        """
        from . import reduce as red

        sys = self.to_statespace()
        if method == "modal":
            lam = np.linalg.eigvals(self.ss_A)
            labels = _labels_for(lam, self.poles, self.mode_labels)
            rigid = [l for l, lab in zip(lam, labels) if not (lab.startswith("elastic") or lab in
                                                                 ("inflow", "fast"))]
            el = sorted([l for l, lab in zip(lam, labels) if lab.startswith("elastic") and l.imag >= 0],
                        key=abs)[:elastic_modes]
            keep = rigid + el + [np.conj(l) for l in el]
            return red.modal_truncation(sys, keep, residualize=residualize, band=band)
        if method in ("balanced", "matchdc"):
            return red.balanced_truncation(sys, order, method="truncate" if method == "balanced" else "matchdc",
                                           tolerance=tolerance, band=band)
        raise ValueError(f"method must be 'modal', 'balanced' or 'matchdc', got {method!r}")

    def with_statespace(self, sys, note: str = "") -> "LinearModel":
        """This model with its state-space part replaced (e.g. by a reduced model).

        Parameters
        ----------
        sys : control.StateSpace
            Same inputs and outputs, in the same order.
        note : str
            How it was obtained (saved with the model).

        Returns
        -------
        LinearModel
        """
        if list(sys.input_labels) != list(self.input_names) or list(sys.output_labels) != list(self.output_names):
            raise LinearizationError("the state-space model must have this model's inputs and outputs, in order")
        A, B, C, D = (np.asarray(m, float) for m in (sys.A, sys.B, sys.C, sys.D))
        lam = _sorted_poles(np.linalg.eigvals(A))
        return replace(self, ss_A=A, ss_B=B, ss_C=C, ss_D=D, ss_state_names=list(sys.state_labels),
                       ss_state_units=[""] * A.shape[0], mode_labels=_labels_for(lam, self.poles, self.mode_labels),
                       note=note, _poles=None)

    def save(self, path) -> Path:
        """Write the model to ``.npz`` (numpy) or ``.mat`` (MATLAB, scipy.io) by the suffix.

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        Path
        """
        path = Path(path)
        data = {k: getattr(self, k) for k in _MATRICES}
        for k in _NAME_LISTS:
            data[k] = np.array(getattr(self, k), dtype=object if path.suffix == ".mat" else str)
        op = self.operating_point
        data["op_input_values"] = np.array([op["inputs"][n] for n in self.input_names], float)
        data["op_output_values"] = np.array([op["outputs"][n] for n in self.output_names], float)
        data["op_conditions"] = np.array([op["airspeed_m_s"], op["density_kg_m3"], op["flight_path_angle_rad"]])
        data["aircraft"] = np.array(str(op.get("aircraft", "")))
        data["note"] = np.array(self.note)
        data["poles"] = self.poles  # (the order the labels are in)
        if path.suffix == ".npz":
            np.savez_compressed(path, **data)
        elif path.suffix == ".mat":
            import scipy.io

            scipy.io.savemat(path, data, do_compression=True)
        else:
            raise ValueError(f"{path}: the file name must end in .npz or .mat")
        return path

    @classmethod
    def load(cls, path) -> "LinearModel":
        """Read a model written by :meth:`save` (``.npz`` or ``.mat``).

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        LinearModel
        """
        path = Path(path)
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                d = {k: z[k] for k in z.files}
            names = lambda k: [str(s) for s in d[k]]  # noqa: E731
        elif path.suffix == ".mat":
            import scipy.io

            d = scipy.io.loadmat(path, squeeze_me=False)
            names = lambda k: [str(np.ravel(s)[0]) if np.size(s) else "" for s in np.ravel(d[k])]  # noqa: E731
        else:
            raise ValueError(f"{path}: the file name must end in .npz or .mat")
        mats = {k: np.atleast_2d(np.asarray(d[k], float)) for k in _MATRICES}
        ins, outs = names("input_names"), names("output_names")
        cond = np.ravel(d["op_conditions"])
        op = {"inputs": dict(zip(ins, np.ravel(d["op_input_values"]).tolist())),
              "outputs": dict(zip(outs, np.ravel(d["op_output_values"]).tolist())),
              "airspeed_m_s": float(cond[0]), "density_kg_m3": float(cond[1]),
              "flight_path_angle_rad": float(cond[2]), "aircraft": str(np.ravel(d["aircraft"])[0])}
        return cls(**mats, state_names=names("state_names"), state_units=names("state_units"),
                   ss_state_names=names("ss_state_names"), ss_state_units=names("ss_state_units"),
                   input_names=ins, input_units=names("input_units"), output_names=outs,
                   output_units=names("output_units"), operating_point=op, mode_labels=names("mode_labels"),
                   note=str(np.ravel(d["note"])[0]) if "note" in d and np.size(d["note"]) else "",
                   _poles=(mats["ss_A"], np.ravel(np.asarray(d["poles"], complex))) if "poles" in d else None)


# ---------------------------------------------------------------------- construction
@limited_blas
def linearize(aircraft, trim_result: TrimResult, inputs=None, outputs=None, max_frequency: float = 60.0) -> LinearModel:
    """Linearise the aircraft about a trim.

    Parameters
    ----------
    aircraft : Aircraft or System
        The trimmed aircraft (its system is taken from ``trim_result``).
    trim_result : TrimResult
    inputs : list of str, optional
        Input names (see the module docstring); default every control and every engine's
        thrust.  A wind input needs the three inertial axes as states: the aircraft is then
        re-trimmed on such a system (same flight condition).
    outputs : list of str, optional
        Output names; default airspeed, angles, rates, altitude, load factor and the tip
        deflection of every member.
    max_frequency : float
        Cut-off of the stability analysis used to label the poles, rad/s.

    Returns
    -------
    LinearModel

    Raises
    ------
    LinearizationError
        Unknown signal names, an aircraft that is not free, or a singular algebraic part.
    """
    tr = trim_result
    if not isinstance(tr, TrimResult):
        raise LinearizationError(f"linearize needs a TrimResult from flexbeam.trim, got {type(tr).__name__}")
    system = tr.system
    if system.clamped:
        raise LinearizationError(f"{system.aircraft.source}: linearize is for a free aircraft in trimmed "
                                 "flight; this structure is clamped (boundary.type): use flutter() or "
                                 "modes() for a clamped wing")
    members = list(system.mesh.member_nodes)
    from ..system.signals import identifier

    inputs = list(inputs) if inputs is not None else (
        [f"{identifier(c.name)}_rad" for c in system.aircraft.controls]
        + [f"thrust_{identifier(e.name)}_N" for e in system.aircraft.engines])
    outputs = list(outputs) if outputs is not None else (list(DEFAULT_OUTPUTS)
                                                         + [f"tip_dz_{identifier(m)}_m" for m in members])
    for k in outputs:
        if k in UNSUPPORTED_OUT:
            raise LinearizationError(f"output {k!r} is not available: {UNSUPPORTED_OUT[k]}")
    if (any(k in NEEDS_AXES_IN for k in inputs) or any(k in NEEDS_AXES_OUT for k in outputs)) \
            and system.directions.n_dir != 3:
        from ..analysis.trim import retrim

        system = System.of(system.aircraft, inertial_axes=True)
        tr = retrim(system, tr)
    return _Linearizer(tr).build(inputs, outputs, max_frequency)


class _Linearizer:
    def __init__(self, tr: TrimResult):
        self.tr, self.s = tr, tr.system
        s, L = self.s, self.s.layout
        self.L = L
        self.x0, self.u0 = tr.x, tr.u
        self.C0 = tr.attitude()
        nv = L.node_vars()[s.root]
        self.V_cols, self.W_cols = nv[0:3], nv[3:6]
        self.D_cols = nv[6:].reshape(L.n_dir, 3)
        self.D0 = tr.x[self.D_cols]
        ax = s.directions.axes
        g = np.asarray(s.aircraft.gravity, float)
        self.g_hat = ax @ (g / np.linalg.norm(g))  # gravity direction's components on the carried axes
        # the trim attitude reproduces the carried directions: d_k = C0^T axis_k
        err = np.abs(self.C0.T @ ax.T - self.D0.T).max()
        if err > 1e-8:
            raise LinearizationError(f"the trim's attitude does not match its direction states (error {err:.2e})")
        # the outputs: the engine's (outputs.c), or the numpy reference's without a compiler
        if getattr(s, "compiled", False):
            from ..engine.outputs import NativeOutputs

            self.native = NativeOutputs(s)
            self.out_index = {n: k for k, n in enumerate(self.native.names)}
        else:
            self.native, self.eval = None, OutputEvaluator(s)
        self.q0 = matrix_to_quat(self.C0)
        self._out_rows = (None, None)  # an output table and its rows in the engine's outputs

    # -- signals --------------------------------------------------------------
    def input_map(self, names, for_outputs=False):
        """(n_u, k) input directions of the named inputs, and their units.  ``for_outputs``: a
        wind input as the outputs see it (the uniform wind), where the residual gets it through
        the stations' winds (Kuessner gust-lag states), as flexbeam.simulate applies it."""
        s, L = self.s, self.L
        table = {d["name"]: d for d in input_signals(s, self.u0)}
        cols, units = [], []
        for k in names:
            b = np.zeros(L.n_u)
            if k == "thrust_N" and L.n_engines:
                b[L.u_thrust] = 1.0 / L.n_engines
                unit = "N"
            elif k in table:
                d = table[k]
                unit = d["unit"]
                if d["kind"] == "control":
                    b[L.u_controls.start + d["index"]] = 1.0
                elif d["kind"] == "thrust":
                    b[L.u_thrust.start + d["index"]] = 1.0
                elif d["kind"] == "density":
                    b[L.u_density] = 1.0
                elif L.n_gust and not for_outputs:
                    # a gust at every station, as flexbeam.simulate applies a wind input: through
                    # the strips' gust-lag (Kuessner) states
                    b[L.u_station_wind.start + d["index"]:L.u_station_wind.stop:3] = d["sign"]
                else:
                    b[L.u_wind.start + d["index"]] = d["sign"]
            else:
                raise LinearizationError(f"unknown input {k!r}; inputs of this aircraft are "
                                         f"{list(table) + (['thrust_N'] if L.n_engines else [])}")
            cols.append(b)
            units.append(unit)
        return np.array(cols).T.reshape(L.n_u, len(names)), units

    def output_table(self, names):
        table = {d["name"]: d for d in output_signals(self.s)}
        bad = [k for k in names if k not in table]
        if bad:
            raise LinearizationError(f"unknown output(s) {bad}; outputs of this aircraft are "
                                     f"{[k for k in table if k not in UNSUPPORTED_OUT]}")
        return [table[k] for k in names]

    def attitude(self, x):
        """Node -> inertial rotation for direction states ``x`` (to first order about the trim:
        the rotation part of their change, the rest, which the dynamics conserve, ignored)."""
        dD = x[self.D_cols] - self.D0
        c = 2.0 if self.L.n_dir == 3 else 1.0
        phi = -np.sum(np.cross(self.D0, dD), axis=0) / c
        return self.C0 @ sla.expm(skew(phi))

    def outputs(self, table, x, xdot, u, h, attitude_moved: bool = True):
        """The outputs of ``table`` at a state; ``attitude_moved=False`` says that the direction
        states are the trim's (the trim's attitude, without comparing them)."""
        moved = attitude_moved and not np.array_equal(x[self.D_cols], self.D0)
        q = matrix_to_quat(self.attitude(x)) if moved else self.q0
        if self.native is not None:
            y = self.native.values(x, xdot, np.array([0.0, 0.0, h]), q, u)
            if self._out_rows[0] is not table:  # (the same table for a whole linearisation)
                self._out_rows = (table, np.array([self.out_index[d["name"]] for d in table], int))
            return y[self._out_rows[1]]
        st = MarchState(t=0.0, x=x, xdot=xdot, x_prev=None, dt_prev=0.0, u=u, position=np.array([0.0, 0.0, h]),
                        quaternion=q)
        raw = self.eval(st, u)
        return np.array([float(raw[d["name"]]) for d in table])

    # -- the model -------------------------------------------------------------
    def build(self, inputs, outputs, max_frequency):
        s, L, tr = self.s, self.L, self.tr
        x0, u0 = self.x0, self.u0
        n = L.n_x
        Bu, in_units = self.input_map(inputs)
        table = self.output_table(outputs)
        with_alt = any(d["name"] == "altitude_m" for d in table)
        # sparse for the products below, dense for the model's descriptor matrices
        Esp = (-s.rate_jacobian(u0)).tocsr()
        Asp = s.jacobian(np.zeros(n), x0, u0).tocsr()
        B = s.input_jacobian(np.zeros(n), x0, u0) @ Bu
        B = np.asarray(B.toarray() if hasattr(B, "toarray") else B)
        # (a pull-up, or a turn carrying the three inertial axes, turns the carried directions at the
        # reference node: its rates are the trim's, the model the deviations from that instant)
        res = np.abs(s.residual(tr.rates(), x0, u0)).max()
        x_scale, r_scale = s.scales(u0, tr.airspeed_m_s)
        if res > 1e-6 * r_scale.max():
            raise LinearizationError(f"the given state is not a trim: residual {res:.3e}; pass a converged "
                                     "TrimResult")
        names, units = _state_names(s)
        if with_alt:
            # h' = up . (C V) = -(gravity direction in the node frame) . V
            dg = self.g_hat @ self.D0
            row = np.zeros(n)
            row[self.V_cols] = -dg
            V0 = x0[self.V_cols]
            for k in range(L.n_dir):
                row[self.D_cols[k]] = -self.g_hat[k] * V0
            Esp = _bordered(Esp, np.zeros(n), 1.0)
            Asp = _bordered(Asp, row, 0.0)
            B = np.vstack([B, np.zeros((1, B.shape[1]))])
            names, units = names + ["altitude_m"], units + ["m"]
        E, A = Esp.toarray(), Asp.toarray()
        C, D, F = self.output_jacobians(table, self.input_map(inputs, for_outputs=True)[0], x_scale, with_alt)
        y0 = self.outputs(table, x0, np.zeros(n), u0, 0.0)
        T, z_names, z_units, W = self.coordinates(with_alt)
        z_scale = abs(T.T) @ np.append(x_scale, max(tr.airspeed_m_s, 1.0)) if with_alt else abs(T.T) @ x_scale
        # the attitude's directions move with the trim's (d_k x theta, d_k turning at -Omega x d_k in a
        # pull-up or a turn carrying the inertial axes): x' = T z' + T' z.  W and T are nearly
        # selections: sparse products (the same sums, without the zeros)
        Ez = W @ Esp @ T
        Az = W @ Asp @ T - W @ Esp @ self.coordinates_rate(T)
        ss = _explicit(Ez, Az, W @ B, C @ T, D, F @ T, z_names, z_units, z_scale)
        op = {"inputs": {k: float(v) for k, v in zip(inputs, Bu.T @ u0 / np.maximum(np.sum(Bu ** 2, axis=0), 1e-300))},
              "outputs": dict(zip(outputs, map(float, y0))), "airspeed_m_s": tr.airspeed_m_s,
              "density_kg_m3": tr.density_kg_m3, "flight_path_angle_rad": tr.flight_path_angle_rad,
              "aircraft": s.aircraft.name}
        # wind inputs have no trim value of their own (zero wind)
        for k in inputs:
            if k in NEEDS_AXES_IN:
                op["inputs"][k] = 0.0
        if "thrust_N" in inputs:
            op["inputs"]["thrust_N"] = float(np.sum(u0[L.u_thrust]))
        model = LinearModel(E=E, A=A, B=B, C=C, D=D, F=F, state_names=names, state_units=units,
                            ss_A=ss[0], ss_B=ss[1], ss_C=ss[2], ss_D=ss[3], ss_state_names=ss[4],
                            ss_state_units=ss[5], input_names=list(inputs), input_units=in_units,
                            output_names=list(outputs), output_units=[d["unit"] or "1" for d in table],
                            operating_point=op, trim=tr, _poles=(ss[0], _sorted_poles(ss[7])))
        T11, Zr, sigma = ss[6]
        return replace(model, mode_labels=self.labels(model, max_frequency, (T[:n], Zr), T11, sigma))

    def output_jacobians(self, table, Bu, x_scale, with_alt):
        """dy/dx, dy/du, dy/dxdot by central differences (outputs involve the shape recovery)."""
        s, L = self.s, self.L
        n = L.n_x
        x0, u0 = self.x0, self.u0
        p = len(table)
        nz = n + int(with_alt)
        C, F = np.zeros((p, nz)), np.zeros((p, nz))
        # outputs read the element forces (shape, root moments), the reference node and the altitude
        cols = np.concatenate([L.elem_vars().ravel(), L.node_vars()[s.root]])
        zero_rate = np.zeros(n)

        def y(x=x0, xd=zero_rate, u=u0, h=0.0, moved=False):
            return self.outputs(table, x, xd, u, h, attitude_moved=moved)

        d_cols = set(self.D_cols.ravel().tolist())
        xb = x0.copy()  # (one buffer, each entry perturbed and restored: the outputs copy it)
        for j in cols:
            e = 1e-6 * max(float(x_scale[j]), 1e-6)
            moved = j in d_cols
            xb[j] = x0[j] + e
            yp = y(x=xb, moved=moved)
            xb[j] = x0[j] - e
            ym = y(x=xb, moved=moved)
            xb[j] = x0[j]
            C[:, j] = (yp - ym) / (2 * e)
        for j in self.V_cols:
            e = 1e-6
            dp, dm = zero_rate.copy(), zero_rate.copy()
            dp[j], dm[j] = e, -e
            F[:, j] = (y(xd=dp) - y(xd=dm)) / (2 * e)
        if with_alt:
            C[:, n] = y(h=0.5) - y(h=-0.5)  # exactly linear in h
        D = np.zeros((p, Bu.shape[1]))
        for j in range(Bu.shape[1]):
            e = 1e-6 * max(1.0, float(np.abs(Bu[:, j] @ u0)))
            D[:, j] = (y(u=u0 + e * Bu[:, j]) - y(u=u0 - e * Bu[:, j])) / (2 * e)
        return C, D, F

    def coordinates_rate(self, T):
        """T', the rate of the coordinates T at the trim: the attitude columns' d_k x theta with the
        directions' rates (zero in an equilibrium)."""
        L = self.L
        Dd = self.tr.rates()[self.D_cols]  # (n_dir, 3)
        if not np.any(Dd):
            return sp.csc_matrix(T.shape)
        first, basis = self._attitude_columns
        Gd = np.vstack([skew(Dd[k]) for k in range(L.n_dir)]) @ basis
        rows = np.repeat(self.D_cols.ravel(), basis.shape[1])
        cols = np.tile(first + np.arange(basis.shape[1]), Gd.shape[0])
        out = sp.csc_matrix((Gd.ravel(), (rows, cols)), shape=T.shape)
        out.eliminate_zeros()
        return out

    def coordinates(self, with_alt):
        """x = T z and the row combination W: flexbeam's unknowns, except that the direction
        states of the reference node become a small rotation of its frame (the only change
        of them the dynamics allow: their lengths and angles are invariants)."""
        s, L = self.s, self.L
        n = L.n_x
        xn, xu = _state_names(s)
        keep_cols = np.ones(n, bool)
        keep_cols[self.D_cols.ravel()] = False
        cols = [sp.identity(n, format="csc")[:, keep_cols]]
        names = [xn[j] for j in np.nonzero(keep_cols)[0]]
        units = [xu[j] for j in np.nonzero(keep_cols)[0]]
        # attitude of the reference node: a small rotation theta (node frame) moves every
        # carried direction by d_k x theta
        G = np.vstack([skew(self.D0[k]) for k in range(L.n_dir)])  # (3 n_dir, 3)
        if L.n_dir == 1:
            d = self.D0[0] / np.linalg.norm(self.D0[0])
            basis = sla.null_space(d[None, :])  # rotations about gravity do not change it
            att_names = ["attitude.tilt1_rad", "attitude.tilt2_rad"]
        else:
            basis = np.eye(3)
            att_names = ["attitude.theta1_rad", "attitude.theta2_rad", "attitude.theta3_rad"]
        Gb = G @ basis
        att = np.zeros((n, basis.shape[1]))
        att[self.D_cols.ravel()] = Gb
        # (sparse: T and W are nearly selections, and the products with them sums of their few terms)
        T = sp.hstack(cols + [sp.csc_matrix(att)], format="csc")
        self._attitude_columns = (int(keep_cols.sum()), basis)
        names, units = names + att_names, units + ["rad"] * basis.shape[1]
        if with_alt:
            T = sp.block_diag((T, sp.csc_matrix(np.ones((1, 1)))), format="csc")
            names, units = names + ["altitude_m"], units + ["m"]
        # rows: the root direction equations reduce to the rotation's (the rest hold identically)
        ne = L.n_eq + int(with_alt)
        keep = np.ones(ne, bool)
        root_rows = L.root_eqs()
        keep[root_rows] = False
        W = sp.identity(ne, format="csr")[keep]
        if s.norm_row is not None:
            time_rows = np.delete(root_rows, s.norm_row)
            Gt = np.delete(Gb, s.norm_row, axis=0)
        else:
            time_rows, Gt = root_rows, Gb
        Wr = np.zeros((basis.shape[1], ne))
        Wr[:, time_rows] = np.linalg.pinv(Gt)
        # the root rows sit where they were, so the equation order stays readable
        pos = int(np.searchsorted(np.nonzero(keep)[0], root_rows[0]))
        W = sp.vstack([W[:pos], sp.csr_matrix(Wr), W[pos:]], format="csr")
        return T, names, units, W

    def labels(self, model: LinearModel, max_frequency: float, lift, T11, sigma: float):
        """Labels of the model's poles: stability's classification of the same roots.

        The kept subspace holds the pencil's slow roots exactly, so its eigenvectors (``T11``'s,
        the roots sigma + 1 / mu of its eigenvalues mu, lifted to flexbeam's unknowns by
        ``lift``, a pair of matrices applied in turn) are the stability eigenvectors of those
        roots; they are labelled as :func:`flexbeam.stability` labels its own (the roots below
        ``max_frequency``, upper half-plane, without the zero roots of the altitude and the
        heading), without a second eigenvalue analysis of the full pencil."""
        from ..analysis.stability import SPURIOUS, _labels, _participations

        # T11 is in real Schur form: its eigenvalues are its diagonal blocks', and the vectors of
        # the labelled roots alone (a fifth of the kept ones on the flying wing) come by back-
        # substitution, not an eigen-decomposition of T11
        mu = schur_eigenvalues(T11)
        lam = sigma + 1.0 / mu
        keep = (np.abs(lam) < max_frequency) & (lam.imag >= -1e-9 * np.maximum(np.abs(lam), 1.0)) \
            & (np.abs(lam) > SPURIOUS)
        lam, vec = lam[keep], lift[0] @ (lift[1] @ schur_eigenvectors(T11, keep))
        keep = np.ones(len(lam), bool)
        if self.L.n_dir == 3:
            # as stability drops them: in a turn, the roots at +-i times the turn rate that move
            # the carried axes alone
            other = np.ones(self.L.n_x, bool)
            other[self.L.node_vars()[:, 6:].ravel()] = False
            keep &= np.linalg.norm(vec[other], axis=0) > 1e-6 * np.linalg.norm(vec, axis=0)
        lam, vec = lam[keep], vec[:, keep]
        order = np.argsort(np.abs(lam))
        ref, vec = lam[order], vec[:, order]
        gap = np.abs(ref[:, None] - ref[None, :])
        np.fill_diagonal(gap, np.inf)
        tol = REPEATED * (1.0 + (np.abs(ref).max() if len(ref) else 0.0))
        if len(ref) and gap.min() <= tol:
            # a repeated root (the gust-lag states of a wind input: one time constant at every
            # strip) has no eigenvector of its own, so its label depends on the basis chosen:
            # stability's run labels, as it always has, its labels shared out over the group
            from ..analysis.stability import stability

            st = stability(self.s, self.tr, max_frequency=max_frequency, n=160)
            return _assign_labels(model.poles, st.eigenvalues, [m.label for m in st.modes], max_frequency, tol)
        labs = _labels(self.s, ref, vec, _participations(self.s, self.tr, vec))
        return _assign_labels(model.poles, ref, labs, max_frequency, None)


REPEATED = 1e-10  # roots closer than this (times 1 + the largest labelled |lambda|) are one repeated root
MATCH = 1e-4  # relative distance within which a pole is the root of stability's it is matched to


def _assign_labels(poles, ref, labs, max_frequency, tol):
    """The labels of ``poles`` (sorted as :attr:`LinearModel.poles`) from the labelled roots
    ``ref``: the nearest within MATCH relative (conjugates share a label), else "zero root",
    "fast" or "unlabelled".

    With ``tol``, the poles of the upper half-plane equal to within ``tol`` form groups (a
    repeated root: its eigenvectors, and so the labels of stability's roots there, depend on a
    basis that round-off chooses, and which of its equal members is nearest to a pole is
    round-off's choice too).  A group gets the labels of the roots of ``ref`` whose nearest pole
    is one of its own (within MATCH), sorted by name, in the order of its poles' positions,
    when their numbers agree (the
    same labels, counted alike, as stability's, however round-off orders the equal roots);
    the one label when they all have it; else each pole the nearest's, as without ``tol``."""
    poles, ref = np.asarray(poles, complex), np.asarray(ref, complex)
    out = [None] * len(poles)
    up = np.flatnonzero(poles.imag >= 0)
    pu = poles[up]
    d = np.abs(pu[:, None] - ref[None, :])  # (poles of the upper half-plane, labelled roots)
    if tol is not None and len(ref) and len(up):
        from scipy.sparse.csgraph import connected_components

        n_groups, group = connected_components(sp.csr_matrix(np.abs(pu[:, None] - pu[None, :]) <= tol),
                                               directed=False)
        # every labelled root belongs to the group of its nearest pole
        owner = np.argmin(d, axis=0)
        owned = d[owner, np.arange(len(ref))] <= MATCH * (1 + np.abs(ref))
        for g in np.flatnonzero(np.bincount(group) > 1):
            members = up[group == g]
            near = sorted(labs[i] for i in np.flatnonzero(owned & (group[owner] == g)))
            if len(near) == len(members):
                for i, lab in zip(members, near):
                    out[i] = lab
            elif near and len(set(near)) == 1:
                for i in members:
                    out[i] = near[0]
    if len(ref):
        j = np.argmin(d, axis=1)
        hit = d[np.arange(len(up)), j] <= MATCH * (1 + np.abs(pu))
    else:
        j, hit = np.zeros(len(up), int), np.zeros(len(up), bool)
    for k, i in enumerate(up):
        if out[i] is None:
            l = pu[k]
            out[i] = labs[j[k]] if hit[k] else (
                "zero root" if abs(l) < 1e-7 else ("fast" if abs(l) > max_frequency else "unlabelled"))
    lo = np.flatnonzero(poles.imag < 0)
    if len(lo):  # the conjugate's label
        partner = np.argmin(np.abs(pu[None, :] - np.conj(poles[lo])[:, None]), axis=1)
        for i, k in zip(lo, partner):
            out[i] = out[up[k]]
    return out


def _sorted_poles(lam):
    """Eigenvalues sorted by magnitude (stable: equal ones keep their order)."""
    lam = np.asarray(lam, complex)
    return lam[np.argsort(np.abs(lam), kind="stable")]


def _labels_for(lam, poles, labels):
    """Labels of ``lam`` by nearest entry of ``poles``."""
    return [labels[int(np.argmin(np.abs(poles - l)))] for l in lam]


def _bordered(M, row, corner):
    """The CSR matrix M with a last row [row, corner] and a zero last column above the corner."""
    n, m = M.shape
    row = np.append(row, corner)
    cols = np.flatnonzero(row)
    indptr = np.append(M.indptr, M.indptr[-1] + len(cols))
    return sp.csr_matrix((np.concatenate([M.data, row[cols]]), np.concatenate([M.indices, cols]), indptr),
                         shape=(n + 1, m + 1))


def _state_names(s: System):
    """Names and units of flexbeam's unknowns (element end loads, node motion, directions, inflow)."""
    L, m = s.layout, s.mesh
    names, units = [""] * L.n_x, [""] * L.n_x
    owner = {}
    for mem, elems in m.member_elements.items():
        for k, e in enumerate(elems):
            owner[int(e)] = f"{mem}.e{k}"
    ev = L.elem_vars()
    for e in range(L.n_elements):
        base = owner.get(e, f"e{e}")
        for blk, (q, end, unit) in enumerate((("F", "a", "N"), ("M", "a", "N.m"), ("F", "b", "N"),
                                              ("M", "b", "N.m"))):
            for i in range(3):
                j = ev[e, 3 * blk + i]
                names[j], units[j] = f"{base}.{q}{i + 1}{end}_{unit.replace('.', '')}", unit
    nv = L.node_vars()
    for k in range(L.n_nodes):
        for i in range(3):
            names[nv[k, i]], units[nv[k, i]] = f"n{k}.V{i + 1}_m_s", "m/s"
            names[nv[k, 3 + i]], units[nv[k, 3 + i]] = f"n{k}.Omega{i + 1}_rad_s", "rad/s"
        for d in range(L.n_dir):
            for i in range(3):
                names[nv[k, 6 + 3 * d + i]], units[nv[k, 6 + 3 * d + i]] = f"n{k}.d{d + 1}_{i + 1}", "1"
    # per-strip aerodynamic states: Peters inflow, gust lag, the lifting line's convected
    # trailing-wake rows (flexbeam.aero.lifting_line; only its first n_ll strips carry them)
    for count, per, idx, label, suffix, unit in (
            (L.n_strips, L.n_inflow, L.inflow_vars, "inflow", "m_s", "m/s"),
            (L.n_strips, L.n_gust, L.gust_vars, "gust_lag", "m_s", "m/s"),
            (L.n_ll, L.n_wake, L.wake_vars, "wake_row", "m2_s", "m^2/s")):
        if not per:
            continue
        strips, v = s.aero.am.strip_elems, idx()
        for si in range(count):
            base = owner.get(int(strips[si]), f"e{strips[si]}")
            for i in range(per):
                names[v[si, i]], units[v[si, i]] = f"{base}.{label}{i + 1}_{suffix}", unit
    return names, units


def _explicit(E, A, B, C, D, F, names, units, z_scale, fast: float = 1e4):
    """Explicit state space of ``E z' = A z + B u, y = C z + D u + F z'`` (regular pencil).

    With a real shift sigma (not a root), K = (A - sigma E)^-1 E has the eigenvalues
    1 / (lambda - sigma): the infinite roots of the pencil (its algebraic part) and the roots
    faster than ``fast`` (rad/s: the axial and shear roots of short elements, ~1e6 rad/s,
    which would make an explicit form ill-conditioned) sit next to zero, the flight-dynamic
    and elastic roots away from it.  The two groups are separated and the group next to zero
    enters with its static gain (exact for the algebraic part; a residualisation with a
    relative error of order omega / fast for the fast roots).  Why not a row/column
    compression of E: the central-difference scheme has alternating ("checkerboard") angular
    velocity patterns that carry no rate and are fixed only through the rates of others
    (index 2), a singular algebraic block for a compression; and an ordered QZ of the stiff
    pencil fails to reorder.

    The split works on the rows of E that are not zero (the equations that carry a rate):
    with E = P^T E_r, K = X E_r where X = (A - sigma E)^-1 P^T, and every non-zero eigenvalue
    of K is one of the m x m matrix G = E_r X (m the number of such rows, two thirds of the
    unknowns): G w = mu w gives K (X w) = mu (X w).  An ordered real Schur form of G and a
    Sylvester equation for its two groups give the kept invariant subspace of K (X times G's)
    and the spectral projection onto it (left subspace [I, Y] U^T E_r); the rest of the space
    (the null space of E_r and X times G's fast subspace) gets the static gain through
    G's fast block alone.  The same subspaces as a Schur form of the n x n K, at a third of
    its cost.

    The states are then chosen among the coordinates ``z`` themselves: the kept invariant
    subspace is parametrised by the values of r of them (pivoted QR of an orthonormal basis,
    in units of ``z_scale``), so every state is one of flexbeam's own unknowns.
    """
    E, A = sp.csr_matrix(E), sp.csr_matrix(A)  # (given sparse: no dense pass over their zeros)
    dr, dc = _equilibrate(abs(E) + abs(A))
    Er = sp.csr_matrix(sp.diags(dr) @ E @ sp.diags(dc))  # exact: powers of two
    Er.eliminate_zeros()
    As_ = sp.csr_matrix(sp.diags(dr) @ A @ sp.diags(dc))
    Bs_ = dr[:, None] * B
    Cz, Fz = C * dc, F * dc
    n = E.shape[0]
    # the shift: a real number away from every root (tried in turn; the LU tells).  A sparse LU
    # (SuperLU, partial pivoting): the shifted matrix hardly fills (17.5k non-zeros in the factors
    # against 16.7k in the matrix on the flying wing), at a seventh of a dense LU's cost
    for sigma in (-0.37, -0.71, -1.3, -2.9, -0.13, -5.3):
        lu = spla.splu(sp.csc_matrix(As_ - sigma * Er))
        piv = np.abs(lu.U.diagonal())
        if piv.min() > 1e-12 * piv.max():
            break
    else:  # pragma: no cover - every trial shift is (nearly) a root
        raise LinearizationError("no shift for the linear model's eigenvalue split was found")
    rows = np.flatnonzero(np.diff(Er.indptr) > 0)
    Er = Er[rows]  # sparse: E_r X costs its few non-zeros, not m n^2
    Pt = np.zeros((n, len(rows)))
    Pt[rows, np.arange(len(rows))] = 1.0
    X = lu.solve(Pt)  # (A - sigma E)^-1 P^T
    G = Er @ X
    m = G.shape[0]
    T, U, k = sla.schur(G, output="real", sort=lambda re, im: (re * re + im * im) * fast * fast > 1.0)
    T11, T12, T22 = T[:k, :k], T[:k, k:], T[k:, k:]
    # G [U1, U1 Xf + U2] = [U1, U1 Xf + U2] diag(T11, T22)
    # T11 and T22 are already in Schur form: the triangular Sylvester solver alone
    Xf = _sylvester_schur(T11, T22, -T12) if 0 < k < m else np.zeros((k, m - k))
    Vr = X @ U[:, :k]  # K Vr = Vr T11
    Vs = np.linalg.qr(Vr)[0]  # an orthonormal basis of it
    # coefficients of (A - sigma E)^-1 B: on Vr through the left subspace [I, -Xf] U^T E_r
    bt = lu.solve(np.asarray(Bs_, float))
    g = U.T @ (Er @ bt)
    cs = np.linalg.solve(T11, g[:k] - Xf @ g[k:])
    # its rest w solves (I + sigma K) w = b_f; E_r w lies in G's fast subspace U [Xf; I]
    eta = np.linalg.solve(np.eye(m - k) + sigma * T22, g[k:])
    static = -(bt - Vr @ cs - sigma * (X @ (U[:, :k] @ (Xf @ eta) + U[:, k:] @ eta)))
    # in the orthonormal basis: K11 = Vs^T K Vs = (Vs^T X)(E_r Vs) (K Vs = Vs K11: an invariant
    # subspace), formed directly rather than as R T11 R^-1 (R carries X's conditioning)
    K11inv = np.linalg.inv((Vs.T @ X) @ (Er @ Vs))
    Av = K11inv + sigma * np.eye(k)
    Bv = K11inv @ (Vs.T @ (Vr @ cs))
    Cv = Cz @ Vs + Fz @ Vs @ Av
    Dv = D + Cz @ static + Fz @ Vs @ Bv
    # states: k of the coordinates themselves
    Zp = dc[:, None] * Vs  # unscaled coordinates of the kept subspace
    P = _select_states(Zp / z_scale[:, None], k)
    Mp = Zp[P]
    lu = sla.lu_factor(Mp)
    As = Mp @ sla.lu_solve(lu, Av.T, trans=1).T
    Bs = Mp @ Bv
    Cs = sla.lu_solve(lu, Cv.T, trans=1).T
    # the kept roots' eigenvectors come from T11 (K Vr = Vr T11 holds to round-off there; the
    # projection K11 above is what the state space needs, not an eigenvector basis)
    # the poles: the kept roots sigma + 1 / mu, mu from T11's diagonal blocks (the eigenvalues of
    # As, which is similar to K11^-1 + sigma I, and K11 to T11, to round-off)
    poles = sigma + 1.0 / schur_eigenvalues(T11)
    return (As, Bs, Cs, Dv, [names[i] for i in P], [units[i] for i in P], (T11, dc[:, None] * Vr, sigma),
            poles)


EQUAL_LOG2 = 1e-9  # half-exponents this close to a tie count as the tie (equilibration)
TIE_BIAS = 1e-8  # relative preference of a lower index between candidates tied to round-off


def _select_states(Z, k):
    """Indices (sorted) of the k rows of ``Z`` (n x k, scaled coordinates of the kept subspace)
    that become the states: a column-pivoted QR of Z^T (each step takes the candidate whose part
    outside the span of those already taken is largest).

    A symmetric aircraft has mirror-image unknowns whose candidates tie exactly, so round-off
    alone would pick among them (1e-14 noise in E and A changed 20-47 of the names).  Row i is
    weighted by 1 + TIE_BIAS (1 - i / n): the weighted residual norms are the unweighted ones
    times the weight, so of two candidates i < j whose norms are equal to within
    TIE_BIAS (j - i) / n relative the lower index is taken, and the rest as the pivoting takes
    them.  (On the flying wing and the conventional aircraft every choice so made is within
    3e-9 of the largest candidate's norm; 1e-14 noise moves none of them.)"""
    n = Z.shape[0]
    w = 1.0 + TIE_BIAS * (1.0 - np.arange(n) / n)
    _, piv = sla.qr((w[:, None] * Z).T, mode="r", pivoting=True)  # (the pivots alone: no Q)
    return np.sort(piv[:k])


def _sylvester_schur(T1, T2, C, base: int = 40):
    """X with T1 X - X T2 = C for T1, T2 in real Schur form (the step of scipy's
    solve_sylvester after its two Schur forms, which these matrices already are).

    Recursive halving (Jonsson and Kagstrom, ACM TOMS 28(4), 2002): the larger of T1, T2 is
    split between its diagonal blocks, the two halves solved in turn with the coupling moved to
    the right-hand side (a matrix product), down to blocks of at most ``base`` rows and columns
    for LAPACK's trsyl (unblocked: on the flying wing's 255 x 147 problem it costs 5 ms, the
    recursion 3 ms; the same solution to 2e-13 of its largest entry)."""
    m, n = C.shape
    if m <= base and n <= base:
        x, scale, info = sla.lapack.dtrsyl(T1, T2, C, isgn=-1)
        if info < 0:  # pragma: no cover - an argument error
            raise LinearizationError(f"trsyl failed (info {info})")
        return x / scale
    if n >= m:  # T2 = [[A, B], [0, D]]: T1 X1 - X1 A = C1, T1 X2 - X2 D = C2 + X1 B
        c = _between_blocks(T2)
        X1 = _sylvester_schur(T1, T2[:c, :c], C[:, :c], base)
        X2 = _sylvester_schur(T1, T2[c:, c:], C[:, c:] + X1 @ T2[:c, c:], base)
        return np.hstack([X1, X2])
    # T1 = [[P, Q], [0, R]]: R X2 - X2 T2 = C2, P X1 - X1 T2 = C1 - Q X2
    c = _between_blocks(T1)
    X2 = _sylvester_schur(T1[c:, c:], T2, C[c:], base)
    X1 = _sylvester_schur(T1[:c, :c], T2, C[:c] - T1[:c, c:] @ X2, base)
    return np.vstack([X1, X2])


def _between_blocks(T):
    """An index near the middle of the quasi-triangular T that does not cut a 2 x 2 block."""
    c = T.shape[0] // 2
    return c + 1 if T[c, c - 1] != 0.0 else c


def _equilibrate(M, sweeps: int = 6):
    """Row and column scalings (powers of two) that bring the largest entry of every row and
    column of ``M`` near one (over its non-zero entries only: the same scalings as over the
    dense matrix, since the products with powers of two are exact, at a fraction of the cost)."""
    if sp.issparse(M):
        M = sp.coo_matrix(M)
        keep = M.data != 0
        i, j, v = M.row[keep], M.col[keep], np.asarray(M.data[keep], float)
    else:
        M = np.asarray(M, float)
        i, j = np.nonzero(M)
        v = M[i, j]
    dr, dc = np.ones(M.shape[0]), np.ones(M.shape[1])

    def largest(idx, vals, size):
        out = np.zeros(size)
        np.maximum.at(out, idx, vals)
        return out

    for _ in range(sweeps):
        rm = largest(i, v * dr[i] * dc[j], M.shape[0])
        dr /= _power_of_two_sqrt(rm)
        cm = largest(j, v * dr[i] * dc[j], M.shape[1])
        dc /= _power_of_two_sqrt(cm)
    return dr, dc


def _power_of_two_sqrt(m):
    """The power of two nearest sqrt(m) (1 where m is 0), rounded the same way for every m
    within EQUAL_LOG2 of a tie: an entry that is an odd power of two (a 1.0 scaled by
    others, which is common) sits exactly between two candidates, so without it round-off in
    the entries would pick either scaling (and with it a different basis of the same
    subspace, and different states).  Ties go to the even exponent, as numpy.round does."""
    t = 0.5 * np.log2(np.where(m > 0, m, 1.0))
    half = np.floor(t) + 0.5
    t = np.where(np.abs(t - half) <= EQUAL_LOG2, half, t)
    return np.where(m > 0, np.exp2(np.round(t)), 1.0)
