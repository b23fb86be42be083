"""One component of an .ssp: its FMU's model description, checked, as a Component."""

from __future__ import annotations

import zipfile
from pathlib import Path

from ...cache import ArchiveError, check_archive, file_digest
from ...naming import array_element_names
from ..parameters import typed_value
from ..types import fmi_type
from ..units import fmu_units
from .model import Component, ModelExchangeInterface, SystemDescriptionError, Variable, check_array_size

# The model descriptions read in this process, by the FMU's content: check and run read one FMU
# several times, and fmpy takes seconds over a description of many variables. Read-only.
_DESCRIPTIONS: dict[str, object] = {}
_KEPT = 16  # FMUs (descriptions and components) remembered


def model_description(fmu_path: Path):
    """fmpy's ModelDescription of the FMU, read once per content (fmpy's exceptions pass)."""
    from fmpy import read_model_description

    digest = file_digest(Path(fmu_path))
    description = _DESCRIPTIONS.get(digest)
    if description is None:
        description = _DESCRIPTIONS[digest] = read_model_description(str(fmu_path))
        while len(_DESCRIPTIONS) > _KEPT:
            del _DESCRIPTIONS[next(iter(_DESCRIPTIONS))]
    return description


# Components read in this process, by the FMU's content and the name and file they are read as:
# what a description of many variables costs is paid once. Callers get copies (they bind values).
_COMPONENTS: dict[tuple[str, str, str], Component] = {}


def read_component(name: str, fmu_path: Path, source: str) -> Component:
    """The FMU's model description, checked, as the Component ``name`` (``source`` names the
    file in messages); SystemDescriptionError says what makes it unusable."""
    if not zipfile.is_zipfile(fmu_path):
        raise SystemDescriptionError(f"component {name}: {source} is not an FMU (not a zip archive; empty or "
                                     "truncated?)")
    key = (file_digest(Path(fmu_path)), name, source)
    known = _COMPONENTS.get(key)
    if known is None:
        known = _COMPONENTS[key] = _read_component(name, fmu_path, source)
        while len(_COMPONENTS) > _KEPT:
            del _COMPONENTS[next(iter(_COMPONENTS))]
    component = known.copy()
    component.fmu_path = fmu_path
    return component


