"""The per-step exchange of the Gauss-Seidel master: outputs into one signal vector, and from
it into the inputs, through raw FMI calls on preallocated buffers.

Components are evaluated in the system's order. An input whose source comes earlier in that
order is set before the component's outputs are read ("early"), so a direct-feedthrough
controller acts on the plant's state at t; any other input is set just before the steps
("late"). The FMUs read and write the signal vector in place where they can (outputs with
consecutive columns, inputs taken unchanged); per step no lists, arrays or ctypes objects
are built. An FMI 3.0 array is read and set whole, in one call with the other arrays of its
type (``nValues`` counting their elements); a connection may join any element of it.
"""

from __future__ import annotations

import ctypes
import math
from typing import TYPE_CHECKING

import numpy as np

from .instances import C_TYPES, FmuError, check_status

if TYPE_CHECKING:
    from .instances import FmuInstance
    from .ssp import System, Variable

TYPES = ("Real", "Integer", "Boolean")
_DTYPES = {ctypes.c_double: float, ctypes.c_int: np.intc, ctypes.c_bool: np.bool_}


class NonFiniteSignalError(RuntimeError):
    """A NaN or infinite value is about to reach an FMU input."""


# destination input, source column, "a.x -> b.y", the end's scale * start + shift, and an
# Integer/Boolean mapping {source: target} or None
Transfer = tuple["Variable", int, str, float, float, "dict | None"]


def plan_transfers(system: System, column_of: dict[tuple[str, str], int]
                   ) -> dict[str, dict[str, list[Transfer]]]:
    """Per component, the inputs set early (source evaluated before) and late (after)."""
    position = {name: i for i, name in enumerate(system.order)}
    transfers = {name: {"early": [], "late": []} for name in system.components}
    for c in system.connections:
        variable = system.components[c.end_component].variables[c.end_variable]
        phase = "early" if position[c.start_component] < position[c.end_component] else "late"
        transfers[c.end_component][phase].append(
            (variable, column_of[(c.start_component, c.start_variable)],
             f"{c.start_component}.{c.start_variable} -> {c.end_component}.{c.end_variable}", c.scale, c.shift,
             dict(c.table) if c.table is not None else None))
    return transfers


def _runs(columns: list[int]) -> list[tuple[int, int]]:
    """(first position, length) of each stretch of consecutive columns."""
    runs, first = [], 0
    for position in range(1, len(columns) + 1):
        if position == len(columns) or columns[position] != columns[position - 1] + 1:
            runs.append((first, position - first))
            first = position
    return runs


def in_call_order(variables: list, fmi3: bool, column) -> list:
    """The order in which one call carries the values of ``variables`` (``column(v)`` their
    signal column): by column for FMI 2.0; for FMI 3.0 each array whole in element order, the
    arrays by their first column."""
    if not fmi3:
        return sorted(variables, key=column)
    first: dict[int, int] = {}
    for v in variables:
        first[v.value_reference] = min(first.get(v.value_reference, column(v)), column(v))
    return sorted(variables, key=lambda v: (first[v.value_reference], v.element or 0))


class _Layout:
    """The value references of one Get/Set call, in call order: FMI 2.0 one value each; FMI 3.0
    an array's values after its one reference, ``nValues`` the count of all of them."""

    def __init__(self, variables: list, fmi3: bool):
        self.fmi3 = fmi3
        sizes: dict[int, int] = {}
        for v in variables:
            key = v.value_reference if fmi3 else len(sizes)
            sizes[key] = v.array_size if fmi3 else 1
        self.vrs = (ctypes.c_uint * len(sizes))(*([v.value_reference for v in variables] if not fmi3 else sizes))
        self.starts, total = [], 0
        for size in sizes.values():
            self.starts.append(total)
            total += size
        self.total = total
        if total != len(variables):
            raise FmuError("an FMI 3.0 array is exchanged whole: some of its elements are missing")

    def arguments(self, component, values, first: int = 0, length: int | None = None) -> tuple:
        """The arguments of the call for the values ``first``.. ``first + length`` (whole arrays),
        read from or written to ``values``."""
        length = self.total - first if length is None else length
        i = self.starts.index(first)
        j = self.starts.index(first + length) if first + length < self.total else len(self.starts)
        vrs = ctypes.c_void_p(ctypes.addressof(self.vrs) + 4 * i) if i else self.vrs
        n_values = (ctypes.c_size_t(length),) if self.fmi3 else ()
        return (component, vrs, ctypes.c_size_t(j - i), values, *n_values)

    def aligned(self, first: int, length: int) -> bool:
        """Whether the values ``first``.. ``first + length`` are whole arrays."""
        return first in self.starts and (first + length == self.total or first + length in self.starts)


