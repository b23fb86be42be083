"""The per-step exchange of the Gauss-Seidel master: outputs into one signal vector, and from
it into the inputs, through raw FMI calls on preallocated buffers.

Components are evaluated in the system's order. An input whose source comes earlier in that
order is set before the component's outputs are read ("early"), so a direct-feedthrough
controller acts on the plant's state at t; any other input is set just before the steps
("late"). The FMUs read and write the signal vector in place where they can (outputs with
consecutive columns, inputs taken unchanged); per step no lists, arrays or ctypes objects
are built.
"""

from __future__ import annotations

import ctypes
import math
from typing import TYPE_CHECKING

import numpy as np

from .instances import check_status

if TYPE_CHECKING:
    from .instances import FmuInstance
    from .ssp import System, Variable

_CTYPES = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}
TYPES = tuple(_CTYPES)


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


class _Write:
    """The fmi2Set<Type> calls for the connected inputs of one type and one phase.

    Inputs are ordered by their source column. Real inputs taken unchanged are set straight
    from the signal vector, one call per stretch of consecutive columns; with a transformation,
    a mapping or a held override, the values are assembled in a buffer first.
    """

    def __init__(self, functions, type_name: str, transfers: list[Transfer], signals: np.ndarray):
        transfers = sorted(transfers, key=lambda t: t[1])
        self.component = functions.component
        self.function_name = f"fmi2Set{type_name}"
        self.function = functions[self.function_name]
        self.signals = signals
        self.names = [t[0].name for t in transfers]
        self.vrs = (ctypes.c_uint * len(transfers))(*[t[0].value_reference for t in transfers])
        self.n = ctypes.c_size_t(len(transfers))
        self.buffer = (_CTYPES[type_name] * len(transfers))()
        self.view = np.frombuffer(self.buffer, dtype=float if type_name == "Real" else np.intc)
        self.columns = np.array([t[1] - 1 for t in transfers])
        self.labels = [t[2] for t in transfers]
        self.real = type_name == "Real"
        self.scale = np.array([t[3] for t in transfers])
        self.shift = np.array([t[4] for t in transfers])
        self.transformed = bool(np.any(self.scale != 1.0) or np.any(self.shift != 0.0))
        self.tables = [(position, t[5]) for position, t in enumerate(transfers) if t[5] is not None]
        self.held: dict[int, float] = {}  # position -> value overriding the connection
        # (vr pointer, count, value pointer, source values, first position, first column) per
        # direct call
        self.direct = []
        if self.real and not self.transformed:
            for first, length in _runs(list(self.columns)):
                column = int(self.columns[first])
                self.direct.append((ctypes.byref(self.vrs, 4 * first), ctypes.c_size_t(length),
                                    ctypes.c_void_p(signals.ctypes.data + 8 * column),
                                    signals[column:column + length], first, column))

    def send(self) -> None:
        """Set the inputs from their sources' columns, transformed, with the held overrides."""
        if self.direct and not self.held:
            for vrs, n, values, source, first, _ in self.direct:
                if not math.isfinite(sum(source.tolist())):
                    self._refuse_non_finite(source, first)
                check_status(self.function_name, self.function(self.component, vrs, n, values))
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
        check_status(self.function_name, self.function(self.component, self.vrs, self.n, self.buffer))

    def non_finite_error(self, position: int, value: float) -> NonFiniteSignalError:
        return NonFiniteSignalError(f"signal {self.labels[position]} = {value!r} is not finite")

    def _refuse_non_finite(self, values: np.ndarray, first: int):
        bad = np.flatnonzero(~np.isfinite(values))
        if len(bad):
            i = int(bad[0])
            raise self.non_finite_error(first + i, float(values[i]))


class Exchange:
    """Buffers and raw FMI functions for one component's per-step calls."""

    def __init__(self, instance: FmuInstance, signals: np.ndarray, column_of: dict,
                 transfers: dict[str, list[Transfer]], timing: dict | None):
        functions = instance.functions(timing)
        self.name = instance.component.name
        self.component = functions.component
        self.signals = signals
        self.reads = []  # (function name, function, vr array, n, target, buffer view, columns) per type
        for type_name in TYPES:
            outputs = sorted((v for v in instance.component.of_causality("output") if v.type == type_name),
                             key=lambda v: column_of[(self.name, v.name)])
            if not outputs:
                continue
            vrs = (ctypes.c_uint * len(outputs))(*[v.value_reference for v in outputs])
            columns = [column_of[(self.name, v.name)] - 1 for v in outputs]
            consecutive = columns == list(range(columns[0], columns[0] + len(columns)))
            function_name = f"fmi2Get{type_name}"
            function = functions[function_name]
            n = ctypes.c_size_t(len(outputs))
            if type_name == "Real" and consecutive:
                # Consecutive Real outputs are written by the FMU straight into the signal vector.
                target = ctypes.c_void_p(signals.ctypes.data + 8 * columns[0])
                self.reads.append((function_name, function, vrs, n, target, None, None))
            else:
                buffer = (_CTYPES[type_name] * len(outputs))()
                place = slice(columns[0], columns[0] + len(columns)) if consecutive else np.array(columns)
                self.reads.append((function_name, function, vrs, n, buffer,
                                   np.frombuffer(buffer, dtype=float if type_name == "Real" else np.intc), place))
        self.writes = {phase: [_Write(functions, type_name, [t for t in entries if t[0].type == type_name],
                                      signals)
                               for type_name in TYPES if any(t[0].type == type_name for t in entries)]
                       for phase, entries in transfers.items()}
        self.do_step = functions["fmi2DoStep"]

    def read(self) -> None:
        signals = self.signals
        for function_name, function, vrs, n, target, view, columns in self.reads:
            check_status(function_name, function(self.component, vrs, n, target))
            if view is not None:
                signals[columns] = view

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
