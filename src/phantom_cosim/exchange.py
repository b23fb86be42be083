"""The per-step exchange of the Gauss-Seidel master: outputs into one signal vector, and from
it into the inputs, through raw FMI calls on preallocated buffers.

Components are evaluated in the system's order. An input whose source comes earlier in that
order is set before the component's outputs are read ("early"), so a direct-feedthrough
controller acts on the plant's state at t; any other input is set just before the steps
("late"). Per step only numbers move between the signal vector and the buffers; no lists,
arrays or ctypes objects are built.
"""

from __future__ import annotations

import ctypes
import math
from typing import TYPE_CHECKING

import numpy as np

from .fmu_runtime import check_status

if TYPE_CHECKING:
    from .fmu_runtime import FmuInstance
    from .system import System, Variable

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


class _Write:
    """One fmi2Set<Type> call: connected inputs of one type and one phase."""

    def __init__(self, functions, type_name: str, transfers: list[Transfer]):
        self.component = functions.component
        self.function_name = f"fmi2Set{type_name}"
        self.function = functions[self.function_name]
        self.names = [t[0].name for t in transfers]
        self.vrs = (ctypes.c_uint * len(transfers))(*[t[0].value_reference for t in transfers])
        self.n = len(transfers)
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

    def send(self, signals: np.ndarray) -> None:
        """Set the inputs from their sources' columns, transformed, with the held overrides."""
        view = self.view
        if self.real:
            np.take(signals, self.columns, out=view)
            if self.transformed:
                view *= self.scale
                view += self.shift
        else:
            view[:] = signals[self.columns]
            for position, table in self.tables:
                view[position] = table.get(int(view[position]), view[position])
        for position, value in self.held.items():
            view[position] = value
        if self.real and not math.isfinite(view.sum()):
            i = int(np.flatnonzero(~np.isfinite(view))[0])
            raise NonFiniteSignalError(f"signal {self.labels[i]} = {float(view[i])!r} is not finite")
        check_status(self.function_name, self.function(self.component, self.vrs, self.n, self.buffer))


class Exchange:
    """Buffers and raw FMI functions for one component's per-step calls."""

    def __init__(self, instance: FmuInstance, signals: np.ndarray, column_of: dict,
                 transfers: dict[str, list[Transfer]], timing: dict | None):
        functions = instance.functions(timing)
        self.name = instance.component.name
        self.component = functions.component
        self.reads = []  # (function name, function, vr array, n, target, view, columns) per type
        for type_name in TYPES:
            outputs = [v for v in instance.component.of_causality("output") if v.type == type_name]
            if not outputs:
                continue
            vrs = (ctypes.c_uint * len(outputs))(*[v.value_reference for v in outputs])
            columns = [column_of[(self.name, v.name)] - 1 for v in outputs]
            function_name = f"fmi2Get{type_name}"
            function = functions[function_name]
            if type_name == "Real" and columns == list(range(columns[0], columns[0] + len(columns))):
                # Contiguous Real outputs are written by the FMU straight into the signal vector.
                target = ctypes.cast(signals.ctypes.data + 8 * columns[0], ctypes.POINTER(ctypes.c_double))
                self.reads.append((function_name, function, vrs, len(outputs), target, None, None))
            else:
                buffer = (_CTYPES[type_name] * len(outputs))()
                self.reads.append((function_name, function, vrs, len(outputs), buffer,
                                   np.frombuffer(buffer, dtype=np.intc if type_name != "Real" else float),
                                   np.array(columns)))
        self.writes = {phase: [_Write(functions, type_name, [t for t in entries if t[0].type == type_name])
                               for type_name in TYPES if any(t[0].type == type_name for t in entries)]
                       for phase, entries in transfers.items()}
        self.do_step = functions["fmi2DoStep"]

    def read(self, signals: np.ndarray) -> None:
        for function_name, function, vrs, n, target, view, columns in self.reads:
            check_status(function_name, function(self.component, vrs, n, target))
            if view is not None:
                signals[columns] = view

    def write(self, phase: str, signals: np.ndarray) -> None:
        for write in self.writes[phase]:
            write.send(signals)

    def step(self, t: float, h: float) -> None:
        check_status("fmi2DoStep", self.do_step(self.component, t, h, 1))

    def connected_input(self, name: str) -> tuple[_Write, int] | None:
        """The write and position that carry connected input ``name``, if it is connected."""
        for writes in self.writes.values():
            for write in writes:
                if name in write.names:
                    return write, write.names.index(name)
        return None
