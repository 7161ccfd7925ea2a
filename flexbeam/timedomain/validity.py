"""Validity monitoring: where a run leaves the range its aerodynamic model describes.

Each lifting surface (a ``[[surfaces]]`` entry, named by its member, or ``<member>_<k>`` when
a member carries several; a rigid surface by its ``name``) has a range of angle of attack:

- with an airfoil table, the table's own range of angles (a table over -180..180 deg covers
  every angle; beyond a partial table the coefficients are extrapolated linearly);
- without one, the attached range |alpha| <= ``alpha_stall_rad`` of the airfoil (the linear
  model lifts without limit; beyond stall its loads are not a section's).

The strips' angle is the one their loads use (:func:`flexbeam.aero.strip.strip_alpha`:
three-quarter-chord normalwash with inflow, gust and pitch rate).  A free aircraft's sideslip
beyond :data:`SIDESLIP_LIMIT_RAD` is reported too: strip theory treats each section in the flow
normal to its span (the spanwise component is dropped) and the fuselage with a cross-flow drag,
which describes a yawed wing at moderate angles only.

:class:`AlphaMonitor` evaluates a state; :class:`ValidityReport` is what a run keeps.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from ..system.signals import SIDESLIP_LIMIT_RAD, _limits, surface_names, validity_limits  # noqa: F401

class ValidityWarning(UserWarning):
    """A run left the range of its aerodynamic model (issued once per run)."""


@dataclass
class SurfaceValidity:
    """What a run met on one surface.

    Attributes
    ----------
    name : str
    low_rad, high_rad : float
        The range of angle of attack its model describes.
    bound : str
        What sets that range.
    max_abs_alpha_rad : float
        Largest |alpha| of its strips over the run.
    first_outside_s : float or None
        First saved time a strip was outside the range.
    """

    name: str
    low_rad: float
    high_rad: float
    bound: str
    max_abs_alpha_rad: float = 0.0
    first_outside_s: float | None = None


@dataclass
class ValidityReport:
    """Validity of a run's aerodynamics (:class:`AlphaMonitor` over the saved states).

    Attributes
    ----------
    surfaces : dict of str -> SurfaceValidity
    max_abs_sideslip_rad : float
        Largest |beta| (free aircraft; 0 when clamped).
    sideslip_first_outside_s : float or None
    """

    surfaces: dict = field(default_factory=dict)
    max_abs_sideslip_rad: float = 0.0
    sideslip_first_outside_s: float | None = None

    @property
    def ok(self) -> bool:
        """True if the run stayed within every range."""
        return self.sideslip_first_outside_s is None and all(
            s.first_outside_s is None for s in self.surfaces.values())

    def to_json(self) -> dict:
        """The report as JSON-ready values (a campaign case's or a co-simulation's ``validity``).

        Returns
        -------
        dict
            ``ok`` (bool: no range left), ``surfaces`` (per name ``max_abs_alpha_rad``,
            ``low_rad``, ``high_rad`` (None for an unbounded table), ``bound`` and
            ``first_outside_s`` (None: never)), ``max_abs_sideslip_rad``,
            ``sideslip_limit_rad``, ``sideslip_first_outside_s`` and ``messages``.
        """
        def num(v):
            return float(v) if v is not None and np.isfinite(v) else None

        return {"ok": self.ok,
                "surfaces": {n: {"max_abs_alpha_rad": float(s.max_abs_alpha_rad), "low_rad": num(s.low_rad),
                                 "high_rad": num(s.high_rad), "bound": s.bound, "first_outside_s": num(s.first_outside_s)}
                             for n, s in self.surfaces.items()},
                "max_abs_sideslip_rad": float(self.max_abs_sideslip_rad), "sideslip_limit_rad": SIDESLIP_LIMIT_RAD,
                "sideslip_first_outside_s": num(self.sideslip_first_outside_s), "messages": self.messages()}

    def messages(self) -> list[str]:
        """One sentence per surface (and sideslip) that left its range."""
        out = []
        for s in self.surfaces.values():
            if s.first_outside_s is not None:
                out.append(f"surface {s.name!r}: angle of attack outside {s.bound} "
                           f"[{s.low_rad:.3g}, {s.high_rad:.3g}] rad from t = {s.first_outside_s:.6g} s "
                           f"(max |alpha| {s.max_abs_alpha_rad:.3g} rad)")
        if self.sideslip_first_outside_s is not None:
            out.append(f"sideslip beyond {SIDESLIP_LIMIT_RAD:.3g} rad (strip theory with a cross-flow drag) "
                       f"from t = {self.sideslip_first_outside_s:.6g} s (max |beta| {self.max_abs_sideslip_rad:.3g} rad)")
        return out


def report_from_outputs(time_s, outputs: dict, limits: dict) -> ValidityReport:
    """The validity report of a recorded history (e.g. a co-simulation's FMU outputs).

    Parameters
    ----------
    time_s : array_like
        Times of the rows, s.
    outputs : dict of str -> array_like
        Recorded signals: ``max_alpha_<surface>_rad`` per surface of ``limits`` and
        ``beta_rad`` (absent: no sideslip record).
    limits : dict
        Per surface name ``(low_rad, high_rad, bound)`` (as :func:`validity_limits` gives them).

    Returns
    -------
    ValidityReport
        The first recorded time outside each range (at the rows only: a range left and re-entered
        between two rows is missed).
    """
    t = np.asarray(time_s, float)
    rep = ValidityReport()
    for name, (lo, hi, bound) in limits.items():
        rec = SurfaceValidity(name, float(lo), float(hi), bound)
        a = np.asarray(outputs.get(f"max_alpha_{name}_rad", np.zeros(len(t))), float)
        fin = np.isfinite(a)
        if fin.any():
            rec.max_abs_alpha_rad = float(np.max(np.abs(a[fin])))
        out = np.nonzero(fin & ((a < lo) | (a > hi)))[0]
        rec.first_outside_s = float(t[out[0]]) if len(out) else None
        rep.surfaces[name] = rec
    if "beta_rad" in outputs:
        b = np.abs(np.asarray(outputs["beta_rad"], float))
        fin = np.isfinite(b)
        if fin.any():
            rep.max_abs_sideslip_rad = float(np.max(b[fin]))
        out = np.nonzero(fin & (b > SIDESLIP_LIMIT_RAD))[0]
        rep.sideslip_first_outside_s = float(t[out[0]]) if len(out) else None
    return rep


def engine_report(engine, aircraft) -> ValidityReport:
    """The validity report of a run of the compiled engine (its record, updated by every output
    evaluation since the reset: :meth:`flexbeam.engine.native.NativeEngine.validity_record`).

    Parameters
    ----------
    engine : flexbeam.engine.native.NativeEngine
    aircraft : flexbeam.Aircraft
        Its aircraft (the surfaces' ranges, :func:`validity_limits`).

    Returns
    -------
    ValidityReport
    """
    names, rec = engine.validity_record()
    limits = validity_limits(aircraft)
    first = [None if np.isnan(v) else float(v) for v in rec[1::2]]
    ns = len(names)
    out = ValidityReport(max_abs_sideslip_rad=float(rec[2 * ns]), sideslip_first_outside_s=first[ns])
    for k, name in enumerate(names):
        lo, hi, bound = limits[name]
        out.surfaces[name] = SurfaceValidity(name, float(lo), float(hi), bound, float(rec[2 * k]), first[k])
    return out


def warn_left_range(aircraft_name: str, report: ValidityReport, stacklevel: int = 3) -> None:
    """The one :class:`ValidityWarning` of a run that left a range of its aerodynamic model."""
    warnings.warn(f"{aircraft_name}: the aerodynamic model left its range: {'; '.join(report.messages())}. "
                  "Later loads there are outside what the model describes (give the airfoils tables "
                  "over the angles met; see TimeHistory.validity for the whole run)",
                  ValidityWarning, stacklevel=stacklevel + 1)


class AlphaMonitor:
    """Angle of attack of every surface's strips at a state, and the run's validity report.

    Parameters
    ----------
    system : System
    warn : bool
        Issue one :class:`ValidityWarning` the first time the run leaves a range.
    """

    def __init__(self, system, warn: bool = True):
        if not hasattr(getattr(system, "aero", None), "strip_angles") and system.aero is not None:
            # the angles are evaluated in numpy: on the reference of a compiled system
            from ..system.system import ReferenceSystem

            system = ReferenceSystem(system.aircraft, boundary=system.boundary, inertial_axes=system.inertial_axes)
        self.s = system
        self.warn = warn
        self.warned = False
        ac = system.aircraft
        self.names = surface_names(ac)
        am = system.aero.am if system.aero is not None else None
        self.am = am
        airfoils = [s.airfoil for s in ac.aero.surfaces] + [r.airfoil for r in ac.aero.rigid_surfaces]
        self.report = ValidityReport(
            {n: SurfaceValidity(n, *_limits(af)) for n, af in zip(self.names, airfoils)})

    def output_names(self) -> list[str]:
        """The per-surface outputs: ``max_alpha_<surface>_rad``."""
        return [f"max_alpha_{n}_rad" for n in self.names]

    def angles(self, x, u) -> tuple[np.ndarray, np.ndarray]:
        """(strip angles, rigid-surface angles), rad."""
        s = self.s
        if self.am is None:
            return np.zeros(0), np.zeros(0)
        ya, yb = s._element_z(x)
        z = 0.5 * (ya + yb)
        llv = s._llv(x)  # the lifting line's induced flow (w, nu) enters the angles
        a_strip = s.aero.strip_angles(z, u, s._lam(x), s._gst(x), None if llv is None else llv[1:])
        *_, V, W, D = s.layout.split(x)
        a_rigid = s.aero.rigid_angles(V, W, D, u)
        return np.real(a_strip), np.real(a_rigid)

    def __call__(self, t: float, x, u, sideslip_rad: float | None = None) -> dict:
        """Signed angle of largest magnitude per surface at time ``t`` (outputs by name), and
        the report updated (with ``sideslip_rad``, the aircraft's beta, if given)."""
        a_strip, a_rigid = self.angles(x, u)
        n_surf = len(self.s.aircraft.aero.surfaces)
        out = {}
        for i, name in enumerate(self.names):
            if i < n_surf:
                a = a_strip[self.am.strip_surface == i] if self.am is not None else np.zeros(0)
            else:
                a = a_rigid[i - n_surf:i - n_surf + 1]
            rec = self.report.surfaces[name]
            if len(a) == 0:
                out[f"max_alpha_{name}_rad"] = 0.0
                continue
            k = int(np.argmax(np.abs(a)))
            out[f"max_alpha_{name}_rad"] = float(a[k])
            rec.max_abs_alpha_rad = max(rec.max_abs_alpha_rad, float(np.abs(a[k])))
            if rec.first_outside_s is None and (a.min() < rec.low_rad or a.max() > rec.high_rad):
                rec.first_outside_s = float(t)
                self._warn(rec)
        if sideslip_rad is not None and np.isfinite(sideslip_rad):
            r = self.report
            r.max_abs_sideslip_rad = max(r.max_abs_sideslip_rad, abs(float(sideslip_rad)))
            if r.sideslip_first_outside_s is None and abs(sideslip_rad) > SIDESLIP_LIMIT_RAD:
                r.sideslip_first_outside_s = float(t)
                self._warn(None)
        return out

    def _warn(self, rec):
        if not self.warn or self.warned:
            return
        self.warned = True
        warn_left_range(self.s.aircraft.name, self.report, stacklevel=3)


__all__ = ["AlphaMonitor", "SIDESLIP_LIMIT_RAD", "SurfaceValidity", "ValidityReport", "ValidityWarning",
           "engine_report", "report_from_outputs", "surface_names", "validity_limits", "warn_left_range"]
