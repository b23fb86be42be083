"""The FMU runtime of the master: instances, their logs, raw FMI calls, Ctrl-C between steps.

Built on fmpy's FMU2Slave. The per-step calls go straight to the FMI functions on
preallocated ctypes buffers (see :mod:`phantom_cosim.exchange`); :class:`FmiFunctions` is the
one place that reaches into fmpy for them, and :func:`check_status` the one place that judges
a raw call's status.
"""

from __future__ import annotations

import shutil
import signal
import threading
import time
from ctypes import byref
from typing import TYPE_CHECKING

from fmpy.fmi1 import FMICallException

if TYPE_CHECKING:
    from fmpy.fmi2 import FMU2Slave

    from .system import Component, Variable

# fmi2Status values above this are failures: fmi2Discard, fmi2Error, fmi2Fatal.
FMI2_WARNING = 1
FMI2_FATAL = 4


def check_status(function_name: str, status: int) -> None:
    """Raise fmpy's FMICallException when a raw FMI call did not succeed."""
    if status > FMI2_WARNING:
        raise FMICallException(function_name, status)


def set_typed(fmu: FMU2Slave, type_name: str, value_reference: int, value) -> None:
    """Set one variable of an FMI 2.0 FMU through the setter of its type."""
    if type_name == "Real":
        fmu.setReal([value_reference], [float(value)])
    elif type_name == "Integer":
        fmu.setInteger([value_reference], [int(value)])
    else:
        fmu.setBoolean([value_reference], [bool(value)])


def get_typed(fmu: FMU2Slave, type_name: str, value_reference: int):
    """Get one variable of an FMI 2.0 FMU through the getter of its type."""
    if type_name == "Real":
        return fmu.getReal([value_reference])[0]
    if type_name == "Integer":
        return fmu.getInteger([value_reference])[0]
    return bool(fmu.getBoolean([value_reference])[0])


class FmiFunctions:
    """The raw FMI 2.0 functions of one instance, optionally timed (seconds per kind of call)."""

    def __init__(self, fmu: FMU2Slave, name: str, timing: dict | None):
        self.component = fmu.component
        self._table = fmu._functions  # fmpy's ctypes function table; read nowhere else
        self._name = name
        self._timing = timing

    def __getitem__(self, function_name: str):
        function = self._table[function_name]
        if self._timing is None:
            return function
        key = f"{self._name} {'doStep' if function_name == 'fmi2DoStep' else 'get/set'}"
        timing = self._timing

        def timed(*args):
            start = time.perf_counter()
            status = function(*args)
            timing[key] = timing.get(key, 0.0) + time.perf_counter() - start
            return status
        return timed


class DeferredInterrupt:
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


_LOG_ROUTER: "_LogRouter | None" = None


def _log_router() -> _LogRouter:
    global _LOG_ROUTER
    if _LOG_ROUTER is None:
        _LOG_ROUTER = _LogRouter()
    return _LOG_ROUTER


class FmuInstance:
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
            self.set(variable, value)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, variable: Variable, value) -> None:
        set_typed(self.fmu, variable.type, variable.value_reference, value)

    def get(self, variable: Variable):
        return get_typed(self.fmu, variable.type, variable.value_reference)

    def functions(self, timing: dict | None = None) -> FmiFunctions:
        return FmiFunctions(self.fmu, self.component.name, timing)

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
