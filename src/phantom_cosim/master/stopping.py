"""Stopping an execution at a step boundary: on request, from anywhere.

The master installs no signal handler of its own: signal policy is the program's. Two ways
to stop a running Execution between two steps, with its rows kept (it raises
SimulationInterrupted there):

- ``execution.request_stop()``, from another thread, an observer or a signal handler;
- ``with SIGNALS.on_signals(): ...``: while inside, SIGINT, SIGTERM and SIGHUP request a stop
  of every execution that is running (a signal while none runs, or a second one, raises
  KeyboardInterrupt at once, as Python's default does). The command line uses this for the
  whole of a command.

A stop is checked before and after every step and the instantiation, so a request made during
the last step still ends the run as interrupted, not complete.
"""

from __future__ import annotations

import signal
import threading
from contextlib import contextmanager


class StopRequest:
    """A request to stop at the next step boundary; ``signum`` is the signal it stands for
    (SIGINT for a plain request), 0 while none was made."""

    HANDLED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

    def __init__(self):
        self.signum = 0
        self.running = 0  # executions inside a step loop, which will honour the request
        self._count_lock = threading.Lock()  # executions run in threads too

    def request(self, signum: int = signal.SIGINT) -> None:
        if not self.signum:
            self.signum = signum

    def _on_signal(self, signum, frame):
        already = self.signum
        self.request(signum)
        if already or not self.running:
            raise KeyboardInterrupt

    @contextmanager
    def on_signals(self):
        """While inside (main thread only): SIGINT, SIGTERM and SIGHUP request a stop; a signal
        that was ignored when entering stays ignored (``nohup``). The handlers are restored and
        the request cleared on leaving."""
        previous = {}
        if threading.current_thread() is threading.main_thread():
            for signum in self.HANDLED:
                if signal.getsignal(signum) not in (signal.SIG_IGN, None):
                    previous[signum] = signal.signal(signum, self._on_signal)
        try:
            yield self
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
            self.signum = 0

    @contextmanager
    def honoured(self):
        """Marks an execution's step loop as running (it checks the request at each boundary)."""
        with self._count_lock:
            self.running += 1
        try:
            yield
        finally:
            with self._count_lock:
                self.running -= 1


# The process's signals, for programs that want them to stop running executions.
SIGNALS = StopRequest()
