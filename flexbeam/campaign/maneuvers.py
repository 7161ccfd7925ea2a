"""Maneuver load cases of a campaign: steady symmetric limit maneuvers and turns (a trim each),
the checked pitch maneuver of CS-25.331(c)(2) and rolls (nonlinear marches).

``maneuver``
    A trim (:func:`flexbeam.trim`): a pull-up or push-over at one of the load factors (the
    instant at the bottom, CS-25.331(b)'s balanced maneuver; the limit load factors of
    CS-25.337 from the aircraft's weight, or the user's), or a coordinated turn at one of the
    bank angles.  Its loads are the trim's.
``checked_pitch``
    CS-25.331(c)(2) / 14 CFR 25.331(c)(2) (Amdt. 25-141): from level flight the pitch control
    moves as delta(t) = delta_1 sin(omega t) for 0 <= t <= t_max = 3 pi / (2 omega), omega the
    short period's undamped natural frequency (stability about the trim) but not less than
    pi V / (2 V_A); delta_1 is the largest pitch-axis displacement the controls' limits allow in
    the initial direction (the reverse one truncated at the limits), scaled down so that the
    positive limit load factor is not exceeded (nose up) or 0 g is not passed (nose down); if
    the full displacement does not reach it, the displacement is held at delta_1 from
    t_1 = pi / (2 omega) for the shortest Delta t (at most 5 s) that reaches it, then returned as
    delta_1 cos(omega (t - t_2)) to t_max = t_2 + pi / omega.  The loads count until t_max, or
    until the load factor goes below 0 g (nose up) or above the positive limit (nose down).  The
    load factor is the reference node's normal one (:func:`normal_load_factor`), taken for the
    rule's centre-of-gravity value.
``roll``
    From level flight, or from the instant of a pull-up at 2/3 of the positive limit load factor
    (a rolling pull-out, CS-25.349(a)), the roll axis is moved by a step (ramped over 0.1 s) and
    held: the loads of the nonlinear march over its duration.

Every case trims from the default guess and records, per monitored load, its trim value and its
largest and smallest values with their times, as the gust cases do (``envelope.csv`` holds both).
"""
from __future__ import annotations

import numpy as np

#: One pound-force, N (CS-25.337's weight W is in lb).
LBF_N = 4.4482216152605
#: The longest hold of the checked maneuver's displacement, s (CS-25.331(c)(2)(iii)).
MAX_HOLD_S = 5.0
#: Relative tolerance on the load factor the checked maneuver reaches.
N_TOL = 2e-3


def cs25_limit_load_factors(weight_N: float) -> tuple[float, float]:
    """CS-25.337's limit maneuvering load factors at weight ``weight_N``: n+ = 2.1 + 24000 / (W +
    10000) (W in lb) between 2.5 and 3.8, n- = -1.0 (at speeds up to V_C).

    Parameters
    ----------
    weight_N : float

    Returns
    -------
    (float, float)
    """
    W = weight_N / LBF_N
    return float(np.clip(2.1 + 24000.0 / (W + 10000.0), 2.5, 3.8)), -1.0


def weight_N(aircraft) -> float:
    """The aircraft's weight, N (its members' and point masses' mass times |g|)."""
    from ..engine.system import System

    m = System.of(aircraft).mesh
    return float((np.sum(m.mass[:, 0, 0] * m.dl) + np.sum(m.node_mass[:, 0, 0])) * np.linalg.norm(aircraft.gravity))


def pitch_history(delta1: float, omega: float, hold_s: float = 0.0):
    """CS-25.331(c)(2)'s pitch control displacement (from trim) as a function of time, and t_max.

    Parameters
    ----------
    delta1 : float
        Amplitude in the initial direction (signed), axis units.
    omega : float
        rad/s.
    hold_s : float
        Delta t of (iii): the hold at delta1 from t_1 = pi / (2 omega); 0: the (i) sine.

    Returns
    -------
    (callable, float)
        delta(t) and t_max.
    """
    t1 = np.pi / (2 * omega)
    if hold_s <= 0:
        return (lambda t: delta1 * np.sin(omega * t) if t <= 3 * t1 else -delta1), 3 * t1
    t2 = t1 + hold_s

    def delta(t):
        if t < t1:
            return delta1 * np.sin(omega * t)
        if t < t2:
            return delta1
        return delta1 * np.cos(omega * (t - t2)) if t <= t2 + np.pi / omega else -delta1

    return delta, t2 + np.pi / omega


