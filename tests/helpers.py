"""Shared by the tests: the command line as installed, a native host's environment, edited .ssp copies."""

import os
import sys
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
