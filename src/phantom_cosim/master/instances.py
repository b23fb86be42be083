"""The master's FMU instances: instantiation, raw FMI calls, Ctrl-C between steps (their logs: :mod:`.logs`).

Built on fmpy's FMU2Slave and FMU3Slave. The per-step calls go straight to the FMI functions on
preallocated ctypes buffers (see :mod:`phantom_cosim.master.exchange`); :class:`FmiFunctions` is the
one place that reaches into fmpy for them, and :func:`check_status` the one place that judges
a raw call's status. An element of an FMI 3.0 array is a variable of its own to the master
(``q[2]``, as the FMI 2.0 FMUs name their scalars); the calls here set and get arrays whole.
"""

from __future__ import annotations

import ctypes
import os
import threading
import time
from typing import TYPE_CHECKING

from fmpy.fmi1 import FMICallException

from . import journal
from .logs import fmi3_logger, log_callbacks, release_log
from .parameters import fmi_type_of
from .types import FmiType, fmi_type

if TYPE_CHECKING:
    from .ssp import Component, System, Variable

# fmi2Status (and fmi3Status) values above this are failures: Discard, Error, Fatal.
FMI2_WARNING = 1
FMI2_ERROR = 3
FMI2_FATAL = 4


class FmuError(RuntimeError):
    """An FMU cannot be loaded or instantiated; the message says why (its own log, if any)."""


def check_status(function_name: str, status: int) -> None:
    """Raise fmpy's FMICallException when a raw FMI call did not succeed."""
    if status > FMI2_WARNING:
        raise FMICallException(function_name, status)


def call_type(variable: Variable) -> FmiType:
    """The type whose Get/Set functions carry ``variable``'s values (FMI 2.0 Enumeration: Integer;
    FMI 3.0 Enumeration: Int64)."""
    kind = fmi_type_of(variable)
    return fmi_type(variable.fmi_version, kind.call) if kind.call != kind.name else kind


def python_value(variable: Variable, value):
    """``value`` as the Python type of the variable's kind."""
    if variable.type == "Real":
        return float(value)
    if variable.type == "Boolean":
        return bool(value)
    if variable.type == "String":
        return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)
    return int(value)


# The per-step FMI functions are called through ctypes prototypes without argument
# conversion: the exchange hands them ctypes objects built once (about 0.3 instead of 0.7 us
# a call). doStep takes Python floats, so its prototype converts those.
_UNCONVERTED = ctypes.CFUNCTYPE(ctypes.c_int)
_DO_STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)
_BOOLEAN_OUT = ctypes.POINTER(ctypes.c_bool)
_DO_STEP3 = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool,
                             _BOOLEAN_OUT, _BOOLEAN_OUT, _BOOLEAN_OUT, ctypes.POINTER(ctypes.c_double))
RAW_FUNCTIONS = (_UNCONVERTED, _DO_STEP, _DO_STEP3)  # the types of what FmiFunctions gives untimed
_PROTOTYPES = {"fmi2DoStep": _DO_STEP, "fmi3DoStep": _DO_STEP3}


class FmiFunctions:
    """The raw FMI functions of one instance, optionally timed (seconds per kind of call).

    Every argument but doStep's times is a ctypes object: ``component`` (a c_void_p), value
    reference and value arrays or pointers, and sizes as c_size_t.
    """

    def __init__(self, fmu, version: str, name: str, timing: dict | None):
        self.prefix = "fmi3" if version == "3.0" else "fmi2"
        self.do_step_name = f"{self.prefix}DoStep"
        self.component = ctypes.c_void_p(fmu.component)
        self._library = fmu.dll  # fmpy's ctypes handle of the binary; read nowhere else
        self._name = name
        self._timing = timing

    def value_function(self, direction: str, kind: FmiType) -> str:
        """The name of the Get or Set function (``direction`` "Get" or "Set") of a type."""
        return f"{self.prefix}{direction}{kind.call}"

    def __getitem__(self, function_name: str):
        prototype = _PROTOTYPES.get(function_name, _UNCONVERTED)
        function = prototype(ctypes.cast(getattr(self._library, function_name), ctypes.c_void_p).value)
        function = journal.journaled(function, f"{self._name}: {function_name}", function_name in _PROTOTYPES)
        if self._timing is None:
            return function
        key = f"{self._name} {'doStep' if function_name in _PROTOTYPES else 'get/set'}"
        timing = self._timing

        def timed(*args):
            start = time.perf_counter()
            status = function(*args)
            timing[key] = timing.get(key, 0.0) + time.perf_counter() - start
            return status
        return timed


