"""Time histories: :func:`simulate` drives the implicit stepper over a time span.

One vocabulary with the FMU, the linear models and the co-simulation (:mod:`flexbeam.system.signals`):
inputs are functions of time (or constants) named ``<control>_rad``, ``thrust_<engine>_N`` (or
``thrust_N``, the total), ``density_kg_m3``, ``wind_north_m_s``, ``wind_east_m_s``,
``wind_down_m_s`` (NED axes of the start; wind needs the three inertial axes, which
:func:`simulate` then carries) and ``load_<name>`` (6-vector [F N, M N m]).  A discrete
"1 - cosine" gust history is :func:`one_minus_cosine_gust`; a gust field the aircraft flies
through (each aerodynamic station meets it in turn) is :class:`DiscreteGust`.

Outputs, per saved time (:class:`flexbeam.timedomain.outputs.OutputEvaluator`): the reference node's
position ``north_m``, ``east_m``, ``down_m`` and climb ``altitude_m`` since the start, Euler
angles ``roll_rad``, ``pitch_rad``, ``yaw_rad`` (aerospace z-y-x, NED), body velocities
``u_m_s``, ``v_m_s``, ``w_m_s`` and rates ``p_rad_s``, ``q_rad_s``, ``r_rad_s`` (body x forward,
y right, z down), ``airspeed_m_s``, ``alpha_rad``, ``beta_rad``, ``load_factor`` (specific force
over g, signed by its body-up component: 1 in steady level flight), per member
``tip_dz_<member>_m`` (body up, relative to the undeformed shape) and ``root_M1/2/3_<member>_Nm``
(internal moments at its node nearest the reference node, beam frame), and the quaternion
``node_quat_w/x/y/z`` of the reference node's frame (inertial file frame), and per lifting
surface ``max_alpha_<surface>_rad`` (validity monitoring, :mod:`flexbeam.timedomain.validity`: a
:class:`~flexbeam.timedomain.validity.ValidityWarning` once when a surface leaves its model's range
of angle of attack or the sideslip its strip theory describes).  :class:`TimeHistory`
writes them as CSV (``time_s`` first, as exact decimals k dt for fixed steps; then the outputs,
then the inputs the run had at each saved time) and plots them.
"""
from __future__ import annotations

import time as _time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from ..analysis.shape import element_strains, recover_shape
from ..analysis.static import StaticResult
from ..analysis.trim import TrimResult, retrim
from ..errors import ConfigError
from ..io.csvio import grid_times, read_columns, write_columns
from ..io.progress import Progress
from ..model.aircraft import Aircraft
from ..structure.rotations import rotvec_exp
from ..engine.system import System
from ..system.setup import SystemSetup
from .integrate import Stepper, quat_to_matrix
from .native_march import simulate_native
from .outputs import QUATERNION, OutputEvaluator, Signals, inertial_position
from ..system.signals import identifier, input_signals, input_slot
from .validity import AlphaMonitor, ValidityReport


def one_minus_cosine_gust(amplitude: float, length: float, airspeed: float,
                          start: float = 0.0) -> Callable[[float], float]:
    """A discrete gust w(t) = A/2 (1 - cos(2 pi U (t - t0) / L_g)) for t0 <= t <= t0 + L_g / U.

    A uniform wind history for one wind input of :func:`simulate`; an updraft is a negative
    ``wind_down_m_s``: ``inputs={"wind_down_m_s": one_minus_cosine_gust(-1.0, 20.0, 20.0)}``.

    Parameters
    ----------
    amplitude : float
        Peak gust velocity A, m/s (signed as the wind component it drives).
    length : float
        Gust length L_g, m.
    airspeed : float
        Speed U at which the aircraft crosses the gust, m/s.
    start : float
        Time the gust starts t0, s.

    Returns
    -------
    callable
        t -> wind velocity, m/s.
    """
    duration = length / airspeed

    def w(t):
        tau = t - start
        if tau < 0 or tau > duration:
            return 0.0
        return 0.5 * amplitude * (1 - np.cos(2 * np.pi * tau / duration))

    return w


