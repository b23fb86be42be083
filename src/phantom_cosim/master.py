"""A Gauss-Seidel co-simulation master for an .ssp, built on fmpy's SSP parser and FMU API.

Unlike ``fmpy.ssp.simulation.simulate_ssp`` it applies the parameter bindings (.ssv) and
the DefaultExperiment, checks the wiring before anything is instantiated, evaluates the
components in data-flow order (so a direct-feedthrough controller acts on the plant's state
at t and the plant integrates that command over [t, t+h]), counts steps with an integer
and stamps each result row with the time its values hold.
"""

from __future__ import annotations

import ctypes
import difflib
import math
import shutil
import signal
import threading
import time
import zipfile
from ctypes import byref
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable
from xml.etree import ElementTree

import numpy as np
from fmpy.fmi1 import FMICallException

from .single_fmu import set_typed

SSD_NAMESPACES = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "pc": "https://github.com/phantom-cosim/ssp",
}
DEFAULT_STEP = 1e-3
TYPES = ("Real", "Integer", "Boolean")


class SystemDescriptionError(ValueError):
    """The .ssp cannot be simulated as written; the message names the offending element."""


class ParameterValueError(ValueError):
    """A parameter override that names no parameter or has an invalid value."""


@dataclass
class Variable:
    name: str
    value_reference: int
    type: str
    causality: str
    unit: str | None
    start: object
    minimum: float | None
    maximum: float | None


@dataclass
class Component:
    name: str
    fmu_path: Path
    guid: str
    model_identifier: str
    variables: dict[str, Variable]
    # output name -> names of the inputs it depends on within the same instant
    feedthrough: dict[str, set[str]]
    bindings: dict[str, object] = field(default_factory=dict)

    def of_causality(self, causality: str) -> list[Variable]:
        return [v for v in self.variables.values() if v.causality == causality]


@dataclass(frozen=True)
class Connection:
    start_component: str
    start_variable: str
    end_component: str
    end_variable: str

    def __str__(self) -> str:
        return (f"connection {self.start_component}.{self.start_variable} -> "
                f"{self.end_component}.{self.end_variable}")


@dataclass
class System:
    """An .ssp unpacked and checked: components, connections, experiment, evaluation order."""

    ssp_path: Path
    unzip_dir: Path
    components: dict[str, Component]
    connections: list[Connection]
    start_time: float
    stop_time: float
    step: float
    order: list[str]

    def close(self) -> None:
        shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def __enter__(self) -> "System":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# -- reading and checking the system description --------------------------------------------

def _typed(value, type_name: str, where: str):
    """A parameter value of the FMI type, from a string (SSV, CLI) or a Python value."""
    try:
        if type_name == "Real":
            return float(value)
        if type_name == "Integer":
            number = float(value)
            if not number.is_integer():
                raise ValueError
            return int(number)
        text = value.strip().lower() if isinstance(value, str) else value
        if text in ("true", "1", True, 1):
            return True
        if text in ("false", "0", False, 0):
            return False
        raise ValueError
    except (TypeError, ValueError):
        raise ParameterValueError(f"{where}: {value!r} is not a valid {type_name} value") from None


def _read_component(name: str, fmu_path: Path) -> Component:
    from fmpy import read_model_description

    description = read_model_description(str(fmu_path))
    if description.coSimulation is None:
        raise SystemDescriptionError(f"component {name}: {fmu_path.name} is not a co-simulation FMU")
    variables = {}
    for v in description.modelVariables:
        if v.type not in TYPES:
            continue
        start = _typed(v.start, v.type, f"{name}.{v.name} start") if v.start is not None else None
        minimum = float(v.min) if getattr(v, "min", None) is not None else None
        maximum = float(v.max) if getattr(v, "max", None) is not None else None
        unit = v.declaredType.unit if v.unit is None and v.declaredType is not None else v.unit
        variables[v.name] = Variable(v.name, v.valueReference, v.type, v.causality, unit, start,
                                     minimum, maximum)
    inputs = {v.name for v in variables.values() if v.causality == "input"}
    feedthrough = {}
    for unknown in description.outputs:
        if unknown.dependencies is None:  # not declared: FMI says it may depend on all inputs
            feedthrough[unknown.variable.name] = set(inputs)
        else:
            feedthrough[unknown.variable.name] = {d.name for d in unknown.dependencies} & inputs
    return Component(name, fmu_path, description.guid,
                     description.coSimulation.modelIdentifier, variables, feedthrough)


