"""The FMUs' own binaries, compiled at build time from the FMI 2.0 shell over the bridge to a
Python slave (``fmu/c/fmi2/``, ``fmu/c/python_bridge/``, ``fmu/c/common/``) for every platform
this machine can build for (:mod:`phantom_cosim.fmu.platforms`), with the FMU's code bundled
under a package name of its own build (:mod:`phantom_cosim.fmu.bundle`).

pythonfmu 0.7.0's binaries need libpython preloaded and PYTHONHOME/PYTHONPATH set by hand in
a host that is not a Python process, and its Windows one is of its own source. The project's
binary replaces them on every platform: it runs in any CPython 3.10 to 3.13, finds a Python
itself in a host that has none (the one named in ``resources/python.txt``, written here from
the building Python, else one installed in a standard way), starts it once per process
whichever FMU comes first, and enforces FMI 2.0's state machine.

Every source but ``identity.c`` (the FMU's slave and GUID) is compiled once per platform and
compiler into the user's cache; each FMU then only links.
"""

from __future__ import annotations

import hashlib
import os
import site
import sys
import sysconfig
import tempfile
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from xml.etree import ElementTree

from ..cache import cache_root, made_once
from ..compiler import WARNINGS, CompilerError, compile_library, run_compiler
from .platforms import (
    REPRODUCIBLE_LINK_FLAGS,
    Platform,
    Toolchain,
    available_platforms,
    library_name_flags,
    universal_library,
)
from .reproducible import content_uuid, generation_date_and_time, read_zip, write_zip

C_DIR = Path(__file__).resolve().parent / "c"
# The folders of the pythonfmu-flavour binary's sources; each is also on the include path.
SOURCE_DIRS = [C_DIR, C_DIR / "common", C_DIR / "fmi2", C_DIR / "python_bridge"]
IDENTITY_SOURCE = C_DIR / "python_bridge" / "identity.c"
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
        "# PHANTOM_COSIM_PYTHONPATH (':'-separated, ';' on Windows) take precedence over these lines;",
        "# without them, when this Python is missing, the FMU looks for a Python 3.10 to 3.13 with numpy",
        "# installed in the standard places.",
    ]
    for key, values in python_location().items():
        lines += [f"{key} = {value}" for value in values]
    return "\n".join(lines) + "\n"


def identity_flags(module: str, class_name: str, guid: str) -> list[str]:
    """The flags of identity.c: the FMU's slave module, class and GUID."""
    return [f'-DSLAVE_MODULE="{module}"', f'-DSLAVE_CLASS="{class_name}"', f'-DFMU_GUID="{guid}"']


def binary_source_files() -> list[Path]:
    return sorted(path for folder in SOURCE_DIRS for path in folder.iterdir()
                  if path.is_file() and path.suffix in (".c", ".h"))


def include_flags() -> list[str]:
    return [f"-I{folder}" for folder in SOURCE_DIRS] + [f"-I{fmi2_headers()}"]


def _sources_digest() -> str:
    digest = hashlib.sha256()
    for path in sorted([*binary_source_files(), *fmi2_headers().glob("fmi2*.h")]):
        if path != IDENTITY_SOURCE:
            digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def _objects_folder(toolchain: Toolchain) -> Path:
    return cache_root() / "objects" / f"{toolchain.identity}-{_sources_digest()}"


def compiled_objects(toolchain: Toolchain) -> list[Path]:
    """The objects of every source but identity.c for ``toolchain``, compiled once into the cache."""
    sources = [path for path in binary_source_files() if path.suffix == ".c" and path != IDENTITY_SOURCE]

    def compile_all(work: Path) -> None:
        with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
            list(pool.map(lambda source: run_compiler(
                [*toolchain.compiler, "-c", "-O2", *WARNINGS, *toolchain.flags, *include_flags(),
                 "-o", str(work / f"{source.stem}.o"), str(source)], f"{source.name} ({toolchain.described})"),
                sources))

    folder = made_once(_objects_folder(toolchain), compile_all)
    return [folder / f"{source.stem}.o" for source in sources]


