"""The cases of a campaign and :func:`run_case`, which computes one.

A case is a pure function of what it carries (the aircraft of its mass case, the flight
condition and the analysis): it builds its own :class:`~flexbeam.System`, trims from the
default guess and uses no cache shared with other cases, and its random numbers come from a
seed of its own, so it gives the same bits wherever and in whatever order it runs.
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
import traceback
from dataclasses import dataclass, field

import numpy as np

from .gusts import DrydenFilter, design_gust_velocity, spectrum
from .spec import GUST_DIRECTIONS, CampaignSpec

#: Result format version (a case file of another version is recomputed).
FORMAT = 1


@dataclass(frozen=True, eq=False)
class Case:
    """One case: mass case x condition x analysis.

    Attributes
    ----------
    id : str
        Unique, file-name safe.
    kind : {"gust", "linear", "montecarlo", "maneuver", "checked_pitch", "roll"}
    mass_case : str
    aircraft : Aircraft
    condition : Condition
    params : dict
        The analysis (JSON-serialisable).
    loads : tuple of str
        Monitored loads (``None`` entries never).
    fingerprint : str
        sha256 of everything the result depends on (the aircraft file and mass case, the
        condition, the analysis, the monitored loads, flexbeam's version): resume reuses a
        result only if it matches.
    """

    id: str
    kind: str
    mass_case: str
    aircraft: object = field(repr=False)
    condition: object = None
    params: dict = field(default_factory=dict)
    loads: tuple | None = None
    fingerprint: str = ""

    def describe(self) -> dict:
        """What the case is, as JSON (written into its result)."""
        return {"case": self.id, "kind": self.kind, "mass_case": self.mass_case,
                "condition": self.condition.to_json(), "analysis": self.params}


def _safe(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "._-" else "_" for ch in text)


def expand(spec: CampaignSpec) -> list[Case]:
    """Every case of ``spec``: per mass case and condition, a ``linear`` case (trim, stability,
    linear model, turbulence spectra), a ``montecarlo`` case if asked, the maneuver cases
    (:func:`flexbeam.campaign.maneuvers.expand_maneuvers`) and a ``gust`` case per gradient length
    and direction.

    Parameters
    ----------
    spec : CampaignSpec

    Returns
    -------
    list of Case
        In a fixed order.
    """
    from .. import __version__

    out = []
    for mc in spec.mass_cases:
        for cond in spec.conditions:
            base = f"{_safe(mc.name)}__{cond.label}"
            common = {"mass": mc.fingerprint, "condition": cond.to_json(), "loads": spec.signals,
                      "members": spec.members, "format": FORMAT, "flexbeam": __version__}

            def add(kind, suffix, params):
                fp = hashlib.sha256(json.dumps({**common, "kind": kind, "params": params},
                                               sort_keys=True).encode()).hexdigest()
                out.append(Case(f"{base}__{suffix}", kind, mc.name, mc.aircraft, cond, params,
                                spec.signals, fp))

            if spec.linear_models or spec.turbulence is not None:
                t = spec.turbulence
                add("linear", "linear", {
                    "save_model": spec.linear_models, "inputs": list(spec.linear_inputs or []) or None,
                    "n_modes": spec.n_modes, "members": list(spec.members or []) or None,
                    "turbulence": None if t is None else {
                        "spectra": list(t.spectra), "scale_length_m": t.scale_length_m,
                        "frequency_min_rad_s": t.frequency_min_rad_s,
                        "frequency_max_rad_s": t.frequency_max_rad_s, "n_frequencies": t.n_frequencies}})
            if spec.turbulence is not None and spec.turbulence.monte_carlo is not None:
                add("montecarlo", "montecarlo", {**spec.turbulence.monte_carlo,
                                                  "scale_length_m": spec.turbulence.scale_length_m,
                                                  "members": list(spec.members or []) or None})
            if spec.maneuvers is not None:
                from .maneuvers import expand_maneuvers

                expand_maneuvers(spec, mc, cond, add)
            g = spec.gusts
            if g is None:
                continue
            for H in g.gradient_lengths_m:
                if g.amplitude_m_s is not None:
                    U = g.amplitude_m_s
                else:
                    U = design_gust_velocity(H, g.U_ref_m_s, g.F_g,
                                             cond.density_kg_m3 if g.equivalent_airspeed else None)
                for d in g.directions:
                    add("gust", f"gust_H{H:g}_{d}", {
                        "gradient_length_m": H, "design_velocity_m_s": U, "direction": d,
                        "U_ref_m_s": g.U_ref_m_s, "F_g": g.F_g, "equivalent_airspeed": g.equivalent_airspeed,
                        "dt_s": g.dt_s, "settle_s": g.settle_s, "members": list(spec.members or []) or None})
    return out


def expected_cost(case: Case) -> float:
    """A rough relative cost of a case (time steps of its march; a linear case ~ 2000), used to
    start the long cases first so the last ones to finish are short."""
    p, V = case.params, case.condition.airspeed_m_s
    if case.kind == "gust":
        return (2 * p["gradient_length_m"] / V + p["settle_s"] + 0.5) / p["dt_s"]
    if case.kind == "montecarlo":
        return p["duration_s"] / p["dt_s"] * 3.0  # random input: more restarts per step
    if case.kind == "maneuver":
        return 200.0
    if case.kind == "checked_pitch":  # a few marches of about 3 pi / (2 omega) with omega ~ 1 .. 5 rad/s
        return 8 * 3.0 / p["dt_s"]
    if case.kind == "roll":
        return p["duration_s"] / p["dt_s"]
    return 2000.0


# ------------------------------------------------------------------------------- running
_BLAS_DONE = False


def _one_blas_thread() -> None:
    """One BLAS thread in the process running cases (once): the same kernels, hence the same
    bits, in every worker, and no oversubscription."""
    global _BLAS_DONE
    if not _BLAS_DONE:
        from ..analysis.blas import one_blas_thread_for_process

        one_blas_thread_for_process()
        _BLAS_DONE = True


def run_case(case: Case) -> dict:
    """Compute one case; never raises for a failure of the case itself.

    Parameters
    ----------
    case : Case

    Returns
    -------
    dict
        The case's result (JSON-serialisable; see :mod:`flexbeam.campaign`): its description,
        ``status`` ("ok" or "failed"), ``reason`` when failed, and the kind's results.  A saved
        linear model comes as bytes under ``"_model_npz"`` (written by the caller).
    """
    _one_blas_thread()
    out = {"format": FORMAT, **case.describe(), "fingerprint": case.fingerprint}
    try:
        from .maneuvers import checked_pitch, roll, steady_maneuver

        out.update({"gust": _gust, "linear": _linear, "montecarlo": _montecarlo, "maneuver": steady_maneuver,
                    "checked_pitch": checked_pitch, "roll": roll}[case.kind](case))
        out["status"] = "ok"
    except Exception as exc:  # a failed case is a result, the campaign goes on
        out["status"] = "failed"
        out["reason"] = f"{type(exc).__name__}: {exc}"
        out["traceback"] = traceback.format_exc(limit=6)
    return out


def _trimmed(case: Case):
    from ..analysis.trim import trim
    from ..errors import ConvergenceError
    from ..engine.system import System

    c = case.condition
    system = System(case.aircraft, inertial_axes=True)
    tr = trim(system, airspeed=c.airspeed_m_s, density=c.density_kg_m3, flight_path_angle=c.flight_path_angle_rad)
    if not tr.converged:
        raise ConvergenceError(f"trim did not converge (residual {tr.residual_norm:.3e})")
    return system, tr


def clamped(aircraft) -> bool:
    """Whether a campaign's aircraft is a clamped structure (a wing in a wind tunnel)."""
    return aircraft.boundary.kind == "clamped"


def _start(case: Case):
    """The system of a case and the state its marches start from: the trim of a free aircraft,
    the static aeroelastic equilibrium of a clamped wing in the tunnel flow at the condition's
    airspeed and density (:func:`flexbeam.solve_static`; the wind inputs and the gust field then
    come on top of that flow, as in :func:`flexbeam.simulate`).

    Raises
    ------
    ConfigError
        A clamped structure without aerodynamics (nothing to run in a tunnel).
    ConvergenceError
        If the trim or the static equilibrium does not converge.
    """
    if not clamped(case.aircraft):
        return _trimmed(case)
    from ..analysis.static import solve_static
    from ..errors import ConfigError, ConvergenceError
    from ..engine.system import System

    c = case.condition
    system = System(case.aircraft, inertial_axes=True)
    if system.aero is None:
        raise ConfigError("a campaign of a clamped structure is a wind-tunnel campaign and needs aerodynamics",
                          source=str(case.aircraft.source), key="surfaces",
                          hint="add lifting surfaces, or make the aircraft free")
    u = system.default_inputs()
    u[system.layout.u_wind] = [-c.airspeed_m_s, 0.0, 0.0]  # the tunnel flow, along -x of the file frame
    u[system.layout.u_density] = c.density_kg_m3
    st = solve_static(system, u=u)
    if not st.converged:
        raise ConvergenceError(f"the static aeroelastic equilibrium did not converge (residual {st.residual_norm:.3e})")
    return system, st


def _start_json(start) -> dict:
    from ..analysis.trim import TrimResult

    if isinstance(start, TrimResult):
        return _trim_json(start)
    return {"static_aeroelastic_equilibrium": True, "residual_norm": float(start.residual_norm),
            "iterations": int(start.iterations)}


def _loads(system, case: Case):
    from .loads import default_load_names, load_table

    members = case.params.get("members")
    return load_table(system, case.loads if case.loads is not None else default_load_names(system, members))


def _trim_json(tr) -> dict:
    return {"angle_of_attack_rad": float(tr.angle_of_attack_rad), "pitch_angle_rad": float(tr.pitch_angle_rad),
            "controls_rad": {k: float(v) for k, v in tr.controls_rad.items()},
            "residual_norm": float(tr.residual_norm), "iterations": int(tr.iterations)}


def gust_field(case: Case, system):
    """The 1-cos gust of a gust case and how long to fly through it.

    The gust front is placed ``max(1 m, 0.1 s x V)`` ahead of the aircraft's most forward node;
    the run lasts until the gust (2 H long) has passed the whole aircraft (its node extent plus
    2 m) and then ``settle_s``, rounded up to a whole number of steps.

    Parameters
    ----------
    case : Case
        A ``gust`` case.
    system : System

    Returns
    -------
    (DiscreteGust, float, float)
        The gust field (inertial), the front's inertial x (m) and the end time (s).
    """
    from ..timedomain.simulate import DiscreteGust

    p, V = case.params, case.condition.airspeed_m_s
    H, U = p["gradient_length_m"], p["design_velocity_m_s"]
    m = system.mesh
    x_rel = m.node_pos[:, 0] - m.node_pos[system.root, 0]
    lead = max(1.0, 0.1 * V)  # calm air ahead of the aircraft at t = 0
    front = float(x_rel.max()) + lead
    extent = float(x_rel.max() - x_rel.min()) + 2.0  # + chords
    dt = p["dt_s"]
    t_end = dt * np.ceil(((lead + extent + 2 * H) / V + p["settle_s"]) / dt)
    return DiscreteGust(amplitude=U, length=2 * H, front=front, direction=GUST_DIRECTIONS[p["direction"]]), front, t_end


def _gust(case: Case) -> dict:
    from ..timedomain.simulate import simulate
    from .loads import load_histories

    p = case.params
    system, tr = _start(case)
    loads = _loads(system, case)
    gust, front, t_end = gust_field(case, system)
    dt = p["dt_s"]
    th = _quiet(simulate, system, tr, t_end=t_end, dt=dt, inputs={"gust": gust})
    hist = load_histories(th, loads)
    res, warn = {}, _validity_warnings(th)
    n = len(th.time_s)
    for ld in loads:
        y = hist[ld.name]
        imax, imin = int(np.argmax(y)), int(np.argmin(y))
        res[ld.name] = {"unit": ld.unit, "trim": float(y[0]), "max": float(y[imax]), "min": float(y[imin]),
                        "t_max_s": float(th.time_s[imax]), "t_min_s": float(th.time_s[imin])}
        tail = int(0.95 * (n - 1))
        if (imax >= tail or imin >= tail) and np.ptp(y) > 1e-9 * (1 + abs(y[0])):
            warn.append(f"{ld.name}: extreme in the last 5 % of the run; gusts.settle_s may be too short")
    return {"trim": _start_json(tr), "t_end_s": float(t_end), "gust_front_m": front, "loads": res,
            "validity": _validity_json(th), "warnings": warn, "t_s": [float(v) for v in th.time_s],
            "series": {k: [float(v) for v in y] for k, y in hist.items()}, "stats": dict(th.stats)}


def _frequency_grid(lo: float, hi: float, n: int, poles) -> np.ndarray:
    """Log-spaced frequencies plus points clustered at every lightly damped pole in range."""
    w = list(np.geomspace(lo, hi, n))
    for lam in poles:
        wn = abs(lam.imag)
        if lam.imag > 0 and lo < wn < hi:
            w.extend(wn + abs(lam.real) * np.linspace(-6.0, 6.0, 49))
    w = np.unique(np.asarray(w))
    return w[(w >= lo) & (w <= hi)]


def turbulence_statistics(omega, H, kind: str, scale_m: float, airspeed_m_s: float) -> dict:
    """RMS per unit intensity (A-bar), characteristic frequency N0 and the statistical error
    of a time-domain estimate, for one load's frequency response ``H`` to the vertical gust.

    A-bar^2 = int_0^inf |H|^2 Phi_1(omega) d omega (Phi_1: the spectrum of unit intensity),
    N0 = 1 / (2 pi) sqrt(int omega^2 |H|^2 Phi_1 / int |H|^2 Phi_1) (Hoblit 1988, ch. 4; the
    trapezoidal rule over ``omega``, plus |H(omega_0)|^2 Phi_1(0) omega_0 below the first point).
    A record of T seconds estimates the variance with the relative standard deviation
    sqrt(2 pi int G^2 d omega / T) / int G d omega (G = |H|^2 Phi, a Gaussian process), and the RMS
    with half of it: ``rms_rel_error_sqrt_s`` is that half times sqrt(T).

    Returns
    -------
    dict
        ``A_bar``, ``N0_Hz``, ``rms_rel_error_sqrt_s`` and ``truncated_fraction``: the variance
        beyond the last frequency relative to the computed one, estimated from a power law
        G ~ omega^-p fitted over the last fifth of the (log-spaced) points (inf if p <= 1;
        large: raise the upper frequency).
    """
    G = np.abs(H) ** 2 * spectrum(kind, omega, 1.0, scale_m, airspeed_m_s)
    G0 = float(np.abs(H[0]) ** 2 * spectrum(kind, 0.0, 1.0, scale_m, airspeed_m_s)) * omega[0]
    m0 = float(np.trapezoid(G, omega)) + G0
    m2 = float(np.trapezoid(omega ** 2 * G, omega))
    g2 = float(np.trapezoid(G ** 2, omega))
    top = omega >= omega[-1] * (omega[0] / omega[-1]) ** 0.2
    if m0 > 0 and G[-1] > 0 and np.count_nonzero(top) >= 3 and np.all(G[top] > 0):
        p = -np.polyfit(np.log(omega[top]), np.log(G[top]), 1)[0]
        tail = float(G[-1] * omega[-1] / (p - 1) / m0) if p > 1 else float("inf")
    else:
        tail = 0.0
    return {"truncated_fraction": tail,"A_bar": float(np.sqrt(m0)), "N0_Hz": float(np.sqrt(m2 / m0) / (2 * np.pi)) if m0 > 0 else 0.0,
            "rms_rel_error_sqrt_s": float(0.5 * np.sqrt(2 * np.pi * g2) / m0) if m0 > 0 else 0.0}


def _linear(case: Case) -> dict:
    from ..analysis.stability import stability
    from ..linear.linearize import DEFAULT_OUTPUTS, linearize
    from ..system.signals import identifier
    from .loads import frequency_response

    p, c = case.params, case.condition
    if clamped(case.aircraft):
        msg = ("linear case skipped: a clamped wing has no trim, so no stability roots, linear model or "
               "turbulence spectra here (they linearise about a trim); use `flexbeam flutter` for the "
               "clamped wing's roots, and [turbulence.monte_carlo] for its time-domain turbulence loads")
        return {"skipped": msg, "warnings": [msg]}
    system, tr = _trimmed(case)
    loads = _loads(system, case)
    sb = stability(system, tr, n=max(60, 4 * p["n_modes"]))
    modes = sorted(sb.modes, key=lambda md: abs(md.eigenvalue))[: p["n_modes"]]
    lam = sb.eigenvalues
    out = {"trim": _trim_json(tr), "stable": bool(np.all(lam.real <= 1e-6 * np.maximum(1.0, np.abs(lam)))),
           "modes": [{"label": md.label, "real_1_s": float(md.eigenvalue.real), "imag_rad_s": float(md.eigenvalue.imag)}
                     for md in modes]}
    inputs = p["inputs"] or ([f"{identifier(k.name)}_rad" for k in system.aircraft.controls]
                             + [f"thrust_{identifier(e.name)}_N" for e in system.aircraft.engines]
                             + ["wind_north_m_s", "wind_east_m_s", "wind_down_m_s"])
    if p["turbulence"] is not None and "wind_down_m_s" not in inputs:
        inputs = list(inputs) + ["wind_down_m_s"]
    sig = [ld.name for ld in loads if ld.member is None]
    outputs = list(DEFAULT_OUTPUTS) + [s for s in sig if s not in DEFAULT_OUTPUTS]
    lm = linearize(system, tr, inputs=inputs, outputs=outputs)
    poles = lm.poles
    unstable = _coupled_unstable_poles(lm, "wind_down_m_s" if "wind_down_m_s" in lm.input_names else None)
    all_unstable = _coupled_unstable_poles(lm, None)
    out["linear_model"] = {"n_states": int(lm.n_states), "state_names": list(lm.ss_state_names),
                           "input_names": list(lm.input_names), "output_names": list(lm.output_names),
                           "unstable_poles": [[l.real, l.imag] for l in all_unstable],
                           "unstable_poles_excited_by_vertical_gust": [[l.real, l.imag] for l in unstable]}
    if p["save_model"]:
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "model.npz")
            lm.save(path)
            out["_model_npz"] = _fixed_zip_times(path)
    t = p["turbulence"]
    out["warnings"] = []
    if t is not None and unstable:
        out["warnings"].append(f"no turbulence statistics: the vertical gust excites unstable poles "
                               f"{[complex(round(u.real, 6), round(u.imag, 6)) for u in unstable[:3]]}, so the "
                               "response has no stationary RMS")
    elif t is not None:
        omega = _frequency_grid(t["frequency_min_rad_s"], t["frequency_max_rad_s"], t["n_frequencies"], poles)
        Hs = frequency_response(lm, loads, omega)
        out["turbulence"] = {kind: {ld.name: {"unit": ld.unit, **turbulence_statistics(
            omega, Hs[ld.name], kind, t["scale_length_m"], c.airspeed_m_s)} for ld in loads}
            for kind in t["spectra"]}
        out["turbulence"]["n_frequencies"] = int(len(omega))
        for kind in t["spectra"]:
            for name, v in out["turbulence"][kind].items():
                if v["truncated_fraction"] > 0.01 and v["A_bar"] > 1e-10:
                    out["warnings"].append(f"{kind} {name}: the variance beyond frequency_max_rad_s is "
                                           f"~{100 * v['truncated_fraction']:.1f} % of the computed one; raise "
                                           "turbulence.frequency_max_rad_s")
    return out


