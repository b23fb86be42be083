"""The master's per-step FMI calls made by one native call each (``step_plan.c``).

When every transfer of the exchange is a plain copy (no transformation, mapping or held
override, outputs with consecutive columns, calls neither timed nor journaled (see
:mod:`phantom_cosim.master.journal`)), the exchange at a communication point and the doSteps
to the next are one call into C each instead of about a dozen ctypes calls with Python around
them; a stretch of grid steps whose points no observer needs as they happen is one call for
all of them, recording every point into an array. The calls, their order, their arguments and
the errors are those of the Python exchange, which runs whenever the plan cannot (and is what
it is built from). The library is compiled on first use into the cache with the C compiler
the FMU build uses; without a compiler the Python exchange runs (a RuntimeWarning says so,
once).
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
from fmpy.fmi1 import FMICallException

from ..cache import cache_root
from .exchange import Exchange
from .instances import RAW_FUNCTIONS, FmuError

SOURCE = Path(__file__).with_name("step_plan.c")
READ_REAL, READ_INTEGER, WRITE_REAL, READ_BOOLEAN = 0, 1, 2, 3
TERMINATE_REQUESTED = -2  # step_plan.c's status for an FMI 3.0 doStep that asks to terminate
GRID_STEP_FAILED, GRID_EXCHANGE_FAILED = 1, 2  # phantom_run_grid's phases of a failure
# The C types of the outputs step_plan.c reads into a buffer (other types: the Python exchange).
_NATIVE_READS = {ctypes.c_int: READ_INTEGER, ctypes.c_bool: READ_BOOLEAN}


class _Action(ctypes.Structure):
    _fields_ = [("op", ctypes.c_int), ("function", ctypes.c_void_p), ("component", ctypes.c_void_p),
                ("vrs", ctypes.c_void_p), ("n", ctypes.c_size_t), ("column", ctypes.c_size_t),
                ("buffer", ctypes.c_void_p), ("n_values", ctypes.c_size_t)]


_library: ctypes.CDLL | None = None
_unavailable: str | None = None  # why the library cannot be had in this process


def library() -> ctypes.CDLL | None:
    """The compiled step plan (compiled into the cache once per source), or None without a
    C compiler (``unavailable()`` says why)."""
    global _library, _unavailable
    if _library is None and _unavailable is None:
        from ..compiler import CompilerError, compile_library

        source = SOURCE.read_bytes()
        target = cache_root() / "compiled" / f"step_plan-{hashlib.sha256(source).hexdigest()[:16]}.so"
        try:
            if not target.is_file():
                target.parent.mkdir(parents=True, exist_ok=True)
                descriptor, partial = tempfile.mkstemp(prefix=".step_plan-", suffix=".so", dir=target.parent)
                os.close(descriptor)
                try:
                    # No contraction: the grid's times must carry the bits Python computes.
                    compile_library([SOURCE], Path(partial), ["-fPIC", "-fvisibility=hidden", "-ffp-contract=off"],
                                    ["-lm"],
                                    "the master's step plan")
                    os.replace(partial, target)
                finally:
                    if os.path.exists(partial):
                        os.unlink(partial)
            loaded = ctypes.CDLL(str(target))
        except (CompilerError, OSError) as error:
            _unavailable = str(error)
            warnings.warn(f"the master's native step plan is not available, so it makes its FMI calls from "
                          f"Python (slower, same results): {error}", RuntimeWarning, stacklevel=2)
            return None
        loaded.phantom_run_actions.argtypes = [ctypes.POINTER(_Action), ctypes.c_int, ctypes.c_void_p,
                                               ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int)]
        loaded.phantom_do_steps.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int,
                                            ctypes.c_double, ctypes.c_double, ctypes.POINTER(ctypes.c_int)]
        integer = ctypes.POINTER(ctypes.c_int)
        loaded.phantom_run_grid.argtypes = [ctypes.POINTER(_Action), ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p,
                                            ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_double,
                                            ctypes.c_long, ctypes.c_long, ctypes.c_void_p, ctypes.c_size_t,
                                            ctypes.c_void_p, integer, integer, integer, integer]
        loaded.phantom_run_grid.restype = ctypes.c_long
        _library = loaded
    return _library


def unavailable() -> str | None:
    return _unavailable


def _action(op: int, function: int, arguments: tuple, column: int, buffer: int | None) -> tuple:
    """The fields of an Action from an exchange call's arguments: (component, value references,
    their count, values[, nValues]); nValues 0 for an FMI 2.0 call."""
    component, vrs, n = arguments[:3]
    address = ctypes.addressof(vrs) if isinstance(vrs, ctypes.Array) else vrs.value
    n_values = arguments[4].value if len(arguments) == 5 else 0
    return op, function, component.value, address, n.value, column, buffer, n_values


def _address(function) -> int | None:
    """The C address of a raw ctypes FMI function; None for a Python wrapper (a timed call)."""
    if not isinstance(function, RAW_FUNCTIONS):
        return None
    return ctypes.cast(function, ctypes.c_void_p).value


class StepPlan:
    """The exchange and the doSteps of an execution as two native calls. The buffers and
    functions the actions point to belong to the exchanges, which live as long as the plan."""

    def __init__(self, native, actions: list[tuple], owners: list[tuple], steps: list[tuple], signals):
        self._run_actions, self._do_steps = native.phantom_run_actions, native.phantom_do_steps
        self._run_grid = native.phantom_run_grid
        self._actions = (_Action * len(actions))(*[_Action(*a) for a in actions])
        self._count = len(actions)
        self._owners = owners  # (component, FMI function name, write or None, its first position) per action
        self._signals = ctypes.c_void_p(signals.ctypes.data)
        self._signal_values = signals
        self._step_names = [name for name, _, _, _ in steps]
        self._step_function_names = [function_name for _, function_name, _, _ in steps]
        self._step_functions = (ctypes.c_void_p * len(steps))(*[address for _, _, address, _ in steps])
        self._step_components = (ctypes.c_void_p * len(steps))(*[component for _, _, _, component in steps])
        self._step_fmi3 = (ctypes.c_int * len(steps))(*[name == "fmi3DoStep" for _, name, _, _ in steps])
        self._status, self._position = ctypes.c_int(), ctypes.c_int()
        self._phase, self._failed = ctypes.c_int(), ctypes.c_int()

    @classmethod
    def of(cls, exchange_plan, exchanges, signals) -> StepPlan | None:
        """The plan of these exchanges, or None when any call cannot be made natively."""
        native = library()
        if native is None:
            return None
        actions, owners = [], []
        for name, action in exchange_plan:
            target = action.__self__  # an Exchange's read, or a write's send
            if not isinstance(target, Exchange):
                address = _address(target.function)
                if address is None or not target.direct:
                    return None
                for arguments, _, first, column in target.direct:
                    actions.append(_action(WRITE_REAL, address, arguments, column, None))
                    owners.append((name, target.function_name, target, first))
            else:
                for read in target.reads:
                    address = _address(read.function)
                    if address is None:
                        return None
                    if read.direct:  # Float64 outputs straight into the signal vector
                        column = (read.target.value - signals.ctypes.data) // 8
                        actions.append(_action(READ_REAL, address, read.arguments, column, None))
                    elif isinstance(read.columns, slice) and read.kind.c_type in _NATIVE_READS:
                        actions.append(_action(_NATIVE_READS[read.kind.c_type], address, read.arguments,
                                               read.columns.start, ctypes.addressof(read.target)))
                    else:
                        return None
                    owners.append((name, read.function_name, None, 0))
        steps = []
        for exchange in exchanges:
            if exchange.do_step is None:  # a Model Exchange component, integrated in Python
                return None
            address = _address(exchange.do_step)
            if address is None:
                return None
            steps.append((exchange.name, exchange.do_step_name, address, exchange.component.value))
        return cls(native, actions, owners, steps, signals)

    def exchange(self) -> tuple[str, Exception] | None:
        """The exchange at the current point; (component, error) if a call failed."""
        failed = self._run_actions(self._actions, self._count, self._signals, ctypes.byref(self._status),
                                   ctypes.byref(self._position))
        return None if failed < 0 else self._exchange_failure(failed)

    def step(self, t: float, h: float) -> tuple[str, Exception] | None:
        """The doSteps from t over h; (component, error) if one failed."""
        failed = self._do_steps(self._step_functions, self._step_components, self._step_fmi3, len(self._step_names),
                                t, h, ctypes.byref(self._status))
        return None if failed < 0 else self._step_failure(failed)

    def run_grid(self, start: float, step: float, first: int, rows: np.ndarray
                 ) -> tuple[int, tuple[str, Exception] | None, bool]:
        """``len(rows)`` steps along the grid start + k step from k = ``first``, each point's
        time and signals recorded into a row of ``rows``. Returns the points recorded, the
        (component, error) that stopped the run or None, and whether the time of the next
        point was reached (its exchange failed) before the error."""
        done = self._run_grid(self._actions, self._count, self._step_functions, self._step_components,
                              self._step_fmi3, len(self._step_names), start, step, first, len(rows),
                              self._signals, len(self._signal_values), rows.ctypes.data, ctypes.byref(self._phase),
                              ctypes.byref(self._failed), ctypes.byref(self._status), ctypes.byref(self._position))
        if self._phase.value == GRID_STEP_FAILED:
            return done, self._step_failure(self._failed.value), False
        if self._phase.value == GRID_EXCHANGE_FAILED:
            return done, self._exchange_failure(self._failed.value), True
        return done, None, False

    def _exchange_failure(self, failed: int) -> tuple[str, Exception]:
        name, function_name, write, first = self._owners[failed]
        if self._status.value < 0:
            column = self._actions[failed].column + self._position.value
            return name, write.non_finite_error(first + self._position.value, float(self._signal_values[column]))
        return name, FMICallException(function_name, self._status.value)

    def _step_failure(self, failed: int) -> tuple[str, Exception]:
        function_name = self._step_function_names[failed]
        if self._status.value == TERMINATE_REQUESTED:
            return self._step_names[failed], FmuError(f"{function_name} asked to terminate the simulation")
        return self._step_names[failed], FMICallException(function_name, self._status.value)
