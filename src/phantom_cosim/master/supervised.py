"""Work that calls FMUs, done in a child process that this one supervises: a crash or a hang of
an FMU there is an error here, naming the FMI call it happened in.

In-process, nothing survives an FMU that segfaults, aborts or calls ``_exit`` (the process goes
with it, whatever handler is installed), and nothing interrupts a call that never returns. The
child is spawned (a fresh interpreter that inherits nothing but its arguments) and runs
``target(send, *args)``: ``send(message)`` passes a picklable object here as it goes. It keeps
a :class:`~phantom_cosim.master.journal.CallJournal` of its FMI calls in memory
shared with this process, which reads it when the child dies before it said it finished, and
watches it for a call that stays in progress longer than the time limit (the child is then
killed). Signals: the child only records SIGINT, SIGTERM and SIGHUP as a stop request (see
:mod:`~phantom_cosim.master.stopping`); this process forwards the one it received, so a stop
from the terminal or from ``kill`` reaches the child once.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import traceback
from typing import Iterator

from . import journal
from .journal import CallJournal, Watch
from .stopping import SIGNALS

CALL_TIMEOUT = 60.0  # s an FMI call may take before its FMU is taken to hang
POLL = 0.1  # s between two looks at the journal while no message comes
SPAWN = multiprocessing.get_context("spawn")


class ChildFailed(RuntimeError):
    """The child died before it finished, or one of its FMI calls did not return in time."""


class _Started:
    """The child's first message: its signal handlers are in place (a signal forwarded before would kill it)."""


class _Finished:
    """The child's last message when its target returned."""


class _Raised:
    """The child's last message when its target raised: the traceback, a fault of the master."""

    def __init__(self, text: str):
        self.text = text


def _child(memory, connection, target, args) -> None:
    journal.ACTIVE = CallJournal(memory)
    if sys.platform.startswith("linux"):  # killed with its supervisor, even one killed with SIGKILL
        ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    for signum in SIGNALS.HANDLED:
        if signal.getsignal(signum) != signal.SIG_IGN:  # an ignored one stays ignored (nohup)
            signal.signal(signum, lambda number, frame: SIGNALS.request(number))
    connection.send(_Started())
    try:
        target(connection.send, *args)
    except BaseException:
        connection.send(_Raised(traceback.format_exc()))
        return
    connection.send(_Finished())


def _ending(exitcode: int) -> str:
    if exitcode < 0:
        return f"killed the process it ran in with {signal.Signals(-exitcode).name} ({signal.strsignal(-exitcode)})"
    return f"ended the process it ran in (exit status {exitcode}: an exit of the FMU's own)"


def supervised(target, args: tuple, call_timeout: float = CALL_TIMEOUT) -> Iterator:
    """Run ``target(send, *args)`` in a child process and yield what it sends, as it comes, until
    the target returns. Raises ChildFailed when the child dies first or a call hangs."""
    memory = SPAWN.RawArray(ctypes.c_char, journal.SIZE)
    here, there = SPAWN.Pipe(duplex=False)
    process = SPAWN.Process(target=_child, args=(memory, there, target, args), daemon=True)
    process.start()
    there.close()
    watch = Watch(CallJournal(memory))
    started, forwarded = False, 0
    try:
        while True:
            if SIGNALS.signum and started and not forwarded:
                forwarded = SIGNALS.signum
                os.kill(process.pid, forwarded)
            if here.poll(POLL):
                try:
                    message = here.recv()
                except EOFError:  # the child is gone
                    break
                if isinstance(message, _Started):
                    started = True
                    continue
                if isinstance(message, _Finished):
                    process.join()
                    return
                if isinstance(message, _Raised):
                    process.join()
                    raise RuntimeError(f"the child process failed:\n{message.text}")
                yield message
                continue
            stuck, call = watch.stuck_for()
            if stuck > call_timeout:
                process.kill()
                process.join()
                raise ChildFailed(f"{call} did not return within {call_timeout:g} s: the process it ran in was "
                                  "stopped (--call-timeout sets the limit)")
            if not process.is_alive() and not here.poll():
                break
        process.join()
        _, in_call, call = watch.journal.read()
        ending = _ending(process.exitcode)
        raise ChildFailed(f"{call} {ending}" if in_call else
                          f"an FMU {ending} between two FMI calls" + (f" (the last: {call})" if call else ""))
    finally:
        if process.is_alive():
            process.kill()
            process.join()
        here.close()
