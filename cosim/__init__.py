"""Co-simulation master: JSBSim's atmosphere and winds driving the flexbeam aircraft FMU.

* :mod:`cosim.atmosphere` -- :class:`~cosim.atmosphere.JSBSimAtmosphere`, JSBSim with frozen
  equations of motion as a density / temperature / speed of sound / wind source, with optional
  MIL-F-8785C turbulence (:class:`~cosim.atmosphere.Turbulence`) and electric motor + propeller
  propulsion (``cosim/jsbsim/engine``).
* :mod:`cosim.scenario` -- scenario files (TOML, strict keys).
* :mod:`cosim.checks` -- the scenario's names checked against the FMU's signals.
* :mod:`cosim.coupler` -- :class:`~cosim.coupler.Coupler`, the inputs of each macro step.
* :mod:`cosim.recording` -- :class:`~cosim.recording.Recording` (CSV, plot).
* :mod:`cosim.master` -- :func:`~cosim.master.run`, Gauss-Seidel macro steps over an
  :class:`~flexbeam.fmu.fmu_slave.FMUSlave`; :func:`~cosim.master.cost_ratio`.
* ``python -m cosim run SCENARIO [--out CSV] [--plot PNG]``.
"""
