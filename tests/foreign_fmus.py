"""Builds the hand-written "foreign" fixture FMUs in tests/foreign/ (FMUs the project's master did not build).

Each tests/foreign/<name>/ holds a modelDescription.xml and C sources over the FMI headers fmpy ships;
build(name, folder) compiles them with gcc and zips them into folder/<name>.fmu. misbehaving2 is built once
per way of misbehaving (``defines={"MISBEHAVE": "SEGFAULT"}``, into misbehaving2-segfault.fmu).
"""

import subprocess
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import fmpy

SOURCES = Path(__file__).parent / "foreign"
NAMES = ["types2", "types3", "me_only2", "me_only3", "ball2", "ball3"]
MISBEHAVIOURS = ["segfault", "abort", "exit", "hang", "stack"]  # misbehaving2's, by its MISBEHAVE
FMI_HEADERS = Path(fmpy.__file__).parent / "c-code"
# A fixed timestamp, so that the same sources always zip to the same bytes.
ZIP_TIME = (2020, 1, 1, 0, 0, 0)
GCC_FLAGS = ["-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror"]


def build(name: str, folder: Path, defines: dict[str, str] | None = None) -> Path:
    """Compile tests/foreign/<name> (with the C macros ``defines``) and pack it as folder/<name>.fmu, or
    folder/<name>-<values of defines>.fmu; return the FMU's path."""
    source_dir = SOURCES / name
    model_description = (source_dir / "modelDescription.xml").read_bytes()
    root = ET.fromstring(model_description)
    interface = root.find("CoSimulation")
    if interface is None:
        interface = root.find("ModelExchange")
    model_identifier = interface.get("modelIdentifier")
    # FMI 3.0 names the platform folder by architecture-system, FMI 2.0 by system and bitness.
    platform = "x86_64-linux" if root.get("fmiVersion").startswith("3.") else "linux64"
    library = f"binaries/{platform}/{model_identifier}.so"
    sources = sorted(str(path) for path in source_dir.glob("*.c"))
    with tempfile.TemporaryDirectory() as scratch:
        binary = Path(scratch) / "model.so"
        macros = [f"-D{macro}={value}" for macro, value in (defines or {}).items()]
        # tests/foreign/ itself is on the include path: headers two fixtures share live there.
        subprocess.run(["gcc", *GCC_FLAGS, *macros, f"-I{FMI_HEADERS}", f"-I{SOURCES}", *sources, "-o", str(binary),
                        "-lm"], check=True)
        fmu = Path(folder) / "-".join([name, *(value.lower() for value in (defines or {}).values())])
        fmu = fmu.with_name(fmu.name + ".fmu")
        with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as archive:
            for member, data in [("modelDescription.xml", model_description), (library, binary.read_bytes())]:
                entry = zipfile.ZipInfo(member, ZIP_TIME)
                entry.compress_type = zipfile.ZIP_DEFLATED
                entry.external_attr = 0o644 << 16
                archive.writestr(entry, data)
    return fmu
