"""One component of an .ssp: its FMU's model description, checked, as a Component."""

from __future__ import annotations

import zipfile
from pathlib import Path

from ...cache import ArchiveError, check_archive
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
    identifier = description.coSimulation.modelIdentifier
    binary = f"binaries/{_platform()}/{identifier}{_library_suffix()}"
    if binary not in members:
        raise SystemDescriptionError(f"{where} has no binary for this platform ({binary})")
    variables = {}
    for v in description.modelVariables:
        if v.type not in TYPES:
            continue
        start = typed_value(v.start, v.type, f"{name}.{v.name} start") if v.start is not None else None
        minimum = float(v.min) if getattr(v, "min", None) is not None else None
        maximum = float(v.max) if getattr(v, "max", None) is not None else None
        unit = v.declaredType.unit if v.unit is None and v.declaredType is not None else v.unit
        variables[v.name] = Variable(v.name, v.valueReference, v.type, v.causality, v.variability, unit,
                                     start, minimum, maximum)
    inputs = {v.name for v in variables.values() if v.causality == "input"}
    feedthrough = {}
    for unknown in description.outputs:
        if unknown.dependencies is None:  # not declared: FMI says it may depend on all inputs
            feedthrough[unknown.variable.name] = set(inputs)
        else:
            feedthrough[unknown.variable.name] = {d.name for d in unknown.dependencies} & inputs
    experiment = description.defaultExperiment
    default_step = float(experiment.stepSize) if experiment is not None and experiment.stepSize else None
    return Component(name, fmu_path, description.guid, identifier, variables, feedthrough,
                     units=fmu_units(description), default_step=default_step)


def _platform() -> str:
    import fmpy

    return fmpy.platform


def _library_suffix() -> str:
    import fmpy

    return fmpy.sharedLibraryExtension