def _connector_units(root: ElementTree.Element) -> dict[tuple[str, str], tuple[str, str, str | None]]:
    """(component, connector) -> (kind, type, unit) as declared in the SSD."""
    connectors = {}
    for component in root.iterfind("ssd:System/ssd:Elements/ssd:Component", SSD_NAMESPACES):
        for connector in component.iterfind("ssd:Connectors/ssd:Connector", SSD_NAMESPACES):
            type_name, unit = None, None
            for candidate in TYPES:
                element = connector.find(f"ssc:{candidate}", SSD_NAMESPACES)
                if element is not None:
                    type_name, unit = candidate, element.get("unit")
            connectors[(component.get("name"), connector.get("name"))] = (
                connector.get("kind"), type_name, unit)
    return connectors


def _experiment(root: ElementTree.Element) -> tuple[float, float | None, float | None]:
    experiment = root.find("ssd:DefaultExperiment", SSD_NAMESPACES)
    if experiment is None:
        return 0.0, None, None
    start = float(experiment.get("startTime", 0.0))
    stop = float(experiment.get("stopTime")) if experiment.get("stopTime") is not None else None
    master = experiment.find("ssd:Annotations/ssc:Annotation/pc:FixedStepMaster", SSD_NAMESPACES)
    step = float(master.get("stepSize")) if master is not None else None
    return start, stop, step


def _check_connections(components: dict[str, Component], connections: list[Connection],
                       declared: dict) -> None:
    drivers: dict[tuple[str, str], list[Connection]] = {}
    for c in connections:
        ends = ((c.start_component, c.start_variable, "output"), (c.end_component, c.end_variable, "input"))
        for component_name, variable_name, causality in ends:
            if component_name not in components:
                raise SystemDescriptionError(
                    f"{c}: unknown component {component_name!r} (components: {', '.join(components)})")
            if (component_name, variable_name) not in declared:
                raise SystemDescriptionError(
                    f"{c}: component {component_name} declares no connector {variable_name!r}")
            variable = components[component_name].variables.get(variable_name)
            if variable is None or variable.causality != causality:
                raise SystemDescriptionError(
                    f"{c}: {component_name}.{variable_name} is not an {causality} of "
                    f"{components[component_name].fmu_path.name}")
        _, start_type, start_unit = declared[(c.start_component, c.start_variable)]
        _, end_type, end_unit = declared[(c.end_component, c.end_variable)]
        if start_type != end_type:
            raise SystemDescriptionError(f"{c}: type mismatch, {start_type} -> {end_type}")
        if start_unit != end_unit:
            raise SystemDescriptionError(f"{c}: unit mismatch, {start_unit!r} -> {end_unit!r}")
        drivers.setdefault((c.end_component, c.end_variable), []).append(c)
    for (component_name, variable_name), driving in drivers.items():
        if len(driving) > 1:
            sources = ", ".join(f"{d.start_component}.{d.start_variable}" for d in driving)
            raise SystemDescriptionError(
                f"input {component_name}.{variable_name} is driven {len(driving)} times ({sources})")
    for (component_name, connector_name), (kind, type_name, unit) in declared.items():
        variable = components[component_name].variables.get(connector_name)
        if variable is None:
            raise SystemDescriptionError(
                f"component {component_name}: connector {connector_name!r} is not a variable of "
                f"{components[component_name].fmu_path.name}")
        if kind != variable.causality:
            raise SystemDescriptionError(
                f"component {component_name}: connector {connector_name} is declared {kind!r} but the "
                f"FMU's variable is {variable.causality!r}")
        if unit != variable.unit:
            raise SystemDescriptionError(
                f"component {component_name}: connector {connector_name} has unit {unit!r} but the "
                f"FMU declares {variable.unit!r}")
    for component in components.values():
        for variable in component.of_causality("input"):
            key = (component.name, variable.name)
            if key not in drivers and variable.name not in component.bindings:
                raise SystemDescriptionError(
                    f"input {component.name}.{variable.name} is neither connected nor bound to a value")


