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

from .instances import FmuError, call_type, check_status
from .types import FmiType

if TYPE_CHECKING:
    from .instances import FmuInstance
    from .ssp import System, Variable


def _by_call(variables: list) -> list[tuple[FmiType, list]]:
    """``variables`` grouped by the type of the Get/Set functions that carry them, in the order
    of first appearance."""
    groups: dict[str, tuple[FmiType, list]] = {}
    for v in variables:
        kind = call_type(v)
        groups.setdefault(kind.name, (kind, []))[1].append(v)
    return list(groups.values())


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
    """The Set<Type> calls for the connected inputs of one FMI type and one phase.

    Inputs are in call order (:func:`in_call_order`, by source column). Float64 inputs taken
    unchanged are set straight from the signal vector, one call per stretch of consecutive
    columns (of whole arrays, for FMI 3.0); with a transformation, a mapping, a held override or
    another type, the values are assembled in a buffer first, each checked to fit its input's
    type (an integer within its range, a Float32 finite).
    """

    def __init__(self, functions, kind: FmiType, transfers: list[Transfer], signals: np.ndarray,
                 exact: dict[int, object]):
        fmi3 = functions.prefix == "fmi3"
        column_of_input = {t[0].name: t[1] for t in transfers}
        order = in_call_order([t[0] for t in transfers], fmi3, lambda v: column_of_input[v.name])
        by_name = {t[0].name: t for t in transfers}
        transfers = [by_name[v.name] for v in order]
        self.kind = kind
        self.component = functions.component
        self.function_name = functions.value_function("Set", kind)
        self.function = functions[self.function_name]
        self.signals = signals
        self.exact = exact
        self.names = [t[0].name for t in transfers]
        self.layout = _Layout([t[0] for t in transfers], fmi3)
        self.buffer = (kind.c_type * len(transfers))()
        self.string = kind.kind == "String"
        self.view = None if self.string else np.ctypeslib.as_array(self.buffer)
        # Sources whose exact values are not in the signal vector (64-bit integers), by position.
        self.exact_sources = [(position, column) for position, column in enumerate(t[1] - 1 for t in transfers)
                              if column in exact and not self.string]
        self.arguments = self.layout.arguments(self.component, self.buffer)
        self.columns = np.array([t[1] - 1 for t in transfers])
        self.labels = [t[2] for t in transfers]
        self.real = kind.kind == "Real"
        self.scale = np.array([t[3] for t in transfers])
        self.shift = np.array([t[4] for t in transfers])
        self.transformed = bool(np.any(self.scale != 1.0) or np.any(self.shift != 0.0))
        self.tables = [(position, t[5]) for position, t in enumerate(transfers) if t[5] is not None]
        self.held: dict[int, object] = {}  # position -> value overriding the connection
        # (call arguments, source values, first position, first column) per direct call
        self.direct = []
        if kind.c_type is ctypes.c_double and not self.transformed:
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
        if self.string:
            for position, column in enumerate(self.columns.tolist()):
                text = self.held.get(position, self.exact.get(column, ""))
                self.buffer[position] = text.encode("utf-8")
            check_status(self.function_name, self.function(*self.arguments))
            return
        if self.kind.c_type is ctypes.c_double:  # assembled in place: no array made per step
            values = self.view
            np.take(self.signals, self.columns, out=values)
            if self.transformed:
                values *= self.scale
                values += self.shift
            for position, value in self.held.items():
                values[position] = value
            if not math.isfinite(sum(values.tolist())):
                self._refuse_non_finite(values, 0)
            check_status(self.function_name, self.function(*self.arguments))
            return
        values = self.signals[self.columns]
        if self.exact_sources:  # 64-bit integers: exact as Python integers
            values = values.astype(object)
            for position, column in self.exact_sources:
                values[position] = self.exact[column]
        if self.real:
            values *= self.scale
            values += self.shift
        else:
            for position, table in self.tables:
                values[position] = table.get(int(values[position]), values[position])
        for position, value in self.held.items():
            values[position] = value
        if self.real and not math.isfinite(sum(values.tolist())):
            self._refuse_non_finite(values, 0)
        if self.kind.low is not None:
            outside = np.flatnonzero((values < self.kind.low) | (values > self.kind.high))
            if len(outside):
                position = int(outside[0])
                raise NonFiniteSignalError(f"signal {self.labels[position]} = {values[position]:.17g} does not fit "
                                           f"the input's type {self.kind.name} [{self.kind.low}, {self.kind.high}]")
        if values.dtype == object:
            for position, value in enumerate(values.tolist()):
                self.buffer[position] = int(value)
        else:
            self.view[:] = values
        if self.view.dtype == np.float32 and not np.all(np.isfinite(self.view)):
            position = int(np.flatnonzero(~np.isfinite(self.view))[0])
            raise NonFiniteSignalError(f"signal {self.labels[position]} = {values[position]:.17g} does not fit the "
                                       "input's type Float32")
        check_status(self.function_name, self.function(*self.arguments))

    def non_finite_error(self, position: int, value: float) -> NonFiniteSignalError:
        return NonFiniteSignalError(f"signal {self.labels[position]} = {value!r} is not finite")

    def _refuse_non_finite(self, values: np.ndarray, first: int):
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            i = int(bad[0])
            raise self.non_finite_error(first + i, float(values[i]))


