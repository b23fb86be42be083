"""phantom-cosim: co-simulation of the PHANToM haptic interface under Cartesian PID control.

The pure model code is in :mod:`phantom_cosim.model` (numpy only). This module is bundled into
every FMU, so the master's names below are imported only when first used.
"""

__version__ = "0.1.0"

_PUBLIC = {
    "Execution": "execution", "Observer": "execution", "MemoryRecorder": "execution",
    "CsvRecorder": "execution", "ProgressObserver": "execution", "StepTimer": "execution",
    "simulate": "master", "run_system": "master",
    "load_system": "system", "SystemDescriptionError": "system",
    "resolve_parameters": "parameters", "ParameterValueError": "parameters",
    "SimulationResult": "results", "SimulationError": "results", "SimulationInterrupted": "results",
}
__all__ = ["__version__", *_PUBLIC]


def __getattr__(name: str):
    if name not in _PUBLIC:
        raise AttributeError(f"module 'phantom_cosim' has no attribute {name!r}")
    from importlib import import_module

    return getattr(import_module(f".{_PUBLIC[name]}", __name__), name)
