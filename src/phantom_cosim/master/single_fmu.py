"""One FMU driven step by step through fmpy's FMU2Slave API: for testing a block alone."""

from __future__ import annotations

import numpy as np
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from ..cache import unpacked
from ..naming import element_names
from .instances import get_typed, log_callbacks, release_log, set_typed


class SingleFmu:
    """Load, initialise and step one co-simulation FMU; variables addressed by name."""

    def __init__(self, path, start_values: dict | None = None, start_time: float = 0.0,
                 instance_name: str = "block"):
        self.description = read_model_description(path)
        self.variables = {v.name: v for v in self.description.modelVariables}
        self.fmu = FMU2Slave(guid=self.description.guid, unzipDirectory=str(unpacked(path)),
                             modelIdentifier=self.description.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.log: list[str] = []  # the FMU's messages (warnings), kept out of the terminal
        self._log_key, callbacks = log_callbacks(instance_name, self.log)
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        for name, value in (start_values or {}).items():
            self.set(name, value)
        self.fmu.exitInitializationMode()

    def set(self, name: str, value) -> None:
        variable = self.variables[name]
        set_typed(self.fmu, variable.type, variable.valueReference, value)

    def set_vector(self, name: str, values) -> None:
        for element, value in zip(element_names(name, len(values)), values):
            self.set(element, value)

    def get(self, name: str):
        variable = self.variables[name]
        return get_typed(self.fmu, variable.type, variable.valueReference)

    def get_vector(self, name: str, n: int = 3) -> np.ndarray:
        return np.array([self.get(element) for element in element_names(name, n)])

    def step(self, current_time: float, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=current_time, communicationStepSize=h)

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        release_log(self._log_key)