class _Read:
    """The Get<Type> call for the outputs of one FMI type: straight into the signal vector when
    they are Float64 in consecutive columns in call order, else into a buffer copied to them
    (Strings, and 64-bit integers exactly, to the execution's ``exact`` values)."""

    def __init__(self, functions, kind: FmiType, outputs: list, columns: list[int], signals: np.ndarray,
                 exact: dict[int, object]):
        self.kind = kind
        self.function_name = functions.value_function("Get", kind)
        self.function = functions[self.function_name]
        self.layout = _Layout(outputs, functions.prefix == "fmi3")
        self.names = [v.name for v in outputs]
        self.signals, self.exact = signals, exact
        self.column_list = columns
        consecutive = columns == list(range(columns[0], columns[0] + len(columns)))
        self.direct = kind.c_type is ctypes.c_double and consecutive  # into the signal vector itself
        if self.direct:
            self.target = ctypes.c_void_p(signals.ctypes.data + 8 * columns[0])
            self.view = self.columns = None
        else:
            self.target = (kind.c_type * len(outputs))()
            self.view = None if kind.kind == "String" else np.ctypeslib.as_array(self.target)
            self.columns = slice(columns[0], columns[0] + len(columns)) if consecutive else np.array(columns)
        self.wide = kind.beyond_double and kind.kind != "String"  # an integer not exact as a double
        self.arguments = self.layout.arguments(functions.component, self.target)

    def store(self) -> None:
        """The values of the last call into the signal vector (and the exact values)."""
        if self.kind.kind == "String":
            for column, text in zip(self.column_list, self.target):
                self.exact[column] = text.decode("utf-8", "replace") if text is not None else ""
            return
        if self.view is None:
            return
        self.signals[self.columns] = self.view
        if self.wide:
            for column, value in zip(self.column_list, self.view.tolist()):
                self.exact[column] = value


class Exchange:
    """Buffers and raw FMI functions for one component's per-step calls."""

    def __init__(self, instance: FmuInstance, signals: np.ndarray, column_of: dict,
                 transfers: dict[str, list[Transfer]], timing: dict | None, exact: dict[int, object] | None = None):
        functions = instance.functions(timing)
        version = instance.component.fmi_version
        self.name = instance.component.name
        self.component = functions.component
        self.signals = signals
        exact = {} if exact is None else exact
        self.reads: list[_Read] = []
        outputs_by_call = _by_call(instance.component.exchanged("output"))
        for kind, outputs in outputs_by_call:
            outputs = in_call_order(outputs, version == "3.0", lambda v: column_of[(self.name, v.name)])
            self.reads.append(_Read(functions, kind, outputs, [column_of[(self.name, v.name)] - 1 for v in outputs],
                                    signals, exact))
        self.writes = {}
        for phase, entries in transfers.items():
            by_name = {t[0].name: t for t in entries}
            self.writes[phase] = [_Write(functions, kind, [by_name[v.name] for v in inputs], signals, exact)
                                  for kind, inputs in _by_call([t[0] for t in entries])]
        # A Model Exchange component is integrated by the master: its instance steps it, in Python,
        # knowing where its connected inputs come from.
        self._integrated_step = instance.step if instance.component.integrated else None
        if self._integrated_step is not None:
            connected = [entry for entries in transfers.values() for entry in entries]
            writes = [write for phase_writes in self.writes.values() for write in phase_writes]
            columns = np.array([entry[1] - 1 for entry in connected], dtype=int)

            def connected_inputs():  # their sources' values (and the overrides held against them)
                return signals[columns].tobytes(), [sorted(write.held.items()) for write in writes]
            instance.watch_inputs(connected_inputs, any(entry[0].variability != "continuous" for entry in connected))
        self.do_step_name = "Model Exchange integration" if self._integrated_step else functions.do_step_name
        self.do_step = None if self._integrated_step else functions[self.do_step_name]
        if version == "3.0":
            flags = [ctypes.c_bool() for _ in range(3)]  # eventHandlingNeeded, terminateSimulation, earlyReturn
            self._terminate = flags[1]
            self._step_outputs = (*[ctypes.byref(flag) for flag in flags], ctypes.byref(ctypes.c_double()))
        else:
            self._terminate, self._step_outputs = None, None

    def step(self, t: float, h: float) -> None:
        """doStep from t over h (noSetFMUStatePriorToCurrentPoint: the master never goes back), or
        the integration of a Model Exchange component."""
        if self._integrated_step is not None:
            self._integrated_step(t, h)
            return
        if self._step_outputs is None:
            check_status(self.do_step_name, self.do_step(self.component, t, h, 1))
            return
        check_status(self.do_step_name, self.do_step(self.component, t, h, True, *self._step_outputs))
        if self._terminate.value:
            raise FmuError(f"{self.do_step_name} asked to terminate the simulation")

    def read(self) -> None:
        for read in self.reads:
            check_status(read.function_name, read.function(*read.arguments))
            read.store()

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
