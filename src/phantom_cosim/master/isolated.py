"""An execution whose FMUs run in a child process (see :mod:`phantom_cosim.master.supervised`),
for FMUs that may crash: its observers are here and see every point as the child sends it, so
an FMU that kills the process or hangs in a call ends the run as that component's failure,
naming the call, with every point before it recorded (results, metrics, plots).

The child runs the ordinary :class:`~phantom_cosim.master.execution.Execution`, with its calls
journaled (so the Python exchange, not the native step plan); each point crosses a pipe.
"""

from __future__ import annotations

import numpy as np

from ..outputs import OutputError
from .execution import Execution
from .observers import Observer
from .results import SimulationError, SimulationInterrupted
from .stopping import SIGNALS
from .supervised import CALL_TIMEOUT, ChildFailed, supervised


class _Forwarder(Observer):
    """In the child: every point, sent to the parent."""

    def __init__(self, send):
        self.send = send
        self._exact = {}

    def start(self, execution):
        self._exact = execution.exact

    def record(self, t, signals):
        self.send(("point", t, signals.tobytes(), list(self._exact.values()) if self._exact else None))


def _run_in_child(send, system, values, step, start_time, real_time, stop) -> None:
    execution = Execution(system, values, step, start_time, real_time)
    execution.add_observer(_Forwarder(send))
    failure = None
    try:
        with execution:
            execution.initialize()
            execution.simulate_until(stop)
    except SimulationInterrupted as error:
        failure = (str(error), error.signum)
    except SimulationError as error:
        failure = (str(error), None)
    send(("end", failure, execution.log, execution.pacer.statistics() if execution.pacer is not None else None))


class _ReportedPacing:
    """The child's pacer, as its statistics came back."""

    def __init__(self, statistics: dict):
        self._statistics = statistics

    def statistics(self) -> dict:
        return self._statistics


class IsolatedExecution:
    """What :func:`~phantom_cosim.master.run.run_system` needs of an Execution (initialize, then
    one ``simulate_until``), and what observers read of one, with the FMUs in a child process.
    A call that does not return within ``call_timeout`` seconds stops the child."""

    def __init__(self, system, values, step: float | None = None, start_time: float | None = None,
                 real_time: float | None = None, call_timeout: float = CALL_TIMEOUT):
        layout = Execution(system, values, step, start_time)  # the child's, which it computes alike
        self.system, self.values = system, values
        self.start_time, self.step_size = layout.start_time, layout.step_size
        self.names, self.types, self.exact = layout.names, layout.types, layout.exact
        self.real_time, self.call_timeout = real_time, call_timeout
        self.observers: list[Observer] = []
        self.time = self.start_time
        self.log: list[str] = []
        self.pacer = None
        self.error: str | None = None

    def add_observer(self, observer: Observer) -> Observer:
        self.observers.append(observer)
        return observer

    def initialize(self) -> None:
        """The observers' start; the child instantiates the FMUs when the run starts."""
        for observer in self.observers:
            observer.start(self)

    def simulate_until(self, t: float) -> None:
        # A first signal is forwarded to the child, which stops at its next step boundary.
        with SIGNALS.honoured():
            try:
                for message in supervised(_run_in_child, (self.system, self.values, self.step_size, self.start_time,
                                                          self.real_time, t), self.call_timeout):
                    self._receive(*message)
            except ChildFailed as error:
                self.error = str(error)
            except OutputError as error:
                self.error = f"at t = {self.time:.6g} s: {error}"
        if self.error is not None:
            raise SimulationError(self.error)

    def _receive(self, kind: str, *content) -> None:
        if kind == "point":
            t, data, exact = content
            self.time = t
            if exact is not None:
                self.exact.update(zip(self.exact, exact))
            signals = np.frombuffer(data)
            for observer in self.observers:
                observer.record(t, signals)
        else:
            failure, self.log, statistics = content
            self.pacer = _ReportedPacing(statistics) if statistics is not None else None
            if failure is not None:
                message, signum = failure
                self.error = message
                if signum is not None:
                    raise SimulationInterrupted(message, signum=signum)

    def close(self) -> None:
        for observer in self.observers:
            observer.finish(self, self.error)

    def __enter__(self) -> IsolatedExecution:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
