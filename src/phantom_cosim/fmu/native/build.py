"""The Python-free FMUs: each Python FMU's interface (its modelDescription.xml, with a GUID of
its own and the list of its sources) over C generated from the model and the block's C file,
with ``sources/`` that any C compiler builds and binaries for the platforms the Python FMU carries."""

from __future__ import annotations

import copy
import hashlib
import shutil
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree

from ...cache import cache_root, made_once
from ...compiler import compile_library
from ..binary import fmi2_headers
from ..platforms import (
    REPRODUCIBLE_LINK_FLAGS,
    Platform,
    library_name_flags,
    platforms_in,
    selected_platforms,
    universal_library,
)
from ..reproducible import content_uuid, write_zip
from . import equations, fmi3, model_exchange, variables

C_DIR = Path(__file__).resolve().parent.parent / "c"
COMMON_DIR, BLOCKS_DIR = C_DIR / "common", C_DIR / "blocks"
# What every Python-free FMU compiles: the block interface, the shells' common parts and the core.
COMMON_SOURCES = [C_DIR / "block.h", *(COMMON_DIR / f"{name}{suffix}" for name in
                                      ("text", "checksum", "registry", "time_rules", "state_record")
                                      for suffix in (".c", ".h")),
                  BLOCKS_DIR / "native.c", BLOCKS_DIR / "native.h"]
# The FMI shells, and the standard's headers each needs (as fmpy ships them).
SHELL_SOURCES = {"2.0": [C_DIR / "fmi2" / "fmi2_shell.c"],
                 "3.0": [C_DIR / "fmi3" / "fmi3_shell.c", C_DIR / "fmi3" / "block_arrays.h"]}
HEADERS = {"2.0": ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
           "3.0": ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}
ARM_SOURCES = [BLOCKS_DIR / "arm.c", BLOCKS_DIR / "arm.h"]
BLOCK_SOURCES = {"plant": [BLOCKS_DIR / "plant.c", *ARM_SOURCES],
                 "controller": [BLOCKS_DIR / "controller.c", *ARM_SOURCES],
                 "planner": [BLOCKS_DIR / "planner.c"]}
# The C library and libm only; an undefined symbol is an error at link time.
LIBRARIES = {"linux64": ("-Wl,--no-undefined", "-lm"), "win64": (), "darwin64": ("-Wl,-undefined,error",)}
C_FLAGS = ("-ffp-contract=off",)  # the same IEEE-754 operations as the Python model: no fused multiply-add
GENERATION_TOOL = "phantom-cosim (Python-free C, generated from the Python model)"


def native_guid(python_guid: str, fmi_version: str, sources: Path, description: bytes) -> str:
    """The Python-free FMU's GUID (its states are not the Python FMU's): of the Python FMU's,
    which names the model and the toolchains, and of what only this FMU has, its ``sources``
    and ``description`` written with an empty GUID, and its compiler and linker flags."""
    files = [path.name.encode() + b"\0" + path.read_bytes() for path in sorted(sources.iterdir())]
    return content_uuid(python_guid.encode(), fmi_version.encode(), *files, description,
                        repr((C_FLAGS, LIBRARIES)).encode())


def write_sources(component: str, slave, guid: str, folder: Path, fmi_version: str = "2.0") -> list[str]:
    """The FMU's sources/ into ``folder``; returns the names of its C files (compile them all)."""
    folder.mkdir(parents=True, exist_ok=True)
    for path in [*COMMON_SOURCES, *SHELL_SOURCES[fmi_version], *BLOCK_SOURCES[component]]:
        shutil.copyfile(path, folder / path.name)
    for name in HEADERS[fmi_version]:
        shutil.copyfile(fmi2_headers() / name, folder / name)
    generated = {**equations.generate(), **variables.generate(slave, guid)}
    if fmi_version == "3.0":
        generated.update(variables.generate_arrays(slave))
    for name, text in generated.items():
        (folder / name).write_text(text)
    return sorted(path.name for path in folder.glob("*.c"))


# What <ModelExchange> declares beside what it shares with <CoSimulation>.
MODEL_EXCHANGE_SHARED = ("modelIdentifier", "needsExecutionTool", "canBeInstantiatedOnlyOncePerProcess",
                         "canNotUseMemoryManagementFunctions", "canGetAndSetFMUstate", "canSerializeFMUstate")


