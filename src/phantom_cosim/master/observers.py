"""Observers of an execution: they see every communication point after its exchange (rows in
memory, a CSV file written as it comes, progress, step timing)."""

from __future__ import annotations

import os
import shutil
import time
from array import array
from pathlib import Path
from typing import Callable

import numpy as np

from ..outputs import OutputError
from .parameters import parameter_values
from .results import SimulationResult, csv_field, csv_formats, csv_header


class Observer:
    """Sees every communication point of an execution, after its exchange.

    An observer that is not ``live`` may see the points in stretches, after they happened
    (:meth:`record_points`), so that the master can run many steps in one native call; a live
    one (the default: it may read the execution or the clock at each point) sees each point
    as it happens."""

    # The file it writes, if any: two observers of one execution may not write the same one.
    output_path: Path | None = None
    live = True

    def start(self, execution) -> None:
        """Called once by the Execution ``execution``, before the first point (the layout of
        ``execution.names`` is fixed)."""

    def record(self, t: float, signals: np.ndarray) -> None:
        """The outputs at t, in the order of ``execution.names[1:]``; do not keep the array."""

    def record_points(self, rows: np.ndarray) -> None:
        """Consecutive points, one per row: the time, then the outputs as :meth:`record` gets
        them; do not keep the array."""
        for row in rows:
            self.record(float(row[0]), row[1:])

    def finish(self, execution, error: str | None) -> None:
        """Called once when the execution closes; ``error`` says why it stopped early."""


class MemoryRecorder(Observer):
    """Keeps every ``every``-th point in memory (none for 0); :meth:`result` gives them as a
    SimulationResult."""

    live = False

    def __init__(self, every: int = 1):
        self.every = every
        self._blocks: list[np.ndarray] = []  # the kept rows, a block of one or more at a time
        self._exact: list[list] = []  # per kept point, the execution's exact values (Strings, 64-bit integers)
        self._seen = 0
        self._execution = None  # the Execution, from start()

    def start(self, execution):
        self._execution = execution

    def record(self, t, signals):
        if self.every and self._seen % self.every == 0:
            row = np.empty((1, len(signals) + 1))
            row[0, 0] = t
            row[0, 1:] = signals
            self._blocks.append(row)
            if self._execution.exact:
                self._exact.append(list(self._execution.exact.values()))
        self._seen += 1

    def record_points(self, rows):
        if self._execution.exact:  # the exact values are those of the execution's current point
            super().record_points(rows)
            return
        if self.every:
            first = -self._seen % self.every  # the first row whose point is kept
            self._blocks.append(rows[first::self.every].copy())
        self._seen += len(rows)

    def result(self, error: str | None = None) -> SimulationResult:
        execution = self._execution
        width = len(execution.names)
        data = np.concatenate(self._blocks) if self._blocks else np.empty((0, width))
        exact = {execution.names[column + 1]: [row[i] for row in self._exact]
                 for i, column in enumerate(execution.exact)}
        return SimulationResult(execution.names, data, execution.types,
                                parameter_values(execution.system, execution.values), execution.step_size,
                                execution.start_time, execution.time, error, list(execution.log),
                                system=execution.system, exact=exact)