def axis_range(aircraft, axis: str, value: float) -> tuple[float, float]:
    """The changes of a trim axis from ``value`` that keep every control it moves within its
    limits: (most negative, most positive)."""
    from ..engine.system import System
    from ..engine.trim_data import axis_inputs

    s = System.of(aircraft)
    L = s.layout
    w = axis_inputs(s)["axes"][axis][L.u_controls]
    lo, hi = -np.inf, np.inf
    for (cl, ch), wk in zip((c.limits for c in aircraft.controls), w):
        if wk == 0:
            continue
        a, b = (cl - value * wk) / wk, (ch - value * wk) / wk
        lo, hi = max(lo, min(a, b)), min(hi, max(a, b))
    return float(lo), float(hi)


def normal_load_factor(history) -> np.ndarray:
    """The reference node's normal load factor over a time history: the specific force a - g
    along the body's up axis over g (a = V' + Omega x V, V' by central differences of the saved
    states, one-sided at the ends; node-frame components).  It passes through 0 g continuously,
    where the ``load_factor`` signal (the specific force's magnitude, signed) jumps.

    Parameters
    ----------
    history : flexbeam.timedomain.simulate.TimeHistory

    Returns
    -------
    ndarray
    """
    from ..engine.trim_data import trim_axes

    s = history.system
    L = s.layout
    nv = L.node_vars()[s.root]
    X = np.asarray(history.states)
    V, W = X[:, nv[0:3]], X[:, nv[3:6]]
    D = X[:, nv[6:]].reshape(len(X), L.n_dir, 3)
    t = np.asarray(history.time_s)
    dV = np.gradient(V, t, axis=0) if len(t) > 1 else np.zeros_like(V)
    g_node = np.einsum("k,nkj->nj", s.directions.gravity, D)
    f = dV + np.cross(W, V) - g_node
    up = s.mesh.node_frame[s.root].T @ trim_axes(s)[1]
    g = float(np.linalg.norm(s.aircraft.gravity))
    return f @ up / g


# ------------------------------------------------------------------------------ case runners

def _axis_inputs(tr, axis: str, delta_of_t):
    """simulate inputs moving the named trim axis by delta_of_t(t) from the trim: each control
    of the axis as its own function of time."""
    from ..engine.trim_data import axis_inputs
    from ..system.signals import identifier

    s = tr.system
    L = s.layout
    w = axis_inputs(s)["axes"][axis][L.u_controls]
    out = {}
    for c, wk in zip(s.aircraft.controls, w):
        if wk != 0:
            c0 = tr.controls_rad[c.name]
            out[f"{identifier(c.name)}_rad"] = (lambda t, c0=c0, wk=wk: c0 + wk * delta_of_t(t))
    return out


def _record(th, loads, hist, t_stop: float | None = None) -> dict:
    """Per load: the trim value, the extremes (and their times) over the run up to ``t_stop``."""
    t = np.asarray(th.time_s)
    keep = np.ones(len(t), bool) if t_stop is None else t <= t_stop + 1e-9
    res = {}
    for ld in loads:
        y = hist[ld.name]
        yk, tk = y[keep], t[keep]
        imax, imin = int(np.argmax(yk)), int(np.argmin(yk))
        res[ld.name] = {"unit": ld.unit, "trim": float(y[0]), "max": float(yk[imax]), "min": float(yk[imin]),
                        "t_max_s": float(tk[imax]), "t_min_s": float(tk[imin])}
    return res


def _system(case):
    """A case's own system (the three inertial axes, as every campaign case) and its loads."""
    from ..engine.system import System

    system = System(case.aircraft, inertial_axes=True)
    return system, case_loads(system, case)


def steady_maneuver(case) -> dict:
    """A ``maneuver`` case: the trim of the pull-up, push-over or turn, and its loads."""
    from ..analysis.trim import trim
    from ..timedomain.simulate import simulate
    from .cases import _quiet, _trim_json
    from .loads import load_histories

    p, c = case.params, case.condition
    system, loads = _system(case)
    args = {"load_factor": p["load_factor"], "bank_angle": 0.0} if "load_factor" in p else \
        {"bank_angle": p["bank_angle_rad"], **({"sideslip": 0.0} if p.get("zero_sideslip") else {})}
    tr = trim(system, airspeed=c.airspeed_m_s, density=c.density_kg_m3, flight_path_angle=c.flight_path_angle_rad,
              **args)
    th = _quiet(simulate, system, tr, t_end=0.01, dt=0.01)  # the outputs of the trim (the first sample)
    hist = load_histories(th, loads)
    res = {ld.name: {"unit": ld.unit, "trim": float(hist[ld.name][0]), "max": float(hist[ld.name][0]),
                     "min": float(hist[ld.name][0]), "t_max_s": 0.0, "t_min_s": 0.0} for ld in loads}
    return {"trim": {**_trim_json(tr), "maneuver": tr.maneuver.kind, "load_factor": tr.load_factor,
                     "bank_angle_rad": tr.bank_angle_rad, "sideslip_rad": tr.sideslip_rad,
                     "body_rates_rad_s": [float(v) for v in tr.body_rates_rad_s],
                     "controls_rad": {k: float(v) for k, v in tr.controls_rad.items()}},
            "loads": res, "warnings": []}


