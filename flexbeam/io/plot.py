"""Plots of deformed shapes and mode shapes (matplotlib, installed with the ``plot`` extra)."""
from __future__ import annotations

import numpy as np

from ..errors import require


def _pyplot():
    matplotlib = require("matplotlib", "plotting", "plot")
    matplotlib.use("Agg", force=False)
    return require("matplotlib.pyplot", "plotting", "plot")


#: Smallest span a time-history panel shows, by the unit suffix of the signal's name: changes
#: below these are numerical noise (1e-14 after a trim), not motion worth a full-height trace.
NOISE_FLOORS = (("_deg_s", 1e-3), ("_rad_s", 1e-5), ("_deg", 1e-3), ("_rad", 1e-5), ("_m_s2", 1e-3),
                ("_m_s", 1e-3), ("_m", 1e-4), ("_N", 1e-3), ("_Nm", 1e-3), ("load_factor", 1e-4),
                ("_kg_m3", 1e-6))
DEFAULT_NOISE_FLOOR = 1e-9


def noise_floor(name: str) -> float:
    """The smallest meaningful span of a signal, from the unit suffix of its name.

    Parameters
    ----------
    name : str
        E.g. ``"roll_deg"``, ``"airspeed_m_s"``, ``"tip_dz_wing_m"``, ``"load_factor"``.

    Returns
    -------
    float
        In the signal's unit (:data:`NOISE_FLOORS`; :data:`DEFAULT_NOISE_FLOOR` otherwise).
    """
    for suffix, floor in NOISE_FLOORS:
        if name.endswith(suffix):
            return floor
    return DEFAULT_NOISE_FLOOR


def set_noise_floor(ax, values, floor: float | None = None, *, name: str | None = None,
                    axis: str = "y") -> tuple[float, float] | None:
    """Keep a panel from autoscaling onto numerical noise.

    When the finite ``values`` span less than ``floor``, the axis is fixed to a span of
    ``floor`` centred on their mid-range (a constant 1e-14-noisy roll angle is drawn as a flat
    line in a +-0.0005 deg band, not as full-height noise); otherwise matplotlib's autoscaling
    is left alone.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    values : array_like
        The data drawn along ``axis``.
    floor : float, optional
        Smallest span shown, in the data's unit; default :func:`noise_floor` of ``name``.
    name : str, optional
        Signal name whose unit suffix gives the floor (when ``floor`` is not given).
    axis : {"y", "x"}

    Returns
    -------
    (float, float) or None
        The limits set, or None when the data span at least ``floor`` (or none is finite).
    """
    if floor is None:
        floor = noise_floor(name or "")
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not v.size or not floor > 0:
        return None
    lo, hi = float(v.min()), float(v.max())
    if hi - lo >= floor:
        return None
    mid = 0.5 * (lo + hi)
    limits = (mid - 0.5 * floor, mid + 0.5 * floor)
    (ax.set_ylim if axis == "y" else ax.set_xlim)(*limits)
    return limits


#: Plotted unit by the unit suffix of a signal's name: (suffix, factor from the data's unit, unit
#: shown).  Angles are drawn in degrees (the data stay in radians).
PLOT_UNITS = (("_rad_s", 180.0 / np.pi, "deg/s"), ("_rad", 180.0 / np.pi, "deg"), ("_m_s2", 1.0, "m/s^2"),
              ("_m_s", 1.0, "m/s"), ("_kg_m3", 1.0, "kg/m^3"), ("_Nm", 1.0, "N m"), ("_N", 1.0, "N"),
              ("_m", 1.0, "m"), ("_s", 1.0, "s"))


def plot_unit(name: str) -> tuple[str, float, str]:
    """How a signal is drawn: (name without its unit suffix, factor to the drawn unit, drawn unit).

    Parameters
    ----------
    name : str
        A signal name with its unit suffix (``pitch_rad``, ``airspeed_m_s``, ``load_factor``).

    Returns
    -------
    (str, float, str)
        E.g. ``("pitch", 57.29..., "deg")``; ``(name, 1.0, "-")`` without a unit suffix.
    """
    for suffix, factor, unit in PLOT_UNITS:
        if name.endswith(suffix):
            return name[: -len(suffix)], factor, unit
    return name, 1.0, "-"


