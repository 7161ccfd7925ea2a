"""One FMI 2.0 co-simulation slave wrapper (fmpy) for every master of the project.

:class:`FMUSlave` extracts an FMU (or takes an extracted one), instantiates it with a logger that
keeps every message, and gives name-based access to its variables.  The co-simulation master
(:mod:`cosim.master`), the FMU identification (:mod:`flexbeam.linear.fmu_linear`), the FMU cost
measurement (:func:`flexbeam.fmu.fmu_step_ratio`) and the tests drive FMUs through it.
Needs the ``fmu`` extra (fmpy).
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np


class FMUSlave:
    """An instantiated FMI 2.0 co-simulation FMU with name-based access and its log kept.

    Parameters
    ----------
    fmu_path : str or Path
        The ``.fmu`` file, or a directory it was extracted to (kept on :meth:`close`).
    instance_name : str
    md : fmpy.model_description.ModelDescription, optional
        Its model description, when already read.

    Attributes
    ----------
    md : ModelDescription
    variables : dict of str -> ModelVariable
    vr : dict of str -> int
        Value reference by name.
    inputs, outputs, parameters : list of str
        Names by causality, in the model description's order.
    log : list of (int, str)
        Every message the FMU logged: (FMI status, text).
    unzipped : Path
        The extracted FMU's folder.
    log_categories : list of str
        The log category of each message of ``log`` (e.g. ``logStatusWarning``).
    time_s : float
        Communication point the slave is at (advanced by :meth:`do_step`).
    fmu : fmpy.fmi2.FMU2Slave
        The raw instance, for calls not wrapped here.
    """

    def __init__(self, fmu_path, instance_name: str = "flexbeam", md=None):
        from fmpy import calloc, extract, free, read_model_description
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

        path = Path(fmu_path)
        self.md = md if md is not None else read_model_description(str(path))
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.vr = {n: v.valueReference for n, v in self.variables.items()}
        by = {c: [v.name for v in self.md.modelVariables if v.causality == c] for c in ("input", "output", "parameter")}
        self.inputs, self.outputs, self.parameters = by["input"], by["output"], by["parameter"]
        self.log: list = []
        self.log_categories: list = []  # the category of each message of log
        self.time_s = 0.0

        def logger(env, instance, status, category, message):
            self.log.append((int(status), message.decode("utf-8", "replace")))
            self.log_categories.append(category.decode("utf-8", "replace") if category else "")

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks = cb  # the ctypes callbacks must outlive the instance
        self._owned_dir = None if path.is_dir() else extract(str(path))
        unzipped = str(path) if path.is_dir() else self._owned_dir
        self.unzipped = Path(unzipped)
        try:
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipped,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
            self.fmu.instantiate(callbacks=cb, loggingOn=True)
        except BaseException:
            self._remove_dir()
            raise
        self._live = True

    # ------------------------------------------------------------------ set-up
    def set_parameters(self, parameters: dict) -> None:
        """Set parameters (Boolean or Real, by the model description's type) before initialisation.

        Parameters
        ----------
        parameters : dict of str -> value
        """
        for k, v in parameters.items():
            if self.variables[k].type == "Boolean":
                self.fmu.setBoolean([self.vr[k]], [bool(v)])
            else:
                self.fmu.setReal([self.vr[k]], [float(v)])

    def initialize(self, parameters: dict | None = None, start_time: float = 0.0) -> None:
        """Set ``parameters``, set up the experiment at ``start_time`` and initialise.

        Parameters
        ----------
        parameters : dict, optional
        start_time : float
            s.
        """
        self.set_parameters(parameters or {})
        self.fmu.setupExperiment(startTime=float(start_time))
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.time_s = float(start_time)

    # ------------------------------------------------------------------ values
    def get(self, names) -> np.ndarray:
        """Real values of the variables ``names``.

        Parameters
        ----------
        names : list of str

        Returns
        -------
        ndarray
        """
        return np.array(self.fmu.getReal([self.vr[n] for n in names]))

    def validity_limits(self) -> dict:
        """The ranges of angle of attack the FMU's validity monitoring uses, from its model data.

        Returns
        -------
        dict
            Per surface name (the ``max_alpha_<surface>_rad`` outputs): ``(low_rad, high_rad,
            bound)`` as :func:`flexbeam.timedomain.validity.validity_limits`; empty for an FMU without
            aerodynamics or built before the monitoring.
        """
        from ..engine import datafile

        f = self.unzipped / "resources" / "flexbeam_model.fbd"
        d = datafile.read(f) if f.is_file() else {}
        if "out.n_surfaces" not in d:
            return {}
        names = bytes(np.asarray(d["out.surface_names"], np.uint8)).decode("ascii").split("\0")[:-1]
        bound = {0: "the attached range alpha_stall_rad (no stall model)", 1: "its airfoil table's range"}
        return {n: (float(lo), float(hi), bound[int(b)])
                for n, lo, hi, b in zip(names, d["out.alpha_low"], d["out.alpha_high"], d["out.alpha_bound"])}

    def value(self, name: str) -> float:
        """Real value of one variable.

        Parameters
        ----------
        name : str

        Returns
        -------
        float
        """
        return float(self.fmu.getReal([self.vr[name]])[0])

    def port(self, names) -> "RealPort":
        """A fixed list of Real variables read or written with one FMI call on preallocated arrays.

        Parameters
        ----------
        names : list of str

        Returns
        -------
        RealPort
        """
        return RealPort(self, names)

    def set(self, **values) -> None:
        """Set Real variables by name (inputs, or parameters before initialisation).

        Parameters
        ----------
        **values : float
        """
        if values:
            self.fmu.setReal([self.vr[k] for k in values], [float(v) for v in values.values()])

    # ------------------------------------------------------------------ stepping
    def do_step(self, t: float, h: float) -> None:
        """``doStep(t, h)``; on success the slave is at ``t + h``.

        Parameters
        ----------
        t, h : float
            Communication point and step, s.

        Raises
        ------
        fmpy.fmi1.FMICallException
            When the FMU returns discard, error or fatal (its reason is in :attr:`log`).
        """
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        self.time_s = t + h

    def step(self, h: float) -> None:
        """One communication step of ``h`` from the current communication point.

        Parameters
        ----------
        h : float
            s.
        """
        self.do_step(self.time_s, h)

    def save_state(self, state=None):
        """``fmi2GetFMUstate``: the FMU's state, written into ``state`` when given (the FMI 2.0
        update in place: no allocation) or into a new one.

        Parameters
        ----------
        state : fmpy.fmi2.fmi2FMUstate, optional
            A state this slave returned before and that was not freed.

        Returns
        -------
        fmpy.fmi2.fmi2FMUstate
            Free it with ``self.fmu.freeFMUState`` when done.
        """
        if state is None:
            return self.fmu.getFMUState()
        import ctypes

        self.fmu.fmi2GetFMUstate(self.fmu.component, ctypes.byref(state))
        return state

    def messages(self, last: int | None = None) -> list[str]:
        """The text of the logged messages (the ``last`` ones only, if given).

        Parameters
        ----------
        last : int, optional

        Returns
        -------
        list of str
        """
        msgs = [m for _, m in self.log]
        return msgs[-last:] if last else msgs

    # ------------------------------------------------------------------ end
    def _remove_dir(self):
        if self._owned_dir is not None:
            shutil.rmtree(self._owned_dir, ignore_errors=True)
            self._owned_dir = None

    def close(self) -> None:
        """Terminate and free the instance, remove the extraction it made (idempotent)."""
        if not getattr(self, "_live", False):
            self._remove_dir()
            return
        self._live = False
        try:
            try:
                self.fmu.terminate()
            finally:
                self.fmu.freeInstance()
        except Exception:  # noqa: BLE001 - an instance in error may refuse terminate; free it anyway
            pass
        finally:
            self._remove_dir()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


class RealPort:
    """Some Real variables of a :class:`FMUSlave` read or written with one ``fmi2GetReal`` /
    ``fmi2SetReal`` call on arrays allocated once (a master's per-step I/O without per-call
    lists or conversions).

    Parameters
    ----------
    slave : FMUSlave
    names : list of str

    Attributes
    ----------
    names : list of str
    values : ndarray
        The buffer :meth:`read` fills and :meth:`write` sends (overwritten by each call).
    """

    def __init__(self, slave: FMUSlave, names):
        import ctypes

        from fmpy.fmi2 import fmi2Real, fmi2ValueReference

        self.names = list(names)
        self._n = len(self.names)
        self._vr = (fmi2ValueReference * self._n)(*[slave.vr[n] for n in self.names])
        self.values = np.zeros(self._n)
        self._ptr = self.values.ctypes.data_as(ctypes.POINTER(fmi2Real))
        fmu = slave.fmu
        self._comp, self._get, self._set = fmu.component, fmu.fmi2GetReal, fmu.fmi2SetReal

    def read(self) -> np.ndarray:
        """The variables' values now (the :attr:`values` buffer itself: copy it to keep it).

        Returns
        -------
        ndarray

        Raises
        ------
        fmpy.fmi1.FMICallException
            When the FMU refuses.
        """
        self._get(self._comp, self._vr, self._n, self._ptr)
        return self.values

    def write(self, values) -> None:
        """Set the variables to ``values`` (in :attr:`names` order).

        Parameters
        ----------
        values : array_like of float

        Raises
        ------
        fmpy.fmi1.FMICallException
            When the FMU refuses.
        """
        self.values[:] = values
        self._set(self._comp, self._vr, self._n, self._ptr)
