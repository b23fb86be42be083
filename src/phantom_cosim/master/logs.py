"""The FMU logger of this process: each FMU instance's messages collected in its own log."""

from __future__ import annotations

import threading
from ctypes import byref


class _LogRouter:
    """The FMU logger of this process: each message goes to the log of the instance it came from.

    Every instance gets its own callback structure whose component environment is a key to its
    log, so two runs in threads with the same instance names keep their logs apart. pythonfmu's
    own binary (the FMUs' win64 one) calls the callbacks of the most recently instantiated FMU
    for every instance; its messages are then matched by instance name instead. The one ctypes
    logger stays alive as long as any FMU could call it.
    """

    def __init__(self):
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE
        from fmpy.fmi3 import fmi3LogMessageCallback

        self.logger = fmi2CallbackLoggerTYPE(self._record)
        self.logger3 = fmi3LogMessageCallback(self._record3)  # FMI 3.0's: no instance name, no format
        self.by_key: dict[int, tuple[str, list[str], object]] = {}  # key -> (name, log, callbacks)
        self.by_name: dict[str, list[str]] = {}
        self._next_key = 1
        self._lock = threading.Lock()

    def register(self, name: str, log: list[str]):
        """Callbacks for a new instance ``name`` whose messages go to ``log``; returns (key, callbacks)."""
        from fmpy.fmi2 import (
            calloc,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            free,
        )
        from fmpy.logging import addLoggerProxy

        with self._lock:
            key = self._next_key
            self._next_key += 1
            callbacks = fmi2CallbackFunctions()
            callbacks.logger = self.logger
            callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            callbacks.componentEnvironment = key
            addLoggerProxy(byref(callbacks))
            self.by_key[key] = (name, log, callbacks)
            self.by_name[name] = log
        return key, callbacks

    def unregister(self, key: int) -> None:
        """Forget a freed instance; its name then goes to the newest live instance of that name, if any."""
        with self._lock:
            entry = self.by_key.pop(key, None)
            if entry is None or self.by_name.get(entry[0]) is not entry[1]:
                return
            del self.by_name[entry[0]]
            for name, log, _ in reversed(self.by_key.values()):
                if name == entry[0]:
                    self.by_name[name] = log
                    break

    def _record(self, environment, instance_name, status, category, message):
        name = instance_name.decode("utf-8", "replace") if instance_name else "?"
        text = message.decode("utf-8", "replace") if message else ""
        entry = self.by_key.get(environment or 0)
        log = entry[1] if entry is not None and entry[0] == name else self.by_name.get(name)
        if log is not None:  # else no live instance has that name: nobody could read the message
            log.append(" ".join(text.split()))

    def _record3(self, environment, status, category, message):
        entry = self.by_key.get(environment or 0)
        if entry is not None:
            entry[1].append(" ".join((message.decode("utf-8", "replace") if message else "").split()))


_LOG_ROUTER: "_LogRouter | None" = None


def _log_router() -> _LogRouter:
    global _LOG_ROUTER
    if _LOG_ROUTER is None:
        _LOG_ROUTER = _LogRouter()
    return _LOG_ROUTER


def log_callbacks(name: str, log: list[str]):
    """FMI 2.0 callbacks for a new instance ``name`` that collect its messages in ``log``;
    returns (key, callbacks); :func:`release_log` with the key once it is freed. For FMI 3.0 the
    key is the instance environment and :func:`fmi3_logger` the callback."""
    return _log_router().register(name, log)


def fmi3_logger():
    return _log_router().logger3


def release_log(key: int) -> None:
    _log_router().unregister(key)
