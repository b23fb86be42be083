"""The FMI call a process is making, kept where the process that supervises it can read it after
a crash: before each call, the component, the function and (for a doStep) its time; after it,
that it returned.

An FMU that segfaults, aborts or calls ``_exit`` takes its process with it, and one whose call
never returns leaves nothing to catch: only another process can tell which call that was. The
record is a small block of shared memory (no system call per FMI call); a process that
supervises none has no journal and its calls go unwrapped.
"""

from __future__ import annotations

import math
import struct
import time

_ENTRY_BYTES = 240
# sequence number of the call, whether it is in progress, doStep's time (NaN for other calls),
# "component: function"
_RECORD = struct.Struct(f"<Q?d{_ENTRY_BYTES}s")
_IN_CALL = struct.Struct("<?")  # at offset 8
SIZE = _RECORD.size


class CallJournal:
    """The record in ``memory`` (a writable buffer of SIZE bytes shared with the supervisor)."""

    def __init__(self, memory):
        self.memory = memory
        self._sequence = 0

    def begin(self, entry: str | bytes, t: float = math.nan) -> None:
        """A call about to be made: ``entry`` says which (``controller: fmi2DoStep``), ``t`` its time."""
        self._sequence += 1
        _RECORD.pack_into(self.memory, 0, self._sequence, True, t, entry if isinstance(entry, bytes) else
                          entry.encode("utf-8")[:_ENTRY_BYTES])

    def end(self) -> None:
        _IN_CALL.pack_into(self.memory, 8, False)

    def read(self) -> tuple[int, bool, str]:
        """(sequence number, in a call, what the call is: ``controller: fmi2DoStep at t = 0.5 s``)."""
        sequence, in_call, t, entry = _RECORD.unpack_from(self.memory, 0)
        what = entry.rstrip(b"\0").decode("utf-8", "replace")
        if what and not math.isnan(t):
            what += f" at t = {t:.6g} s"
        return sequence, in_call, what

    def wrap(self, function, entry: str, do_step: bool):
        """``function`` recorded before and after each call (a doStep with its time, its second
        argument)."""
        entry_bytes = entry.encode("utf-8")[:_ENTRY_BYTES]  # encoded once, not at every call
        begin, end = self.begin, self.end

        def journaled(*args):
            begin(entry_bytes, float(args[1]) if do_step else math.nan)
            result = function(*args)
            end()
            return result
        return journaled

    def watch_slave(self, slave, name: str) -> None:
        """Every call that fmpy's FMU2Slave or FMU3Slave ``slave`` makes, recorded as ``name``'s."""
        call = slave._call  # fmpy's one gate to the FMI functions (fmpy 0.3.32)

        def journaled(function_name, *args):
            self.begin(f"{name}: {function_name}", float(args[1]) if function_name.endswith("DoStep") else math.nan)
            result = call(function_name, *args)
            self.end()
            return result
        slave._call = journaled


class Watch:
    """The supervisor's view of a journal: how long its current call has been in progress."""

    def __init__(self, journal: CallJournal, clock=time.monotonic):
        self.journal = journal
        self._clock = clock
        self._seen, self._since = -1, clock()

    def stuck_for(self) -> tuple[float, str]:
        """(seconds the same call has been in progress, 0 between calls; what the call is)."""
        sequence, in_call, what = self.journal.read()
        now = self._clock()
        if sequence != self._seen:
            self._seen, self._since = sequence, now
        return (now - self._since if in_call else 0.0), what


ACTIVE: CallJournal | None = None  # this process's, when a supervisor watches it


def journaled(function, entry: str, do_step: bool):
    """A raw FMI function, recorded in this process's journal if it has one (see :meth:`CallJournal.wrap`)."""
    return function if ACTIVE is None else ACTIVE.wrap(function, entry, do_step)


def loaded(name: str, load):
    """``load()``, which loads component ``name``'s binary into an fmpy slave, and the slave's
    calls from then on, recorded in this process's journal if it has one."""
    if ACTIVE is None:
        return load()
    ACTIVE.begin(f"{name}: loading its binary")
    slave = load()
    ACTIVE.end()
    ACTIVE.watch_slave(slave, name)
    return slave