class FmuInstance:
    """One instantiated FMU (FMI 2.0 or 3.0) with its captured log."""

    def __init__(self, component: Component):
        from ..cache import unpacked

        self.component = component
        self.fmi3 = component.fmi_version == "3.0"
        self.log: list[str] = []
        self._log_key, callbacks = log_callbacks(component.name, self.log)
        self.instantiated = False
        self.status = 0  # the worst status a call of this instance returned
        try:
            unzip_dir = str(unpacked(component.fmu_path))
            fmpy_class = self._fmpy_class()
            self.fmu = journal.loaded(component.name, lambda: fmpy_class(
                guid=component.guid, unzipDirectory=unzip_dir, modelIdentifier=component.model_identifier,
                instanceName=component.name))
        except Exception as error:  # fmpy: OSError from the loader, or a missing function
            release_log(self._log_key)
            raise FmuError(f"its binary cannot be loaded: {error}") from None
        try:
            if self.fmi3:
                self._instantiate3()
            else:
                self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        except Exception:
            # The FMU's own message says why; fmpy's exception only that it failed.
            release_log(self._log_key)
            detail = "; ".join(self.log)
            function = self.INSTANTIATE3 if self.fmi3 else "fmi2Instantiate"
            raise FmuError(f"{function} failed{': ' + detail if detail else ''}") from None
        self.instantiated = True

    INSTANTIATE3 = "fmi3InstantiateCoSimulation"

    def _fmpy_class(self):
        """fmpy's class for this instance's interface."""
        if self.fmi3:
            from fmpy.fmi3 import FMU3Slave
            return FMU3Slave
        from fmpy.fmi2 import FMU2Slave
        return FMU2Slave

    def _instantiate3(self) -> None:
        """fmi3InstantiateCoSimulation with this instance's log key as its environment (fmpy's
        instantiate passes none, so messages could not be told apart)."""
        from fmpy.fmi3 import fmi3IntermediateUpdateCallback, fmi3ValueReference

        self.fmu.logMessage = fmi3_logger()
        self.fmu.intermediateUpdate = fmi3IntermediateUpdateCallback()
        self._instantiated3(self.fmu.fmi3InstantiateCoSimulation(
            self.component.name.encode("utf-8"), self.component.guid.encode("utf-8"), self._resources(),
            False, True, False, False, (fmi3ValueReference * 0)(), 0, self._log_key, self.fmu.logMessage,
            self.fmu.intermediateUpdate))

    def _resources(self) -> bytes:
        return (os.path.join(self.fmu.unzipDirectory, "resources") + os.path.sep).encode("utf-8")

    def _instantiated3(self, component) -> None:
        if not component:
            raise FmuError(f"{self.INSTANTIATE3} returned no instance")
        self.fmu.component = component

    def initialize(self, start_time: float, values: dict[str, object]) -> None:
        """Set ``values`` where FMI lets each be set (see :func:`settable_in_instantiated`), in
        Instantiated and then in Initialization Mode, and initialize at ``start_time``."""
        variables = self.component.variables
        early = {name: value for name, value in values.items() if settable_in_instantiated(variables[name], self.fmi3)}
        late = {name: value for name, value in values.items() if name not in early}
        for name in late:
            if not settable_in_initialization(variables[name]):
                v = variables[name]
                raise FmuError(f"{self.component.name}.{name} cannot be given a value: FMI lets a variable of "
                               f"causality {v.causality}, variability {v.variability} and initial {v.initial} be set "
                               "neither in Instantiated nor in Initialization Mode")
        # A Model Exchange component's tolerance tells the FMU how exactly it is integrated.
        tolerance = self.component.tolerance
        if self.fmi3:
            self._set_values(early)
            self.fmu.enterInitializationMode(tolerance=tolerance, startTime=start_time)
        else:
            self.fmu.setupExperiment(tolerance=tolerance, startTime=start_time)
            self._set_values(early)
            self.fmu.enterInitializationMode()
        self._set_values(late)
        self.fmu.exitInitializationMode()

    def _set_values(self, values: dict[str, object]) -> None:
        """Set values by name; an FMI 3.0 array whole, its other elements at their start values."""
        if not self.fmi3:  # one call per type: a parameter set's few dozen values in a few calls
            by_call: dict[str, tuple[list[int], list]] = {}
            for name, value in values.items():
                variable = self.component.variables[name]
                references, converted = by_call.setdefault(call_type(variable).call, ([], []))
                references.append(variable.value_reference)
                converted.append(python_value(variable, value))
            for call, (references, converted) in by_call.items():
                getattr(self.fmu, f"set{call}")(references, converted)
            return
        arrays: dict[int, tuple[Variable, list]] = {}
        for name, value in values.items():
            variable = self.component.variables[name]
            if variable.element is None:
                self._set_array(variable, [value])
                continue
            if variable.value_reference not in arrays:
                arrays[variable.value_reference] = (variable, [v.start for v in self.component.elements(variable)])
            arrays[variable.value_reference][1][variable.element] = value
        for variable, elements in arrays.values():
            self._set_array(variable, elements)

    def reset(self) -> bool:
        """Back to the instantiated state for another run (terminate, reset), with an empty log;
        False if the instance failed before or refuses."""
        if not self.instantiated or self.status >= FMI2_ERROR:
            return False
        try:
            self.fmu.terminate()
            self.fmu.reset()
        except Exception:
            return False
        self.log.clear()
        return True

    def _accessor(self, direction: str, variable: Variable):
        """fmpy's setter or getter (``direction`` "set" or "get") of the variable's type."""
        return getattr(self.fmu, f"{direction}{call_type(variable).call}")

    def _set_array(self, variable: Variable, values: list) -> None:
        self._accessor("set", variable)([variable.value_reference], [python_value(variable, value) for value in values])

    def _get_array(self, variable: Variable) -> list:
        return self._accessor("get", variable)([variable.value_reference], variable.array_size)

    def set(self, variable: Variable, value) -> None:
        if not self.fmi3:
            self._accessor("set", variable)([variable.value_reference], [python_value(variable, value)])
        elif variable.element is None:
            self._set_array(variable, [value])
        else:
            values = self._get_array(variable)
            values[variable.element] = value
            self._set_array(variable, values)

    def get(self, variable: Variable):
        if not self.fmi3:
            return python_value(variable, self._accessor("get", variable)([variable.value_reference])[0])
        return python_value(variable, self._get_array(variable)[variable.element or 0])

    # -- the FMU's state (FMI 2.0 section 2.1.8, FMI 3.0 "Getting and Setting the Complete FMU
    # State"; fmpy names both versions' functions alike) -------------------------------------
    def get_state(self):
        """A copy of the instance's state, for :meth:`set_state` (freed with :meth:`free_state`)."""
        return self.fmu.getFMUState()

    def set_state(self, state) -> None:
        """Back to a state from :meth:`get_state` or :meth:`deserialize_state`."""
        self.fmu.setFMUState(state)

    def free_state(self, state) -> None:
        self.fmu.freeFMUState(state)

    def serialize_state(self, state) -> bytes:
        """A state as bytes, which :meth:`deserialize_state` of an instance of the same FMU takes."""
        return self.fmu.serializeFMUState(state)

    def deserialize_state(self, data: bytes):
        return self.fmu.deserializeFMUState(data)

    def functions(self, timing: dict | None = None) -> FmiFunctions:
        return FmiFunctions(self.fmu, self.component.fmi_version, self.component.name, timing)

    def close(self) -> None:
        # After an Error only FreeInstance (or a reset) is allowed, after a Fatal nothing
        # (FMI 2.0, 2.1.3; FMI 3.0, 2.2.3): an instance in error is freed without terminating,
        # a fatal one is left to the process exit.
        if self.instantiated and self.status < FMI2_FATAL:
            if self.status < FMI2_ERROR:
                try:
                    self.fmu.terminate()
                except Exception:
                    pass  # an FMU that refuses to terminate is freed anyway
            self.fmu.freeInstance()
            release_log(self._log_key)
        self.instantiated = False  # a second close frees nothing twice


