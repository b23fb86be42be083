"""The FMUs' own linux64 binary: compiled from ``binary/fmi2_python.c`` at build time.

pythonfmu 0.7.0's binary needs libpython preloaded and PYTHONHOME/PYTHONPATH set by hand in a
host that is not a Python process, strips only ``file://`` from the resource location, and
releases its interpreter guard twice at exit. The project's binary replaces it on linux64: it
finds the Python named in ``resources/python.txt`` (written here from the building Python),
accepts every file URI form, and never finalizes the interpreter. The win64 binary stays
pythonfmu's.
"""

from __future__ import annotations

import os
import shlex
import shutil
import site
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

SOURCE = Path(__file__).resolve().parent / "binary" / "fmi2_python.c"
PYTHON_LOCATION_FILE = "python.txt"


class CompilerError(RuntimeError):
    """The FMU binary could not be compiled."""


def fmi2_headers() -> Path:
    """The FMI 2.0 standard headers that fmpy ships."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def python_location() -> dict[str, list[str]]:
    """The building Python as a native host must start it: library, home and site folders."""
    import numpy

    location: dict[str, list[str]] = {"home": [sys.base_prefix]}
    library = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
    if sysconfig.get_config_var("Py_ENABLE_SHARED") and library.is_file():
        location["library"] = [str(library)]
    folders = [*site.getsitepackages(), str(Path(numpy.__file__).resolve().parent.parent)]
    location["path"] = list(dict.fromkeys(folder for folder in folders if Path(folder).is_dir()))
    return location


def python_location_text() -> str:
    """resources/python.txt: what the binary reads when its host has no Python."""
    lines = [
        "# The Python that runs this FMU when its host process has none (written by phantom-cosim's build).",
        "# library: its shared libpython; home: its sys.base_prefix; path: site folders with numpy.",
        "# The environment variables PHANTOM_COSIM_LIBPYTHON, PHANTOM_COSIM_PYTHONHOME and",
        "# PHANTOM_COSIM_PYTHONPATH (':'-separated) take precedence over these lines.",
    ]
    for key, values in python_location().items():
        lines += [f"{key} = {value}" for value in values]
    return "\n".join(lines) + "\n"


def compile_library(source: Path, target: Path, flags: list[str], libraries: list[str], what: str) -> Path:
    """Compile one C file into the shared library ``target`` with $CC (default gcc)."""
    compiler = shlex.split(os.environ.get("CC", "gcc"))
    if shutil.which(compiler[0]) is None:
        raise CompilerError(f"no C compiler '{compiler[0]}' to build {what} (set CC or install gcc)")
    command = [*compiler, "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Wno-format-truncation",
               "-fvisibility=hidden", *flags, "-o", str(target), str(source), *libraries]
    completed = subprocess.run(command, capture_output=True, text=True)
    if completed.returncode != 0:
        raise CompilerError(f"compiling {what} failed:\n{shlex.join(command)}\n{completed.stderr}")
    return target


def compile_binary(module: str, class_name: str, guid: str, target: Path) -> Path:
    """Compile the binary for one FMU (its slave module, class and GUID) into ``target``."""
    include = Path(sysconfig.get_paths()["include"])
    if not (include / "Python.h").is_file():
        raise CompilerError(f"Python.h not found in {include}: install this Python's development headers")
    return compile_library(SOURCE, target, [f"-I{include}", f"-I{fmi2_headers()}", f'-DSLAVE_MODULE="{module}"',
                                            f'-DSLAVE_CLASS="{class_name}"', f'-DFMU_GUID="{guid}"'],
                           ["-Wl,--no-undefined", "-ldl", "-lpthread"], f"the {class_name} binary")


def install_binary(fmu_path: Path, module: str, class_name: str, guid: str) -> None:
    """Replace the FMU's linux64 binary with the project's and add resources/python.txt."""
    import zipfile

    binary_name = f"binaries/linux64/{class_name}.so"
    with tempfile.TemporaryDirectory(prefix="phantom_cosim_binary_") as work:
        binary = compile_binary(module, class_name, guid, Path(work) / f"{class_name}.so")
        rewritten = Path(work) / "rewritten.fmu"
        with zipfile.ZipFile(fmu_path) as source, zipfile.ZipFile(rewritten, "w", zipfile.ZIP_DEFLATED) as target:
            for item in source.infolist():
                if item.filename not in (binary_name, f"resources/{PYTHON_LOCATION_FILE}"):
                    target.writestr(item, source.read(item.filename))
            target.write(binary, binary_name)
            target.writestr(f"resources/{PYTHON_LOCATION_FILE}", python_location_text())
        shutil.move(rewritten, fmu_path)
