"""V-g and V-f diagrams of a flutter sweep's tracked branches (``flexbeam flutter --plot``)."""
from __future__ import annotations

import numpy as np

from .flutter_track import is_oscillatory


def plot_vg(result, path: str | None = None, include_inflow: bool = False, max_branches: int = 12):
    """The classical V-g and V-f diagrams, with the real roots below them.

    Top: damping g = 2 Re(lambda) / |lambda| (= -2 zeta; above zero is unstable) of the
    oscillatory part of each branch against airspeed.  Middle: its frequency Im(lambda),
    rad/s.  Bottom: the real roots' Re(lambda), 1/s, where divergence shows as a root through
    zero.  The flutter point is marked on all three (a cross at zero damping and at the
    flutter frequency), the divergence point on the bottom one; crossings back to stable
    (hump modes) with open circles.

    Parameters
    ----------
    result : FlutterResult
    path : str, optional
        Write the figure (PNG) here.
    include_inflow : bool
        Also draw the inflow branches (aerodynamic lag roots; many, always stable).
    max_branches : int
        Draw at most this many oscillatory branches: the ones that come nearest to instability.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..io.plot import _pyplot

    plt = _pyplot()
    fig, (ag, af, ar) = plt.subplots(3, 1, figsize=(8, 10), sharex=True,
                                     gridspec_kw={"height_ratios": [3, 3, 2]})
    branches = [(i, b) for i, b in enumerate(result.branches) if include_inflow or b.label != "inflow"]
    osc = [(i, b) for i, b in branches if np.any(is_oscillatory(b.eigenvalues))]
    osc.sort(key=lambda ib: -float(np.max(ib[1].damping_g[is_oscillatory(ib[1].eigenvalues)])))
    osc = osc[:max_branches]
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    flutter_branch = result.flutter.branch if result.flutter is not None else None
    for n, (i, b) in enumerate(osc):
        m = is_oscillatory(b.eigenvalues)
        U = np.where(m, b.speeds_m_s, np.nan)
        c = colors[n % len(colors)]
        lw = 2.2 if i == flutter_branch else 1.2
        label = f"{i}: {b.label}" + (" (flutter)" if i == flutter_branch else "")
        ag.plot(U, np.where(m, b.damping_g, np.nan), "-o", ms=2.5, lw=lw, color=c, label=label)
        af.plot(U, np.where(m, b.frequency_rad_s, np.nan), "-o", ms=2.5, lw=lw, color=c)
    for i, b in branches:
        m = ~is_oscillatory(b.eigenvalues)
        if np.any(m):
            ar.plot(np.where(m, b.speeds_m_s, np.nan), np.where(m, b.eigenvalues.real, np.nan), "-",
                    lw=1.0, color="0.45")
    for c in result.crossings:
        style = dict(marker="x", ms=10, mew=2.2, ls="none") if c.destabilising else \
            dict(marker="o", ms=8, mfc="none", mew=1.5, ls="none")
        if c.kind == "flutter":
            ag.plot(c.speed_m_s, 0.0, color="r", **style)
            af.plot(c.speed_m_s, c.frequency_rad_s, color="r", **style)
        else:
            ar.plot(c.speed_m_s, 0.0, color="b", **style)
    if result.flutter_speed_m_s is not None:
        for ax in (ag, af, ar):
            ax.axvline(result.flutter_speed_m_s, color="r", ls="--", lw=0.8)
        ag.plot([], [], "rx", label=f"flutter {result.flutter_speed_m_s:.3f} m/s, "
                                    f"{result.flutter_frequency_rad_s:.2f} rad/s")
    if result.divergence_speed_m_s is not None:
        for ax in (ag, af, ar):
            ax.axvline(result.divergence_speed_m_s, color="b", ls=":", lw=0.8)
        ar.plot([], [], "bx", label=f"divergence {result.divergence_speed_m_s:.3f} m/s")
        ar.legend(fontsize=8, loc="lower left")
    g = np.concatenate([b.damping_g[is_oscillatory(b.eigenvalues)] for _, b in osc] or [np.zeros(1)])
    ag.set_ylim(max(-1.0, float(g.min()) - 0.05), min(1.0, max(0.1, float(g.max()) + 0.05)))
    ag.axhline(0.0, color="k", lw=0.8)
    ar.axhline(0.0, color="k", lw=0.8)
    ag.set_ylabel("damping g = 2 Re(λ)/|λ|")
    af.set_ylabel("frequency Im(λ) [rad/s]")
    ar.set_ylabel("real roots Re(λ) [1/s]")
    ar.set_xlabel("airspeed [m/s]")
    for ax in (ag, af, ar):
        ax.grid(True, alpha=0.3)
    ag.legend(fontsize=7, loc="lower left", ncol=2)
    title = (f"V-g / V-f, density {result.density_kg_m3:g} kg/m^3, about the {result.about} state"
             + ("" if include_inflow else " (inflow roots not drawn)"))
    if result.unstable_at_lowest_speed:
        title += f"\nUNSTABLE at the lowest speed {result.speeds_m_s[0]:g} m/s"
    fig.suptitle(title)
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=110, bbox_inches="tight")
    return fig