def _short_period_omega(system, tr) -> float:
    """The undamped natural frequency of the short period about ``tr``, rad/s (its root's |lambda|)."""
    from ..analysis.stability import stability

    sp = stability(system, tr, n=160).find("short period")  # (the carried axes' zero roots take up part of n)
    if not sp:
        raise ValueError("the stability roots about the trim have no short period: give "
                         "maneuvers.checked_pitch_omega_rad_s")
    return float(sp[0].frequency_rad_s)


def checked_pitch(case) -> dict:
    """A ``checked_pitch`` case (CS-25.331(c)(2), see the module)."""
    from ..timedomain.simulate import simulate
    from .cases import _quiet, _trimmed, _validity_json, _validity_warnings
    from .loads import load_histories

    p, c = case.params, case.condition
    system, tr = _trimmed(case)
    loads = case_loads(system, case)
    V = c.airspeed_m_s
    omega = p.get("omega_rad_s") or _short_period_omega(system, tr)
    omega = max(omega, np.pi * V / (2 * p["maneuvering_speed_m_s"]))
    nose_up = p["direction"] == "nose_up"
    target = p["limit_load_factor"] if nose_up else 0.0
    sign = _nose_up_sign(system, tr)
    lo, hi = axis_range(system.aircraft, "pitch", tr.trim_axes["pitch"])
    d_full = (hi if sign > 0 else lo) if nose_up else (lo if sign > 0 else hi)
    d_back = (lo if sign > 0 else hi) if nose_up else (hi if sign > 0 else lo)

    def run(scale, hold):
        d1 = scale * d_full
        f, t_max = pitch_history(d1, omega, hold)
        clip = (lambda t: float(np.clip(f(t), min(d_back, d1), max(d_back, d1))))  # the reverse truncated
        th = _quiet(simulate, system, tr, t_end=p["dt_s"] * np.ceil(t_max / p["dt_s"]), dt=p["dt_s"],
                    inputs=_axis_inputs(tr, "pitch", clip))
        n = normal_load_factor(th)
        t = np.asarray(th.time_s)
        # loads after the load factor leaves the rule's band are not considered
        out = (n < 0.0) if nose_up else (n > p["limit_load_factor"])
        t_stop = float(t[np.argmax(out)]) if out.any() else float(t[-1])
        k = t <= t_stop + 1e-9
        reach = float(n[k].max() if nose_up else n[k].min())
        return th, t_stop, reach, d1, n

    th, t_stop, reach, d1, n_hist = run(1.0, 0.0)
    hold, scale, how = 0.0, 1.0, "full displacement"
    over = (reach > target) if nose_up else (reach < target)
    if over:  # scale the amplitude down (bisection on the reached load factor)
        a, b = 0.0, 1.0
        for _ in range(40):
            m = 0.5 * (a + b)
            th, t_stop, reach, d1, n_hist = run(m, 0.0)
            if abs(reach - target) <= N_TOL * max(1.0, abs(target)):
                break
            a, b = (m, b) if ((reach < target) if nose_up else (reach > target)) else (a, m)
        scale, how = m, "scaled displacement"
    elif abs(reach - target) > N_TOL * max(1.0, abs(target)):  # hold at delta_1 for the shortest Delta t
        a, b = 0.0, MAX_HOLD_S
        th_b, ts_b, r_b, _, n_b = run(1.0, b)
        if (r_b < target) if nose_up else (r_b > target):
            th, t_stop, reach, hold, n_hist, how = th_b, ts_b, r_b, b, n_b, "held 5 s: the limit not reached"
        else:
            for _ in range(40):
                m = 0.5 * (a + b)
                th, t_stop, reach, d1, n_hist = run(1.0, m)
                if abs(reach - target) <= N_TOL * max(1.0, abs(target)):
                    break
                a, b = (a, m) if ((reach > target) if nose_up else (reach < target)) else (m, b)
            hold, how = m, "held displacement"
    hist = load_histories(th, loads)
    warn = _validity_warnings(th)
    if how.startswith("held 5 s"):
        warn.append(f"checked pitch {p['direction']}: the controls' full displacement held 5 s reaches a load "
                    f"factor of {reach:.3f}, not {target:g}")
    return {"trim": {"angle_of_attack_rad": float(tr.angle_of_attack_rad), "pitch_axis": tr.trim_axes["pitch"]},
            "omega_rad_s": float(omega), "delta1": float(d1), "scale": float(scale), "hold_s": float(hold),
            "how": how, "load_factor_reached": float(reach), "t_considered_s": float(t_stop),
            "loads": _record(th, loads, hist, t_stop), "validity": _validity_json(th), "warnings": warn,
            "t_s": [float(v) for v in th.time_s], "series": {k: [float(v) for v in y] for k, y in hist.items()},
            "normal_load_factor": [float(v) for v in n_hist], "stats": dict(th.stats)}