def _read_component(name: str, fmu_path: Path, source: str) -> Component:
    from fmpy.model_description import ValidationError

    where = f"component {name}: {source}"
    try:
        members = {member.filename for member in check_archive(fmu_path)}
        with zipfile.ZipFile(fmu_path) as archive:
            damaged = archive.testzip()  # every member read once: its CRC checked
        if damaged is not None:
            raise SystemDescriptionError(f"{where} is damaged: its member {damaged} fails its CRC check")
        if "modelDescription.xml" not in members:
            raise SystemDescriptionError(f"{where} has no modelDescription.xml")
        description = model_description(fmu_path)
    except SystemDescriptionError:
        raise
    except ArchiveError as error:
        raise SystemDescriptionError(f"component {name}: {error}") from None
    except ValidationError as error:  # its problems on one line, after the component and the file
        raise SystemDescriptionError(f"{where}: Failed to validate modelDescription.xml: "
                                     f"{'; '.join(error.problems)}") from None
    except Exception as error:  # fmpy raises lxml, zipfile and plain exceptions
        reason = _unreadable_size(fmu_path) or error
        raise SystemDescriptionError(f"{where}: modelDescription.xml cannot be read: {reason}") from None
    fmi3 = description.fmiVersion.startswith("3.")
    model_exchange = _model_exchange(description)
    if description.coSimulation is None and model_exchange is None:
        scheduled = getattr(description, "scheduledExecution", None) is not None
        raise SystemDescriptionError(f"{where} offers {'only Scheduled Execution' if scheduled else 'no interface'}, "
                                     "and the master runs an FMU's <CoSimulation> or <ModelExchange> interface")
    # Without Co-Simulation the master integrates the FMU itself (see integrate_as_model_exchange).
    identifier = (description.coSimulation or description.modelExchange).modelIdentifier
    _check_binary(where, members, fmi3, identifier)
    version = "3.0" if fmi3 else "2.0"
    variables: dict[str, Variable] = {}
    elements_of: dict[str, list[str]] = {}  # an FMI 3.0 variable -> the names of its elements
    shape_of: dict[str, list[int]] = {}
    owners = _alias_owners(description.modelVariables, version)
    for v in description.modelVariables:
        kind = fmi_type(version, v.type)
        if v.causality == "independent" or owners.get(v.name, v.name) != v.name:  # time, or an alias
            continue
        declared = v.declaredType
        minimum = _bound(v, declared, "min")
        maximum = _bound(v, declared, "max")
        unit = v.unit if v.unit is not None else getattr(declared, "unit", None)
        items = ({item.name: int(item.value) for item in declared.items}
                 if kind.kind == "Enumeration" and declared is not None else None)
        shape = _shape(v, f"{where}: variable {v.name}") if fmi3 else []
        names = array_element_names(v.name, shape)
        starts = (_starts(v, kind.kind, len(names), f"{name}.{v.name} start") if kind.exchanged
                  else [v.start] * len(names))
        for position, (element, start) in enumerate(zip(names, starts)):
            variables[element] = Variable(element, v.valueReference, kind.kind, v.causality, v.variability, unit,
                                          start, minimum, maximum, position if shape else None, len(names),
                                          fmi_type=kind.name, fmi_version=version,
                                          initial=v.initial, items=items)
        elements_of[v.name], shape_of[v.name] = names, shape
    aliases = {alias_element: element for alias, owner in owners.items() if alias != owner
               for alias_element, element in zip(array_element_names(alias, shape_of[owner]), elements_of[owner])}
    inputs = {v.name for v in variables.values() if v.causality == "input"}
    feedthrough = {}
    for unknown in description.outputs:
        depends = (set(inputs) if unknown.dependencies is None  # not declared: FMI says on all inputs
                   else {e for d in unknown.dependencies
                         for e in elements_of.get(owners.get(d.name, d.name), [d.name])} & inputs)
        output_name = owners.get(unknown.variable.name, unknown.variable.name)
        for output in elements_of.get(output_name, [output_name]):
            feedthrough[output] = depends
    experiment = description.defaultExperiment
    default_step = float(experiment.stepSize) if experiment is not None and experiment.stepSize else None
    component = Component(name, fmu_path, description.guid, identifier, variables, feedthrough,
                          units=fmu_units(description), default_step=default_step, fmi_version=version,
                          aliases=aliases, model_exchange=model_exchange)
    if description.coSimulation is None:
        integrate_as_model_exchange(component, None, "the FMU")
    return component


# The relative tolerance of a Model Exchange component's integration when neither the system,
# the command line nor the FMU's DefaultExperiment gives one.
DEFAULT_TOLERANCE = 1e-6


def _model_exchange(description) -> ModelExchangeInterface | None:
    interface = description.modelExchange
    if interface is None:
        return None
    experiment = description.defaultExperiment
    tolerance = experiment.tolerance if experiment is not None else None
    return ModelExchangeInterface(
        interface.modelIdentifier, description.numberOfContinuousStates, description.numberOfEventIndicators,
        bool(interface.needsCompletedIntegratorStep), bool(interface.canGetAndSetFMUstate),
        bool(interface.canSerializeFMUstate), float(tolerance) if tolerance is not None else None)


def integrate_as_model_exchange(component: Component, tolerance: float | None, who: str) -> None:
    """Run ``component`` through its FMU's Model Exchange interface, integrated by the master at
    relative ``tolerance`` (None: the FMU's DefaultExperiment tolerance, else DEFAULT_TOLERANCE);
    ``who`` names who asks, for the message when the FMU offers no Model Exchange."""
    interface = component.model_exchange
    if interface is None:
        raise SystemDescriptionError(f"component {component.name}: {who} asks to run it as Model Exchange, and its "
                                     f"FMU {Path(component.fmu_path).name} offers only Co-Simulation")
    chosen = tolerance if tolerance is not None else interface.tolerance or DEFAULT_TOLERANCE
    if not 0.0 < chosen < 1.0:
        raise SystemDescriptionError(f"component {component.name}: Model Exchange tolerance {chosen!r} must be a "
                                     "relative tolerance in (0, 1)")
    if interface.model_identifier != component.model_identifier:
        with zipfile.ZipFile(component.fmu_path) as archive:
            members = set(archive.namelist())
        _check_binary(f"component {component.name}: {Path(component.fmu_path).name}", members,
                      component.fmi_version == "3.0", interface.model_identifier)
    component.model_identifier = interface.model_identifier
    component.tolerance = chosen