def _evaluation_order(components: dict[str, Component], connections: list[Connection]) -> list[str]:
    """Components sorted so that every direct-feedthrough input is set from a fresh output."""
    waits_for = {name: set() for name in components}
    for c in connections:
        end = components[c.end_component]
        if any(c.end_variable in inputs for inputs in end.feedthrough.values()):
            waits_for[c.end_component].add(c.start_component)
    order = []
    remaining = dict(waits_for)
    while remaining:
        ready = [name for name, needs in remaining.items() if needs <= set(order)]
        if not ready:
            raise SystemDescriptionError(
                f"algebraic loop through direct feedthrough among: {', '.join(remaining)}")
        order.extend(ready)
        for name in ready:
            del remaining[name]
    return order


def load_system(ssp_path) -> System:
    """Read, schema-validate and check an .ssp without instantiating any FMU."""
    from fmpy import extract
    from fmpy.ssp.ssd import read_ssd

    ssp_path = Path(ssp_path)
    if not ssp_path.is_file():
        raise SystemDescriptionError(f"{ssp_path}: no such .ssp file")
    try:
        ssd = read_ssd(str(ssp_path))
        with zipfile.ZipFile(ssp_path) as archive:
            root = ElementTree.fromstring(archive.read("SystemStructure.ssd"))
    except Exception as error:  # fmpy raises bare Exception on schema errors
        raise SystemDescriptionError(f"{ssp_path.name}: {error}") from None
    unzip_dir = Path(extract(str(ssp_path)))
    try:
        components = {}
        for element in ssd.system.elements:
            fmu_path = unzip_dir / element.source
            if not fmu_path.is_file():
                raise SystemDescriptionError(
                    f"component {element.name}: FMU file {element.source!r} is not in {ssp_path.name}")
            component = _read_component(element.name, fmu_path)
            for binding in element.parameterBindings:
                for parameter_set in binding.parameterValues:
                    for parameter in parameter_set.parameters:
                        where = f"component {element.name}, parameter set {binding.source or parameter_set.name}"
                        try:
                            variable = _parameter_variable(component, parameter.name, where)
                            component.bindings[parameter.name] = _typed(
                                parameter.value, variable.type, f"{where}: {parameter.name}")
                        except ParameterValueError as error:
                            raise SystemDescriptionError(str(error)) from None
            components[element.name] = component
        connections = [Connection(c.startElement, c.startConnector, c.endElement, c.endConnector)
                       for c in ssd.system.connections]
        _check_connections(components, connections, _connector_units(root))
        start, stop, step = _experiment(root)
        return System(ssp_path, unzip_dir, components, connections, start,
                      stop if stop is not None else start + 1.0,
                      step if step is not None else DEFAULT_STEP,
                      _evaluation_order(components, connections))
    except BaseException:
        shutil.rmtree(unzip_dir, ignore_errors=True)
        raise


# -- parameters -------------------------------------------------------------------------------

def _parameter_variable(component: Component, name: str, where: str) -> Variable:
    variable = component.variables.get(name)
    settable = [v.name for v in component.variables.values() if v.causality in ("parameter", "input")]
    if variable is None or variable.causality not in ("parameter", "input"):
        same_letters = [n for n in settable if n.lower() == name.lower()]
        close = same_letters + [n for n in difflib.get_close_matches(name, settable, n=3)
                                if n not in same_letters]
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise ParameterValueError(f"{where}: {component.name} has no parameter {name!r}{hint}")
    return variable