def _nose_up_sign(system, tr) -> float:
    """+1 if raising the pitch axis pitches the nose up (a pull-up trims it higher), else -1."""
    from ..analysis.trim import trim

    up = trim(system, airspeed=tr.airspeed_m_s, density=tr.density_kg_m3,
              flight_path_angle=tr.flight_path_angle_rad, load_factor=1.1, bank_angle=0.0)
    return 1.0 if up.trim_axes["pitch"] > tr.trim_axes["pitch"] else -1.0


def roll(case) -> dict:
    """A ``roll`` case: a roll-axis step from level flight or from a pull-up (see the module)."""
    from ..analysis.trim import trim
    from ..timedomain.simulate import simulate
    from .cases import _quiet, _trim_json, _validity_json, _validity_warnings
    from .loads import load_histories

    p, c = case.params, case.condition
    system, loads = _system(case)
    if "roll" not in system.aircraft.flight.axes():
        msg = ("roll case skipped: the aircraft file names no roll trim axis ([flight] trim_controls = "
               "{pitch = ..., roll = ...}) to move")
        return {"skipped": msg, "warnings": [msg], "loads": {}}
    args = {"load_factor": p["load_factor"], "bank_angle": 0.0} if p["load_factor"] != 1.0 else {}
    tr = trim(system, airspeed=c.airspeed_m_s, density=c.density_kg_m3, flight_path_angle=c.flight_path_angle_rad,
              **args)
    step, ramp = p["roll_rad"], 0.1
    inputs = _axis_inputs(tr, "roll", lambda t: step * min(1.0, t / ramp))
    th = _quiet(simulate, system, tr, t_end=p["duration_s"], dt=p["dt_s"], inputs=inputs)
    hist = load_histories(th, loads)
    return {"trim": _trim_json(tr), "loads": _record(th, loads, hist), "validity": _validity_json(th),
            "warnings": _validity_warnings(th), "t_s": [float(v) for v in th.time_s],
            "series": {k: [float(v) for v in y] for k, y in hist.items()}, "stats": dict(th.stats)}


def case_loads(system, case):
    """The monitored loads of a case (its own, or the defaults of its members)."""
    from .cases import _loads

    return _loads(system, case)


def expand_maneuvers(spec, mc, cond, add) -> None:
    """Add the maneuver cases of one mass case and condition through ``add(kind, suffix, params)``."""
    m = spec.maneuvers
    if m is None:
        return
    n_pos, n_neg = (cs25_limit_load_factors(weight_N(mc.aircraft)) if m.load_factors == "cs25" else
                    (max([n for n in m.load_factors if n > 1] or [1.0]), min([n for n in m.load_factors if n < 1] or
                                                                             [1.0])))
    factors = (n_pos, n_neg) if m.load_factors == "cs25" else m.load_factors
    for n in factors:
        add("maneuver", f"maneuver_n{n:g}", {"load_factor": float(n), "members": m.members})
    for b in m.bank_angles_rad:
        add("maneuver", f"maneuver_bank{b:g}", {"bank_angle_rad": float(b), "zero_sideslip": m.zero_sideslip_turns,
                                                "members": m.members})
    if m.checked_pitch:
        VA = m.maneuvering_speed_m_s or min(cd.airspeed_m_s for cd in spec.conditions)
        for d in ("nose_up", "nose_down"):
            add("checked_pitch", f"checked_{d}", {"direction": d, "limit_load_factor": float(n_pos),
                                                   "maneuvering_speed_m_s": float(VA), "omega_rad_s": m.omega_rad_s,
                                                   "dt_s": m.dt_s, "members": m.members})
    for r in m.rolls_rad:
        for n0, what in ((1.0, "level"), (2.0 / 3.0 * n_pos, "pullout")):
            add("roll", f"roll{r:g}_{what}", {"roll_rad": float(r), "load_factor": float(n0),
                                              "duration_s": m.roll_duration_s, "dt_s": m.dt_s, "members": m.members})