_WORDS = {"airspeed": "airspeed", "alpha": "angle of attack", "beta": "sideslip", "pitch": "pitch", "roll": "roll",
          "yaw": "heading", "load_factor": "load factor", "altitude": "altitude", "density": "density",
          "q": "pitch rate", "p": "roll rate", "r": "yaw rate", "u": "forward speed u", "v": "side speed v",
          "w": "vertical speed w"}
_MEMBER_WORDS = (("tip_dz_", "tip deflection (up), "), ("root_M1_", "root torsion M1, "),
                 ("root_M2_", "root bending M2, "), ("root_M3_", "root chordwise bending M3, "),
                 ("root_F1_", "root axial force F1, "), ("root_F2_", "root chordwise shear F2, "),
                 ("root_F3_", "root shear F3, "), ("max_alpha_", "largest angle of attack, "), ("thrust_", "thrust, "))


def signal_words(name: str) -> str:
    """The words of a plot's axis for a signal (its name without the unit suffix, in words where
    it has a common one: ``tip_dz_wing_m`` -> "tip deflection (up), wing").

    Parameters
    ----------
    name : str
        Signal name with its unit suffix.

    Returns
    -------
    str
    """
    base = plot_unit(name)[0]
    if base in _WORDS:
        return _WORDS[base]
    for prefix, words in _MEMBER_WORDS:
        if base.startswith(prefix) and len(base) > len(prefix):
            return words + base[len(prefix):]
    return base


def plain_axis(ax, axis: str = "y") -> None:
    """Tick labels as the numbers themselves: no offset (``+2e4``) added to the axis.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    axis : {"y", "x", "both"}
    """
    from matplotlib.ticker import ScalarFormatter

    for which in (("x", "y") if axis == "both" else (axis,)):
        fmt = ScalarFormatter(useOffset=False)
        fmt.set_powerlimits((-4, 6))  # a power of ten as a multiplier only for very small or large numbers
        (ax.xaxis if which == "x" else ax.yaxis).set_major_formatter(fmt)


