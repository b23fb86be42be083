"""phantom-cosim: co-simulation of the PHANToM haptic interface under Cartesian PID control.

The pure model code is in :mod:`phantom_cosim.model` (numpy only). This module is bundled into
every FMU, so the master's names below are imported only when first used.
"""

__version__ = "0.1.0"

_PUBLIC = {
    "Execution": "master.execution", "Observer": "master.observers", "MemoryRecorder": "master.observers",
    "CsvRecorder": "master.observers", "ProgressObserver": "master.observers", "StepTimer": "master.observers",
    "simulate": "master.run", "run_system": "master.run",
    "load_system": "master.ssp", "SystemDescriptionError": "master.ssp",
    "resolve_parameters": "master.parameters", "ParameterValueError": "master.parameters",
    "SimulationResult": "master.results", "SimulationError": "master.results",
    "SimulationInterrupted": "master.results",
}
__all__ = ["__version__", *_PUBLIC]


def __getattr__(name: str):
    if name not in _PUBLIC:
        raise AttributeError(f"module 'phantom_cosim' has no attribute {name!r}")
    from importlib import import_module

    return getattr(import_module(f".{_PUBLIC[name]}", __name__), name)
