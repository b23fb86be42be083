"""A step-wise execution of an .ssp: initialize, step, observe, override, pace to the clock.

Time runs on the grid t_k = start + k h, with an integer k; ``simulate_until(t)`` may end
between two grid points with one shorter step, and the next step returns to the grid. Each
communication point is exchanged (see :mod:`phantom_cosim.master.exchange`) and then handed to every
observer; the steps of all components follow, from t to the next point.
"""

from __future__ import annotations

import math
import signal
from typing import Callable

import numpy as np
from fmpy.fmi1 import FMICallException

from ..outputs import OutputError
from .connected import ConnectedInstances
from .exchange import Exchange, NonFiniteSignalError
from .grid import GRID_TOLERANCE, check_step, grid_index
from .instances import FmuError, FmuInstance, InstancePool
from .integrator import IntegrationError
from .model_exchange import new_instance
from .observers import Observer
from .pacing import RealTimePacer
from .parameters import (
    ParameterValueError,
    check_range,
    find_parameter,
    fmi_type_of,
    resolve_parameters,
    variable_value,
)
from .results import SimulationError, SimulationInterrupted
from .ssp import System, load_system
from .step_plan import StepPlan
from .stopping import SIGNALS, StopRequest

# Grid steps run by one native call when nothing needs the points as they happen: about 5 ms
# of the PHANToM's Python-free FMUs, so a stop request is seen within that; fewer for a system
# so wide that their rows would pass STRETCH_BYTES.
STRETCH_STEPS = 1000
STRETCH_BYTES = 1 << 22

# What an FMU's failure looks like to the master: a call's status, a failed load or
# instantiation, a non-finite value on its way between FMUs, a Model Exchange FMU that
# cannot be integrated.
FMU_FAILURES = (FMICallException, FmuError, NonFiniteSignalError, IntegrationError)


class ObserverError(RuntimeError):
    """An observer raised while it recorded a point; the cause is its exception."""


