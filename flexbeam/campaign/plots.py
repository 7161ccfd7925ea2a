"""Plots of a campaign: the gust envelope against gradient length and airspeed, correlated
loads (bending against torsion) with the critical cases marked, and the maneuver envelope
(loads against the load factor of the steady maneuvers, the checked maneuvers' extremes)."""
from __future__ import annotations

import re

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _unit(unit: str) -> tuple[float, str]:
    """(factor, unit drawn) of a load's unit: angles in degrees (the data stay in radians)."""
    return {"rad": (180.0 / np.pi, "deg"), "rad/s": (180.0 / np.pi, "deg/s")}.get(unit, (1.0, unit))


def _suptitle(fig, text: str) -> None:
    """The figure's title, wrapped to its width (about 13 characters per inch at 10 pt)."""
    import textwrap

    fig.suptitle("\n".join(textwrap.wrap(text, width=max(int(13 * fig.get_figwidth()), 40))), fontsize=10)


def _label(name: str, unit: str) -> str:
    """An axis label: the load in words (as the time-history plots), its unit drawn."""
    from ..io.plot import signal_words

    return f"{signal_words(name)} [{unit}]"


def _plain(ax) -> None:
    from ..io.plot import plain_axis

    plain_axis(ax, "both")


def _gusts(results):
    return [(c, r) for c, r in results if r.get("kind") == "gust" and r.get("status") == "ok"]


def _varying(results) -> list:
    """The loads of ``results`` that do not stay at round-off level (the midspan torsion of a
    symmetric wing is left out)."""
    return [n for n in results[0][1]["loads"]
            if max(max(abs(r["loads"][n]["max"]), abs(r["loads"][n]["min"])) for _, r in results) > 1e-10]