def time_history_figure(fig, time_s, inputs, outputs, title: str, flat_note: bool = True):
    """Panels of signals against time on ``fig``: the inputs that vary first (in red: what drove
    the run), then the outputs that vary; signals that stay flat (within :func:`noise_floor`)
    get no panel but a line under the plot with their value.

    Angles are drawn in degrees, every other signal in its unit (:func:`plot_unit`); no axis
    carries an offset (:func:`plain_axis`).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        An empty figure (its height is set from the number of panels).
    time_s : array_like
    inputs, outputs : list of (str, array_like)
        Signal name (with its unit suffix) and values in the data's unit; a name may carry a
        label after a ``"|"`` (``"gust_up_m_s|gust, up"``), drawn instead of the name.
    title : str
        The figure's title (name the aircraft and the case).
    flat_note : bool
        Write the flat signals under the plot.

    Returns
    -------
    dict of str -> matplotlib.axes.Axes
        The panels by signal name, top to bottom.
    """
    t = np.asarray(time_s, float)
    drawn, flat = [], []
    for kind, series in (("input", inputs), ("output", outputs)):
        for key, v in series:
            name, _, label = key.partition("|")
            v = np.asarray(v, float)
            if not np.all(np.isfinite(v)) and not np.any(np.isfinite(v)):
                continue
            _, factor, unit = plot_unit(name)
            label = label or signal_words(name)
            finite = v[np.isfinite(v)]
            floor = noise_floor(name)
            if np.ptp(finite) < floor:
                mean = float(np.mean(finite))
                value = 0.0 if abs(mean) < floor else factor * mean  # (round-off about zero: 0)
                flat.append(f"{label} {value:.4g}" + (f" {unit}" if unit != "-" else ""))
                continue
            drawn.append((kind, name, label, factor * v, unit))
    note = 0.35 if flat and flat_note else 0.0  # inches for the line of flat signals
    height = 1.25 + 1.7 * max(len(drawn), 1) + note
    fig.set_size_inches(9.0, height)
    axes = fig.subplots(max(len(drawn), 1), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (kind, _, label, v, unit) in zip(axes, drawn):
        ax.plot(t, v, color="tab:red" if kind == "input" else "tab:blue", lw=1.4)
        ax.set_ylabel(f"{label}\n[{unit}]" if unit != "-" else label, fontsize=8)
        ax.grid(True, alpha=0.3)
        plain_axis(ax)
        if kind == "input":
            ax.set_title("input", fontsize=8, loc="left", color="tab:red")
    axes[-1].set_xlabel("time [s]")
    plain_axis(axes[-1], "x")
    fig.suptitle(title, fontsize=11)
    if flat and flat_note:
        fig.text(0.01, 0.005, "constant over the run: " + ", ".join(flat), fontsize=7, ha="left", va="bottom",
                 wrap=True)
    if not drawn:
        axes[0].set_title("none of the plotted signals varies over the run", fontsize=9)
    fig.tight_layout(rect=(0, note / height, 1, 1))
    return {d[1]: ax for d, ax in zip(drawn, axes)} if drawn else {"": axes[0]}


def label_colours(labels) -> dict:
    """One distinct colour per label, in order of first appearance.

    Up to 10 labels take matplotlib's "tab10" colours, up to 20 "tab20" (pairs reordered so
    neighbours differ), more an evenly spaced "hsv" sweep.  Used by the root and pole plots so
    that the same label has the same colour in every panel and no two labels share one.

    Parameters
    ----------
    labels : iterable of str

    Returns
    -------
    dict of str -> RGBA tuple
    """
    import matplotlib

    keys = list(dict.fromkeys(labels))
    n = len(keys)
    if n <= 10:
        cols = [matplotlib.colormaps["tab10"](i) for i in range(n)]
    elif n <= 20:
        order = list(range(0, 20, 2)) + list(range(1, 20, 2))
        cols = [matplotlib.colormaps["tab20"](order[i]) for i in range(n)]
    else:
        cols = [matplotlib.colormaps["hsv"](i / n) for i in range(n)]
    return dict(zip(keys, cols))


def _root_key(label: str) -> str:
    """The legend entry of a root: elastic roots share two (oscillatory, real), others keep theirs."""
    if label.startswith("elastic real root"):
        return "elastic real root"
    return "elastic" if label.startswith("elastic") else label


def _legend_outside(ax) -> None:
    """A legend to the right of the axes, where it cannot cover data."""
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def _equal_axes(ax, pts: np.ndarray) -> None:
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = 0.5 * (lo + hi), 0.5 * max(float((hi - lo).max()), 1e-9)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def plot_static(result, path: str | None = None, title: str | None = None):
    """3-D plot of the deformed shape over the undeformed one (static or trim result).

    Parameters
    ----------
    result : StaticResult or TrimResult
    path : str, optional
        Write the figure to this file (PNG, PDF, ...).
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    system = result.system
    fig = plt.figure(figsize=(13, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    front = fig.add_subplot(1, 2, 2)
    pts = [system.mesh.node_pos]
    for i, (name, ms) in enumerate(result.members.items()):
        und = system.mesh.node_pos[system.mesh.member_nodes[name]]
        label = "undeformed" if i == 0 else None
        ax.plot(*und.T, color="0.6", ls="--", lw=1, label=label)
        line = ax.plot(*ms.positions.T, "o-", ms=3, lw=2, label=name)[0]
        front.plot(und[:, 1], und[:, 2], color="0.6", ls="--", lw=1, label=label)
        front.plot(ms.positions[:, 1], ms.positions[:, 2], "o-", ms=3, lw=2, color=line.get_color(),
                   label=name)
        pts.append(ms.positions)
    _equal_axes(ax, np.concatenate(pts))
    ax.set_title("3-D view (equal axes)")
    front.set_xlabel("y [m]")
    front.set_ylabel("z [m]")
    front.set_title("front view (y-z, axes not to scale)")
    front.grid(True, alpha=0.3)
    front.legend(fontsize=8)
    plain_axis(front, "both")
    if hasattr(result, "thrust_N"):  # a trim: its condition
        from .text import angle_text

        what = (f"trimmed shape at {result.airspeed_m_s:g} m/s, density {result.density_kg_m3:g} kg/m^3, "
                f"flight-path angle {angle_text(result.flight_path_angle_rad)}")
    else:
        what = "static deformation"
    fig.suptitle(title or f"{system.aircraft.name}: {what}")
    if path:
        fig.savefig(path, dpi=120, bbox_inches="tight")
    return fig


def plot_modes(result, path: str | None = None, count: int = 6, amplitude: float | None = None):
    """Mode shapes of the first ``count`` elastic modes, one 3-D panel each.

    Parameters
    ----------
    result : ModalResult
    path : str, optional
        Write the figure to this file.
    count : int
        Number of elastic modes to draw.
    amplitude : float, optional
        Largest drawn displacement, m; default 10 % of the structure's size.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    system = result.system
    mesh = system.mesh
    size = float(np.ptp(mesh.node_pos, axis=0).max()) or 1.0
    amp = 0.1 * size if amplitude is None else amplitude
    elastic = [m for m in result.modes if m.kind == "elastic"][:count]
    cols = min(3, max(1, len(elastic)))
    rows = max(1, int(np.ceil(len(elastic) / cols)))
    fig = plt.figure(figsize=(4.5 * cols, 4.0 * rows))
    for k, mode in enumerate(elastic):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        pts = [mesh.node_pos]
        for name, shp in mode.shapes.items():
            nodes = mesh.member_nodes[name]
            und = mesh.node_pos[nodes]
            disp = np.real(shp["displacement"])
            rot = np.real(shp["rotation"])
            # a line off the reference line along b2 shows twist as well as bending
            off = 0.03 * size * mesh.node_frame[nodes][:, :, 1]
            ax.plot(*und.T, color="0.6", ls="--", lw=1)
            line = ax.plot(*(und + amp * disp).T, lw=2)[0]
            edge = und + off + amp * (disp + np.cross(rot, off))
            ax.plot(*edge.T, lw=1, color=line.get_color(), alpha=0.6)
            pts.append(und + amp * disp)
        _equal_axes(ax, np.concatenate(pts))
        ax.set_title(f"{mode.description}\n{mode.frequency_rad_s:.3f} rad/s", fontsize=9)
    fig.suptitle(f"{system.aircraft.name}: mode shapes")
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    return fig


def plot_stability(result, path: str | None = None):
    """Eigenvalues in the complex plane, labelled, with a zoom on the flight-dynamic roots.

    Parameters
    ----------
    result : StabilityResult
    path : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(14, 5))
    groups: dict = {}
    for m in result.modes:
        groups.setdefault(_root_key(m.label), []).append(m.eigenvalue)
    colours = label_colours(groups)
    for ax, zoom in zip(axes, (False, True)):
        for key, vals in groups.items():
            v = np.array(vals)
            ax.plot(v.real, v.imag, "o" if key not in ("inflow", "elastic", "elastic real root") else ".",
                    label=key, ms=6, color=colours[key], ls="none")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlabel("real [1/s]")
        ax.set_ylabel("imag [rad/s]")
        ax.grid(True, alpha=0.3)
        if zoom:
            rigid = [m.eigenvalue for m in result.modes
                     if m.label in ("phugoid", "short period", "Dutch roll", "roll", "spiral")]
            if rigid:
                r = np.array(rigid)
                span = max(0.05, float(np.abs(r).max()) * 1.2)
                ax.set_xlim(-span, span * 0.5)
                ax.set_ylim(-0.05 * span, span)
            ax.set_title("flight-dynamic roots")
            _legend_outside(ax)  # one legend for both panels (same colours), outside the data
        else:
            ax.set_title("all roots kept")
    t = result.trim
    fig.suptitle(f"{t.system.aircraft.name}: roots at {t.airspeed_m_s:g} m/s")
    if path:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    return fig


def plot_flutter(result, path: str | None = None):
    """Real part and frequency of the roots against airspeed (V-g-like diagram).

    Parameters
    ----------
    result : FlutterResult
    path : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 8), sharex=True)
    for U, lam in zip(result.speeds_m_s, result.eigenvalues):
        osc = lam[lam.imag > 1e-6]
        a1.plot(np.full(len(osc), U), osc.real, "k.", ms=3)
        a2.plot(np.full(len(osc), U), osc.imag, "k.", ms=3)
    for ax in (a1, a2):
        if result.flutter_speed_m_s:
            ax.axvline(result.flutter_speed_m_s, color="r", ls="--", label=f"flutter {result.flutter_speed_m_s:.2f} m/s")
        if result.divergence_speed_m_s:
            ax.axvline(result.divergence_speed_m_s, color="b", ls=":",
                       label=f"divergence {result.divergence_speed_m_s:.2f} m/s")
        ax.grid(True, alpha=0.3)
    a1.axhline(0.0, color="k", lw=0.8)
    a1.set_ylabel("real part [1/s]")
    a2.set_ylabel("frequency [rad/s]")
    a2.set_xlabel("airspeed [m/s]")
    if a1.get_legend_handles_labels()[0]:
        _legend_outside(a1)
    fig.suptitle(f"flutter sweep, density {result.density_kg_m3:g} kg/m^3, about the {result.about} state")
    if path:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    return fig