def settable_in_instantiated(variable: Variable, fmi3: bool) -> bool:
    """Whether FMI lets ``variable`` be set in the Instantiated state: one that is not a constant
    with initial exact or approx, and in FMI 3.0 an input. FMI 2.0 gives inputs no ``initial``
    and sets them in Initialization Mode only (its state machine, section 4.2.4); fmpy, reading
    FMI 3.0's default of exact into them, sets them here."""
    if variable.causality == "input":
        return fmi3
    return variable.variability != "constant" and variable.initial in ("exact", "approx")


def settable_in_initialization(variable: Variable) -> bool:
    """Whether FMI lets ``variable`` be set in Initialization Mode: an input, or one that is not a
    constant with initial exact."""
    return variable.causality == "input" or (variable.variability != "constant" and variable.initial == "exact")


class InstancePool:
    """FMU instances kept between the runs of one process and reset for the next (fmi2Reset).

    A process that runs many cases of one .ssp (a sweep or tuning worker) instantiates each
    FMU once: the binary, fmpy's function table and the slave's module are loaded once. An
    instance is matched by its FMU's content, GUID, instance name and interface. A system's
    instances connected for a run (:class:`~phantom_cosim.master.connected.ConnectedInstances`)
    are kept together, with their exchanges and step plan, for a run of the same system: the
    same FMUs in the same order with the same connections.
    """

    KEPT = 2  # idle instances kept per FMU and instance name (and connected sets per system)

    def __init__(self):
        self._idle: dict[tuple[str, str, str, bool], list[FmuInstance]] = {}
        self._connected: dict[tuple, list] = {}
        self._lock = threading.Lock()

    @staticmethod
    def _key(component: Component) -> tuple[str, str, str, bool]:
        from ..cache import file_digest

        return file_digest(component.fmu_path), component.guid, component.name, component.integrated

    @classmethod
    def connected_key(cls, system: System) -> tuple:
        """What a system's connected instances are built from: its components' FMUs in evaluation
        order (which gives the signal columns) and its connections."""
        return tuple(cls._key(system.components[name]) for name in system.order), tuple(system.connections)

    def take(self, component: Component) -> FmuInstance | None:
        """An idle instance of the component's FMU, or None if there is none."""
        instance = self._take(self._idle, self._key(component))
        if instance is not None:
            instance.component = component
        return instance

    def give(self, instance: FmuInstance) -> None:
        """Keep a finished instance for the next run, reset; free it if it failed or is not needed."""
        self._keep(self._idle, self._key(instance.component), instance, [instance])

    def take_connected(self, key: tuple):
        """Idle connected instances of the system of ``key`` (:meth:`connected_key`), or None."""
        return self._take(self._connected, key)

    def give_connected(self, key: tuple, connected) -> None:
        """Keep finished connected instances for the next run of their system, every instance
        reset and no input held; free them all if one failed or they are not needed."""
        connected.release_overrides()
        self._keep(self._connected, key, connected, connected.instances.values())

    def _take(self, store: dict, key: tuple):
        with self._lock:
            idle = store.get(key)
            return idle.pop() if idle else None

    def _keep(self, store: dict, key: tuple, kept, instances) -> None:
        """Keep ``kept`` under ``key`` when fewer than KEPT are and each of its ``instances``
        resets; else close them all."""
        with self._lock:
            wanted = len(store.get(key, ())) < self.KEPT
        if wanted and all(instance.reset() for instance in instances):
            with self._lock:
                store.setdefault(key, []).append(kept)
        else:
            for instance in instances:
                instance.close()
