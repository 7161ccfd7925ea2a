"""Figures and numbers of docs/maneuvers.md: the flying wing in turns and pull-ups, what it can
trim, and the maneuver envelope of the campaign example.

Writes docs/figures/maneuvers_turn.png (the flying wing with elevons in its largest turns at zero
sideslip and coordinated: deformed shapes seen from behind, spanwise bending, the elevons),
maneuvers_pullup.png (the seed flying wing in pull-ups and push-overs up to the flap's limit:
shapes and spanwise bending), maneuvers_turn30_pullup2g.png (the flying wing with elevons at
25 m/s in a 30 deg zero-sideslip turn and a 2 g pull-up: shapes, spanwise bending and torsion), maneuvers_capability.png (the largest bank angle and load factor
against the airspeed) and maneuvers.json (the numbers the page quotes); with ``--campaign`` also
runs examples/campaigns/flying_wing_maneuvers.toml (about 2 minutes on 2 cores) and copies its
maneuver_envelope.png to docs/figures/maneuvers_campaign_envelope.png.

Usage::

    PYTHONPATH=$PWD OPENBLAS_NUM_THREADS=1 python docs/make_maneuvers.py [--campaign]
"""
from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
import flexbeam as fb  # noqa: E402
from flexbeam.errors import ConvergenceError  # noqa: E402

EX = ROOT / "examples"
FIG = ROOT / "docs" / "figures"


def _largest(f, lo, hi, tol):
    """The largest x in [lo, hi] with f(x) trimmed (bisection; f returns the trim or None)."""
    if f(lo) is None:
        return None, None
    best = f(lo)
    a, b = lo, hi
    top = f(hi)
    if top is not None:
        return hi, top
    while b - a > tol:
        m = 0.5 * (a + b)
        r = f(m)
        if r is None:
            b = m
        else:
            a, best = m, r
    return a, best


def _try(ac, **kw):
    try:
        return fb.trim(ac, **kw)
    except ConvergenceError:
        return None


def spanwise(tr, member="wing"):
    """(y m, flatwise bending N m, vertical deflection m) along a member of a trim."""
    ms = tr.members[member]
    return ms.positions[:, 1], ms.moments[:, 1], ms.positions[:, 2]