class CsvRecorder(Observer):
    """Writes every ``every``-th point to a CSV file as it comes: ``time``, then every output.

    Rows go to ``<name>.partial`` in whole lines, ``flush_every`` rows at a time; when the
    execution closes (complete or not) the file is renamed to ``path``. If writing fails (a
    full disk), the file is cut back to the last whole flush and the run stops with an
    OutputError that names the file and says after which row and time the table is cut (it
    still gets its final name: the rows are right, only fewer); a killed process leaves only
    the ``.partial`` file. If
    the file or its folder was removed during the run, both are made again from the rows still
    held by the open file (``restored`` is then true).
    """

    def __init__(self, path, every: int = 1, flush_every: int = 1000):
        self.path = self.output_path = Path(path)
        self.partial = self.path.with_name(self.path.name + ".partial")
        self.every = every
        self.flush_every = flush_every
        self._stream = None
        self._formats: list[str] = []
        self._exact: dict[int, object] = {}
        self._lines: list[str] = []
        self._seen = 0
        self._written = 0  # bytes on disk in whole lines
        self._rows_written, self._rows_pending = 0, 0  # data rows on disk, and in _lines
        self._last_written_time = self._last_pending_time = None
        self.restored = False

    live = False

    def start(self, execution):
        self._formats = csv_formats(execution.types)
        self._exact = execution.exact
        try:
            self._stream = open(self.partial, "w+b")  # read back if the file is removed meanwhile
        except OSError as error:
            raise OutputError(f"cannot write {self.partial}: {error.strerror}") from None
        self._lines.append(csv_header(execution.names))
        self._write()

    def record(self, t, signals):
        if self._seen % self.every == 0:
            formats, values = self._formats, signals.tolist()
            for column, value in self._exact.items():
                values[column] = csv_field(value)
            self._lines.append(",".join([formats[0] % t] + [f % v for f, v in zip(formats[1:], values)]) + "\n")
            self._rows_pending, self._last_pending_time = self._rows_pending + 1, t
            if len(self._lines) >= self.flush_every:
                self._write()
        self._seen += 1

    def _write(self) -> None:
        data = "".join(self._lines).encode("utf-8")
        self._lines.clear()
        try:
            self._stream.write(data)
            self._stream.flush()
        except OSError as error:
            self._stream.truncate(self._written)
            kept = ("no row" if self._last_written_time is None else
                    f"its first {self._rows_written} rows, to t = {self._last_written_time:.6g} s")
            raise OutputError(f"cannot write {self.partial}: {error.strerror or error}; {self.path.name} is cut "
                              f"there and holds {kept}") from None
        self._written += len(data)
        self._rows_written += self._rows_pending
        self._last_written_time = self._last_pending_time if self._rows_pending else self._last_written_time
        self._rows_pending = 0

    @property
    def rows_written(self) -> int:
        """Data rows in the file, in whole lines (fewer than recorded when a write failed)."""
        return self._rows_written

    def finish(self, execution, error):
        if self._stream is None:
            return
        try:
            if self._lines:
                self._write()
        finally:
            try:
                if not self._in_place():
                    self._restore()
            finally:
                self._stream.close()
            os.replace(self.partial, self.path)

    def _in_place(self) -> bool:
        """Whether the open file is still the one at its path."""
        try:
            here, opened = os.stat(self.partial), os.fstat(self._stream.fileno())
        except FileNotFoundError:
            return False
        return (here.st_dev, here.st_ino) == (opened.st_dev, opened.st_ino)

    def _restore(self) -> None:
        self.partial.parent.mkdir(parents=True, exist_ok=True)
        self._stream.seek(0)
        with open(self.partial, "wb") as copy:
            shutil.copyfileobj(self._stream, copy)
        self.restored = True


class ProgressObserver(Observer):
    """Calls ``callback(t)`` at every point after the first (at the last point of each stretch
    when the master runs stretches of steps natively)."""

    live = False

    def __init__(self, callback: Callable[[float], None]):
        self.callback = callback
        self._first = True

    def record_points(self, rows):
        if len(rows):  # the progress reached, once per stretch
            self.record(float(rows[-1, 0]), rows[-1, 1:])

    def record(self, t, signals):
        if self._first:
            self._first = False
        else:
            self.callback(t)


class StepTimer(Observer):
    """Wall-clock time between consecutive points: the cost of each macro step."""

    def __init__(self):
        self.stamps = array("d")

    def record(self, t, signals):
        self.stamps.append(time.perf_counter())

    def step_seconds(self) -> np.ndarray:
        return np.diff(np.frombuffer(self.stamps, dtype=float))