class _Write:
    """The Set<Type> calls for the connected inputs of one type and one phase.

    Inputs are in call order (:func:`in_call_order`, by source column). Real inputs taken
    unchanged are set straight from the signal vector, one call per stretch of consecutive
    columns (of whole arrays, for FMI 3.0); with a transformation, a mapping or a held override,
    the values are assembled in a buffer first.
    """

    def __init__(self, functions, version: str, type_name: str, transfers: list[Transfer],
                 signals: np.ndarray):
        fmi3 = version == "3.0"
        column_of_input = {t[0].name: t[1] for t in transfers}
        order = in_call_order([t[0] for t in transfers], fmi3, lambda v: column_of_input[v.name])
        by_name = {t[0].name: t for t in transfers}
        transfers = [by_name[v.name] for v in order]
        self.component = functions.component
        self.function_name = functions.raw_names["set"][type_name]
        self.function = functions[self.function_name]
        self.signals = signals
        self.names = [t[0].name for t in transfers]
        self.layout = _Layout([t[0] for t in transfers], fmi3)
        c_type = C_TYPES[version][type_name]
        self.buffer = (c_type * len(transfers))()
        self.view = np.frombuffer(self.buffer, dtype=_DTYPES[c_type])
        self.arguments = self.layout.arguments(self.component, self.buffer)
        self.columns = np.array([t[1] - 1 for t in transfers])
        self.labels = [t[2] for t in transfers]
        self.real = type_name == "Real"
        self.scale = np.array([t[3] for t in transfers])
        self.shift = np.array([t[4] for t in transfers])
        self.transformed = bool(np.any(self.scale != 1.0) or np.any(self.shift != 0.0))
        self.tables = [(position, t[5]) for position, t in enumerate(transfers) if t[5] is not None]
        self.held: dict[int, float] = {}  # position -> value overriding the connection
        # (call arguments, source values, first position, first column) per direct call
        self.direct = []
        if self.real and not self.transformed:
            runs = _runs(list(self.columns))
            if all(self.layout.aligned(first, length) for first, length in runs):
                for first, length in runs:
                    column = int(self.columns[first])
                    values = ctypes.c_void_p(signals.ctypes.data + 8 * column)
                    self.direct.append((self.layout.arguments(self.component, values, first, length),
                                        signals[column:column + length], first, column))

    def send(self) -> None:
        """Set the inputs from their sources' columns, transformed, with the held overrides."""
        if self.direct and not self.held:
            for arguments, source, first, _ in self.direct:
                if not math.isfinite(sum(source.tolist())):
                    self._refuse_non_finite(source, first)
                check_status(self.function_name, self.function(*arguments))
            return
        view = self.view
        if self.real:
            np.take(self.signals, self.columns, out=view)
            if self.transformed:
                view *= self.scale
                view += self.shift
        else:
            view[:] = self.signals[self.columns]
            for position, table in self.tables:
                view[position] = table.get(int(view[position]), view[position])
        for position, value in self.held.items():
            view[position] = value
        if self.real and not math.isfinite(sum(view.tolist())):
            self._refuse_non_finite(view, 0)
        check_status(self.function_name, self.function(*self.arguments))

    def non_finite_error(self, position: int, value: float) -> NonFiniteSignalError:
        return NonFiniteSignalError(f"signal {self.labels[position]} = {value!r} is not finite")

    def _refuse_non_finite(self, values: np.ndarray, first: int):
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            i = int(bad[0])
            raise self.non_finite_error(first + i, float(values[i]))


