"""Shared by the tests: the command line as installed, a native host's environment, edited .ssp copies."""

import os
import subprocess
import sys
import time
import zipfile
from pathlib import Path

_SCRIPT = Path(sys.executable).parent / "phantom-cosim"
COMMAND = [str(_SCRIPT)] if _SCRIPT.exists() else [sys.executable, "-m", "phantom_cosim.app.cli"]
# What a login shell gives a native host: no PYTHONHOME, PYTHONPATH or LD_PRELOAD.
MINIMAL_ENVIRONMENT = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/root"), "LANG": "C.UTF-8"}


def edited_ssp(ssp, target, edit):
    """Copy ``ssp`` to ``target``; ``edit(name, data)`` returns each member's new bytes, or
    None to leave the member out."""
    with zipfile.ZipFile(ssp) as source, zipfile.ZipFile(target, "w") as destination:
        for item in source.infolist():
            data = edit(item.filename, source.read(item.filename))
            if data is not None:
                destination.writestr(item, data)
    return target


def wait_until(condition, timeout: float) -> None:
    """Poll ``condition()`` every 50 ms until it holds or ``timeout`` seconds have passed (the
    test's own assertions then say what went wrong)."""
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.05)


def lines_in(path) -> int:
    """How many lines the file ``path`` has so far (0 while it does not exist)."""
    return len(path.read_text().splitlines()) if path.exists() else 0


def stopped_by_signal(arguments, cwd, watched, lines: int, signum: int, timeout: float) -> tuple[int, str]:
    """Run the command line with ``arguments``, send it ``signum`` once the file ``watched`` has
    ``lines`` lines, and give its exit status and stderr."""
    process = subprocess.Popen(COMMAND + arguments, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    wait_until(lambda: lines_in(watched) >= lines, timeout)
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=timeout)
    return process.returncode, stderr


# Every logger fmi2_callbacks made: fmpy's native logger proxy forwards every FMU's messages to
# the last logger it was given (one global), for as long as the process runs.
_LOGGERS: list = []


def fmi2_callbacks(log: list):
    """FMI 2.0 callback functions (fmpy's) whose logger appends (status, message) to ``log``;
    keep the result alive while an instance uses it."""
    from ctypes import byref

    from fmpy.fmi2 import (
        calloc,
        fmi2CallbackAllocateMemoryTYPE,
        fmi2CallbackFreeMemoryTYPE,
        fmi2CallbackFunctions,
        fmi2CallbackLoggerTYPE,
        free,
    )
    from fmpy.logging import addLoggerProxy

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(
        lambda env, instance, status, category, message: log.append((status, message.decode())))
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    _LOGGERS.append(callbacks.logger)
    addLoggerProxy(byref(callbacks))
    return callbacks
