"""Campaign descriptions: :class:`CampaignSpec` and the reader of campaign files,
:func:`load_campaign` (the schema is in :mod:`flexbeam.campaign`)."""
from __future__ import annotations

import hashlib
import itertools
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..errors import ConfigError
from ..io.tomlcheck import Table, read_toml, suggest
from ..model.aircraft import Aircraft
from .atmosphere import isa_density
from .gusts import gradient_lengths

GUST_DIRECTIONS = {"up": (0.0, 0.0, 1.0), "down": (0.0, 0.0, -1.0), "left": (0.0, 1.0, 0.0),
                   "right": (0.0, -1.0, 0.0)}
SPECTRA = ("von_karman", "dryden")
_TOP = ("campaign", "mass_cases", "conditions", "gusts", "turbulence", "linear_models", "loads", "maneuvers")
_CAMPAIGN = ("name", "description", "aircraft")
_MASS = ("name", "aircraft", "point_masses_kg")
_CONDITIONS = ("airspeed_m_s", "altitude_m", "density_kg_m3", "flight_path_angle_rad")
_GUSTS = ("gradient_lengths_m", "count", "U_ref_m_s", "F_g", "equivalent_airspeed", "amplitude_m_s",
          "directions", "dt_s", "settle_s")
_TURB = ("spectra", "scale_length_m", "frequency_min_rad_s", "frequency_max_rad_s", "n_frequencies",
         "monte_carlo")
_MC = ("duration_s", "dt_s", "intensity_m_s", "discard_s", "seed")
_LINEAR = ("save", "inputs", "n_modes")
_LOADS = ("members", "signals")
_MANEUVERS = ("load_factors", "bank_angles_rad", "zero_sideslip_turns", "checked_pitch", "maneuvering_speed_m_s",
              "checked_pitch_omega_rad_s", "rolls_rad", "roll_duration_s", "dt_s")


@dataclass(frozen=True)
class MassCase:
    """One mass case: an aircraft (a file, with point masses set).

    Attributes
    ----------
    name : str
    aircraft : Aircraft
    fingerprint : str
        sha256 of the aircraft file and the point masses (what the results depend on).
    """

    name: str
    aircraft: Aircraft = field(repr=False)
    fingerprint: str = ""


@dataclass(frozen=True)
class Condition:
    """A flight condition.

    Attributes
    ----------
    airspeed_m_s : float
        True airspeed.
    density_kg_m3 : float
    altitude_m : float or None
        Geometric altitude when the density came from the standard atmosphere.
    flight_path_angle_rad : float
    """

    airspeed_m_s: float
    density_kg_m3: float
    altitude_m: float | None = None
    flight_path_angle_rad: float = 0.0

    @property
    def label(self) -> str:
        """Short text naming the condition (used in case ids)."""
        where = f"h{self.altitude_m:g}" if self.altitude_m is not None else f"rho{self.density_kg_m3:g}"
        g = f"_g{self.flight_path_angle_rad:g}" if self.flight_path_angle_rad else ""
        return f"V{self.airspeed_m_s:g}_{where}{g}"

    def to_json(self) -> dict:
        """The condition as a JSON object."""
        return {"airspeed_m_s": self.airspeed_m_s, "density_kg_m3": self.density_kg_m3,
                "altitude_m": self.altitude_m, "flight_path_angle_rad": self.flight_path_angle_rad}


@dataclass(frozen=True)
class GustSpec:
    """The discrete gusts of every condition.

    Attributes
    ----------
    gradient_lengths_m : tuple of float
        H (the gust is 2 H long).
    U_ref_m_s, F_g : float or None
        U_ds = U_ref F_g (H / 107)^(1/6); None with a fixed ``amplitude_m_s``.
    equivalent_airspeed : bool
        U_ref is an equivalent airspeed (converted to true at the condition's density).
    amplitude_m_s : float or None
        Fixed U_ds for every H (instead of the formula).
    directions : tuple of str
        Of :data:`GUST_DIRECTIONS`.
    dt_s : float
        Time step of the march.
    settle_s : float
        Simulated time after the gust has left the aircraft.
    """

    gradient_lengths_m: tuple
    U_ref_m_s: float | None
    F_g: float | None
    equivalent_airspeed: bool
    amplitude_m_s: float | None
    directions: tuple
    dt_s: float = 0.02
    settle_s: float = 2.0


