"""An FMI 3.0 co-simulation instance through fmpy with name-based access and its log kept: the
FMI 3.0 counterpart of :class:`flexbeam.fmu.fmu_slave.FMUSlave` for the tests."""
from __future__ import annotations

from pathlib import Path

import numpy as np


class FMU3Instance:
    """Instantiate the FMI 3.0 FMU extracted at ``unzipped`` (logging on, every message kept)."""

    def __init__(self, unzipped, instance_name: str = "flexbeam"):
        from fmpy import read_model_description
        from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback

        self.md = read_model_description(str(unzipped))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        by = {c: [v.name for v in self.md.modelVariables if v.causality == c] for c in ("input", "output", "parameter")}
        self.inputs, self.outputs, self.parameters = by["input"], by["output"], by["parameter"]
        self.log: list = []
        self.log_categories: list = []
        self.time_s = 0.0

        def logger(env, status, category, message):
            self.log.append((int(status), message.decode("utf-8", "replace")))
            self.log_categories.append(category.decode("utf-8", "replace") if category else "")

        self._cb = fmi3LogMessageCallback(logger)
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=str(Path(unzipped)),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.fmu.instantiate(loggingOn=True, logMessage=logger)
        self._live = True

    def initialize(self, parameters: dict | None = None, start_time: float = 0.0):
        if parameters:
            self.set(**parameters)
        self.fmu.enterInitializationMode(startTime=start_time)
        self.fmu.exitInitializationMode()
        self.time_s = start_time

    def get(self, names) -> np.ndarray:
        return np.array(self.fmu.getFloat64([self.vr[n] for n in names]))

    def value(self, name: str) -> float:
        return float(self.get([name])[0])

    def set(self, **values):
        if values:
            self.fmu.setFloat64([self.vr[k] for k in values], [float(v) for v in values.values()])

    def step(self, h: float):
        out = self.fmu.doStep(self.time_s, h)
        self.time_s += h
        return out

    def messages(self):
        return [m for _, m in self.log]

    def close(self):
        if self._live:
            self._live = False
            try:
                self.fmu.terminate()
            except Exception:  # noqa: BLE001 - an instance in error refuses terminate; free it anyway
                pass
            self.fmu.freeInstance()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
