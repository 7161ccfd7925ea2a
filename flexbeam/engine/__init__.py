"""The compiled time-domain engine (C99, ``fmu_src/engine``) and its Python binding.

The C sources are compiled on first use into a shared library cached per source hash (see
:mod:`flexbeam.engine.build`); they need a C compiler and nothing beyond libc and libm.

Modules: :mod:`~flexbeam.engine.data` (the whole model data image of a System and its start
state, written from :mod:`~flexbeam.engine.model_data`, :mod:`~flexbeam.engine.aero_data` and
:mod:`~flexbeam.engine.output_data` through :mod:`~flexbeam.engine.datafile`),
:mod:`~flexbeam.engine.native` (ctypes binding of ``fb_engine.h``: ``NativeEngine`` and the
``NativeStepper`` that ``flexbeam.timedomain.integrate.Stepper`` returns by default),
:mod:`~flexbeam.engine.simulation` (``flexbeam.simulate(engine="native")``); bindings of the
pieces for their tests: :mod:`~flexbeam.engine.model`, :mod:`~flexbeam.engine.outputs`,
:mod:`~flexbeam.engine.march`.
"""