@dataclass(frozen=True)
class TurbulenceSpec:
    """Continuous turbulence: spectra through the linear model, optional Monte Carlo run.

    Attributes
    ----------
    spectra : tuple of str
    scale_length_m : float
        L of the spectra (MIL-HDBK-1797: 762 m (2500 ft) at high altitude).
    frequency_min_rad_s, frequency_max_rad_s : float
        The integration range.
    n_frequencies : int
        Log-spaced points (plus points clustered at every lightly damped pole).
    monte_carlo : dict or None
        ``duration_s``, ``dt_s``, ``intensity_m_s``, ``discard_s``, ``seed`` of a Dryden
        time-domain run through the nonlinear march, or None.
    """

    spectra: tuple = SPECTRA
    scale_length_m: float = 762.0
    frequency_min_rad_s: float = 1e-3
    frequency_max_rad_s: float = 100.0
    n_frequencies: int = 400
    monte_carlo: dict | None = None


@dataclass(frozen=True)
class ManeuverSpec:
    """The maneuver load cases of every condition (:mod:`flexbeam.campaign.maneuvers`).

    Attributes
    ----------
    load_factors : tuple of float or "cs25"
        Symmetric pull-ups and push-overs (the instant at the bottom); "cs25": CS-25.337's
        positive and negative limits from the aircraft's weight.
    bank_angles_rad : tuple of float
        Steady turns (coordinated, or at zero sideslip with ``zero_sideslip_turns``).
    zero_sideslip_turns : bool
    checked_pitch : bool
        CS-25.331(c)(2)'s nose-up (to the positive limit) and nose-down (to 0 g) checked
        maneuvers, in time.
    maneuvering_speed_m_s : float or None
        V_A of the rule's lowest control frequency pi V / (2 V_A) (default: the lowest airspeed of
        the conditions).
    omega_rad_s : float or None
        The control frequency (default: the short period's undamped natural frequency).
    rolls_rad : tuple of float
        Roll-axis steps from level flight and from a pull-up at 2/3 of the positive limit.
    roll_duration_s, dt_s : float
    members : list of str or None
        (the campaign's monitored members, carried into every case)
    """

    load_factors: object = "cs25"
    bank_angles_rad: tuple = ()
    zero_sideslip_turns: bool = False
    checked_pitch: bool = False
    maneuvering_speed_m_s: float | None = None
    omega_rad_s: float | None = None
    rolls_rad: tuple = ()
    roll_duration_s: float = 3.0
    dt_s: float = 0.01
    members: list | None = None


@dataclass(frozen=True, eq=False)
class CampaignSpec:
    """A loads and models campaign.

    Attributes
    ----------
    name, description, source : str
    mass_cases : tuple of MassCase
    conditions : tuple of Condition
    gusts : GustSpec or None
    turbulence : TurbulenceSpec or None
    linear_models : bool
        Save a linear model per condition (trim and stability are always recorded).
    linear_inputs : tuple of str or None
        Inputs of the saved models (default: controls, thrust, the three winds).
    n_modes : int
        Roots recorded per condition.
    members : tuple of str or None
        Members whose default loads are monitored (None: every member).
    signals : tuple of str or None
        The monitored loads (None: the defaults of ``members``).
    maneuvers : ManeuverSpec or None
    """

    name: str
    mass_cases: tuple
    conditions: tuple
    gusts: GustSpec | None = None
    maneuvers: ManeuverSpec | None = None
    turbulence: TurbulenceSpec | None = None
    linear_models: bool = True
    linear_inputs: tuple | None = None
    n_modes: int = 8
    members: tuple | None = None
    signals: tuple | None = None
    source: str = "<python>"
    description: str = ""

    def cases(self) -> list:
        """Every case of the campaign (see :func:`flexbeam.campaign.cases.expand`)."""
        from .cases import expand

        return expand(self)


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _aircraft_path(t, key: str, source: str) -> Path:
    rel = t.string(key)
    p = Path(rel) if Path(rel).is_absolute() else Path(source).resolve().parent / rel
    if not p.is_file():
        raise t.error(f"aircraft file {str(p)!r} not found", key,
                      hint="give the path of the aircraft TOML file relative to the campaign file")
    return p


def _with_point_masses(aircraft: Aircraft, masses: dict, t, key: str) -> Aircraft:
    names = [pm.name for pm in aircraft.point_masses]
    for n, v in masses.items():
        if n not in names:
            raise t.error(f"no point mass named {n!r} in {aircraft.source}", key,
                          hint=suggest(n, names, f"point masses are {', '.join(names) or 'none'}"))
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise t.error(f"the mass of {n!r} must be a positive number of kg, got {v!r}", key)
    pms = tuple(replace(pm, mass=float(masses[pm.name])) if pm.name in masses else pm
                for pm in aircraft.point_masses)
    return replace(aircraft, point_masses=pms).validate()