def plot_envelope(results, path, loads=None, title: str = ""):
    """Peak loads of the gust cases: against the gradient length H (a line per airspeed,
    direction and mass case: solid the maximum, dashed the minimum) and, over every H,
    against the airspeed.

    Parameters
    ----------
    results : list of (Case, dict)
    path : path
        PNG file.
    loads : list of str, optional
        Default: every monitored load.
    title : str
        The campaign: its name and what it flies (and the aircraft).

    Returns
    -------
    matplotlib.figure.Figure or None
        The figure written (closed), None when there is nothing to draw.
    """
    plt = _pyplot()
    g = _gusts(results)
    loads = loads or _varying(g)
    fig, axes = plt.subplots(len(loads), 2, figsize=(11, 2.3 * len(loads)), squeeze=False)
    groups: dict = {}
    for c, r in g:
        key = (c.mass_case, c.condition, c.params["direction"])
        groups.setdefault(key, []).append((c.params["gradient_length_m"], r))
    speeds: dict = {}
    for i, name in enumerate(loads):
        ax, ax2 = axes[i]
        f, unit = _unit(g[0][1]["loads"][name]["unit"])
        for (mass, cond, d), items in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1].airspeed_m_s,
                                                                             kv[0][2])):
            items.sort(key=lambda t: t[0])
            H = [t[0] for t in items]
            lab = f"{mass} {cond.label} {d}" if len({k[0] for k in groups}) > 1 else f"{cond.label} {d}"
            ln, = ax.plot(H, [f * t[1]["loads"][name]["max"] for t in items], "o-", ms=3, label=lab)
            ax.plot(H, [f * t[1]["loads"][name]["min"] for t in items], "o--", ms=3, color=ln.get_color())
            key = (mass, cond.density_kg_m3)
            s = speeds.setdefault(name, {}).setdefault(key, {})
            v = cond.airspeed_m_s
            hi = max(t[1]["loads"][name]["max"] for t in items)
            lo = min(t[1]["loads"][name]["min"] for t in items)
            s[v] = (max(hi, s.get(v, (hi, lo))[0]), min(lo, s.get(v, (hi, lo))[1]))
        ax.set_ylabel(_label(name, unit).replace(" [", "\n["), fontsize=8)
        ax.grid(True, alpha=0.3)
        for (mass, rho), s in speeds[name].items():
            V = sorted(s)
            ln, = ax2.plot(V, [f * s[v][0] for v in V], "s-", ms=4, label=f"{mass} rho={rho:.4g}")
            ax2.plot(V, [f * s[v][1] for v in V], "s--", ms=4, color=ln.get_color())
        ax2.grid(True, alpha=0.3)
        _plain(ax)
        _plain(ax2)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    rows = -(-len(labels) // 4)
    legend_in = 0.14 * rows + 0.1  # inches under the panels
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=6, frameon=False,
               title="solid max, dashed min", title_fontsize=6)
    axes[0, 1].legend(fontsize=6)
    axes[-1, 0].set_xlabel("gust gradient length H [m]")
    axes[-1, 1].set_xlabel("airspeed [m/s] (envelope over H and direction)")
    axes[0, 0].set_title("peak loads against gust length (solid max, dashed min)", fontsize=9)
    axes[0, 1].set_title("envelope against airspeed", fontsize=9)
    if title:
        _suptitle(fig, f"{title}: gust envelope ({len(g)} gust cases)")
    fig.tight_layout(rect=(0, (legend_in + 0.15) / fig.get_figheight(), 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return fig


def _pairs(names, ranges):
    """(bending, torsion) load pairs of each member; (bending, shear) where the torsion does not
    vary (a symmetric aircraft's midspan); else the first two loads."""
    pairs = []
    for n in names:
        m = re.match(r"^root_M2_(.+)_Nm$", n)
        if not m:
            continue
        tor, shear = f"root_M1_{m.group(1)}_Nm", f"root_F3_{m.group(1)}_N"
        if tor in names and ranges[tor] > 1e-9 * ranges[n]:
            pairs.append((n, tor))
        elif shear in names:
            pairs.append((n, shear))
    return pairs or ([tuple(names[:2])] if len(names) >= 2 else [])


def plot_correlated(results, env, path, title: str = ""):
    """Correlated loads: the simultaneous values of two loads (bending and torsion, see :func:`_pairs`) over every gust case's time
    history (grey), with the cases giving the envelope's extremes of either marked.

    Parameters
    ----------
    results : list of (Case, dict)
    env : list of dict
        From :func:`flexbeam.campaign.outputs.envelope`.
    path : path
        PNG file.
    title : str
        The campaign: its name and what it flies (and the aircraft).

    Returns
    -------
    matplotlib.figure.Figure or None
        The figure written (closed), None when there is nothing to draw.
    """
    plt = _pyplot()
    g = _gusts(results)
    names = list(g[0][1]["loads"])
    ranges = {n: max(r["loads"][n]["max"] for _, r in g) - min(r["loads"][n]["min"] for _, r in g) for n in names}
    pairs = _pairs(names, ranges)
    if not pairs:
        return
    byname = {e["load"]: e for e in env}
    fig, axes = plt.subplots(1, len(pairs), figsize=(5.5 * len(pairs), 4.6), squeeze=False)
    ids = {c.id: r for c, r in g}
    for ax, (a, b) in zip(axes[0], pairs):
        (fa, ua), (fb, ub) = _unit(g[0][1]["loads"][a]["unit"]), _unit(g[0][1]["loads"][b]["unit"])
        for c, r in g:
            ax.plot(fa * np.asarray(r["series"][a]), fb * np.asarray(r["series"][b]), color="0.7", lw=0.6)
        marks = []
        for load in (a, b):
            e = byname[load]
            for which in ("max", "min"):
                marks.append((e[f"{which}_case"], e[f"{which}_t_s"], f"{which} {load}"))
        for k, (cid, t, lab) in enumerate(marks):
            r = ids[cid]
            i = int(np.argmin(np.abs(np.asarray(r["t_s"]) - t)))
            ax.plot(fa * r["series"][a][i], fb * r["series"][b][i], "os^v"[k], ms=7,
                    label=f"{lab}: {cid}")
        ax.set_xlabel(_label(a, ua))
        ax.set_ylabel(_label(b, ub))
        ax.grid(True, alpha=0.3)
        _plain(ax)
        ax.legend(fontsize=6)
        ax.set_title("correlated loads over every gust case", fontsize=9)
    if title:
        _suptitle(fig, f"{title}: correlated loads")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return fig


def plot_maneuvers(results, path, loads=None, title: str = ""):
    """The maneuver loads: every monitored load at the steady pull-ups and push-overs against
    their load factor (a line per airspeed and mass case), the turns (triangles at their load
    factor), and the extremes of the checked pitch maneuvers and rolls (their largest and
    smallest values, at the load factor they reached: squares and diamonds).

    Parameters
    ----------
    results : list of (Case, dict)
    path : path
        PNG file.
    loads : list of str, optional
        Default: every monitored load that varies.
    title : str
        The campaign: its name and what it flies (and the aircraft).

    Returns
    -------
    matplotlib.figure.Figure or None
        The figure written (closed), None when there is nothing to draw.
    """
    plt = _pyplot()
    m = [(c, r) for c, r in results if r.get("kind") in ("maneuver", "checked_pitch", "roll")
         and r.get("status") == "ok" and r.get("loads")]
    if not m:
        return
    names = loads or _varying(m)
    fig, axes = plt.subplots(len(names), 1, figsize=(7.5, 2.4 * len(names)), squeeze=False)
    lines: dict = {}
    for c, r in m:
        if c.kind == "maneuver" and "load_factor" in c.params:
            lines.setdefault((c.mass_case, c.condition), []).append((r["trim"]["load_factor"], r))
    for i, name in enumerate(names):
        ax = axes[i, 0]
        f, unit = _unit(m[0][1]["loads"][name]["unit"])
        for (mass, cond), items in sorted(lines.items(), key=lambda kv: (kv[0][0], kv[0][1].airspeed_m_s)):
            pts = sorted((n, r["loads"][name]["trim"]) for n, r in items)
            lab = f"{mass} {cond.label}" if len({k[0] for k in lines}) > 1 else cond.label
            ax.plot([p[0] for p in pts], [f * p[1] for p in pts], "o-", ms=4, label=f"pull-up/push-over {lab}")
        for c, r in m:
            v = r["loads"][name]
            if c.kind == "maneuver" and "bank_angle_rad" in c.params:
                ax.plot(r["trim"]["load_factor"], f * v["trim"], "^", ms=6, color="k")
            elif c.kind == "checked_pitch":
                n = r["load_factor_reached"]
                ax.plot([n, n], [f * v["min"], f * v["max"]], "s-", ms=5, color="tab:red", alpha=0.7)
            elif c.kind == "roll":
                n = c.params["load_factor"]
                ax.plot([n, n], [f * v["min"], f * v["max"]], "D-", ms=4, color="tab:green", alpha=0.7)
        ax.set_ylabel(_label(name, unit).replace(" [", "\n["), fontsize=8)
        ax.grid(True, alpha=0.3)
        _plain(ax)
    axes[0, 0].plot([], [], "^", color="k", label="steady turns")
    axes[0, 0].plot([], [], "s-", color="tab:red", label="checked pitch: range")
    axes[0, 0].plot([], [], "D-", color="tab:green", label="rolls: range")
    axes[0, 0].legend(fontsize=6, ncol=2)
    axes[0, 0].set_title("maneuver loads against the load factor", fontsize=9)
    axes[-1, 0].set_xlabel("load factor n")
    if title:
        _suptitle(fig, f"{title}: maneuver loads ({len(m)} cases)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return fig