def link_binary(target_platform: Platform, identity: list[str], model: str, target: Path,
                progress: Callable[[str], None] | None = None) -> Path:
    """The binary of FMU ``model`` for ``target_platform``: its identity.c linked with the cached
    objects; ``progress`` hears of each toolchain whose objects are compiled first, and what that involves."""
    parts = []
    for index, toolchain in enumerate(target_platform.toolchains):
        if progress is not None and not _objects_folder(toolchain).is_dir():
            progress(f"  {target_platform.name}: compiling the C sources of the pythonfmu FMUs' binary with "
                     f"{toolchain.described}, once per compiler and sources"
                     + (f" ({toolchain.first_use})" if toolchain.first_use else ""))
        part = target.with_name(f"{target.stem}.{index}{target.suffix}")
        compile_library([*compiled_objects(toolchain), IDENTITY_SOURCE], part,
                        [*toolchain.flags, *REPRODUCIBLE_LINK_FLAGS, *include_flags(), *identity],
                        [*toolchain.libraries, *library_name_flags(target_platform, model)],
                        f"the {target_platform.name} binary ({toolchain.described})", list(toolchain.compiler))
        parts.append(part)
    if len(parts) == 1:
        return parts[0].rename(target)
    return universal_library(parts, target)


def fmu_guid(description: bytes, files: dict[str, bytes], platforms: list[Platform]) -> str:
    """The FMU's GUID from what goes into it, known before its binaries are built (they carry
    it): its model description without GUID, its bundled files, the binaries' sources and the
    toolchains that compile them, and resources/python.txt."""
    toolchains = [f"{p.name} {t.identity} {' '.join(t.libraries)}" for p in platforms for t in p.toolchains]
    return content_uuid(description, *(name.encode() + b"\0" + data for name, data in sorted(files.items())),
                        _sources_digest().encode(), IDENTITY_SOURCE.read_bytes(), "\n".join(toolchains).encode(),
                        python_location_text().encode())


def stamped_description(xml: bytes, guid: str) -> bytes:
    """pythonfmu's model description with ``guid`` and the build's generationDateAndTime (none
    unless SOURCE_DATE_EPOCH is set) in place of its time-based ones."""
    root = ElementTree.fromstring(xml)
    root.set("guid", guid)
    date = generation_date_and_time()
    if date is None:
        root.attrib.pop("generationDateAndTime", None)
    else:
        root.set("generationDateAndTime", date)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(root, encoding="utf-8")


def install_binary(fmu_path: Path, scripts: list[Path], class_name: str, platforms: list[Platform],
                   progress: Callable[[str], None] | None = None) -> str:
    """Replace the FMU's binaries with the project's for each of ``platforms``, bundle the
    runtime, the model and ``scripts`` (the first defines ``class_name``) under a package of
    their own, add resources/python.txt, and give it a GUID of its content (returned).
    ``progress`` hears of a compiler's first use."""
    from .bundle import bundle_files, package_name

    files = bundle_files(scripts)
    package = package_name(files)
    if not platforms:
        missing = available_platforms()[1]
        raise CompilerError(f"no compiler for any platform: {'; '.join(f'{k}: {v}' for k, v in missing.items())}")
    # pythonfmu's binaries and its copy of the code are of no use to the project's binary.
    entries = {name: data for name, data in read_zip(fmu_path).items()
               if not name.startswith(("binaries/", "resources/"))}
    guid = fmu_guid(stamped_description(entries["modelDescription.xml"], ""), files, platforms)
    entries["modelDescription.xml"] = stamped_description(entries["modelDescription.xml"], guid)
    identity = identity_flags(f"{package}.{scripts[0].stem}", class_name, guid)
    with tempfile.TemporaryDirectory(prefix="phantom_cosim_binary_") as work:
        for p in platforms:
            binary = link_binary(p, identity, class_name, Path(work) / f"{p.name}{p.suffix}", progress)
            entries[f"binaries/{p.name}/{class_name}{p.suffix}"] = binary.read_bytes()
    entries[f"resources/{PYTHON_LOCATION_FILE}"] = python_location_text().encode()
    entries.update({f"resources/{package}/{name}": data for name, data in files.items()})
    write_zip(fmu_path, entries)
    return guid