def main(campaign: bool):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    FIG.mkdir(parents=True, exist_ok=True)
    out = {}
    fwe = fb.load_aircraft(EX / "flying_wing_elevons.toml")
    fw = fb.load_aircraft(EX / "flying_wing.toml")
    level = fb.trim(fwe)

    # --- turns of the flying wing with elevons: the largest at 20 m/s, zero sideslip and coordinated
    mu0, t0 = _largest(lambda b: _try(fwe, bank_angle=b, sideslip=0.0), 0.01, 0.5, 0.002)
    mu1, t1 = _largest(lambda b: _try(fwe, bank_angle=b), 0.01, 0.5, 0.002)
    half = fb.trim(fwe, bank_angle=0.5 * mu0, sideslip=0.0)
    out["turn"] = {"largest_bank_zero_sideslip_rad": mu0, "largest_bank_coordinated_rad": mu1,
                   "zero_sideslip": _trim_numbers(t0), "coordinated": _trim_numbers(t1),
                   "half_zero_sideslip": _trim_numbers(half), "level": _trim_numbers(level)}
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    _shapes(ax, ((level, "level"), (half, f"zero sideslip, bank {np.degrees(0.5 * mu0):.1f} deg"),
                 (t0, f"zero sideslip, bank {np.degrees(mu0):.1f} deg (largest)"),
                 (t1, f"coordinated, bank {np.degrees(mu1):.1f} deg (largest)")),
            "deformed wing seen from behind (right turn: right wing inner)")
    banks = np.linspace(0.0, mu0, 7)
    rows = [fb.trim(fwe, bank_angle=b, sideslip=0.0) if b > 0 else level for b in banks]
    for name, st in (("elevon_left", "-"), ("elevon_right", "--")):
        ax[2].plot(np.degrees(banks), [np.degrees(r.controls_rad[name]) for r in rows], "o" + st, label=name)
    ax[2].plot(np.degrees(banks), [r.trim_axes.get("yaw", 0.0) for r in rows], "s:", label="differential thrust [N m]")
    ax[2].set_xlabel("bank angle [deg] (zero-sideslip turn, 20 m/s)")
    ax[2].set_ylabel("elevon [deg] / yawing moment [N m]")
    ax[2].set_title("lateral trim", fontsize=9)
    _finish(fig, ax, "maneuvers_turn.png")

    # --- pull-ups and push-overs of the seed flying wing, up to the flap's limit
    n_top, t_top = _largest(lambda n: _try(fw, load_factor=n, bank_angle=0.0), 1.0, 3.0, 0.01)
    n_bot, t_bot = _largest(lambda n: _try(fw, load_factor=-n, bank_angle=0.0), 0.0, 2.0, 0.01)
    cases = [(fb.trim(fw, load_factor=0.0, bank_angle=0.0), "push-over 0 g"), (fb.trim(fw), "level 1 g"),
             (fb.trim(fw, load_factor=1.5, bank_angle=0.0), "pull-up 1.5 g"),
             (t_top, f"pull-up {n_top:.2f} g (the flap's limit)")]
    two_g = None
    try:
        fb.trim(fw, load_factor=2.0, bank_angle=0.0)
    except ConvergenceError as exc:
        two_g = str(exc)
    out["pullup"] = {"largest_load_factor": n_top, "smallest_load_factor": -n_bot, "two_g": two_g,
                     "cases": {lab: _trim_numbers(tr) for tr, lab in cases}}
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    _shapes(ax, cases, "seed flying wing: deformed shapes (20 m/s, 20 km)")
    _finish(fig, ax, "maneuvers_pullup.png")

    # --- the two figures on one aircraft: a 30 deg turn and a 2 g pull-up (25 m/s, where both trim)
    V = 25.0
    big = [(fb.trim(fwe, airspeed=V), "level 1 g"),
           (fb.trim(fwe, airspeed=V, bank_angle=np.radians(30.0), sideslip=0.0), "zero-sideslip turn, bank 30 deg"),
           (fb.trim(fwe, airspeed=V, load_factor=2.0, bank_angle=0.0), "pull-up 2 g")]
    out["turn30_pullup2g"] = {"airspeed_m_s": V, "cases": {lab: _trim_numbers(tr) for tr, lab in big}}
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    _shapes(ax, big, f"flying wing with elevons, {V:g} m/s: seen from behind")
    for tr, lab in big:
        ms = tr.members["wing"]
        ax[2].plot(-ms.positions[:, 1], ms.moments[:, 0], label=lab)
    ax[2].set_xlabel("spanwise position, right positive [m]")
    ax[2].set_ylabel("torsion moment M1 [N m]")
    ax[2].set_title("spanwise torsion", fontsize=9)
    _finish(fig, ax, "maneuvers_turn30_pullup2g.png")

    # --- capability against the airspeed
    speeds = [16.0, 18.0, 20.0, 22.0, 25.0]
    cap = {"airspeed_m_s": speeds, "largest_load_factor": [], "largest_bank_zero_sideslip_rad": []}
    for V in speeds:
        n, _ = _largest(lambda n: _try(fw, airspeed=V, load_factor=n, bank_angle=0.0), 1.0, 3.0, 0.02)
        b, _ = _largest(lambda b: _try(fwe, airspeed=V, bank_angle=b, sideslip=0.0), 0.005, 0.5, 0.004)
        cap["largest_load_factor"].append(n)
        cap["largest_bank_zero_sideslip_rad"].append(b)
    out["capability"] = cap
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
    ax[0].plot(speeds, cap["largest_load_factor"], "o-")
    ax[0].set_ylabel("largest pull-up load factor")
    ax[0].set_title("seed flying wing: the flap's limit (+-28.6 deg)", fontsize=9)
    ax[1].plot(speeds, [np.degrees(b) if b is not None else np.nan for b in cap["largest_bank_zero_sideslip_rad"]],
               "o-")
    ax[1].set_ylabel("largest bank angle [deg]")
    ax[1].set_title("flying wing with elevons: zero-sideslip turn", fontsize=9)
    for a in ax:
        a.set_xlabel("airspeed [m/s] (20 km)")
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(FIG / "maneuvers_capability.png", dpi=110)
    plt.close(fig)

    if campaign:
        from flexbeam.campaign import run_campaign

        with tempfile.TemporaryDirectory() as d:
            res = run_campaign(EX / "campaigns" / "flying_wing_maneuvers.toml", Path(d) / "out", progress=False)
            out["campaign"] = {**res.summary(), "wall_time_s": res.wall_time_s,
                               "envelope": (Path(d) / "out" / "envelope.csv").read_text()}
            shutil.copyfile(Path(d) / "out" / "maneuver_envelope.png", FIG / "maneuvers_campaign_envelope.png")
    elif (FIG / "maneuvers.json").exists():  # keep the last campaign's numbers
        old = json.loads((FIG / "maneuvers.json").read_text())
        if "campaign" in old:
            out["campaign"] = old["campaign"]
    (FIG / "maneuvers.json").write_text(json.dumps(out, indent=1, default=float))
    print(json.dumps({k: v for k, v in out.items() if k != "campaign"}, indent=1, default=float)[:3000])


def _shapes(ax, cases, title):
    """The deformed wings seen from behind (ax[0]) and their spanwise bending (ax[1])."""
    for tr, lab in cases:
        y, M, z = spanwise(tr)
        ax[0].plot(-y, z, label=lab)
        ax[1].plot(-y, M, label=lab)
    ax[0].set_xlabel("spanwise position, right positive [m]")
    ax[0].set_ylabel("height above the reference node [m] (body axes)")
    ax[0].set_title(title, fontsize=9)
    ax[1].set_xlabel("spanwise position, right positive [m]")
    ax[1].set_ylabel("flatwise bending moment M2 [N m]")
    ax[1].set_title("spanwise bending", fontsize=9)


def _finish(fig, ax, name):
    """Grid and legend on every panel; the figure written to docs/figures/``name`` and closed."""
    import matplotlib.pyplot as plt

    for a in ax:
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(FIG / name, dpi=110)
    plt.close(fig)


def _trim_numbers(tr) -> dict:
    y, M, z = spanwise(tr)
    return {"bank_angle_rad": tr.bank_angle_rad, "sideslip_rad": tr.sideslip_rad, "load_factor": tr.load_factor,
            "turn_rate_rad_s": tr.turn_rate_rad_s, "angle_of_attack_rad": tr.angle_of_attack_rad,
            "controls_rad": tr.controls_rad, "trim_axes": tr.trim_axes, "thrust_N": tr.thrust_N,
            "thrust_per_engine_N": list(tr.thrust_per_engine_N), "tip_z_left_m": float(z[0]),
            "tip_z_right_m": float(z[-1]), "root_bending_Nm": float(M[len(M) // 2])}


if __name__ == "__main__":
    main("--campaign" in sys.argv)
