"""One component of an .ssp: its FMU's model description, checked, as a Component."""

from __future__ import annotations

import zipfile
from pathlib import Path

from ...cache import ArchiveError, check_archive
from ...naming import array_element_names
from ..parameters import typed_value
from ..units import fmu_units
from .model import TYPES, Component, SystemDescriptionError, Variable


def read_component(name: str, fmu_path: Path, source: str) -> Component:
    from fmpy import read_model_description

    where = f"component {name}: {source}"
    if not zipfile.is_zipfile(fmu_path):
        raise SystemDescriptionError(f"{where} is not an FMU (not a zip archive; empty or truncated?)")
    try:
        members = {member.filename for member in check_archive(fmu_path)}
        with zipfile.ZipFile(fmu_path) as archive:
            damaged = archive.testzip()  # every member read once: its CRC checked
        if damaged is not None:
            raise SystemDescriptionError(f"{where} is damaged: its member {damaged} fails its CRC check")
        if "modelDescription.xml" not in members:
            raise SystemDescriptionError(f"{where} has no modelDescription.xml")
        description = read_model_description(str(fmu_path))
    except SystemDescriptionError:
        raise
    except ArchiveError as error:
        raise SystemDescriptionError(f"component {name}: {error}") from None
    except Exception as error:  # fmpy raises lxml, zipfile and plain exceptions
        raise SystemDescriptionError(f"{where}: modelDescription.xml cannot be read: {error}") from None
    if description.coSimulation is None:
        raise SystemDescriptionError(f"{where} is not a co-simulation FMU")
    fmi3 = description.fmiVersion.startswith("3.")
    identifier = description.coSimulation.modelIdentifier
    binary = f"binaries/{_platform(fmi3)}/{identifier}{_library_suffix()}"
    if binary not in members:
        raise SystemDescriptionError(f"{where} has no binary for this platform ({binary})")
    variables = {}
    elements_of: dict[str, list[str]] = {}  # an FMI 3.0 variable -> the names of its elements
    for v in description.modelVariables:
        type_name = FMI3_TYPES.get(v.type) if fmi3 else v.type
        if type_name not in TYPES or v.causality == "independent":  # FMI 3.0 declares time; no master sets it
            continue
        minimum = float(v.min) if getattr(v, "min", None) is not None else None
        maximum = float(v.max) if getattr(v, "max", None) is not None else None
        unit = v.declaredType.unit if v.unit is None and v.declaredType is not None else v.unit
        shape = _shape(v, f"{where}: variable {v.name}") if fmi3 else []
        names = array_element_names(v.name, shape)
        starts = _starts(v, type_name, len(names), f"{name}.{v.name} start")
        for position, (element, start) in enumerate(zip(names, starts)):
            variables[element] = Variable(element, v.valueReference, type_name, v.causality, v.variability, unit,
                                          start, minimum, maximum, position if shape else None, len(names))
        elements_of[v.name] = names
    inputs = {v.name for v in variables.values() if v.causality == "input"}
    feedthrough = {}
    for unknown in description.outputs:
        depends = (set(inputs) if unknown.dependencies is None  # not declared: FMI says on all inputs
                   else {e for d in unknown.dependencies for e in elements_of.get(d.name, [d.name])} & inputs)
        for output in elements_of.get(unknown.variable.name, [unknown.variable.name]):
            feedthrough[output] = depends
    experiment = description.defaultExperiment
    default_step = float(experiment.stepSize) if experiment is not None and experiment.stepSize else None
    return Component(name, fmu_path, description.guid, identifier, variables, feedthrough,
                     units=fmu_units(description), default_step=default_step,
                     fmi_version="3.0" if fmi3 else "2.0")


# FMI 3.0 types the master exchanges, as the SSP 1.0 connector types it knows them by.
FMI3_TYPES = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean"}


def _shape(variable, where: str) -> list[int]:
    """The fixed sizes of an FMI 3.0 array's dimensions ([] for a scalar)."""
    shape = []
    for dimension in variable.dimensions:
        if dimension.start is None:
            raise SystemDescriptionError(f"{where}: a dimension sized by a structural parameter is not supported "
                                         "(the master runs arrays of fixed size)")
        shape.append(int(dimension.start))
    if len(shape) > 2:
        raise SystemDescriptionError(f"{where}: arrays of {len(shape)} dimensions are not supported (1 or 2)")
    return shape


def _starts(variable, type_name: str, count: int, where: str) -> list:
    """The start value of each element (FMI 3.0 lists an array's starts separated by spaces)."""
    if variable.start is None:
        return [None] * count
    texts = variable.start.split() if count > 1 else [variable.start]
    if len(texts) != count:
        raise SystemDescriptionError(f"{where}: {len(texts)} values for {count} elements")
    return [typed_value(text, type_name, where) for text in texts]


def _platform(fmi3: bool) -> str:
    """The binaries/ folder of this platform: FMI 2.0's name (linux64) or FMI 3.0's tuple (x86_64-linux)."""
    import fmpy

    return fmpy.platform_tuple if fmi3 else fmpy.platform


def _library_suffix() -> str:
    import fmpy

    return fmpy.sharedLibraryExtension