def _numbers(t, key: str, positive: bool = True) -> list[float]:
    raw = t.raw(key)
    vals = raw if isinstance(raw, list) else [raw]
    out = []
    for v in vals:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise t.error(f"expected a number or an array of numbers, got {raw!r}", key)
        if positive and not v > 0:
            raise t.error(f"values must be positive, got {v!r}", key)
        out.append(float(v))
    if not out:
        raise t.error("the array is empty", key, hint="give at least one value")
    return out


def load_campaign(path: str | os.PathLike) -> CampaignSpec:
    """Read a campaign file (TOML) and check it.

    Parameters
    ----------
    path : str or path-like
        Paths inside it are relative to it.

    Returns
    -------
    CampaignSpec

    Raises
    ------
    ConfigError
        Naming the file and the key at fault (unknown keys with the nearest valid key
        suggested, bad values, missing aircraft files); errors inside an aircraft file name
        that file.
    """
    from ..model.config import load_aircraft

    source = str(path)
    top = Table(read_toml(path), "", str(path), _TOP)
    c = top.table("campaign", _CAMPAIGN)
    ac_path = _aircraft_path(c, "aircraft", source)
    base_sha = _sha(ac_path)
    mass_cases = []
    for mt in top.tables("mass_cases", _MASS):
        name = mt.string("name")
        p = _aircraft_path(mt, "aircraft", source) if "aircraft" in mt else ac_path
        ac = load_aircraft(p)
        masses = mt.raw("point_masses_kg", {})
        if not isinstance(masses, dict):
            raise mt.error(f"expected a table of name = kg, got {masses!r}", "point_masses_kg",
                           hint="write point_masses_kg = { payload = 10.0 }")
        ac = _with_point_masses(ac, masses, mt, "point_masses_kg")
        fp = hashlib.sha256((_sha(p) + repr(sorted(masses.items()))).encode()).hexdigest()
        if any(m.name == name for m in mass_cases):
            raise mt.error(f"duplicate mass case name {name!r}", "name")
        mass_cases.append(MassCase(name, ac, fp))
    if not mass_cases:
        mass_cases.append(MassCase("nominal", load_aircraft(ac_path), base_sha))
    flight = mass_cases[0].aircraft.flight

    ct = top.table("conditions", _CONDITIONS)
    speeds = _numbers(ct, "airspeed_m_s")
    if "altitude_m" in ct and "density_kg_m3" in ct:
        raise ct.error("give either altitude_m or density_kg_m3, not both", "density_kg_m3")
    if "altitude_m" in ct:
        alts = _numbers(ct, "altitude_m", positive=False)
        for a in alts:
            try:
                isa_density(a)
            except ValueError as exc:
                raise ct.error(str(exc), "altitude_m") from None
        places = [(isa_density(a), a) for a in alts]
    elif "density_kg_m3" in ct:
        places = [(r, None) for r in _numbers(ct, "density_kg_m3")]
    else:
        places = [(float(flight.density), None)]
    gamma = ct.number("flight_path_angle_rad", float(flight.flight_path_angle))
    conditions = tuple(Condition(v, rho, alt, gamma) for (rho, alt), v in itertools.product(places, speeds))

    gusts = _read_gusts(top.table("gusts", _GUSTS)) if "gusts" in top else None
    turb = _read_turbulence(top.table("turbulence", _TURB)) if "turbulence" in top else None
    lin = top.table("linear_models", _LINEAR) if "linear_models" in top else None
    save = lin.boolean("save", True) if lin is not None else True
    lin_inputs = tuple(lin.raw("inputs")) if lin is not None and "inputs" in lin else None
    if lin_inputs is not None and not all(isinstance(s, str) for s in lin_inputs):
        raise lin.error(f"expected an array of signal names, got {list(lin_inputs)!r}", "inputs")
    n_modes = lin.integer("n_modes", 8) if lin is not None else 8
    if not 1 <= n_modes <= 60:
        raise lin.error(f"n_modes must be in 1..60, got {n_modes}", "n_modes")
    members = signals = None
    if "loads" in top:
        lt = top.table("loads", _LOADS)
        members = _strings(lt, "members") if "members" in lt else None
        signals = _strings(lt, "signals") if "signals" in lt else None
    maneuvers = _read_maneuvers(top.table("maneuvers", _MANEUVERS), members) if "maneuvers" in top else None
    spec = CampaignSpec(name=c.string("name"), description=c.string("description", ""), source=source,
                        mass_cases=tuple(mass_cases), conditions=conditions, gusts=gusts, turbulence=turb,
                        linear_models=save, linear_inputs=lin_inputs, n_modes=n_modes, members=members,
                        signals=signals, maneuvers=maneuvers)
    _check_loads(spec)
    if gusts is None and turb is None and not save and maneuvers is None:
        raise top.error("the campaign has nothing to do", "gusts",
                        hint="add [gusts], [maneuvers], [turbulence] or [linear_models] save = true")
    return spec


