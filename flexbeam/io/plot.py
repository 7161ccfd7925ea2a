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
    fig.suptitle(title or f"{system.aircraft.name}: {'trimmed shape' if hasattr(result, 'thrust_N') else 'static deformation'}")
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


def plot_stability_modes(result, path: str | None = None, count: int = 4, amplitude: float | None = None):
    """Shapes of the lowest non-inflow modes about trim, over the trimmed shape (body axes).

    The drawn displacement is Re(C V / lambda) at every node (the motion of the mode at one
    instant, rigid-body part included), scaled to ``amplitude`` (default 5 % of the span).

    Parameters
    ----------
    result : StabilityResult
    path : str, optional
    count : int
    amplitude : float, optional
        Largest drawn displacement, m.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    tr = result.trim
    s = tr.system
    mesh = s.mesh
    pos, frames = tr.shape.node_pos, tr.shape.node_frame
    size = float(np.ptp(pos, axis=0).max()) or 1.0
    amp = 0.05 * size if amplitude is None else amplitude
    chosen = [m for m in result.modes if m.label != "inflow"][:count]
    fig = plt.figure(figsize=(4.8 * len(chosen), 4.2))
    for k, mode in enumerate(chosen):
        *_, V, _W, _D = s.layout.split(mode.vector)
        lam = mode.eigenvalue if abs(mode.eigenvalue) > 1e-12 else 1.0
        disp = np.einsum("nij,nj->ni", frames, V) / lam
        disp = np.real(disp / disp.flat[np.argmax(np.abs(disp))])
        ax = fig.add_subplot(1, len(chosen), k + 1, projection="3d")
        for name, nodes in mesh.member_nodes.items():
            ax.plot(*pos[nodes].T, color="0.6", ls="--", lw=1)
            ax.plot(*(pos[nodes] + amp * disp[nodes]).T, lw=2)
        _equal_axes(ax, np.concatenate([pos, pos + amp * disp]))
        ax.set_title(f"{mode.label}\n{mode.eigenvalue.real:+.4f} {mode.eigenvalue.imag:+.4f}i", fontsize=9)
    fig.suptitle(f"{s.aircraft.name}: mode shapes about trim")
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