FLIGHT_MODES = ("phugoid", "short period", "Dutch roll", "roll", "spiral")


def mode_motion(result, mode) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    """The motion of a mode about trim at one instant: node displacements and their rigid-body
    part, body axes (the file frame: x forward, y left, z up).

    Displacement Re(c C V / lambda) at every node (V the nodes' velocity in the eigenvector, C
    their frames at trim) and rotation Re(c C W / lambda); the rigid-body part is the
    translation of the centre of mass and the rotation about it that fit both best in the mass-
    weighted least-squares sense (rotations weighted by half the aircraft's size L, so that a
    flying wing's pitch, which moves no node of its span, is still found), and the elastic share
    is what that fit leaves, relative to the whole motion.  One complex factor c makes the
    largest of the displacements and of the mean rotation times L equal to 1.

    Parameters
    ----------
    result : StabilityResult
    mode : StabilityMode

    Returns
    -------
    displacement : ndarray (n_nodes, 3)
        m per unit amplitude.
    translation : ndarray (3,)
        The centre of mass's displacement.
    rotation : ndarray (3,)
        The small rotation vector of the fit, rad per unit amplitude.
    centre : ndarray (3,)
        The centre of mass at trim (node masses and element masses shared by their end nodes), m.
    elastic : float
        The part of the motion the rigid-body fit leaves (0: rigid, 1: no rigid-body content).
    """
    tr = result.trim
    s, m = tr.system, tr.system.mesh
    pos, frames = tr.shape.node_pos, tr.shape.node_frame
    *_, V, W, _D = s.layout.split(mode.vector)
    lam = mode.eigenvalue if abs(mode.eigenvalue) > 1e-12 else 1.0
    z = np.einsum("nij,nj->ni", frames, V) / lam
    rot = np.einsum("nij,nj->ni", frames, W) / lam
    w = np.array(m.node_mass[:, 0, 0], float)
    np.add.at(w, m.elem_nodes[:, 0], 0.5 * m.mass[:, 0, 0] * m.dl)
    np.add.at(w, m.elem_nodes[:, 1], 0.5 * m.mass[:, 0, 0] * m.dl)
    w = w / w.sum() if w.sum() > 0 else np.full(len(w), 1.0 / len(w))
    centre = w @ pos
    half = 0.5 * (float(np.ptp(pos, axis=0).max()) or 1.0)
    # weighted least squares for p = [d, theta]: z_n = d + theta x (r_n - c), L rot_n = L theta
    n = len(pos)
    M = np.zeros((6 * n, 6))
    r = pos - centre
    for i in range(n):
        M[6 * i:6 * i + 3, :3] = np.eye(3)
        M[6 * i:6 * i + 3, 3:] = -np.array([[0, -r[i, 2], r[i, 1]], [r[i, 2], 0, -r[i, 0]], [-r[i, 1], r[i, 0], 0]])
        M[6 * i + 3:6 * i + 6, 3:] = half * np.eye(3)
    b = np.concatenate([z, half * rot], axis=1).ravel()
    sw = np.repeat(np.sqrt(w), 6)
    p, *_ = np.linalg.lstsq(M * sw[:, None], b * sw, rcond=None)
    res = (M @ p - b) * sw
    elastic = float(np.linalg.norm(res) / max(np.linalg.norm(b * sw), 1e-300))
    d, th = p[:3], p[3:]
    both = np.concatenate([z.ravel(), th * half])
    c = 1.0 / both[int(np.argmax(np.abs(both)))]
    return np.real(z * c), np.real(d * c), np.real(th * c), centre, elastic