def _strings(t, key: str) -> tuple:
    raw = t.raw(key)
    if not isinstance(raw, list) or not raw or not all(isinstance(s, str) for s in raw):
        raise t.error(f"expected a non-empty array of strings, got {raw!r}", key)
    return tuple(raw)


def _read_gusts(g) -> GustSpec:
    if "gradient_lengths_m" in g and "count" in g:
        raise g.error("give either gradient_lengths_m or count, not both", "count")
    if "count" in g:
        n = g.integer("count")
        if not 1 <= n <= 200:
            raise g.error(f"count must be in 1..200, got {n}", "count")
        H = tuple(gradient_lengths(n))
    elif "gradient_lengths_m" in g:
        H = tuple(_numbers(g, "gradient_lengths_m"))
    else:
        raise g.error("missing gradient_lengths_m (or count)", "gradient_lengths_m",
                      hint="e.g. gradient_lengths_m = [9.0, 50.0, 107.0] or count = 10 (9 to 107 m)")
    fixed = "amplitude_m_s" in g
    if fixed and ("U_ref_m_s" in g or "F_g" in g):
        raise g.error("give either amplitude_m_s or U_ref_m_s and F_g, not both", "amplitude_m_s")
    if not fixed and not ("U_ref_m_s" in g and "F_g" in g):
        raise g.error("missing U_ref_m_s and F_g (or a fixed amplitude_m_s)",
                      "F_g" if "U_ref_m_s" in g else "U_ref_m_s",
                      hint="U_ds = U_ref F_g (H / 107 m)^(1/6), CS-25.341(a)")
    amp = g.number("amplitude_m_s") if fixed else None
    U_ref = None if fixed else g.number("U_ref_m_s")
    F_g = None if fixed else g.number("F_g")
    for k, v in (("amplitude_m_s", amp), ("U_ref_m_s", U_ref)):
        if v is not None and not v > 0:
            raise g.error(f"{k} must be positive, got {v!r}", k)
    if F_g is not None and not 0 < F_g <= 1:
        raise g.error(f"F_g must be in (0, 1], got {F_g!r}", "F_g")
    dirs = _strings(g, "directions") if "directions" in g else ("up", "down")
    for d in dirs:
        if d not in GUST_DIRECTIONS:
            raise g.error(f"unknown gust direction {d!r}; directions are {', '.join(GUST_DIRECTIONS)}",
                          "directions", hint=suggest(d, GUST_DIRECTIONS, "choose among them"))
    dt, settle = g.number("dt_s", 0.02), g.number("settle_s", 2.0)
    if not dt > 0:
        raise g.error(f"dt_s must be positive, got {dt!r}", "dt_s")
    if not settle >= 0:
        raise g.error(f"settle_s must be >= 0, got {settle!r}", "settle_s")
    return GustSpec(H, U_ref, F_g, g.boolean("equivalent_airspeed", True), amp, tuple(dirs), dt, settle)