def find_parameter(system: System, key: str) -> tuple[Component, Variable]:
    """The component and parameter (or input) named ``component.variable``, or an error that
    suggests the closest names."""
    component_name, _, variable_name = key.partition(".")
    if component_name not in system.components or not variable_name:
        close = difflib.get_close_matches(component_name, list(system.components), n=1)
        hint = f"; did you mean {close[0]}.{variable_name}?" if close else ""
        raise ParameterValueError(
            f"parameter {key!r}: expected COMPONENT.VARIABLE with COMPONENT one of "
            f"{', '.join(system.components)}{hint}")
    component = system.components[component_name]
    return component, _parameter_variable(component, variable_name, f"parameter {key}")


def resolve_parameters(system: System, overrides: dict[str, object] | None = None
                       ) -> dict[str, dict[str, object]]:
    """Values to set per component: the .ssv bindings, then ``component.variable`` overrides.

    Every value is checked against the variable's type and its min/max in the model
    description.
    """
    values = {name: dict(component.bindings) for name, component in system.components.items()}
    for key, value in (overrides or {}).items():
        component, variable = find_parameter(system, key)
        values[component.name][variable.name] = _typed(value, variable.type, f"parameter {key}")
    for component_name, assigned in values.items():
        component = system.components[component_name]
        for name, value in assigned.items():
            _check_range(component, component.variables[name], value)
    return values


def _check_range(component: Component, variable: Variable, value) -> None:
    if variable.type == "Boolean":
        return
    unit = f" {variable.unit}" if variable.unit else ""
    if isinstance(value, float) and not math.isfinite(value):
        raise ParameterValueError(f"{component.name}.{variable.name} = {value!r} is not a finite number")
    low = variable.minimum if variable.minimum is not None else -math.inf
    high = variable.maximum if variable.maximum is not None else math.inf
    if not low <= value <= high:
        raise ParameterValueError(
            f"{component.name}.{variable.name} = {value!r}{unit} is outside its range "
            f"[{low:g}, {high:g}]{unit}")


def parameter_value(system: System, values: dict[str, dict[str, object]], component: str,
                    variable: str):
    """The value a parameter will have: assigned, else the FMU's start value."""
    if variable in values[component]:
        return values[component][variable]
    return system.components[component].variables[variable].start


def parameter_values(system: System, values: dict[str, dict[str, object]]) -> dict[str, dict[str, object]]:
    """Every parameter of every component with the value a run will give it."""
    return {name: {v.name: parameter_value(system, values, name, v.name)
                   for v in component.of_causality("parameter")}
            for name, component in system.components.items()}


# -- running ----------------------------------------------------------------------------------

@dataclass
class SimulationResult:
    """Rows of ``time`` and every output, each row holding the values at its time."""

    names: list[str]
    data: np.ndarray
    types: list[str]
    parameters: dict[str, dict[str, object]]
    step: float
    start_time: float
    stop_time: float
    error: str | None = None
    log: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return self.error is None

    @property
    def time(self) -> np.ndarray:
        return self.data[:, 0]

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            close = difflib.get_close_matches(name, self.names, n=3)
            raise KeyError(f"no result column {name!r}; closest: {', '.join(close)}") from None

    def vector(self, name: str, n: int = 3) -> np.ndarray:
        """Columns ``name[1]``..``name[n]`` as an (rows, n) array."""
        return np.column_stack([self[f"{name}[{i + 1}]"] for i in range(n)])

    def write_csv(self, path) -> None:
        formats = ["%.17g" if t == "Real" else "%d" for t in self.types]
        with open(path, "w", encoding="utf-8", newline="\n") as stream:
            stream.write(",".join(self.names) + "\n")
            np.savetxt(stream, self.data, fmt=formats, delimiter=",")


class SimulationError(RuntimeError):
    """A component failed during the run; ``result`` holds the rows computed before."""

    def __init__(self, message: str, result: SimulationResult):
        super().__init__(message)
        self.result = result


class SimulationInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run: it stopped between two steps; ``result`` holds the rows before."""

    def __init__(self, message: str, result: SimulationResult):
        super().__init__(message)
        self.result = result


class _DeferredInterrupt:
    """While installed (main thread only), SIGINT is held until the next step boundary.

    A KeyboardInterrupt raised inside an FMU's Python code would fail that FMU's call (an
    exception there is an fmi2Error), so it waits. A second Ctrl-C interrupts at once.
    """

    def __init__(self):
        self.requested = False
        self._previous = None

    def __enter__(self):
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is not None):
            self._previous = signal.signal(signal.SIGINT, self._request)
        return self

    def _request(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc_info):
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


class _LogRouter:
    """The FMU logger of this process: messages go to the log of the instance they name.

    pythonfmu's own binary (the FMUs' win64 one) is one shared library for every FMU (soname
    libpythonfmu-export.so) that calls the logger of the most recently instantiated FMU for
    every instance's messages; one process-wide callback that dispatches on the instance name
    puts each message where it belongs with any binary, and stays alive as long as any FMU
    could call it.
    """

    def __init__(self):
        from fmpy.fmi2 import (calloc, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                               fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, free)
        from fmpy.logging import addLoggerProxy

        self.logs: dict[str, list[str]] = {}
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._record)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))

    def _record(self, environment, instance_name, status, category, message):
        name = instance_name.decode("utf-8", "replace") if instance_name else "?"
        text = message.decode("utf-8", "replace") if message else ""
        self.logs.setdefault(name, []).append(" ".join(text.split()))


_LOG_ROUTER: _LogRouter | None = None


def _log_router() -> _LogRouter:
    global _LOG_ROUTER
    if _LOG_ROUTER is None:
        _LOG_ROUTER = _LogRouter()
    return _LOG_ROUTER


class _Instance:
    """One instantiated FMU with its captured log."""

    def __init__(self, component: Component):
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave

        router = _log_router()
        self.component = component
        self.log: list[str] = []
        router.logs[component.name] = self.log
        self.instantiated = False
        self.fatal = False
        self.unzip_dir = extract(str(component.fmu_path))
        self.fmu = FMU2Slave(guid=component.guid, unzipDirectory=self.unzip_dir,
                             modelIdentifier=component.model_identifier, instanceName=component.name)
        self.fmu.instantiate(callbacks=router.callbacks, loggingOn=True)
        self.instantiated = True

    def initialize(self, start_time: float, values: dict[str, object]) -> None:
        self.fmu.setupExperiment(startTime=start_time)
        for name, value in values.items():
            variable = self.component.variables[name]
            set_typed(self.fmu, variable.type, variable.value_reference, value)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def close(self) -> None:
        # After fmi2Fatal no further call is allowed (FMI 2.0, 2.1.3): a fatal instance is left
        # to the process exit.
        if self.instantiated and not self.fatal:
            try:
                self.fmu.terminate()
            except Exception:
                pass  # an FMU that reported an error may refuse to terminate; free it anyway
            self.fmu.freeInstance()
        shutil.rmtree(self.unzip_dir, ignore_errors=True)


def _time_grid(start: float, stop: float, step: float) -> np.ndarray:
    """Communication points start + k*step, and stop itself when it is not on the grid."""
    if not (math.isfinite(step) and step > 0.0):
        raise ParameterValueError(f"step = {step!r} s must be a finite number > 0")
    if not (math.isfinite(stop) and stop > start):
        raise ParameterValueError(f"stop time {stop!r} s must be finite and after the start time {start!r} s")
    n_full = math.floor((stop - start) / step + 1e-9)
    times = start + step * np.arange(n_full + 1)
    if stop - times[-1] > 1e-9 * step:
        times = np.append(times, stop)
    return times


def simulate(ssp, stop_time: float | None = None, step: float | None = None,
             parameters: dict[str, object] | None = None, start_time: float | None = None,
             progress: Callable[[float], None] | None = None) -> SimulationResult:
    """Run the .ssp with the Gauss-Seidel master; returns every output at every step.

    ``parameters`` maps ``component.variable`` to a value, applied after the .ssv bindings.
    Times default to the SSD's DefaultExperiment. Raises SimulationError, carrying the rows
    computed so far, when a component fails or a signal becomes non-finite, and
    SimulationInterrupted, carrying them too, on Ctrl-C.
    """
    with load_system(ssp) as system:
        values = resolve_parameters(system, parameters)
        return run_system(system, values, stop_time, step, start_time, progress)


class NonFiniteSignalError(RuntimeError):
    """A NaN or infinite value is about to reach an FMU input."""


_CTYPES = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}


class _Exchange:
    """Preallocated buffers and raw FMI functions for one component's per-step calls.

    Per step the master only moves numbers between one signal vector (every output, in
    column order) and these buffers; no lists, arrays or ctypes objects are built.
    """

    def __init__(self, instance: _Instance, signals: np.ndarray, column_of: dict,
                 transfers: dict[str, list[tuple[Variable, int, str]]], timing: dict | None):
        fmu, name = instance.fmu, instance.component.name
        self.name = name
        self.component = fmu.component
        self.reads = []    # (function name, function, vr array, n, target) per type
        self.writes = {"early": [], "late": []}
        wrap = (lambda f: f) if timing is None else (lambda f: _timed(f, timing, f"{name} get/set"))
        for type_name in TYPES:
            outputs = [v for v in instance.component.of_causality("output") if v.type == type_name]
            if not outputs:
                continue
            vrs = (ctypes.c_uint * len(outputs))(*[v.value_reference for v in outputs])
            columns = [column_of[(name, v.name)] - 1 for v in outputs]
            function_name = f"fmi2Get{type_name}"
            function = wrap(fmu._functions[function_name])
            if type_name == "Real" and columns == list(range(columns[0], columns[0] + len(columns))):
                # Contiguous Real outputs are written by the FMU straight into the signal vector.
                target = ctypes.cast(signals.ctypes.data + 8 * columns[0], ctypes.POINTER(ctypes.c_double))
                self.reads.append((function_name, function, vrs, len(outputs), target, None, None))
            else:
                buffer = (_CTYPES[type_name] * len(outputs))()
                self.reads.append((function_name, function, vrs, len(outputs), buffer,
                                   np.frombuffer(buffer, dtype=np.intc if type_name != "Real" else float),
                                   np.array(columns)))
        for phase, entries in transfers.items():
            for type_name in TYPES:
                typed = [(v, column, label) for v, column, label in entries if v.type == type_name]
                if not typed:
                    continue
                vrs = (ctypes.c_uint * len(typed))(*[v.value_reference for v, _, _ in typed])
                buffer = (_CTYPES[type_name] * len(typed))()
                view = np.frombuffer(buffer, dtype=float if type_name == "Real" else np.intc)
                function_name = f"fmi2Set{type_name}"
                self.writes[phase].append((function_name, wrap(fmu._functions[function_name]), vrs,
                                           len(typed), buffer, view,
                                           np.array([column - 1 for _, column, _ in typed]),
                                           [label for _, _, label in typed], type_name == "Real"))
        do_step = fmu._functions["fmi2DoStep"]
        self.do_step = do_step if timing is None else _timed(do_step, timing, f"{name} doStep")

    def read(self, signals: np.ndarray) -> None:
        for function_name, function, vrs, n, target, view, columns in self.reads:
            status = function(self.component, vrs, n, target)
            if status > 1:
                raise FMICallException(function_name, status)
            if view is not None:
                signals[columns] = view

    def write(self, phase: str, signals: np.ndarray) -> None:
        for function_name, function, vrs, n, buffer, view, columns, labels, real in self.writes[phase]:
            if real:
                np.take(signals, columns, out=view)
                if not math.isfinite(view.sum()):
                    i = int(np.flatnonzero(~np.isfinite(view))[0])
                    raise NonFiniteSignalError(f"signal {labels[i]} = {float(view[i])!r} is not finite")
            else:
                view[:] = signals[columns]
            status = function(self.component, vrs, n, buffer)
            if status > 1:
                raise FMICallException(function_name, status)

    def step(self, t: float, h: float) -> None:
        status = self.do_step(self.component, t, h, 1)
        if status > 1:
            raise FMICallException("fmi2DoStep", status)


def _timed(function, timing: dict, key: str):
    def call(*args):
        start = time.perf_counter()
        status = function(*args)
        timing[key] = timing.get(key, 0.0) + time.perf_counter() - start
        return status
    return call


def run_system(system: System, values: dict[str, dict[str, object]], stop_time=None, step=None,
               start_time=None, progress=None, timing: dict | None = None) -> SimulationResult:
    """Run a loaded system with resolved parameter values (see :func:`simulate`).

    ``timing``, when given, accumulates the seconds spent in each FMU's doStep and in the
    FMUs' get/set calls (for the benchmark).
    """
    start = system.start_time if start_time is None else float(start_time)
    stop = system.stop_time if stop_time is None else float(stop_time)
    h = system.step if step is None else float(step)
    times = _time_grid(start, stop, h)

    # Column layout: time, then every output of every component, in SSD order.
    columns = [(name, v) for name, c in system.components.items() for v in c.of_causality("output")]
    names = ["time"] + [f"{name}.{v.name}" for name, v in columns]
    types = ["Real"] + [v.type for _, v in columns]
    column_of = {(name, v.name): i + 1 for i, (name, v) in enumerate(columns)}
    data = np.full((len(times), len(names)), np.nan)
    result = SimulationResult(names, data, types, parameter_values(system, values), h, start, stop)

    position = {name: i for i, name in enumerate(system.order)}
    transfers = {name: {"early": [], "late": []} for name in system.components}
    for c in system.connections:
        variable = system.components[c.end_component].variables[c.end_variable]
        # A source evaluated before its destination is fresh at t already; otherwise the value is
        # set just before doStep (a destination whose output does not depend on that input).
        phase = "early" if position[c.start_component] < position[c.end_component] else "late"
        transfers[c.end_component][phase].append(
            (variable, column_of[(c.start_component, c.start_variable)],
             f"{c.start_component}.{c.start_variable} -> {c.end_component}.{c.end_variable}"))

    signals = np.zeros(len(names) - 1)
    instances: dict[str, _Instance] = {}
    current, t, rows_done = "?", start, 0
    with _DeferredInterrupt() as interrupt:
        try:
            for name in system.order:
                current = name
                instances[name] = _Instance(system.components[name])
                instances[name].initialize(start, values[name])
            exchanges = [_Exchange(instances[name], signals, column_of, transfers[name], timing)
                         for name in system.order]
            for k, t in enumerate(times):
                if interrupt.requested:
                    raise KeyboardInterrupt
                for exchange in exchanges:
                    current = exchange.name
                    exchange.write("early", signals)
                    exchange.read(signals)
                for exchange in exchanges:
                    current = exchange.name
                    exchange.write("late", signals)
                data[k, 0] = t
                data[k, 1:] = signals
                rows_done = k + 1
                if rows_done == len(times):
                    break
                h_k = times[k + 1] - t
                for exchange in exchanges:
                    current = exchange.name
                    exchange.step(t, h_k)
                if progress is not None:
                    progress(float(times[k + 1]))
        except (Exception, KeyboardInterrupt) as error:
            instance = instances.get(current)
            if instance is not None and getattr(error, "status", None) == 4:
                instance.fatal = True
            result.data = data[:rows_done]
            if interrupt.requested or isinstance(error, KeyboardInterrupt):
                result.error = f"interrupted at t = {t:.6g} s"
                failure = SimulationInterrupted(result.error, result)
            else:
                log = "; ".join(m for m in (instance.log if instance else []) if m)
                detail = f" (FMU log: {log})" if log else ""
                result.error = f"{current} at t = {t:.6g} s: {error}{detail}"
                failure = SimulationError(result.error, result)
        else:
            failure = None
        finally:
            for name in system.order:
                if name in instances:
                    result.log.extend(instances[name].log)
                    instances[name].close()
    if failure is not None:
        raise failure
    return result
