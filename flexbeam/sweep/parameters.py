"""The parameter kinds of a sweep: :class:`Parameter` and the :data:`PARAMETERS` registry."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..errors import ConfigError
from ..model.aircraft import PYTHON_SOURCE, Aircraft
from .fuselage import scale_fuselage_length, set_fuselage_mass
from .modifiers import apply_moments, scale_stiffness, scale_tail_area, set_airspeed, spread_payload
from .options import OPTIONS_KEY


@dataclass(frozen=True)
class Parameter:
    """A kind of sweep parameter.

    Attributes
    ----------
    name : str
        The ``parameter`` of a sweep file.
    unit : str
        Unit of the values ("-" for factors and fractions).
    description : str
    modify : callable
        ``(Aircraft, value, options) -> Aircraft``, a pure function.
    options : tuple of str
        Allowed keys of ``[sweep.options]``.
    same_system : bool
        True if the variants differ only in the flight condition, so that one System serves a
        whole chunk and each trim restarts from the previous case.
    """

    name: str
    unit: str
    description: str
    modify: Callable[[Aircraft, float, dict], Aircraft]
    options: tuple[str, ...] = ()
    same_system: bool = False

    def apply(self, aircraft: Aircraft, value: float, options: dict | None = None,
              source: str | None = None) -> Aircraft:
        """The validated variant of ``aircraft`` for ``value``.

        Parameters
        ----------
        aircraft : Aircraft
        value : float
        options : dict, optional
            Checked against :attr:`options`.
        source : str, optional
            Sweep file to name in errors about the options or the value.

        Returns
        -------
        Aircraft

        Raises
        ------
        ConfigError
        """
        options = options or {}
        for k in options:
            if k not in self.options:
                allowed = ", ".join(self.options) or "none"
                raise ConfigError(f"unknown option {k!r} of parameter {self.name!r}; allowed options are "
                                  f"{allowed}", source=source, key=f"{OPTIONS_KEY}.{k}")
        try:
            return self.modify(aircraft, value, options).validate()
        except ConfigError as err:
            if source is not None and err.source in (None, PYTHON_SOURCE) and (err.key or "").startswith("sweep"):
                raise err.with_source(source) from None
            raise


PARAMETERS: dict[str, Parameter] = {p.name: p for p in (
    Parameter("airspeed", "m/s", "trim airspeed", set_airspeed, (), same_system=True),
    Parameter("payload_spread", "-", "payload spread about the centre node (0: concentrated, 1: even)",
              spread_payload, ("names", "member", "centre")),
    Parameter("applied_moment", "N m", "opposite follower moments at two nodes", apply_moments,
              ("axis", "member", "nodes")),
    Parameter("stiffness_scale", "-", "stiffness factor", scale_stiffness, ("members",)),
    Parameter("tail_area", "-", "tail chord (area) as a fraction of the file's", scale_tail_area, ("member",)),
    Parameter("fuselage_mass", "index", "fuselage mass distribution (index into distributions)",
              set_fuselage_mass, ("distributions", "member")),
    Parameter("fuselage_length", "m", "fuselage element length", scale_fuselage_length, ("member", "about")),
)}
