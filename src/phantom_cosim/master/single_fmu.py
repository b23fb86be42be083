"""One FMU driven step by step, as the master drives each of a system's: for testing a block alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..naming import element_names
from .instances import FmuInstance
from .parameters import variable_value
from .ssp.components import read_component


class SingleFmu:
    """Load, initialize and step one co-simulation FMU; variables addressed by name.

    The FMU goes through the master's own FmuInstance: start values are set where the master
    sets them (after fmi2SetupExperiment, before Initialization Mode). ``fmu`` is fmpy's
    FMU2Slave, for calls of one's own; ``log`` collects the FMU's messages.
    """

    def __init__(self, path, start_values: dict | None = None, start_time: float = 0.0,
                 instance_name: str = "block"):
        path = Path(path)
        self.component = read_component(instance_name, path, path.name)
        self.variables = self.component.variables
        self.instance = FmuInstance(self.component)
        self.fmu = self.instance.fmu
        self.log = self.instance.log
        values = {name: variable_value(self.variables[name], value, f"{instance_name}.{name}")
                  for name, value in (start_values or {}).items()}
        self.instance.initialize(start_time, values)

    def set(self, name: str, value) -> None:
        self.instance.set(self.variables[name], value)

    def set_vector(self, name: str, values) -> None:
        for element, value in zip(element_names(name, len(values)), values):
            self.set(element, value)

    def get(self, name: str):
        return self.instance.get(self.variables[name])

    def get_vector(self, name: str, n: int = 3) -> np.ndarray:
        return np.array([self.get(element) for element in element_names(name, n)])

    def step(self, current_time: float, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=current_time, communicationStepSize=h)

    def close(self) -> None:
        self.instance.close()
