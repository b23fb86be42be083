"""One-call runs of an .ssp with the Gauss-Seidel master, built on the step-wise Execution.

Unlike ``fmpy.ssp.simulation.simulate_ssp`` the master applies the parameter bindings (.ssv)
and the DefaultExperiment, checks the wiring before anything is instantiated, evaluates the
components in data-flow order (so a direct-feedthrough controller acts on the plant's state
at t and the plant integrates that command over [t, t+h]), counts steps with an integer and
stamps each result row with the time its values hold.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Callable

from .execution import Execution
from .grid import check_grid
from .isolated import IsolatedExecution
from .observers import CsvRecorder, MemoryRecorder, Observer, ProgressObserver
from .parameters import ParameterValueError, resolve_parameters
from .results import SimulationError, SimulationInterrupted, SimulationResult
from .ssp import System, load_system

if TYPE_CHECKING:
    from .instances import InstancePool


def simulate(ssp, stop_time: float | None = None, step: float | None = None,
             parameters: dict[str, object] | None = None, start_time: float | None = None,
             progress: Callable[[float], None] | None = None, real_time: float | None = None,
             output_interval: float | None = None, results_file=None, keep_rows: bool = True,
             observers: tuple[Observer, ...] = (), fmus: dict | None = None) -> SimulationResult:
    """Run the .ssp with the Gauss-Seidel master; returns every output at every step.

    Args:
        ssp (str | os.PathLike): the ``.ssp`` file.
        stop_time: the end of the run (s); default the SSD's DefaultExperiment.
        step: the communication step (s); default the SSD's.
        parameters: ``component.variable`` to a value, applied after the .ssv bindings and
            checked against the variable's type and range (``{"controller.Kp[3]": 40.0}``).
        start_time: the start of the run (s); default the SSD's DefaultExperiment.
        progress: called with the time reached, as the run goes.
        real_time: paces the steps to the wall clock at this factor of real time (0.001 to 1000).
        output_interval: records every k-th point; a whole number of steps (s).
        results_file (str | os.PathLike | None): streams the rows to this CSV file as they come.
        keep_rows: false keeps no row in memory, so memory does not grow with the duration
            (``observers`` see every point, to compute what is needed on the way).
        observers: each sees every communication point (see :class:`Observer`).
        fmus: a component to an FMU file that replaces its FMU (see ``load_system``).

    Returns:
        The rows of ``time`` and every output, the parameters set and the FMUs' log.

    Raises:
        SimulationError: a component failed, a signal became non-finite or an output could
            not be written; it carries the rows kept so far.
        SimulationInterrupted: Ctrl-C, SIGTERM or SIGHUP (inside ``SIGNALS.on_signals()``) or
            a requested stop; it carries them too.
        ParameterValueError: a parameter is unknown, of the wrong type or outside its range.
        SystemDescriptionError: the .ssp cannot be read or does not hold together.
    """
    with load_system(ssp, fmus) as system:
        values = resolve_parameters(system, parameters)
        return run_system(system, values, stop_time, step, start_time, progress, real_time=real_time,
                          output_interval=output_interval, results_file=results_file, keep_rows=keep_rows,
                          observers=observers)


def output_stride(output_interval: float | None, step: float) -> int:
    """Steps between recorded points: ``output_interval`` must be a whole number of steps."""
    if output_interval is None:
        return 1
    stride = round(output_interval / step)
    if not (math.isfinite(output_interval) and stride >= 1 and abs(stride * step - output_interval) <= 1e-9 * step):
        raise ParameterValueError(f"output interval {output_interval!r} s must be a whole number of steps of "
                                  f"{step!r} s")
    return stride


def run_system(system: System, values: dict[str, dict[str, object]], stop_time=None, step=None,
               start_time=None, progress=None, timing: dict | None = None, real_time: float | None = None,
               observers: tuple[Observer, ...] = (), output_interval: float | None = None, results_file=None,
               keep_rows: bool = True, pool: InstancePool | None = None,
               call_timeout: float | None = None) -> SimulationResult:
    """Run a loaded system with resolved parameter values (see :func:`simulate`).

    ``timing``, when given, accumulates the seconds spent in each FMU's doStep and in the
    FMUs' get/set calls (for the benchmark); ``observers`` see every point as well; ``pool``
    lends the FMU instances and takes them back, reset, for the next run. With a
    ``call_timeout`` the FMUs run in a child process (:mod:`phantom_cosim.master.isolated`; not
    with ``timing`` or ``pool``): a crash there, or a call that takes longer, fails the run.
    """
    execution = (Execution(system, values, step, start_time, real_time, timing, pool=pool) if call_timeout is None
                 else IsolatedExecution(system, values, step, start_time, real_time, call_timeout))
    stop = system.stop_time if stop_time is None else float(stop_time)
    check_grid(execution.start_time, stop, execution.step_size)
    stride = output_stride(output_interval, execution.step_size)
    recorder = execution.add_observer(MemoryRecorder(every=stride if keep_rows else 0))
    if results_file is not None:
        execution.add_observer(CsvRecorder(results_file, every=stride))
    for observer in observers:
        execution.add_observer(observer)
    if progress is not None:
        execution.add_observer(ProgressObserver(progress))

    def result_of(error: str | None) -> SimulationResult:
        result = recorder.result(error)
        result.stop_time = stop
        result.real_time = execution.pacer.statistics() if execution.pacer is not None else None
        return result

    try:
        with execution:
            execution.initialize()
            execution.simulate_until(stop)
    except (SimulationError, SimulationInterrupted) as failure:
        failure.result = result_of(str(failure))
        raise
    return result_of(None)
