"""The local Dask cluster's processes: how many are useful, and the terminal's signals kept
from them (the process that owns the cluster stops them)."""

from __future__ import annotations

import os
import signal
import threading
from contextlib import contextmanager

from ..master.stopping import StopRequest


def local_cores() -> int:
    """The cores this process may run on (its affinity, which a container or taskset may make
    fewer than the machine's): as many local workers as are useful, since a worker runs one case
    at a time."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


@contextmanager
def signals_held_back():
    """SIGINT, SIGTERM and SIGHUP held back while a local cluster starts. Its threads and worker
    processes inherit the blocked mask and keep it, so a Ctrl-C (sent to the whole process group)
    reaches this process alone, which stops the workers itself (they would each print a
    traceback). In this process a signal that comes meanwhile (to a thread started before) waits
    for the cluster to be whole, so that it is closed, not left half-started, and is then handled
    as it would have been."""
    if not hasattr(signal, "pthread_sigmask"):  # Windows: no process groups to signal
        yield
        return
    from multiprocessing import resource_tracker

    # Started later, from a cluster's thread, the tracker would unblock SIGINT and SIGTERM there.
    resource_tracker.ensure_running()
    arrived: list[int] = []
    handlers = {}
    if threading.current_thread() is threading.main_thread():
        handlers = {signum: signal.signal(signum, lambda signum, frame: arrived.append(signum))
                    for signum in StopRequest.HANDLED if callable(signal.getsignal(signum))}
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, StopRequest.HANDLED)
    try:
        yield
    finally:
        for signum, handler in handlers.items():
            signal.signal(signum, handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        if arrived:
            handlers[arrived[0]](arrived[0], None)
