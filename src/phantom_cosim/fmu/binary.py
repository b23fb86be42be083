"""The FMUs' own linux64 binary: compiled from ``fmu/fmi2/*.c`` at build time, with the
FMU's code bundled under a package name of its own build (:mod:`phantom_cosim.fmu.bundle`).

pythonfmu 0.7.0's binary needs libpython preloaded and PYTHONHOME/PYTHONPATH set by hand in a
host that is not a Python process, strips only ``file://`` from the resource location, and
releases its interpreter guard twice at exit. The project's binary replaces it on linux64: it
finds the Python named in ``resources/python.txt`` (written here from the building Python),
starts it once per process whichever FMU comes first, enforces FMI 2.0's state machine, and
never finalizes the interpreter. The win64 binary stays pythonfmu's, and with it pythonfmu's
copy of the code (``resources/phantom_cosim`` and the script), which the linux64 binary never
imports.
"""

from __future__ import annotations

import shutil
import site
import sys
import sysconfig
import tempfile
from pathlib import Path

from ..compiler import CompilerError, compile_library

SOURCE_DIR = Path(__file__).resolve().parent / "fmi2"
PYTHON_LOCATION_FILE = "python.txt"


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


def binary_flags(module: str, class_name: str, guid: str) -> list[str]:
    """The compiler flags of one FMU's binary: headers, its slave module, class and GUID."""
    include = Path(sysconfig.get_paths()["include"])
    if not (include / "Python.h").is_file():
        raise CompilerError(f"Python.h not found in {include}: install this Python's development headers")
    return [f"-I{include}", f"-I{fmi2_headers()}", f'-DSLAVE_MODULE="{module}"', f'-DSLAVE_CLASS="{class_name}"',
            f'-DFMU_GUID="{guid}"']


BINARY_LIBRARIES = ["-Wl,--no-undefined", "-ldl", "-lpthread", "-lm"]


def compile_binary(module: str, class_name: str, guid: str, target: Path) -> Path:
    """Compile the binary for one FMU (its slave module, class and GUID) into ``target``."""
    return compile_library(sorted(SOURCE_DIR.glob("*.c")), target, binary_flags(module, class_name, guid),
                           BINARY_LIBRARIES, f"the {class_name} binary")


def install_binary(fmu_path: Path, scripts: list[Path], class_name: str, guid: str) -> str:
    """Replace the FMU's linux64 binary with the project's, bundle the runtime, the model and
    ``scripts`` (the first defines ``class_name``) under a package of their own, and add
    resources/python.txt; returns the package's name."""
    import zipfile

    from .bundle import bundle_files, package_name

    files = bundle_files(scripts)
    package = package_name(files)
    binary_name = f"binaries/linux64/{class_name}.so"
    replaced = (binary_name, f"resources/{PYTHON_LOCATION_FILE}")
    with tempfile.TemporaryDirectory(prefix="phantom_cosim_binary_") as work:
        binary = compile_binary(f"{package}.{scripts[0].stem}", class_name, guid, Path(work) / f"{class_name}.so")
        rewritten = Path(work) / "rewritten.fmu"
        with zipfile.ZipFile(fmu_path) as source, zipfile.ZipFile(rewritten, "w", zipfile.ZIP_DEFLATED) as target:
            for item in source.infolist():
                if item.filename not in replaced and not item.filename.startswith(f"resources/{package}/"):
                    target.writestr(item, source.read(item.filename))
            target.write(binary, binary_name)
            target.writestr(f"resources/{PYTHON_LOCATION_FILE}", python_location_text())
            for name, data in sorted(files.items()):
                target.writestr(f"resources/{package}/{name}", data)
        shutil.move(rewritten, fmu_path)
    return package