class Execution:
    """The system's FMUs instantiated and stepped on demand.

    ``get``/``set`` address any variable as ``component.variable``. ``set`` on an input holds
    that value against its connection until ``release``; on a parameter it needs a tunable one.
    Failures raise SimulationError (a component failed, or a signal became non-finite) and
    SimulationInterrupted (a stop requested with :meth:`request_stop`, by the process's
    signals inside ``SIGNALS.on_signals()``, or a KeyboardInterrupt in the master's code; see
    :mod:`phantom_cosim.master.stopping`); the observers keep what came before.
    With a ``pool``, the FMU instances come from it and go back to it, reset, when the
    execution closes, instead of being instantiated and freed.
    """

    def __init__(self, system: System, values: dict[str, dict[str, object]], step: float | None = None,
                 start_time: float | None = None, real_time: float | None = None,
                 timing: dict | None = None, owns_system: bool = False, pool: InstancePool | None = None):
        self.system = system
        self.values = values
        self.start_time = system.start_time if start_time is None else float(start_time)
        self.step_size = system.step if step is None else float(step)
        check_step(self.step_size)
        self.pacer = RealTimePacer(real_time, self._requested_stop) if real_time is not None else None
        self._timing = timing
        self._owns_system = owns_system
        self._pool = pool
        self._final_log: list[str] | None = None  # the log as it was when the execution closed
        # Column layout: time, then every output of every component, in SSD order.
        outputs = [(name, v) for name, c in system.components.items() for v in c.exchanged("output")]
        self.names = ["time"] + [f"{name}.{v.name}" for name, v in outputs]
        self.types = ["Real"] + [v.type for _, v in outputs]
        self._column_of = {(name, v.name): i + 1 for i, (name, v) in enumerate(outputs)}
        self.signals = np.zeros(len(outputs))
        # The values of outputs a double cannot hold, by their position in signals: Strings (NaN
        # there) and 64-bit integers (rounded there).
        self.exact: dict[int, object] = {i: "" if v.type == "String" else 0 for i, (_, v) in enumerate(outputs)
                                         if fmi_type_of(v).beyond_double}
        self.signals[[i for i, (_, v) in enumerate(outputs) if v.type == "String"]] = math.nan
        self.observers: list[Observer] = []
        self.instances: dict[str, FmuInstance] = {}
        self.exchanges: list[Exchange] = []
        self._connected: ConnectedInstances | None = None  # the instances and exchanges, once instantiated
        self._connected_key: tuple | None = None  # the pool's key of this system's connected instances
        self._exchange_plan: list[tuple[str, Callable[[], None]]] = []  # (component, call) per point
        self.step_plan: StepPlan | None = None  # the same calls made natively, when they can be
        self._grid_index = 0
        self._time = self.start_time
        self._current = "?"  # the component being called, for error messages
        self._held: dict[tuple[str, str], object] = {}
        self._stretch_rows = np.empty((max(1, min(STRETCH_STEPS, STRETCH_BYTES // (8 * len(self.names)))),
                                       len(self.names)))
        self.error: str | None = None
        self.stop = StopRequest()  # this execution's own; SIGNALS is the process's
        self._closed = False
        self.initialized = False

    @classmethod
    def from_ssp(cls, path, parameters: dict[str, object] | None = None, step: float | None = None,
                 start_time: float | None = None, real_time: float | None = None,
                 fmus: dict | None = None) -> Execution:
        """An execution of an .ssp: read and checked with its parameters, not yet initialized.

        Args:
            path (str | os.PathLike): the ``.ssp`` file.
            parameters: ``component.variable`` overrides, after the .ssv bindings.
            step: the communication step (s); default the SSD's.
            start_time: the start (s); default the SSD's DefaultExperiment.
            real_time: paces the steps to the wall clock at this factor of real time.
            fmus: a component to an FMU file that replaces its FMU.
        """
        system = load_system(path, fmus)
        try:
            values = resolve_parameters(system, parameters)
            return cls(system, values, step, start_time, real_time, owns_system=True)
        except BaseException:
            system.close()
            raise

    # -- state ------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._time

    @property
    def log(self) -> list[str]:
        if self._final_log is not None:
            return self._final_log
        return [message for name in self.system.order if name in self.instances
                for message in self.instances[name].log]

    def add_observer(self, observer: Observer) -> Observer:
        if self.initialized:
            raise RuntimeError("observers are added before initialize()")
        if observer.output_path is not None:
            target = observer.output_path.resolve()
            other = next((o for o in self.observers if o.output_path is not None and o.output_path.resolve() == target),
                         None)
            if other is not None:
                raise ValueError(f"{type(observer).__name__} would write {observer.output_path}, which "
                                 f"{type(other).__name__} of this execution writes already")
        self.observers.append(observer)
        return observer

    # -- running ----------------------------------------------------------------------------
    def initialize(self) -> None:
        """Instantiate and initialize every FMU, then exchange and record the start point."""
        if self.initialized:
            raise RuntimeError("the execution is already initialized")
        self.initialized = True
        for observer in self.observers:
            observer.start(self)
        with SIGNALS.honoured():
            self._guard(self._instantiate)
        if self.pacer is not None:
            self.pacer.begin(self._time)

    def _instantiate(self) -> None:
        kept = None
        if self._pool is not None and self._timing is None and not self.exact:
            self._connected_key = self._pool.connected_key(self.system)
            kept = self._connected = self._pool.take_connected(self._connected_key)
        if kept is not None:  # the signals the kept exchanges move, as a new execution's start
            self.signals = kept.signals
            self.signals[:] = 0.0
        for name in self.system.order:
            self._current = name
            component = self.system.components[name]
            if kept is not None:
                self.instances[name] = kept.instances[name]
                self.instances[name].component = component
            else:
                self.instances[name] = (self._pool.take(component) if self._pool else None) or new_instance(component)
            self.instances[name].initialize(self.start_time, self.values[name])
        if kept is None:
            self._connected = ConnectedInstances(self.system, self.instances, self._column_of, self.signals,
                                                 self._timing, self.exact)
        self.exchanges = self._connected.exchanges
        self._exchange_plan = self._connected.exchange_plan
        self.step_plan = self._connected.step_plan
        self._exchange_and_record()

    def _to_grid_index(self, last: int) -> None:
        """Along the grid to point ``last``: stretches of native steps where they can run, one
        step at a time otherwise."""
        while self._grid_index < last:
            if self._stretch_possible():
                self._guard(self._run_stretch, min(last - self._grid_index, len(self._stretch_rows)))
            else:
                self._guard(self._step_to, self.start_time + self.step_size * (self._grid_index + 1), True)

    def _stretch_possible(self) -> bool:
        return (self.step_plan is not None and not self._held and self.pacer is None and not self.exact
                and not any(observer.live for observer in self.observers)
                and self._time == self.start_time + self.step_size * self._grid_index)

    def _run_stretch(self, n: int) -> None:
        rows = self._stretch_rows[:n]
        done, failure, reached = self.step_plan.run_grid(self.start_time, self.step_size, self._grid_index, rows)
        if done:
            self._grid_index += done
            self._time = float(rows[done - 1, 0])
            for observer in self.observers:
                self._tell(observer.record_points, rows[:done])
        if failure is not None:
            if reached:  # the step was taken; the exchange at its end failed
                self._grid_index += 1
                self._time = self.start_time + self.step_size * self._grid_index
            self._current, error = failure
            raise error

    def step(self, n: int = 1) -> None:
        """Advance n steps along the grid."""
        self._require_running()
        with SIGNALS.honoured():
            self._to_grid_index(self._grid_index + n)

    def simulate_until(self, t: float) -> None:
        """Advance to time t: along the grid, then one shorter step if t lies between points."""
        self._require_running()
        t = float(t)
        if not (math.isfinite(t) and t >= self._time):
            raise ParameterValueError(f"time {t!r} s must be finite and not before the current time "
                                      f"{self._time!r} s")
        with SIGNALS.honoured():
            self._to_grid_index(grid_index(self.start_time, t, self.step_size))
            if t - self._time > GRID_TOLERANCE * self.step_size:
                self._guard(self._step_to, t, False)
            if self.pacer is not None and not self.pacer.wait_until(self._time, step_start=False):
                self._fail_interrupted(self._requested_stop())

    def _step_to(self, next_time: float, on_grid: bool) -> None:
        t = self._time
        if self.pacer is not None and not self.pacer.wait_until(t):
            return  # stopped while waiting: the guard raises SimulationInterrupted
        h = next_time - t
        if self.step_plan is not None:
            failure = self.step_plan.step(t, h)
            if failure is not None:
                self._current, error = failure
                raise error
        else:
            for exchange in self.exchanges:
                self._current = exchange.name
                exchange.step(t, h)
        self._time = next_time
        if on_grid:
            self._grid_index += 1
        self._exchange_and_record()

    def _exchange_and_record(self) -> None:
        if self.step_plan is not None and not self._held:
            failure = self.step_plan.exchange()
            if failure is not None:
                self._current, error = failure
                raise error
        else:
            for self._current, action in self._exchange_plan:
                action()
        for observer in self.observers:
            self._tell(observer.record, self._time, self.signals)

    def _tell(self, record, *points) -> None:
        """An observer's record call; its failure an ObserverError (an OutputError as it is)."""
        try:
            record(*points)
        except OutputError:
            raise
        except Exception as error:
            raise ObserverError(f"observer {type(record.__self__).__name__} failed at t = {self._time:.6g} s: "
                                f"{type(error).__name__}: {error}") from error

    def request_stop(self, signum: int = signal.SIGINT) -> None:
        """Stop at the next step boundary (SimulationInterrupted there); safe from another
        thread, an observer or a signal handler."""
        self.stop.request(signum)

    def _requested_stop(self) -> int:
        return self.stop.signum or SIGNALS.signum

    def _guard(self, action, *args) -> None:
        """Run one action; turn a failure of an FMU, an observer or an output into
        SimulationError, a signal into SimulationInterrupted. Anything else is a fault of the
        master itself: it propagates as it is, with its traceback."""
        if self._requested_stop():
            self._fail_interrupted(self._requested_stop())
        try:
            action(*args)
        except KeyboardInterrupt:
            self._fail_interrupted(self._requested_stop() or signal.SIGINT)
        except OutputError as error:
            self.error = f"at t = {self._time:.6g} s: {error}"
            raise SimulationError(self.error) from None
        except ObserverError as error:
            self.error = str(error)
            raise SimulationError(self.error) from error.__cause__
        except FMU_FAILURES as error:
            if self._requested_stop():  # a signal inside an FMU's own Python code failed its call
                self._fail_interrupted(self._requested_stop())
            instance = self.instances.get(self._current)
            if instance is not None:
                instance.status = max(instance.status, getattr(error, "status", 0) or 0)
            log = "; ".join(m for m in (instance.log if instance else []) if m)
            detail = f" (FMU log: {log})" if log else ""
            self.error = f"{self._current} at t = {self._time:.6g} s: {error}{detail}"
            raise SimulationError(self.error) from error
        except Exception as error:
            self.error = f"the master failed at t = {self._time:.6g} s: {type(error).__name__}: {error}"
            raise
        if self._requested_stop():
            self._fail_interrupted(self._requested_stop())

    def _fail_interrupted(self, signum: int):
        name = "" if signum == signal.SIGINT else f" by {signal.Signals(signum).name}"
        self.error = f"interrupted{name} at t = {self._time:.6g} s"
        raise SimulationInterrupted(self.error, signum=signum)

    def _require_running(self) -> None:
        if not self.initialized:
            raise RuntimeError("call initialize() first")
        if self.error is not None:
            raise RuntimeError(f"the execution stopped: {self.error}")
        if self._closed:
            raise RuntimeError("the execution is closed")

    # -- values and overrides ---------------------------------------------------------------
    def _variable(self, name: str):
        component_name, _, variable_name = name.partition(".")
        component = self.system.components.get(component_name)
        if component is None or component.resolve(variable_name) not in component.variables:
            if component is None:
                find_parameter(self.system, name)  # raises with the closest component
            raise ParameterValueError(f"{component_name} has no variable {variable_name!r}")
        variable = component.variables[component.resolve(variable_name)]
        if not variable.exchanged:
            raise ParameterValueError(f"{name} is a {variable.fmi_type} variable, which the master does not get or set")
        return component, variable

    def _array(self, name: str) -> list[str] | None:
        """The element names of ``name`` if it names a whole vector or matrix (``plant.q``)."""
        component_name, _, variable_name = name.partition(".")
        component = self.system.components.get(component_name)
        if component is None or variable_name in component.variables:
            return None
        return [f"{component_name}.{v.name}" for v in component.array(variable_name)] or None

    def get(self, name: str):
        """The current value of any variable, ``component.variable``; of a whole vector or
        matrix (``plant.q``, ``planner.waypoints``) a list of its elements in order (row-major)."""
        self._require_running()
        elements = self._array(name)
        if elements is not None:
            return [self.get(element) for element in elements]
        component, variable = self._variable(name)
        return self.instances[component.name].get(variable)

    def set(self, name: str, value) -> None:
        """Between steps: hold an input at ``value`` (until :meth:`release`), or change a tunable
        parameter; a whole vector or matrix takes a sequence of its elements' values."""
        self._require_running()
        elements = self._array(name)
        if elements is not None:
            values = list(np.ravel(value))
            if len(values) != len(elements):
                raise ParameterValueError(f"{name} has {len(elements)} elements, {len(values)} values given")
            for element, element_value in zip(elements, values):
                self.set(element, element_value)
            return
        component, variable = self._variable(name)
        value = variable_value(variable, value, name)
        if variable.causality == "input":
            if isinstance(value, float) and not math.isfinite(value):
                raise ParameterValueError(f"{name} = {value!r} is not finite")
            held = self._exchange(component.name).connected_input(variable.name)
            if held is not None:
                write, position = held
                write.held[position] = value
            self._held[(component.name, variable.name)] = value
        elif variable.causality == "parameter" and variable.variability == "tunable":
            check_range(component, variable, value)
        else:
            kind = variable.variability if variable.causality == "parameter" else variable.causality
            raise ParameterValueError(
                f"{name} is {'an' if kind[0] in 'aeiou' else 'a'} {kind} "
                f"{'parameter' if variable.causality == 'parameter' else 'variable'}: only inputs and "
                f"tunable parameters can be set during a run")
        self.instances[component.name].set(variable, value)

    def release(self, name: str) -> None:
        """End an override: the input takes its connection's value again, at once; an input
        with no connection takes the value it had before any override (its binding in the
        .ssp's parameter sets, or its start value). A whole vector's elements are released together."""
        self._require_running()
        elements = self._array(name)
        if elements is not None:
            for element in elements:
                self.release(element)
            return
        component, variable = self._variable(name)
        if self._held.pop((component.name, variable.name), None) is None:
            raise ParameterValueError(f"{name} is not overridden")
        held = self._exchange(component.name).connected_input(variable.name)
        if held is not None:
            write, position = held
            del write.held[position]
            write.send()  # the connection's value (transformed) at once
        else:
            before = self.values[component.name].get(variable.name, variable.start)
            self.instances[component.name].set(variable, variable_value(variable, before, name))

    @property
    def overrides(self) -> dict[str, object]:
        return {f"{c}.{v}": value for (c, v), value in self._held.items()}

    def _exchange(self, component: str) -> Exchange:
        return next(e for e in self.exchanges if e.name == component)

    # -- closing ----------------------------------------------------------------------------
    def close(self) -> None:
        """Free every FMU, tell the observers, and remove the unzipped system if it is ours."""
        if self._closed:
            return
        self._closed = True
        try:
            for observer in self.observers:
                observer.finish(self, self.error)
        finally:
            self._final_log = self.log
            if self._pool is not None and self._connected is not None and self._connected.reusable:
                self._pool.give_connected(self._connected_key, self._connected)
            else:
                for name in self.system.order:
                    if name in self.instances:
                        if self._pool is not None:
                            self._pool.give(self.instances[name])
                        else:
                            self.instances[name].close()
            if self._owns_system:
                self.system.close()

    def __enter__(self) -> Execution:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
