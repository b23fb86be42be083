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


def native_compiler(what: str) -> list[str]:
    """$CC (default gcc), the compiler of libraries for this machine."""
    compiler = shlex.split(os.environ.get("CC", "gcc"))
    if shutil.which(compiler[0]) is None:
        raise CompilerError(f"no C compiler '{compiler[0]}' to build {what} (set CC or install gcc)")
    return compiler


def run_compiler(command: list[str], what: str) -> None:
    completed = subprocess.run(command, capture_output=True, text=True)
    if completed.returncode != 0:
        raise CompilerError(f"compiling {what} failed:\n{shlex.join(command)}\n{completed.stderr}")


def compile_library(sources: list[Path], target: Path, flags: list[str], libraries: list[str], what: str,
                    compiler: list[str] | None = None) -> Path:
    """Compile C files (or objects) into the shared library ``target``, with ``compiler`` or
    else the machine's own."""
    compiler = compiler or native_compiler(what)
    run_compiler([*compiler, "-shared", "-O2", *WARNINGS, *flags, "-o", str(target), *map(str, sources),
                  *libraries], what)
    return target