def _declare_model_exchange(root: ElementTree.Element, continuous: model_exchange.Continuous) -> None:
    """FMI 2.0's <ModelExchange> (section 3.3) beside <CoSimulation>: the added derivative
    variables, each derivative's ``derivative`` attribute, and ModelStructure's <Derivatives>
    and dependencies on the states and inputs (the knowns of section 3.3.4)."""
    co_simulation = root.find("CoSimulation")
    attributes = {name: co_simulation.get(name) for name in MODEL_EXCHANGE_SHARED if co_simulation.get(name)}
    attributes.update(completedIntegratorStepNotNeeded="false",
                      providesDirectionalDerivative=str(continuous.directional_derivatives).lower())
    interface = ElementTree.Element("ModelExchange", attributes)
    interface.append(copy.deepcopy(co_simulation.find("SourceFiles")))
    root.insert(list(root).index(co_simulation), interface)
    model_exchange.declare_units(root.find("UnitDefinitions"), continuous)
    variables = root.find("ModelVariables")
    for added in continuous.added:
        element = ElementTree.SubElement(variables, "ScalarVariable", {
            "name": added.name, "valueReference": str(len(variables)), "description": added.description,
            "causality": "local", "variability": "continuous", "initial": "calculated"})
        ElementTree.SubElement(element, "Real", unit=added.unit)
    index = {v.get("name"): i for i, v in enumerate(variables, start=1)}
    knowns = {v.get("name") for v in variables if v.get("causality") == "input"} | set(continuous.states)

    def indices(names) -> str:
        return " ".join(str(i) for i in sorted({index[name] for name in names if name in knowns}))

    for state, derivative in zip(continuous.states, continuous.derivatives):
        variables[index[derivative] - 1].find("Real").set("derivative", str(index[state]))
    structure = root.find("ModelStructure")
    for unknown in structure.find("Outputs"):
        name = variables[int(unknown.get("index")) - 1].get("name")
        if unknown.get("dependencies") is None:  # on every known already
            continue
        declared = [variables[int(i) - 1].get("name") for i in unknown.get("dependencies", "").split()]
        unknown.set("dependencies", indices(declared + continuous.output_dependencies.get(name, [])))
    if continuous.states:
        derivatives = ElementTree.Element("Derivatives")
        for derivative, reads in zip(continuous.derivatives, continuous.derivative_dependencies):
            ElementTree.SubElement(derivatives, "Unknown", index=str(index[derivative]), dependencies=indices(reads))
        structure.insert(list(structure).index(structure.find("Outputs")) + 1, derivatives)
    initial = structure.find("InitialUnknowns")
    listed = {int(unknown.get("index")) for unknown in initial}
    calculated = {index[name] for name in [*continuous.derivatives, *(added.name for added in continuous.added)]}
    for unknown in sorted(calculated - listed):  # after the listed ones: the added variables come last
        ElementTree.SubElement(initial, "Unknown", index=str(unknown))


def _model_description(python_xml: bytes, guid: str, sources: list[str],
                       continuous: model_exchange.Continuous | None) -> bytes:
    root = ElementTree.fromstring(python_xml)
    root.set("guid", f"{{{guid}}}" if python_xml.count(b'guid="{') else guid)
    root.set("generationTool", GENERATION_TOOL)
    co_simulation = root.find("CoSimulation")
    files = ElementTree.SubElement(co_simulation, "SourceFiles")
    for name in sources:
        ElementTree.SubElement(files, "File", name=name)
    if continuous is not None:
        _declare_model_exchange(root, continuous)
    ElementTree.indent(root, "\t")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(root, encoding="utf-8")


def _binaries(platform: Platform, sources: Path, names: list[str], model: str) -> list[Path]:
    """The FMU's binary for each toolchain of ``platform`` (two for darwin64), compiled once per
    toolchain and sources into the cache."""
    digest = hashlib.sha256()
    for path in sorted(sources.iterdir()):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    parts = []
    for toolchain in platform.toolchains:
        def compile_into(folder: Path, toolchain=toolchain) -> None:
            compile_library([sources / name for name in names], folder / f"{model}{platform.suffix}",
                            [*toolchain.flags, *C_FLAGS, *REPRODUCIBLE_LINK_FLAGS, f"-I{sources}"],
                            [*LIBRARIES[platform.name], *library_name_flags(platform, model)],
                            f"the Python-free {model} for {platform.name} ({toolchain.described})",
                            list(toolchain.compiler))

        folder = made_once(cache_root() / "native" / f"{toolchain.identity}-{digest.hexdigest()[:16]}", compile_into)
        parts.append(folder / f"{model}{platform.suffix}")
    return parts


def build_native_fmu(python_fmu: Path, component: str, script: Path, class_name: str, destination: Path,
                     fmi_version: str = "2.0") -> Path:
    """The Python-free twin of ``python_fmu`` (component ``component``, Python class
    ``class_name`` in ``script``) at ``destination``, an FMI 2.0 or 3.0 FMU with binaries for
    the platforms the Python FMU carries (which its documentation names)."""
    with zipfile.ZipFile(python_fmu) as source:
        python_xml = source.read("modelDescription.xml")
        documents = {item.filename: source.read(item.filename) for item in source.infolist()
                     if item.filename.startswith("documentation/") and not item.is_dir()}
        platforms = selected_platforms(platforms_in(source.namelist()))
    python_guid = ElementTree.fromstring(python_xml).get("guid").strip("{}")
    slave = variables.block_slave(script, class_name)

    def described(guid: str, names: list[str]) -> bytes:
        if fmi_version == "2.0":
            return _model_description(python_xml, guid, names, model_exchange.interface(slave.modelName))
        return fmi3.model_description(python_xml, slave, guid, class_name)

    with tempfile.TemporaryDirectory(prefix="phantom_cosim_native_") as work:
        sources = Path(work) / "sources"
        names = write_sources(component, slave, "", sources, fmi_version)
        if fmi_version == "3.0":
            (sources / "buildDescription.xml").write_bytes(fmi3.build_description(class_name, names, C_FLAGS))
        # The GUID of what goes in, before the binaries that carry it are compiled.
        guid = native_guid(python_guid, fmi_version, sources, described("", names))
        write_sources(component, slave, guid, sources, fmi_version)
        entries = {"modelDescription.xml": described(guid, names), **documents}
        if fmi_version == "2.0":
            for p in platforms:
                parts = _binaries(p, sources, names, class_name)
                binary = parts[0] if len(parts) == 1 else \
                    universal_library(parts, Path(work) / f"{class_name}-{p.name}{p.suffix}")
                entries[f"binaries/{p.name}/{class_name}{p.suffix}"] = binary.read_bytes()
        else:
            entries.update({f"binaries/{tuple_name}/{class_name}{p.suffix}": part.read_bytes() for p in platforms
                            for tuple_name, part in zip(fmi3.PLATFORM_TUPLES[p.name],
                                                        _binaries(p, sources, names, class_name))})
        entries.update({f"sources/{path.name}": path.read_bytes() for path in sources.iterdir()})
        return write_zip(destination, entries)