def _rigid_mode(mode) -> bool:
    return not (mode.label.startswith("elastic") or mode.label == "inflow")


def plot_stability_modes(result, path: str | None = None, count: int = 6, amplitude: float | None = None):
    """The motion of the flight-dynamic modes and the lowest elastic ones about trim, one 3-D
    panel each (body axes: x forward, y left, z up).

    Every panel draws the trimmed aircraft (grey, dashed) and the aircraft moved by the mode at
    one instant (:func:`mode_motion`, largest displacement ``amplitude``).  A rigid-body mode
    (phugoid, short period, Dutch roll, roll, spiral, other rigid-body roots) is drawn as the
    motion it is: the moved aircraft, body axes through the reference node (forward and up)
    before and after the motion, which show its pitch, roll and yaw even on a flying wing whose
    nodes lie on the pitch axis, and an arrow for the translation of the reference node; the
    panel's title gives the rotation in degrees and the translation at the drawn amplitude.

    Parameters
    ----------
    result : StabilityResult
    path : str, optional
    count : int
        Panels: the flight-dynamic modes found first (in the order of :data:`FLIGHT_MODES`),
        then the slowest other non-inflow roots.
    amplitude : float, optional
        Largest drawn displacement, m (default 5 % of the aircraft's size).

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    tr = result.trim
    s = tr.system
    mesh = s.mesh
    pos = tr.shape.node_pos
    size = float(np.ptp(pos, axis=0).max()) or 1.0
    amp = 0.05 * size if amplitude is None else amplitude
    named = [m for name in FLIGHT_MODES for m in result.modes if m.label == name][:count]
    rest = [m for m in result.modes if m.label != "inflow" and m not in named and m.eigenvalue.imag >= 0]
    chosen = (named + rest)[:count]
    cols = min(3, max(len(chosen), 1))
    rows = max(1, int(np.ceil(len(chosen) / cols)))
    fig = plt.figure(figsize=(5.2 * cols, 4.6 * rows))
    for k, mode in enumerate(chosen):
        disp, d, th, centre, share = mode_motion(result, mode)
        moved = pos + amp * disp
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        for name, nodes in mesh.member_nodes.items():
            ax.plot(*pos[nodes].T, color="0.6", ls="--", lw=1)
            ax.plot(*moved[nodes].T, lw=2, color="tab:blue")
        pts = [pos, moved]
        lam = mode.eigenvalue
        head = f"{mode.label}: {lam.real:+.4f} {lam.imag:+.4f}i 1/s"
        if _rigid_mode(mode):
            # body axes through the centre of mass, rotated and moved by the rigid-body motion
            R = np.eye(3) + amp * np.array([[0, -th[2], th[1]], [th[2], 0, -th[0]], [-th[1], th[0], 0]])
            for axis, length in ((np.array([1.0, 0, 0]), 0.3 * size), (np.array([0, 0, 1.0]), 0.15 * size)):
                ax.plot(*np.stack([centre, centre + length * axis]).T, color="0.6", lw=1.5, ls="--")
                tip = centre + amp * d + length * (R @ axis)
                ax.plot(*np.stack([centre + amp * d, tip]).T, color="k", lw=2.0, label="body axes, moved")
                pts.append(tip[None])
            if np.linalg.norm(d) > 1e-9:
                ax.quiver(*centre, *(amp * d), color="tab:red", lw=2, arrow_length_ratio=0.25, label="translation")
            deg = np.degrees(amp * th)

            def f(v):  # (no "-0.00")
                return f"{v + 0.0:+.2f}" if abs(v) >= 0.005 else "0.00"

            # aerospace signs: roll right wing down, pitch nose up, yaw nose right (file frame: y left, z up)
            head += (f"\nrigid body: roll {f(deg[0])}, pitch {f(-deg[1])}, yaw {f(-deg[2])} deg\n"
                     f"forward {f(amp * d[0])}, right {f(-amp * d[1])}, up {f(amp * d[2])} m; "
                     f"elastic part {share:.0%}")
        _equal_axes(ax, np.concatenate(pts))
        ax.set_title(head, fontsize=8)
    fig.suptitle(f"{s.aircraft.name}: mode shapes about the trim at {tr.airspeed_m_s:g} m/s (largest displacement "
                 f"{amp:.3g} m; grey: trimmed; black: body axes moved by the mode; red: translation)", fontsize=10)
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    return fig


def plot_poles(model, path: str | None = None, reduced=None, max_frequency: float = 30.0):
    """Pole map of a linear model (and of a reduced one), with a zoom on the slow roots.

    Parameters
    ----------
    model : flexbeam.linear.linearize.LinearModel
    path : str, optional
    reduced : control.StateSpace, optional
        Drawn as crosses.
    max_frequency : float
        Poles with |lambda| above this (rad/s) are left out of the left panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(14, 5))
    groups: dict = {}
    for lam, lab in zip(model.poles, model.mode_labels):
        groups.setdefault(_root_key(lab), []).append(lam)
    colours = label_colours(groups)
    red = None if reduced is None else np.linalg.eigvals(np.asarray(reduced.A, float))
    for ax, lim in zip(axes, (max_frequency, 1.0)):
        for key, vals in groups.items():
            v = np.array(vals)
            v = v[np.abs(v) <= lim]
            if len(v):
                ax.plot(v.real, v.imag, "o" if key not in ("inflow", "elastic", "elastic real root", "fast") else ".",
                        label=key, ms=6, color=colours[key], ls="none")
        if red is not None:
            r = red[np.abs(red) <= lim]
            ax.plot(r.real, r.imag, "kx", ms=8, label="reduced model")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlabel("real [1/s]")
        ax.set_ylabel("imag [rad/s]")
        ax.grid(True, alpha=0.3)
        ax.set_title(f"poles with |lambda| <= {lim:g} rad/s")
    # every label in one legend, outside the axes (each panel shows only some of them)
    handles = [plt.Line2D([], [], marker="o", ls="none", color=c, label=k) for k, c in colours.items()]
    if red is not None:
        handles.append(plt.Line2D([], [], marker="x", ls="none", color="k", label="reduced model"))
    axes[1].legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.suptitle(f"{model.operating_point.get('aircraft', '')}: linear model at "
                 f"{model.operating_point.get('airspeed_m_s', float('nan')):g} m/s")
    if path:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    return fig
