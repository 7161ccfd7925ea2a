"""The compiled engine (C99, ``fmu_src``) and its one binding: the model in production.

The C sources are compiled on first use into a shared library cached per source hash
(:mod:`flexbeam.engine.build`); they need a C compiler and nothing beyond libc and libm.
:mod:`~flexbeam.engine.binding` loads it once, declares every C function and parses the C
headers' constants.  On it: :mod:`~flexbeam.engine.system` (:class:`flexbeam.System`, the
aircraft's residual and Jacobians evaluated by the engine's :mod:`~flexbeam.engine.model`),
:mod:`~flexbeam.engine.outputs` (output signals and shape recovery), :mod:`~flexbeam.engine.trim`
(the trim solver) and :mod:`~flexbeam.engine.native` (the engine: one aircraft, its march, named
inputs and outputs, the validity record).  The data the engine reads are written by
:mod:`~flexbeam.engine.data` (the whole image of a System and its start state) from
:mod:`~flexbeam.engine.model_data`, :mod:`~flexbeam.engine.aero_data`,
:mod:`~flexbeam.engine.output_data` and :mod:`~flexbeam.engine.trim_data`, through
:mod:`~flexbeam.engine.datafile`.  The analyses (:mod:`flexbeam.analysis`) and the time domain
(:mod:`flexbeam.timedomain`) build on this package; it imports neither.
"""