class _Read:
    """The Get<Type> call for the outputs of one type: straight into the signal vector when
    they fill consecutive columns in call order (Real), else into a buffer copied to them."""

    def __init__(self, functions, version: str, type_name: str, outputs: list, columns: list[int],
                 signals: np.ndarray):
        self.function_name = functions.raw_names["get"][type_name]
        self.function = functions[self.function_name]
        self.layout = _Layout(outputs, version == "3.0")
        consecutive = columns == list(range(columns[0], columns[0] + len(columns)))
        if type_name == "Real" and consecutive:
            self.target = ctypes.c_void_p(signals.ctypes.data + 8 * columns[0])
            self.view = self.columns = None
        else:
            c_type = C_TYPES[version][type_name]
            self.target = (c_type * len(outputs))()
            self.view = np.frombuffer(self.target, dtype=_DTYPES[c_type])
            self.columns = slice(columns[0], columns[0] + len(columns)) if consecutive else np.array(columns)
        self.arguments = self.layout.arguments(functions.component, self.target)


class Exchange:
    """Buffers and raw FMI functions for one component's per-step calls."""

    def __init__(self, instance: FmuInstance, signals: np.ndarray, column_of: dict,
                 transfers: dict[str, list[Transfer]], timing: dict | None):
        functions = instance.functions(timing)
        version = instance.component.fmi_version
        self.name = instance.component.name
        self.component = functions.component
        self.signals = signals
        self.reads: list[_Read] = []
        for type_name in TYPES:
            outputs = [v for v in instance.component.of_causality("output") if v.type == type_name]
            if not outputs:
                continue
            outputs = in_call_order(outputs, version == "3.0", lambda v: column_of[(self.name, v.name)])
            self.reads.append(_Read(functions, version, type_name, outputs,
                                    [column_of[(self.name, v.name)] - 1 for v in outputs], signals))
        self.writes = {phase: [_Write(functions, version, type_name, [t for t in entries if t[0].type == type_name],
                                      signals)
                               for type_name in TYPES if any(t[0].type == type_name for t in entries)]
                       for phase, entries in transfers.items()}
        self.do_step_name = functions.raw_names["doStep"]
        self.do_step = functions[self.do_step_name]
        if version == "3.0":
            flags = [ctypes.c_bool() for _ in range(3)]  # eventHandlingNeeded, terminateSimulation, earlyReturn
            self._terminate = flags[1]
            self._step_outputs = (*[ctypes.byref(flag) for flag in flags], ctypes.byref(ctypes.c_double()))
        else:
            self._terminate, self._step_outputs = None, None

    def step(self, t: float, h: float) -> None:
        """doStep from t over h (noSetFMUStatePriorToCurrentPoint: the master never goes back)."""
        if self._step_outputs is None:
            check_status(self.do_step_name, self.do_step(self.component, t, h, 1))
            return
        check_status(self.do_step_name, self.do_step(self.component, t, h, True, *self._step_outputs))
        if self._terminate.value:
            raise FmuError(f"{self.do_step_name} asked to terminate the simulation")

    def read(self) -> None:
        signals = self.signals
        for read in self.reads:
            check_status(read.function_name, read.function(*read.arguments))
            if read.view is not None:
                signals[read.columns] = read.view

    def actions(self, phase: str) -> list:
        """The calls of one phase: the writes, then (early) the reads."""
        return [write.send for write in self.writes[phase]] + ([self.read] if phase == "early" else [])

    def connected_input(self, name: str) -> tuple[_Write, int] | None:
        """The write and position that carry connected input ``name``, if it is connected."""
        for writes in self.writes.values():
            for write in writes:
                if name in write.names:
                    return write, write.names.index(name)
        return None
