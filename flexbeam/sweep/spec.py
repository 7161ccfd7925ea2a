"""Sweep descriptions: :class:`SweepSpec` and the reader of sweep files, :func:`load_sweep`.

The file schema is described in :mod:`flexbeam.sweep`.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..model.aircraft import PYTHON_SOURCE, Aircraft
from .options import VALUES_KEY
from .parameters import PARAMETERS, Parameter


@dataclass(frozen=True, eq=False)
class SweepSpec:
    """A parameter sweep: a base aircraft, a parameter kind, its values and options.

    Attributes
    ----------
    name : str
    parameter : str
        A key of :data:`PARAMETERS`.
    values : tuple of float
    aircraft : Aircraft
        The base aircraft, with the sweep's flight-condition overrides applied to its
        ``flight``.
    options : dict
        Options of the parameter kind.
    n_modes : int
        Roots kept per case (those nearest the origin).
    source : str
        The sweep file, or "<python>".
    description : str
    """

    name: str
    parameter: str
    values: tuple
    aircraft: Aircraft
    options: dict = field(default_factory=dict)
    n_modes: int = 6
    source: str = PYTHON_SOURCE
    description: str = ""

    @property
    def kind(self) -> Parameter:
        """The :class:`Parameter` of this sweep."""
        try:
            return PARAMETERS[self.parameter]
        except KeyError:
            raise ConfigError(f"unknown parameter {self.parameter!r}; parameters are {', '.join(PARAMETERS)}",
                              source=self.source, key="sweep.parameter") from None

    def variant(self, value: float) -> Aircraft:
        """The validated aircraft of one case.

        Parameters
        ----------
        value : float

        Returns
        -------
        Aircraft
        """
        return self.kind.apply(self.aircraft, value, self.options, self.source)

    def check(self) -> "SweepSpec":
        """Build every variant once (cheap, no solution) so bad values fail early; return self.

        Raises
        ------
        ConfigError
            Naming the sweep file and key (``sweep.values``, ``sweep.options.KEY`` ...).
        """
        if not self.values:
            raise ConfigError("the sweep has no values", source=self.source, key=VALUES_KEY)
        if not (isinstance(self.n_modes, int) and 1 <= self.n_modes <= 30):
            raise ConfigError(f"n_modes must be an integer in 1..30, got {self.n_modes!r}", source=self.source,
                              key="sweep.n_modes")
        for v in self.values:
            if not np.isfinite(v):
                raise ConfigError(f"values must be finite, got {v!r}", source=self.source, key=VALUES_KEY)
            self.variant(v)
        return self


_SWEEP_KEYS = ("name", "description", "aircraft", "parameter", "values", "start", "stop", "count", "n_modes",
               "airspeed_m_s", "density_kg_m3", "flight_path_angle_rad", "options")


def load_sweep(path: str | os.PathLike) -> SweepSpec:
    """Read a sweep description (TOML) and check it.

    Parameters
    ----------
    path : str or path-like
        The sweep file (see :mod:`flexbeam.sweep` for its keys).  ``aircraft`` is relative
        to it.

    Returns
    -------
    SweepSpec

    Raises
    ------
    ConfigError
        Naming the file and the key at fault: unknown keys, an unknown parameter or option,
        a missing aircraft file, bad values.  Errors inside the aircraft file name that file.
    """
    from ..io.tomlcheck import Table, read_toml, suggest
    from ..model.config import load_aircraft

    source = str(path)
    top = Table(read_toml(path), "", source, ("sweep",))
    t = top.table("sweep", _SWEEP_KEYS)
    name = t.string("name")
    parameter = t.string("parameter")
    if parameter not in PARAMETERS:
        raise t.error(f"unknown parameter {parameter!r}; parameters are {', '.join(PARAMETERS)}", "parameter",
                      hint=suggest(parameter, PARAMETERS, "choose one of them"))
    kind = PARAMETERS[parameter]
    if "values" in t:
        for k in ("start", "stop", "count"):
            if k in t:
                raise t.error("give either values or start, stop and count, not both", k)
        values = tuple(float(v) for v in t.array("values", (None,), what="an array of numbers"))
        if not values:
            raise t.error("values is empty", "values", hint="give at least one value")
    else:
        missing = [k for k in ("start", "stop", "count") if k not in t]
        if missing:
            raise t.error(f"missing {', '.join(missing)}: give values = [...] or start, stop and count",
                          "values" if len(missing) == 3 else missing[0])
        count = t.integer("count")
        if count < 1:
            raise t.error(f"count must be at least 1, got {count}", "count")
        values = tuple(float(v) for v in np.linspace(t.number("start"), t.number("stop"), count))
    n_modes = t.integer("n_modes", 6)
    if not 1 <= n_modes <= 30:
        raise t.error(f"n_modes must be in 1..30, got {n_modes}", "n_modes")
    ac_rel = t.string("aircraft")
    ac_path = Path(ac_rel) if Path(ac_rel).is_absolute() else Path(source).resolve().parent / ac_rel
    if not ac_path.is_file():
        raise t.error(f"aircraft file {str(ac_path)!r} not found", "aircraft",
                      hint="give the path of the aircraft TOML file relative to the sweep file")
    aircraft = load_aircraft(ac_path)
    flight = aircraft.flight
    over = {}
    for key, attr in (("airspeed_m_s", "airspeed"), ("density_kg_m3", "density"),
                      ("flight_path_angle_rad", "flight_path_angle")):
        if key in t:
            if kind.name == "airspeed" and attr == "airspeed":
                raise t.error("airspeed_m_s conflicts with parameter = 'airspeed'", key,
                              hint="remove it: the swept values are the airspeeds")
            val = t.number(key)
            if attr != "flight_path_angle" and not val > 0:
                raise t.error(f"{key} must be positive, got {val!r}", key)
            over[attr] = val
    if over:
        aircraft = replace(aircraft, flight=replace(flight, **over))
    options = t.table("options", None).data if "options" in t else {}
    spec = SweepSpec(name=name, parameter=parameter, values=values, aircraft=aircraft, options=dict(options),
                     n_modes=n_modes, source=source, description=t.string("description", ""))
    return spec.check()
