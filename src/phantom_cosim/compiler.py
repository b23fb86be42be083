"""Compiling C into a shared library with the machine's C compiler: the FMUs' binaries and the
master's step plan."""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
from pathlib import Path


class CompilerError(RuntimeError):
    """A C library could not be compiled."""


# The binaries build without a warning under these and gcc -fanalyzer (a test checks, with
# -Werror; a build does not fail on a warning a newer compiler adds).
WARNINGS = ["-Wall", "-Wextra"]


def compile_library(sources: list[Path], target: Path, flags: list[str], libraries: list[str], what: str) -> Path:
    """Compile C files into the shared library ``target`` with $CC (default gcc)."""
    compiler = shlex.split(os.environ.get("CC", "gcc"))
    if shutil.which(compiler[0]) is None:
        raise CompilerError(f"no C compiler '{compiler[0]}' to build {what} (set CC or install gcc)")
    command = [*compiler, "-shared", "-fPIC", "-O2", *WARNINGS, "-fvisibility=hidden", *flags,
               "-o", str(target), *map(str, sources), *libraries]
    completed = subprocess.run(command, capture_output=True, text=True)
    if completed.returncode != 0:
        raise CompilerError(f"compiling {what} failed:\n{shlex.join(command)}\n{completed.stderr}")
    return target