def _check_binary(where: str, members, fmi3: bool, identifier: str) -> None:
    binary = f"binaries/{_platform(fmi3)}/{identifier}{_library_suffix()}"
    if binary not in members:
        raise SystemDescriptionError(f"{where} has no binary for this platform ({binary})")


# Of FMI 2.0 variables sharing a value reference (aliases), the one the master keeps is the first
# by causality: an output or input over the locals that name the same value.
_CAUSALITY_ORDER = ("output", "input", "parameter", "calculatedParameter", "structuralParameter", "local")


def _alias_owners(model_variables, version: str) -> dict[str, str]:
    """Each exchanged variable's name -> the name of the variable the master keeps for its value:
    itself, or for an alias the variable it names (FMI 3.0's ``<Alias>``; in FMI 2.0 one of the
    variables of one type and value reference, chosen by causality)."""
    rank = {causality: i for i, causality in enumerate(_CAUSALITY_ORDER)}
    owners, owner_of = {}, {}
    for v in sorted(model_variables, key=lambda v: rank.get(v.causality, len(rank))):
        kind = fmi_type(version, v.type)
        if not kind.exchanged or v.causality == "independent":
            continue
        if version == "3.0":
            owners[v.name] = v.alias.name if v.alias is not None else v.name
        else:
            owners[v.name] = owner_of.setdefault((kind.call, v.valueReference), v.name)
    return owners


def _bound(variable, declared, attribute: str) -> float | None:
    """A variable's min or max, else its declared type's (FMI lets the variable's override it)."""
    text = getattr(variable, attribute, None)
    if text is None:
        text = getattr(declared, attribute, None)
    return float(text) if text is not None else None


def _shape(variable, where: str) -> list[int]:
    """The sizes of an FMI 3.0 array's dimensions ([] for a scalar): fixed, or the start value of
    the UInt64 structural parameter a Dimension names (as fmpy reads it), a size the master keeps,
    since it sets no structural parameter (it enters no Configuration Mode)."""
    for dimension in variable.dimensions:
        sizing = dimension.variable if dimension.start is None else None
        if sizing is not None and (sizing.type, sizing.causality) != ("UInt64", "structuralParameter"):
            raise SystemDescriptionError(f"{where}: its Dimension's size is {sizing.type} {sizing.name} of causality "
                                         f"{sizing.causality}; FMI 3.0 sizes an array by a UInt64 structural "
                                         "parameter")
    shape = [int(size) for size in variable.shape]
    if len(shape) > 2:
        raise SystemDescriptionError(f"{where}: arrays of {len(shape)} dimensions are not supported (1 or 2)")
    check_array_size(shape, where)
    return shape


def _unreadable_size(fmu_path: Path) -> str | None:
    """Why the size of an FMI 3.0 array cannot be read from the variable its Dimension names, or
    None: fmpy reads that variable's start as a whole number and fails with int()'s message."""
    from .archive import parse

    try:
        with zipfile.ZipFile(fmu_path) as archive:
            variables = parse(archive.read("modelDescription.xml")).find("ModelVariables")
    except Exception:  # what fmpy said is then the reason
        return None
    by_reference = {v.get("valueReference"): v for v in variables if v.get("valueReference") is not None}
    for variable in variables:
        for reference in [d.get("valueReference") for d in variable.iterfind("Dimension") if d.get("start") is None]:
            sizing = by_reference.get(reference)
            where = f"variable {variable.get('name')}: its Dimension names the value reference {reference}"
            if sizing is None:
                return f"{where}, which no variable has"
            start = sizing.get("start")
            if start is None or not start.strip().isdigit():
                given = "which has no start value" if start is None else f"whose start {start!r} is not a size"
                return (f"{where}, {sizing.tag} {sizing.get('name')}, {given} (FMI 3.0 sizes an array by the start "
                        "of a UInt64 structural parameter)")
    return None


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
