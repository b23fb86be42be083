"""One-call runs of an .ssp with the Gauss-Seidel master, built on the step-wise Execution.

Unlike ``fmpy.ssp.simulation.simulate_ssp`` the master applies the parameter bindings (.ssv)
and the DefaultExperiment, checks the wiring before anything is instantiated, evaluates the
components in data-flow order (so a direct-feedthrough controller acts on the plant's state
at t and the plant integrates that command over [t, t+h]), counts steps with an integer and
stamps each result row with the time its values hold.
"""

from __future__ import annotations

import math
from typing import Callable

from .execution import Execution, MemoryRecorder, Observer, ProgressObserver
from .parameters import ParameterValueError, resolve_parameters
from .results import SimulationError, SimulationInterrupted, SimulationResult
from .system import System, load_system


def simulate(ssp, stop_time: float | None = None, step: float | None = None,
             parameters: dict[str, object] | None = None, start_time: float | None = None,
             progress: Callable[[float], None] | None = None, real_time: float | None = None
             ) -> SimulationResult:
    """Run the .ssp with the Gauss-Seidel master; returns every output at every step.

    ``parameters`` maps ``component.variable`` to a value, applied after the .ssv bindings.
    Times default to the SSD's DefaultExperiment; ``real_time`` paces the steps to the wall
    clock at that factor. Raises SimulationError, carrying the rows computed so far, when a
    component fails or a signal becomes non-finite, and SimulationInterrupted, carrying them
    too, on Ctrl-C.
    """
    with load_system(ssp) as system:
        values = resolve_parameters(system, parameters)
        return run_system(system, values, stop_time, step, start_time, progress, real_time=real_time)


def run_system(system: System, values: dict[str, dict[str, object]], stop_time=None, step=None,
               start_time=None, progress=None, timing: dict | None = None, real_time: float | None = None,
               observers: tuple[Observer, ...] = ()) -> SimulationResult:
    """Run a loaded system with resolved parameter values (see :func:`simulate`).

    ``timing``, when given, accumulates the seconds spent in each FMU's doStep and in the
    FMUs' get/set calls (for the benchmark); ``observers`` see every point as well.
    """
    execution = Execution(system, values, step, start_time, real_time, timing)
    stop = system.stop_time if stop_time is None else float(stop_time)
    if not (math.isfinite(stop) and stop > execution.start_time):
        raise ParameterValueError(f"stop time {stop!r} s must be finite and after the start time "
                                  f"{execution.start_time!r} s")
    recorder = execution.add_observer(MemoryRecorder())
    for observer in observers:
        execution.add_observer(observer)
    if progress is not None:
        execution.add_observer(ProgressObserver(progress))
    try:
        with execution:
            execution.initialize()
            execution.simulate_until(stop)
    except (SimulationError, SimulationInterrupted) as failure:
        failure.result = recorder.result(str(failure))
        failure.result.stop_time = stop
        raise
    result = recorder.result()
    result.stop_time = stop
    result.real_time = execution.pacer.statistics() if execution.pacer is not None else None
    return result