def _fixed_zip_times(path) -> bytes:
    """The bytes of a zip file (an ``.npz``) with every entry's time stamp set to 1980-01-01, so
    the same model gives the same file wherever and whenever it is computed."""
    import io
    import zipfile

    buf = io.BytesIO()
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info)
            fixed = zipfile.ZipInfo(info.filename, date_time=(1980, 1, 1, 0, 0, 0))
            fixed.compress_type, fixed.external_attr = zipfile.ZIP_DEFLATED, 0o644 << 16
            dst.writestr(fixed, data)
    return buf.getvalue()


def _coupled_unstable_poles(lm, input_name: str | None) -> list:
    """The unstable poles of the state-space model that ``input_name`` excites (all unstable
    poles without an input): a symmetric aircraft's vertical gust leaves a weakly unstable
    lateral mode (e.g. a slow Dutch roll) alone, and then the turbulence response still exists."""
    lam, V = np.linalg.eig(lm.ss_A)
    bad = lam.real > 1e-6 * np.maximum(1.0, np.abs(lam))
    if input_name is None or not bad.any():
        return [complex(v) for v in lam[bad]]
    b = np.linalg.solve(V, lm.ss_B[:, lm.input_names.index(input_name)])
    # modal participation |b_i| |C v_i| relative to the largest: round-off level means uncoupled
    part = np.abs(b) * np.linalg.norm(lm.ss_C @ V, axis=0)
    coupled = part > 1e-7 * part.max()
    return [complex(v) for v in lam[bad & coupled]]


