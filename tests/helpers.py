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
