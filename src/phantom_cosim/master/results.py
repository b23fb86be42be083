"""What a run produced: every output at every communication point, and how a run can fail."""

from __future__ import annotations

import csv
import difflib
import io
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..naming import element_names

if TYPE_CHECKING:
    from .ssp import System


@dataclass
class SimulationResult:
    """Rows of ``time`` and every output, each row holding the values at its time.

    ``result["plant.q[2]"]`` is one column, ``result.vector("plant.q")`` the columns
    ``q[1]``..``q[3]``, ``result.time`` the times.

    Attributes:
        names: ``time``, then every output as ``component.variable``.
        data: one row per recorded point, one column per name.
        types: each column's FMI type.
        parameters: the values set, per component.
        step: the communication step (s).
        start_time: the start (s).
        stop_time: the stop time asked for (s).
        error: why the run stopped early, or None when it completed.
        log: the FMUs' log messages.
        real_time: deadline statistics of a paced run.
        system: the system that produced the rows.
        exact: the exact values of the columns a double cannot hold (Strings, 64-bit integers).
    """

    names: list[str]
    data: np.ndarray
    types: list[str]
    parameters: dict[str, dict[str, object]]
    step: float
    start_time: float
    stop_time: float
    error: str | None = None
    log: list[str] = field(default_factory=list)
    real_time: dict | None = None  # deadline statistics of a paced run
    system: System | None = None   # the system that produced the rows
    # The exact values of the columns a double cannot hold: Strings (NaN in data), 64-bit integers
    exact: dict[str, list] = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        return self.error is None

    @property
    def time(self) -> np.ndarray:
        return self.data[:, 0]

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.exact:
            values = self.exact[name]
            return np.array(values, dtype=object if values and isinstance(values[0], str) else None)
        try:
            return self.data[:, self.names.index(name)]
        except ValueError:
            close = difflib.get_close_matches(name, self.names, n=3)
            raise KeyError(f"no result column {name!r}; closest: {', '.join(close)}") from None

    def vector(self, name: str, n: int = 3) -> np.ndarray:
        """Columns ``name[1]``..``name[n]`` as an (rows, n) array."""
        return np.column_stack([self[element] for element in element_names(name, n)])

    def write_csv(self, path) -> None:
        formats = csv_formats(self.types)
        with open(path, "w", encoding="utf-8", newline="\n") as stream:
            stream.write(csv_header(self.names))
            if not self.exact:
                np.savetxt(stream, self.data, fmt=formats, delimiter=",")
                return
            columns = {self.names.index(name): values for name, values in self.exact.items()}
            for i, row in enumerate(self.data.tolist()):
                for column, values in columns.items():
                    row[column] = csv_field(values[i])
                stream.write(",".join(f % v for f, v in zip(formats, row)) + "\n")


def csv_formats(types: list[str]) -> list[str]:
    """The format of each results column by its type: Reals to the last bit, integers as
    integers, Strings as they are (quoted by :func:`csv_field`)."""
    return ["%.17g" if t == "Real" else "%s" if t == "String" else "%d" for t in types]


def csv_field(value):
    """An exact value for its column's format: a String quoted as one CSV field, an integer as it is."""
    return '"' + value.replace('"', '""') + '"' if isinstance(value, str) else value


def csv_header(names: list[str]) -> str:
    """The header line of a results file: the column names, quoted as the csv module quotes
    them (a component or variable name may hold a comma)."""
    line = io.StringIO()
    csv.writer(line, lineterminator="\n").writerow(names)
    return line.getvalue()


class SimulationError(RuntimeError):
    """A component failed during the run; ``result`` holds the rows computed before (when they
    were recorded in memory)."""

    def __init__(self, message: str, result: SimulationResult | None = None):
        super().__init__(message)
        self.result = result


class SimulationInterrupted(Exception):
    """A stop was requested during a run (see :mod:`phantom_cosim.master.stopping`): it stopped
    between two steps; ``result`` holds the rows before, ``signum`` the signal it stands for."""

    def __init__(self, message: str, result: SimulationResult | None = None, signum: int = 2):
        super().__init__(message)
        self.result = result
        self.signum = signum
