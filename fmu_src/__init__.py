"""The C sources of the compiled engine (``engine/``), of the FMI 2.0 / 3.0 co-simulation
wrappers (``fmi/``) and the headers (``include/``: the public contract fb_engine.h, the standard
FMI headers), shipped as package data.

No Python here: :mod:`flexbeam.engine.build` compiles the engine from this package's
directory and :func:`flexbeam.fmu.build_fmu` builds an aircraft's FMU from it.
"""
