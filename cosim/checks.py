"""Checks of a co-simulation scenario against the FMU it drives, before any step is taken.

Every name a scenario uses (commands, controller inputs and outputs, recorded signals) must be
a signal of the FMU (:mod:`flexbeam.system.signals` names); a mismatch is a
:class:`~flexbeam.errors.ConfigError` naming the scenario key and listing the valid names.
"""
from __future__ import annotations

from dataclasses import dataclass

from flexbeam.errors import ConfigError

from .scenario import Scenario


@dataclass(frozen=True)
class Ports:
    """The FMU's signals as the master sees them.

    Attributes
    ----------
    outputs, inputs : tuple of str
        Every FMU output and input.
    thrust_inputs : tuple of str
        ``thrust_<engine>_N`` inputs.
    controls : tuple of str
        Control inputs (``<control>_rad``).
    """

    outputs: tuple
    inputs: tuple
    thrust_inputs: tuple
    controls: tuple

    @classmethod
    def of(cls, outputs, inputs) -> "Ports":
        """Sort the FMU's inputs into thrusts, controls and the atmosphere's.

        Parameters
        ----------
        outputs, inputs : list of str

        Returns
        -------
        Ports
        """
        thrust = tuple(n for n in inputs if n.startswith("thrust_"))
        controls = tuple(n for n in inputs if n not in thrust and n != "density_kg_m3" and not n.startswith("wind_"))
        return cls(tuple(outputs), tuple(inputs), thrust, controls)


def check_scenario(sc: Scenario, ports: Ports, jsbsim_propulsion: bool) -> None:
    """Refuse a scenario whose names do not fit the FMU, or whose controllers cannot act.

    Parameters
    ----------
    sc : Scenario
    ports : Ports
    jsbsim_propulsion : bool
        Whether JSBSim's engines give the thrust (then no controller may command it).

    Raises
    ------
    ConfigError
        Naming the scenario key, with the valid names.
    """
    controls = list(ports.controls)
    for name in sc.commands:
        if name not in controls and name not in ("thrust_N", "throttle"):
            raise ConfigError(f"the FMU has no control input '{name}'", source=sc.source, key=f"commands.{name}",
                              hint="controls: " + ", ".join(controls + ["thrust_N", "throttle"]))
    for i, spec in enumerate(sc.controllers):
        for n in spec.inputs:
            if n not in ports.outputs:
                raise ConfigError(f"the FMU has no output '{n}'", source=sc.source, key=f"controllers[{i}].input",
                                  hint="outputs: " + ", ".join(ports.outputs))
        for n in spec.outputs:
            if n in ports.thrust_inputs and jsbsim_propulsion:
                raise ConfigError(f"with propulsion = 'jsbsim' the thrust '{n}' comes from JSBSim's engines and "
                                  "cannot be commanded by a controller", source=sc.source,
                                  key=f"controllers[{i}].output",
                                  hint="use propulsion = 'fixed' for a thrust-commanding controller")
            if n == "throttle" and not jsbsim_propulsion and sc.max_thrust_N is None:
                raise ConfigError("a controller commanding the throttle needs propulsion = 'jsbsim' or "
                                  "commands.max_thrust_N", source=sc.source, key=f"controllers[{i}].output")
            if n not in controls and n not in ports.thrust_inputs and n != "throttle":
                raise ConfigError(f"the FMU has no control input '{n}'", source=sc.source,
                                  key=f"controllers[{i}].output",
                                  hint="controls: " + ", ".join(controls + list(ports.thrust_inputs) + ["throttle"]))
    if sc.record is not None:
        known = set(ports.outputs) | set(ports.inputs) | {"throttle"}
        bad = [n for n in sc.record if n not in known]
        if bad:
            raise ConfigError(f"the FMU has no signal(s) {bad}", source=sc.source, key="scenario.record",
                              hint="outputs: " + ", ".join(ports.outputs) + "; inputs: " + ", ".join(ports.inputs))