def _montecarlo(case: Case) -> dict:
    from ..timedomain.simulate import simulate
    from .loads import load_histories

    p, c = case.params, case.condition
    system, tr = _start(case)
    loads = _loads(system, case)
    dt, T = p["dt_s"], p["duration_s"]
    n = int(round(T / dt))
    sigma = p["intensity_m_s"]
    w = DrydenFilter(sigma, p["scale_length_m"], c.airspeed_m_s).sample(n + 1, dt, p["seed"])
    tg = dt * np.arange(n + 1)

    def wind_down(t):  # the sample is an updraft (inertial up); evaluated at the step times
        return -float(np.interp(t, tg, w))

    th = _quiet(simulate, system, tr, t_end=n * dt, dt=dt, inputs={"wind_down_m_s": wind_down})
    hist = load_histories(th, loads)
    keep = th.time_s >= p["discard_s"] - 1e-9
    T_used = float(th.time_s[keep][-1] - th.time_s[keep][0])
    res = {}
    for ld in loads:
        y = hist[ld.name][keep]
        res[ld.name] = {"unit": ld.unit, "A_bar": float(np.std(y) / sigma), "mean": float(np.mean(y))}
    return {"trim": _start_json(tr), "record_s": T_used, "gust_rms_m_s": float(np.std(w[tg >= p["discard_s"] - 1e-9])),
            "loads": res, "validity": _validity_json(th), "warnings": _validity_warnings(th), "stats": dict(th.stats)}


def _quiet(simulate, *args, **kwargs):
    """simulate without its ValidityWarning: a case reports its validity in its result."""
    import warnings

    from ..timedomain.validity import ValidityWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ValidityWarning)
        return simulate(*args, **kwargs)


def _validity_json(th) -> dict | None:
    """A history's validity report (:meth:`flexbeam.timedomain.validity.ValidityReport.to_json`)."""
    return None if th.validity is None else th.validity.to_json()


def _validity_warnings(th) -> list[str]:
    """One campaign warning per range the run left (its loads there are outside the model)."""
    if th.validity is None:
        return []
    return [f"validity: {m}" for m in th.validity.messages()]