def _read_maneuvers(m, members) -> ManeuverSpec:
    raw = m.raw("load_factors", "cs25")
    if raw == "cs25":
        factors = "cs25"
    else:
        factors = tuple(_numbers(m, "load_factors", positive=False))
        for n in factors:
            if not -3.0 <= n <= 10.0 or n == 1.0:
                raise m.error(f"load factors must be within -3..10 and not 1 (level flight), got {n!r}", "load_factors",
                              hint='e.g. load_factors = [2.5, 0.0, -1.0], or "cs25" for CS-25.337\'s limits')
    banks = tuple(_numbers(m, "bank_angles_rad", positive=False)) if "bank_angles_rad" in m else ()
    rolls = tuple(_numbers(m, "rolls_rad", positive=False)) if "rolls_rad" in m else ()
    for k, vals in (("bank_angles_rad", banks), ("rolls_rad", rolls)):
        for v in vals:
            if not 0 < abs(v) < 1.4:
                raise m.error(f"{k} must be non-zero angles in rad within +-1.4, got {v!r}", k,
                              hint="angles are radians: 30 deg is 0.5236")
    va = m.number("maneuvering_speed_m_s", None) if "maneuvering_speed_m_s" in m else None
    om = m.number("checked_pitch_omega_rad_s", None) if "checked_pitch_omega_rad_s" in m else None
    dur, dt = m.number("roll_duration_s", 3.0), m.number("dt_s", 0.01)
    for k, v in (("maneuvering_speed_m_s", va), ("checked_pitch_omega_rad_s", om), ("roll_duration_s", dur),
                 ("dt_s", dt)):
        if v is not None and not v > 0:
            raise m.error(f"{k} must be positive, got {v!r}", k)
    return ManeuverSpec(load_factors=factors, bank_angles_rad=banks,
                        zero_sideslip_turns=m.boolean("zero_sideslip_turns", False),
                        checked_pitch=m.boolean("checked_pitch", False), maneuvering_speed_m_s=va, omega_rad_s=om,
                        rolls_rad=rolls, roll_duration_s=dur, dt_s=dt,
                        members=list(members) if members is not None else None)


def _read_turbulence(t) -> TurbulenceSpec:
    spectra = _strings(t, "spectra") if "spectra" in t else SPECTRA
    for s in spectra:
        if s not in SPECTRA:
            raise t.error(f"unknown spectrum {s!r}; spectra are {', '.join(SPECTRA)}", "spectra",
                          hint=suggest(s, SPECTRA, "choose among them"))
    L = t.number("scale_length_m", 762.0)
    lo, hi = t.number("frequency_min_rad_s", 1e-3), t.number("frequency_max_rad_s", 100.0)
    n = t.integer("n_frequencies", 400)
    if not L > 0:
        raise t.error(f"scale_length_m must be positive, got {L!r}", "scale_length_m")
    if not 0 < lo < hi:
        raise t.error(f"need 0 < frequency_min_rad_s < frequency_max_rad_s, got {lo!r}, {hi!r}",
                      "frequency_max_rad_s")
    if not 20 <= n <= 20000:
        raise t.error(f"n_frequencies must be in 20..20000, got {n}", "n_frequencies")
    mc = None
    if "monte_carlo" in t:
        m = t.table("monte_carlo", _MC)
        mc = {"duration_s": m.number("duration_s"), "dt_s": m.number("dt_s", 0.02),
              "intensity_m_s": m.number("intensity_m_s", 0.1), "seed": m.integer("seed", 1)}
        mc["discard_s"] = m.number("discard_s", 0.1 * mc["duration_s"])
        for k in ("duration_s", "dt_s", "intensity_m_s"):
            if not mc[k] > 0:
                raise m.error(f"{k} must be positive, got {mc[k]!r}", k)
        if not 0 <= mc["discard_s"] < mc["duration_s"]:
            raise m.error("discard_s must be in [0, duration_s)", "discard_s")
    return TurbulenceSpec(tuple(spectra), L, lo, hi, n, mc)


def _check_loads(spec: CampaignSpec) -> None:
    """Every monitored load and linear-model input exists on every mass case (cheap: no solve)."""
    from ..engine.system import System
    from .loads import default_load_names, load_table

    for mc in spec.mass_cases:
        system = System(mc.aircraft, inertial_axes=True)
        members = list(system.mesh.member_nodes)
        if spec.members is not None:
            for m in spec.members:
                if m not in members:
                    raise ConfigError(f"no member named {m!r} in {mc.aircraft.source}", source=spec.source,
                                      key="loads.members", hint=suggest(m, members, f"members are {members}"))
        names = spec.signals if spec.signals is not None else default_load_names(system, spec.members)
        try:
            load_table(system, names)
        except KeyError as exc:
            raise ConfigError(str(exc.args[0]), source=spec.source, key="loads.signals") from None
        if spec.linear_inputs is not None:
            from ..system.signals import input_signals

            valid = [d["name"] for d in input_signals(system, system.default_inputs())] + ["thrust_N"]
            for k in spec.linear_inputs:
                if k not in valid:
                    raise ConfigError(f"unknown input {k!r}; inputs are {', '.join(valid)}", source=spec.source,
                                      key="linear_models.inputs", hint=suggest(k, valid, "choose among them"))