@dataclass(frozen=True)
class DiscreteGust:
    """A stationary 1-cosine gust field that the aircraft flies through.

    w(X) = A/2 (1 - cos(2 pi s / L_g)) along ``direction`` for 0 <= s <= L_g, where
    s = (X - front) . e_x is the distance past the gust front along the inertial x axis (the
    initial flight direction).  Each aerodynamic station (strip, fuselage element, rigid
    surface) sees it when it gets there, so a tail meets it after the wing.  The field is at rest
    in the air: :func:`simulate` carries it with the start's wind, so the tunnel flow of a
    clamped wing sweeps it past the wing (a station at X sees it at X - w_0 t).  Positions are
    inertial, relative to the reference node's start (a clamped wing's root).  With the Kuessner
    gust model the strips meet it at their leading edges.

    Attributes
    ----------
    amplitude : float
        m/s.
    length : float
        L_g, m.
    front : float
        Inertial x of the gust front, m.
    direction : tuple
        Inertial direction of the gust velocity (default up).
    """

    amplitude: float
    length: float
    front: float
    direction: tuple = (0.0, 0.0, 1.0)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Wind (n, 3), m/s, at inertial positions X (n, 3)."""
        d = np.asarray(self.direction, float)
        d = d / np.linalg.norm(d)
        s = np.asarray(X)[:, 0] - self.front
        inside = (s >= 0) & (s <= self.length)
        mag = np.where(inside, 0.5 * self.amplitude * (1 - np.cos(2 * np.pi * s / self.length)), 0.0)
        return mag[:, None] * d[None, :]


@dataclass(frozen=True, eq=False)
class TimeHistory:
    """Saved outputs of a simulation.

    Attributes
    ----------
    time_s : ndarray
        Saved times, s.
    outputs : flexbeam.timedomain.outputs.Signals (a dict of str -> ndarray)
        Each output at the saved times, under the names of :func:`flexbeam.system.signals.output_signals`
        (NED axes, SI units) plus the quaternion ``node_quat_w/x/y/z``
        (:data:`flexbeam.timedomain.outputs.QUATERNION`); an old name (``pitch_deg``, ``x_m`` ...) raises a
        KeyError naming its replacement.
    states : list of ndarray
        The unknowns at the saved times (for deformed shapes, restarts).
    system : System
    wall_time_s : float
    stats : dict
        Newton work: steps, iterations, factorisations, rejected steps.
    validity : ValidityReport or None
        Where the run left the range of its aerodynamic model (:mod:`flexbeam.timedomain.validity`);
        the outputs carry ``max_alpha_<surface>_rad`` per saved time (the signed angle of
        attack of largest magnitude on each surface's strips).
    inputs : dict of str -> ndarray
        The inputs the run had at each saved time, under the names of :func:`input_names`
        (every control, engine thrust, the density and the three uniform winds, NED, as added
        to the start's wind; a load only when it was an input), and with a gust field
        ``gust_north_m_s``, ``gust_east_m_s``, ``gust_down_m_s``: its wind at the reference
        node (each station meets it at its own time).
    """

    time_s: np.ndarray
    outputs: dict
    states: list
    system: System
    wall_time_s: float = 0.0
    stats: dict = field(default_factory=dict)
    validity: ValidityReport | None = None
    inputs: dict = field(default_factory=dict)

    def summary(self) -> str:
        """A few lines: the run, the signals and their ranges (also the ``repr``; the arrays stay
        in the attributes).

        Returns
        -------
        str
        """
        t = np.asarray(self.time_s)
        st = self.stats or {}
        steps = st.get("steps", 0)
        head = (f"TimeHistory ({self.system.aircraft.name}): {len(t)} saved times, {t[0]:g} .. {t[-1]:g} s"
                if len(t) else f"TimeHistory ({self.system.aircraft.name}): no saved time")
        lines = [head + (f", {steps} steps" if steps else "") + f", {len(self.outputs)} outputs, "
                 f"{len(self.inputs)} inputs; wall time {self.wall_time_s:.3g} s"
                 + (f" (real-time factor {self.real_time_factor:.3g})" if len(t) > 1 and self.wall_time_s > 0 else "")
                 + (f", {st['engine']} engine" if "engine" in st else "")]

        def ranges(d, names):
            return ", ".join(f"{k} {np.min(d[k]):.4g} .. {np.max(d[k]):.4g}" for k in names if k in d)

        main = [k for k in ("airspeed_m_s", "alpha_rad", "pitch_rad", "load_factor") if k in self.outputs]
        main += [k for k in self.outputs if k.startswith("tip_dz")][:2]
        if main:
            lines.append("  " + ranges(self.outputs, main))
        moving = [k for k, v in self.inputs.items() if np.ptp(v) > 0][:4]
        if moving:
            lines.append("  inputs that vary: " + ranges(self.inputs, moving))
        if self.validity is not None and not self.validity.ok:
            lines.append(f"  outside the aerodynamic model's range: {len(self.validity.messages())} event(s) "
                         "in .validity")
        lines.append("  arrays in .time_s, .outputs[name], .inputs[name], .states; .plot(), .to_csv(), .shape(i)")
        return "\n".join(lines)

    __repr__ = summary

    @property
    def t(self):
        """Renamed: the saved times are :attr:`time_s`."""
        raise AttributeError("TimeHistory.t is now TimeHistory.time_s (the saved times, s)")

    def shape(self, i: int):
        """Deformed shape (:class:`~flexbeam.analysis.shape.Shape`) at saved time index ``i``, body axes."""
        return recover_shape(self.system, self.states[i])

    def _pose(self, i: int):
        """(node frame -> inertial rotation composed with the undeformed root frame, position)
        of the reference node at saved index ``i``, inertial file frame."""
        s = self.system
        q = np.array([self.outputs[k][i] for k in QUATERNION])
        return quat_to_matrix(q) @ s.mesh.node_frame[s.root].T, inertial_position(self.outputs, i)

    def inertial_shape(self, i: int) -> dict:
        """Node positions of every member in the inertial frame at saved index ``i``, m.

        The inertial frame is flexbeam's: the file frame at the start (x forward, y left, z up).
        """
        s, m = self.system, self.system.mesh
        sh = self.shape(i)
        Q, origin = self._pose(i)
        pos = origin + (sh.node_pos - sh.node_pos[s.root]) @ Q.T
        return {name: pos[nodes] for name, nodes in m.member_nodes.items()}

    def animate(self, path, every: int = 1, fps: int = 20, follow: bool = True, progress: bool = False,
                title: str | None = None):
        """Write a GIF of the deformed aircraft flying through the run.

        Parameters
        ----------
        path : str
            Output file (.gif).
        every : int
            Use every so many saved times as a frame.
        fps : int
            Frames per second of the GIF.
        follow : bool
            Keep the view centred on the reference node (the flight path is drawn in the
            inertial frame behind it).
        progress : bool
            Progress of the frames on stderr (:class:`flexbeam.io.progress.Progress`).
        title : str, optional
            The case, after the aircraft's name and the time in each frame's title.

        Returns
        -------
        matplotlib.figure.Figure
            The figure, closed, as its last frame was drawn.
        """
        import textwrap

        from matplotlib import animation

        from ..io.plot import _pyplot

        plt = _pyplot()
        frames = list(range(0, len(self.time_s), max(1, every)))
        shapes = [self.inertial_shape(i) for i in frames]
        path_xyz = inertial_position(self.outputs)
        size = max(float(np.ptp(np.concatenate(list(shapes[0].values())), axis=0).max()), 1.0)
        fig = plt.figure(figsize=(7, 5))
        ax = fig.add_subplot(projection="3d")
        lines = {name: ax.plot([], [], [], "o-", ms=2, lw=2, label=name)[0] for name in shapes[0]}
        trail, = ax.plot([], [], [], "k:", lw=1)
        heading = ax.set_title("", fontsize=9)
        ax.legend(loc="upper left", fontsize=7)

        def draw(k):
            i = frames[k]
            centre = path_xyz[i] if follow else path_xyz[0]
            for name, p in shapes[k].items():
                lines[name].set_data_3d(p[:, 0], p[:, 1], p[:, 2])
            trail.set_data_3d(path_xyz[: i + 1, 0], path_xyz[: i + 1, 1], path_xyz[: i + 1, 2])
            h = 0.6 * size
            ax.set_xlim(centre[0] - h, centre[0] + h)
            ax.set_ylim(centre[1] - h, centre[1] + h)
            ax.set_zlim(centre[2] - h, centre[2] + h)
            heading.set_text(case + f"\nt = {self.time_s[i]:.2f} s")
            return list(lines.values()) + [trail, heading]

        case = "\n".join(textwrap.wrap(self.system.aircraft.name + (f": {title}" if title else ""), 64))
        anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
        with Progress(len(frames), "animate", unit="frame", enabled=progress) as bar:
            anim.save(path, writer=animation.PillowWriter(fps=fps), progress_callback=lambda i, n: bar.to(i + 1))
        plt.close(fig)
        return fig

    def momentum(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Linear (kg m/s) and angular (kg m^2/s, about the inertial origin) momentum at saved
        time index ``i``, inertial file frame (elements and point masses)."""
        s, m = self.system, self.system.mesh
        x = self.states[i]
        sh = self.shape(i)
        Q, origin = self._pose(i)  # body (file) axes -> inertial
        ya, yb = s._element_z(x)
        z = 0.5 * (ya + yb)
        mom = np.einsum("eij,ej->ei", m.mass, z[:, 6:12])
        _, kap = element_strains(s, x)
        C_mid = np.einsum("ij,ejk->eik", Q, sh.elem_start @ rotvec_exp(m.k + kap, 0.5 * m.dl))
        a, b = m.elem_nodes.T
        r_mid = origin + (0.5 * (sh.node_pos[a] + sh.node_pos[b]) - sh.node_pos[s.root]) @ Q.T
        P = np.einsum("eij,ej->ei", C_mid, mom[:, :3]) * m.dl[:, None]
        H = np.einsum("eij,ej->ei", C_mid, mom[:, 3:]) * m.dl[:, None] + np.cross(r_mid, P)
        *_, V, W, _D = s.layout.split(x)
        Yn = np.concatenate([V, W], axis=1)
        mom_n = np.einsum("nij,nj->ni", m.node_mass, Yn)
        C_n = np.einsum("ij,njk->nik", Q, sh.node_frame)
        r_n = origin + (sh.node_pos - sh.node_pos[s.root]) @ Q.T
        Pn = np.einsum("nij,nj->ni", C_n, mom_n[:, :3])
        Hn = np.einsum("nij,nj->ni", C_n, mom_n[:, 3:]) + np.cross(r_n, Pn)
        return P.sum(0) + Pn.sum(0), H.sum(0) + Hn.sum(0)

    @property
    def real_time_factor(self) -> float:
        """Simulated time over wall time."""
        t = self.time_s
        return float((t[-1] - t[0]) / self.wall_time_s) if self.wall_time_s > 0 else float("inf")

    def to_csv(self, path) -> None:
        """Write the run, one row per saved time: ``time_s``, every output, then every input
        (:attr:`inputs`: what the run ran with) (:mod:`flexbeam.io.csvio`).

        Parameters
        ----------
        path : path-like
        """
        write_columns(path, {"time_s": self.time_s, **self.outputs,
                             **{k: v for k, v in self.inputs.items() if k not in self.outputs}})

    def plot(self, path=None, names=None, title: str | None = None):
        """Plot the run: the inputs that vary (a gust or wind at the reference node, controls,
        thrust), then the outputs that vary, one panel each, angles in degrees.

        Default outputs: airspeed, angle of attack, pitch, roll, heading (yaw: it turns in a turn),
        load factor, each member's tip deflection and root bending (``root_M2``) and torsion
        (``root_M1``) moments; a signal that stays flat gets no panel but its value under the plot.

        Parameters
        ----------
        path : path-like, optional
            Image file to write.
        names : list of str, optional
            Outputs to draw instead of the default ones.
        title : str, optional
            Default: the aircraft's name and "time history"; name the case (``flexbeam simulate``
            gives the start, the gust or the input file).

        Returns
        -------
        matplotlib.figure.Figure
        """
        from ..io.plot import _pyplot, time_history_figure

        plt = _pyplot()
        o = self.outputs
        names = names or ([n for n in ("airspeed_m_s", "alpha_rad", "pitch_rad", "roll_rad", "yaw_rad", "load_factor")
                           if n in o]
                          + [n for n in o if n.startswith("tip_dz")]
                          + [n for n in o if n.startswith("root_M2_")] + [n for n in o if n.startswith("root_M1_")])
        fig = plt.figure()
        time_history_figure(fig, self.time_s, plotted_inputs(self.inputs), [(n, o[n]) for n in names],
                            title or f"{self.system.aircraft.name}: time history")
        if path:
            fig.savefig(path, dpi=110, bbox_inches="tight")
        return fig


def plotted_inputs(inputs: dict) -> list[tuple[str, np.ndarray]]:
    """The inputs of a run as :func:`flexbeam.io.plot.time_history_figure` draws them: a gust
    field's and the uniform wind's vertical components as updrafts (up positive), the horizontal
    ones as they are, then the other inputs; winds that stay zero are left out.

    Parameters
    ----------
    inputs : dict of str -> ndarray
        Under the signal names (:attr:`TimeHistory.inputs`, a co-simulation's recorded inputs).

    Returns
    -------
    list of (str, ndarray)
    """
    out = []
    for field_, what in (("gust", "gust at the reference node"), ("wind", "uniform wind")):
        for comp in ("down", "north", "east"):
            v = inputs.get(f"{field_}_{comp}_m_s")
            if v is None or not np.any(np.asarray(v, float)):
                continue
            if comp == "down":
                out.append((f"{field_}_up_m_s|{what}, up", -np.asarray(v, float)))
            else:
                out.append((f"{field_}_{comp}_m_s|{what}, {comp}", np.asarray(v, float)))
    out += [(k, np.asarray(v, float)) for k, v in inputs.items()
            if not (k.startswith("gust_") or k.startswith("wind_") or k.startswith("setpoint:"))]
    return out


def input_names(system: System) -> list[str]:
    """The inputs :func:`simulate` accepts for ``system`` (besides ``"gust"``).

    The names of :func:`flexbeam.system.signals.input_signals` (``<control>_rad``,
    ``thrust_<engine>_N``, ``density_kg_m3``, ``wind_north_m_s``, ``wind_east_m_s``,
    ``wind_down_m_s``), ``thrust_N`` (total, shared equally by the engines) and one
    ``load_<name>`` per applied load (a 6-vector [F N, M N m]; unnamed loads ``load_0``,
    ``load_1``, ... by their place in the file).

    Parameters
    ----------
    system : System

    Returns
    -------
    list of str
    """
    ac = system.aircraft
    names = [d["name"] for d in input_signals(system, system.default_inputs())]
    if ac.engines:
        names.append("thrust_N")
    return names + _load_names(ac)


def _load_names(ac) -> list[str]:
    return [f"load_{identifier(ld.name) if ld.name else i}" for i, ld in enumerate(ac.loads)]


def _renamed(name: str, ac) -> str | None:
    """The current name of an input called by an old name, or None."""
    controls = {c.name: f"{identifier(c.name)}_rad" for c in ac.controls}
    if name in controls:
        return controls[name]
    if name.startswith("thrust:"):
        return f"thrust_{identifier(name[7:])}_N"
    if name.startswith("load:"):
        return f"load_{identifier(name[5:])}"
    return {"wind_m_s": "wind_north_m_s, wind_east_m_s, wind_down_m_s (NED components, one scalar each)",
            "wind_x_m_s": "wind_north_m_s", "wind_y_m_s": "wind_east_m_s (= -y)",
            "wind_z_m_s": "wind_down_m_s (= -z)", "t_s": "time_s"}.get(name)


def _check_names(names, system: System, source: str) -> None:
    """Refuse unknown inputs, naming the new name of a renamed one and listing the valid ones."""
    valid = input_names(system)
    for k in names:
        if k in valid or k == "gust":
            continue
        new = _renamed(k, system.aircraft)
        if new is not None:
            raise ConfigError(f"input {k!r} is renamed: use {new}", source=source, key=k,
                              hint="inputs carry the signal names and units of flexbeam.system.signals")
        raise ConfigError(f"unknown input {k!r}", source=source, key=k, hint="inputs: " + ", ".join(valid))


def inputs_from_csv(path) -> dict:
    """Input histories from a CSV file: a ``time_s`` column and one column per input.

    Columns carry the input names of :func:`input_names` (scalars: loads are 6-vectors and are
    not read from CSV); values are linearly interpolated in time and held beyond the last row.
    Columns are checked against the aircraft by :func:`simulate`.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    dict
        Input name -> function of time, for :func:`simulate`.

    Raises
    ------
    ConfigError
        If the file has no ``time_s`` column (an old ``t_s`` is named as renamed) or a cell is
        not a number.
    """
    try:
        cols = read_columns(path)
    except ValueError as exc:
        raise ConfigError(str(exc), source=str(path)) from None
    if "time_s" not in cols:
        hint = "the column t_s is renamed time_s" if "t_s" in cols else "one column per input, named as the inputs"
        raise ConfigError("needs a time_s column (s)", source=str(path), key="time_s", hint=hint)
    t = cols.pop("time_s")
    return {k: (lambda v: (lambda tt: float(np.interp(tt, t, v))))(v) for k, v in cols.items()}


def _as_function(v) -> Callable[[float], np.ndarray]:
    if callable(v):
        return v
    arr = np.asarray(v, dtype=float)
    return lambda t: arr


def _station_positions(system: System, x: np.ndarray) -> np.ndarray:
    """Body-frame positions of the aerodynamic stations relative to the reference node, m,
    from the deformed shape of ``x``: strips at their leading edge with the Kuessner gust model
    (the gust front reaches a strip there first) and at their element mid-point with the
    uniform model, fuselage elements at their mid-points, rigid surfaces at their aerodynamic
    centres."""
    am = system.aero.am if system.aero is not None else None
    if am is None:
        return np.zeros((0, 3))
    sh = recover_shape(system, x)
    m = system.mesh
    mid = 0.5 * (sh.node_pos[m.elem_nodes[:, 0]] + sh.node_pos[m.elem_nodes[:, 1]]) - sh.node_pos[system.root]
    strips = mid[am.strip_elems]
    if am.strips.n and system.aircraft.aero.gust_model == "kuessner":
        e = am.strip_elems
        _, kap = element_strains(system, x)
        C_mid = sh.elem_start[e] @ rotvec_exp(m.k[e] + kap[e], 0.5 * m.dl[e])
        P = am.strips
        r_le = P.r_mc + P.b[:, None] * P.R[:, :, 1]  # host point -> leading edge, host frame
        strips = strips + np.einsum("nij,nj->ni", C_mid, r_le)
    rigid = (sh.node_pos[am.rigid_nodes] - sh.node_pos[system.root]
             + np.einsum("nij,nj->ni", sh.node_frame[am.rigid_nodes], am.rigid.r_ac)) if am.rigid.n else np.zeros((0, 3))
    return np.concatenate([strips, mid[am.fus_elems], rigid])


def simulate(aircraft: Aircraft | System, initial: TrimResult | StaticResult | np.ndarray | str | None = None, t_end: float = 10.0,
             dt: float = 0.01, inputs: dict | None = None, save_every: int = 1, method: str = "bdf2",
             progress: bool = False, stepper: Stepper | None = None,
             perturbation: np.ndarray | None = None, adaptive: bool = False, rtol: float = 1e-4,
             dt_max: float | None = None, engine: str = "native") -> TimeHistory:
    """Simulate the nonlinear aircraft from a trim (or any state) over ``[0, t_end]``.

    Parameters
    ----------
    aircraft : Aircraft or System
    initial : TrimResult, StaticResult, ndarray or "undeformed", optional
        Start state; a TrimResult also gives the inputs and the initial attitude
        (:meth:`TrimResult.attitude`), a StaticResult (:func:`flexbeam.solve_static`, e.g. the
        static aeroelastic equilibrium of a clamped wing in its wind tunnel) its inputs.
        Default: for a clamped structure with aerodynamics (a wind-tunnel run), the static
        aeroelastic equilibrium in the tunnel flow at the file's airspeed and root angle
        (``solve_static`` of the system, as ``flexbeam simulate`` does); otherwise the
        undeformed state at rest.  ``"undeformed"``: the undeformed state at rest in every case
        (a clamped wing released undeformed into its tunnel flow).
    t_end, dt : float
        s.
    inputs : dict, optional
        Overrides by name (:func:`input_names`), each a constant or a function of time:
        ``<control>_rad``, ``thrust_<engine>_N``, ``thrust_N`` (total, shared equally by the
        engines), ``density_kg_m3``, ``wind_north_m_s``, ``wind_east_m_s``, ``wind_down_m_s``
        (uniform wind, NED axes of the start: north along the initial heading; added to the
        start's wind, which is still air for a free aircraft and the tunnel flow for a clamped
        wing, so a wind input is a gust on top of the tunnel flow; with the Kuessner gust model
        it reaches every strip's leading edge at once and builds its lift by Kuessner's
        function), ``load_<name>``
        (6-vector [F N, M N m] of the applied load, in the load's own frame convention), and
        ``"gust"``: a :class:`DiscreteGust` (or any callable of inertial positions) evaluated at
        every aerodynamic station's position each step (inertial, relative to the reference
        node's start; the field is carried by the start's wind w_0, so a station at X sees it at
        X - w_0 t: a clamped wing stays put and its tunnel flow sweeps the field past it).  Wind and gust inputs need the three
        inertial axes: a System without them is rebuilt with them (and a TrimResult trimmed
        again on it).  An old name (``flap``, ``thrust:motor``, ``load:push``, ``wind_m_s``) is
        refused with its new one.
    save_every : int
        Save the outputs every so many steps.
    method : {"bdf2", "trapezoid"}
    progress : bool
        A progress bar on stderr when it is a terminal.
    stepper : Stepper, optional
        Reuse a stepper (and its factorisation).
    perturbation : ndarray, optional
        Added to the initial state (e.g. a small multiple of an eigenvector).
    adaptive : bool
        Error-controlled steps (step doubling) instead of fixed ones: ``dt`` is the first
        step, ``rtol`` the local error per step relative to each unknown's typical magnitude,
        ``dt_max`` the largest step (default 50 dt); every accepted step is saved.
    rtol, dt_max : float
    engine : {"native", "python"}
        "native" (default): the march runs in the compiled engine (:mod:`flexbeam.engine`), its
        outputs from the compiled outputs; it needs a C compiler (without one, a one-line
        warning and the Python path).  "python": the Python stepper and outputs (the oracle the
        engine is tested against); also taken for ``adaptive`` steps, a given ``stepper`` and
        a gust that is not a :class:`DiscreteGust`.

    Returns
    -------
    TimeHistory

    Raises
    ------
    ConfigError
        For an unknown or renamed input, or a wind input with a start state of a system
        without the inertial axes.
    """
    inputs = dict(inputs or {})
    system = initial.system if isinstance(initial, (TrimResult, StaticResult)) else (
        aircraft if isinstance(aircraft, SystemSetup) else System.of(aircraft))
    gust = inputs.pop("gust", None)
    if (gust is not None or any(k.startswith("wind_") for k in inputs)) and system.directions.n_dir != 3:
        # the wind acts in inertial axes: rebuild the system carrying them, trim again on it
        if not (initial is None or isinstance(initial, TrimResult)):  # (a StaticResult of a clamped wing has them)
            raise ConfigError("a wind or gust input needs the three inertial axes", source="simulate", key="initial",
                              hint="start from a TrimResult, or build the System with inertial_axes=True and give "
                                   "a state of that system")
        system = System.of(system.aircraft, inertial_axes=True)
        if isinstance(initial, TrimResult):
            initial = retrim(system, initial)
    _check_names(inputs, system, "simulate inputs")
    if isinstance(initial, str):
        if initial != "undeformed":
            raise ConfigError(f"initial must be a TrimResult, a StaticResult, a state vector or 'undeformed', "
                              f"got {initial!r}", source="simulate", key="initial")
        initial = None
    elif initial is None and system.aero is not None and system.aircraft.boundary.kind == "clamped":
        # a wind-tunnel run starts where the wing sits in its tunnel flow, as the CLI does
        from ..analysis.static import solve_static

        initial = solve_static(system)
    L = system.layout
    if isinstance(initial, TrimResult):
        x0, u0, attitude = initial.x, initial.u.copy(), initial.attitude()
    elif isinstance(initial, StaticResult):
        x0, u0, attitude = initial.x, initial.u.copy(), None
    else:
        x0 = system.initial_state() if initial is None else np.asarray(initial, float)
        u0, attitude = system.default_inputs(), None
    if perturbation is not None:
        x0 = x0 + np.asarray(perturbation, float)
    u_at = _input_schedule(system, u0, {k: _as_function(v) for k, v in inputs.items()})

    def finish(hist: TimeHistory) -> TimeHistory:
        # the saved times as exact decimals k dt (fixed steps), the inputs the run had at them
        if not adaptive:
            n = int(round(t_end / dt))
            k = [0] + [i for i in range(1, n + 1) if i % save_every == 0 or i == n]
            if len(k) == len(hist.time_s):
                hist = replace(hist, time_s=grid_times(k, dt))
        return replace(hist, inputs=_recorded_inputs(system, u0, inputs, gust, tunnel, hist))

    stations = _station_positions(system, x0) if gust is not None else None
    tunnel = u0[L.u_wind].copy()  # the wind that carries a gust field past a clamped wing

    def with_gust(u, st, t):
        if stations is None:
            return u
        # the field is carried by the start's wind (still air in flight; the tunnel flow sweeps
        # it past a clamped wing, which stays put); positions relative to the reference node's start
        Q = quat_to_matrix(st.quaternion) @ system.mesh.node_frame[system.root].T
        X = st.position + stations @ Q.T - t * tunnel
        u = u.copy()
        u[L.u_station_wind] += np.asarray(gust(X), float).ravel()  # (on top of a uniform wind input's gust)
        return u

    # ---- the compiled engine (flexbeam.timedomain.native_march); None: this case takes the Python path
    if engine not in ("native", "python"):
        raise ValueError(f"engine must be 'native' or 'python', got {engine!r}")
    if engine == "native" and stepper is None and not adaptive:
        hist = simulate_native(system, x0, u0, attitude, t_end, dt, inputs, gust, save_every, method, progress)
        if hist is not None:
            return finish(hist)
    # ---- the Python path
    stepper = stepper if stepper is not None and stepper.s is system else Stepper(system, method=method,
                                                                                   engine="python")
    st = stepper.initial_state(x0, u_at(0.0), attitude=attitude)
    st = replace(st, u=with_gust(st.u, st, 0.0))
    out = OutputEvaluator(system)
    plain = _input_schedule(system, u0, {k: _as_function(v) for k, v in inputs.items()}, route=False)
    monitor = AlphaMonitor(system) if system.aero is not None else None

    def evaluate(st, t_in=None):
        # the outputs see the uniform wind (a wind input routed to the stations' winds counts:
        # the one of the step's inputs, composed at t_in) and the gust field at the reference
        # node, carried by the start's wind
        u = st.u
        if L.n_gust:
            u = u.copy()
            u[L.u_wind] = plain(st.t if t_in is None else t_in)[L.u_wind]
        g = gust
        if gust is not None and np.any(tunnel != 0):
            g = (replace(gust, front=gust.front + st.t * float(tunnel[0])) if isinstance(gust, DiscreteGust)
                 and not np.any(tunnel[1:]) else (lambda X, t=st.t: gust(np.asarray(X) - t * tunnel)))
        r = out(st, u, g)
        if monitor is not None:  # validity: each surface's largest angle of attack (the loads' inputs)
            r.update(monitor(st.t, st.x, st.u, r.get("beta_rad")))
        return r

    times, rows, states = [0.0], [evaluate(st)], [st.x.copy()]

    def save(st, t_in=None):
        times.append(st.t)
        rows.append(evaluate(st, t_in))
        states.append(st.x.copy())

    t0 = _time.perf_counter()
    with Progress(t_end, "simulate", unit="s", enabled=progress) as bar:
        if adaptive:
            h_try, h_max = dt, (50 * dt if dt_max is None else dt_max)
            while st.t < t_end - 1e-12:
                h_try = min(h_try, t_end - st.t)
                u = with_gust(u_at(st.t + h_try), st, st.t + h_try)
                st, _, h_try = stepper.adaptive_step(st, u, h_try, rtol=rtol, dt_max=h_max)
                save(st)
                bar.to(st.t, f"step {h_try:.3g} s")
        else:
            n = int(round(t_end / dt))
            du_prev = np.zeros_like(st.u)
            for i in range(1, n + 1):
                u = with_gust(u_at(i * dt), st, i * dt)  # station positions at the start of the step
                du = u - st.u
                # an input that jumps (not a smooth change) restarts the history with an Euler step
                jump = bool(np.any(np.abs(du) > 10 * np.abs(du_prev) + 1e-12 * (1 + np.abs(u))))
                du_prev = du
                st = stepper.step(st, u, dt, restart=jump)
                if i % save_every == 0 or i == n:
                    save(st, i * dt)  # (the inputs of this step: u_at(i dt), not at the summed st.t)
                bar.to(st.t)
    wall = _time.perf_counter() - t0
    outputs = Signals({k: np.array([r[k] for r in rows]) for k in rows[0]})
    stats = {"steps": stepper.stats.steps, "iterations": stepper.stats.iterations,
             "factorizations": stepper.stats.factorizations, "rejected": stepper.stats.rejected}
    return finish(TimeHistory(time_s=np.array(times), outputs=outputs, states=states, system=system,
                              wall_time_s=wall, stats=stats, validity=None if monitor is None else monitor.report))


def _recorded_inputs(system: System, u0: np.ndarray, given: dict, gust, tunnel: np.ndarray,
                     hist: TimeHistory) -> dict:
    """The inputs of a run at its saved times (:attr:`TimeHistory.inputs`): every named input of
    :func:`flexbeam.system.signals.input_signals` (a wind as added to the start's wind), the
    loads given as inputs (``load_<name>_F1_N`` .. ``_M3_Nm``) and a gust field's wind at the
    reference node (NED), carried by the start's wind as :func:`simulate` carries it."""
    L = system.layout
    plain = _input_schedule(system, u0, {k: _as_function(v) for k, v in given.items()}, route=False)
    t = np.asarray(hist.time_s, float)
    U = np.array([plain(float(tk)) for tk in t]) if len(t) else np.zeros((0, len(u0)))
    out = {}
    for d in input_signals(system, u0):
        i, sign = input_slot(d, L)
        out[d["name"]] = sign * (U[:, i] - (u0[i] if d["kind"] == "wind" else 0.0)) + 0.0  # (+0.0: no -0.0)
    for j, name in enumerate(_load_names(system.aircraft)):
        if name in given:
            for c, label in enumerate(("F1_N", "F2_N", "F3_N", "M1_Nm", "M2_Nm", "M3_Nm")):
                out[f"{name}_{label}"] = U[:, 1 + 6 * j + c]
    if gust is not None and len(t):
        X = inertial_position(hist.outputs) - t[:, None] * tunnel[None, :]
        w = np.array([np.asarray(gust(X[k:k + 1]), float).reshape(-1, 3)[0] for k in range(len(t))])
        # flexbeam's inertial frame (x forward, y left, z up) -> NED
        out.update({"gust_north_m_s": w[:, 0] + 0.0, "gust_east_m_s": -w[:, 1] + 0.0, "gust_down_m_s": -w[:, 2] + 0.0})
    return out


class _Pose:
    """The reference node's pose at a saved time, as :func:`simulate`'s gust field reads it."""

    def __init__(self, outputs: dict, i: int):
        self.position = inertial_position(outputs, i)
        self.quaternion = np.array([outputs[k][i] for k in QUATERNION])


def _input_schedule(system: System, u0: np.ndarray, funcs: dict, route: bool = True) -> Callable[[float], np.ndarray]:
    """t -> input vector: ``u0`` with the named inputs (functions of time) put in their slots.

    A wind input adds to the start's wind; with Kuessner gust-lag states (and ``route``) it
    goes to every station's wind instead, so that it builds lift through them."""
    L = system.layout
    specs = input_signals(system, u0)
    table = {d["name"]: input_slot(d, L) for d in specs}
    winds = {d["name"] for d in specs if d["kind"] == "wind"}
    gusty = route and L.n_gust > 0
    loads = {name: 1 + 6 * j for j, name in enumerate(_load_names(system.aircraft))}
    n_eng = max(L.n_engines, 1)

    def u_at(t):
        u = u0.copy()
        for k, f in funcs.items():
            v = f(t)
            if k in winds and gusty:
                # a gust on top of the start's wind: through every station's wind, so that it
                # builds the strips' lift through their gust-lag (Kuessner) states
                i, sign = table[k]
                u[L.u_station_wind.start + (i - L.u_wind.start):L.u_station_wind.stop:3] += sign * float(v)
            elif k in table:
                i, sign = table[k]
                # a wind input adds to the start's wind (the tunnel flow of a clamped wing)
                u[i] = (u0[i] if k in winds else 0.0) + sign * float(v)
            elif k == "thrust_N":
                u[L.u_thrust] = float(v) / n_eng
            else:
                u[loads[k]:loads[k] + 6] = np.asarray(v, float)
        return u

    return u_at
