"""Reading an .ssp: every check is made before any FMU is instantiated (connections to unknown
components or connectors, inputs driven twice or not at all, type, unit and causality
mismatches, algebraic loops through direct feedthrough)."""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

from ...cache import ArchiveError, file_digest, unpacked
from ..units import parse_units
from .archive import Element, inside, read_description, validate_description
from .bindings import bind, bind_system_parameters, parameter_sets
from .components import integrate_as_model_exchange, read_component
from .model import FMU_TYPE, MIN_STEP, SSD_NAMESPACES, Component, ReplacementError, System, SystemDescriptionError
from .wiring import (
    check_array_connectors,
    check_connections,
    complete_connectors,
    connector_units,
    evaluation_order,
    inputs_at_start,
    misfits,
    read_connections,
    resolve_aliases,
    take_array_connectors,
)


def _time_attribute(element, name: str, default=None) -> float | None:
    text = element.get(name) if element is not None else None
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise SystemDescriptionError(f"DefaultExperiment {name} = {text!r} is not a number") from None


def _experiment(root: Element) -> tuple[float, float | None, float | None]:
    """Start, stop and step of the DefaultExperiment, checked."""
    experiment = root.find("ssd:DefaultExperiment", SSD_NAMESPACES)
    start = _time_attribute(experiment, "startTime", 0.0)
    stop = _time_attribute(experiment, "stopTime")
    master = experiment.find("ssd:Annotations/ssc:Annotation/pc:FixedStepMaster", SSD_NAMESPACES) \
        if experiment is not None else None
    step = _time_attribute(master, "stepSize")
    if not math.isfinite(start):
        raise SystemDescriptionError(f"DefaultExperiment startTime = {start!r} is not a finite number")
    if stop is not None and not (math.isfinite(stop) and stop > start):
        raise SystemDescriptionError(f"DefaultExperiment stopTime = {stop!r} must be a finite number after "
                                     f"startTime = {start!r}")
    if step is not None and not (math.isfinite(step) and step >= MIN_STEP):
        raise SystemDescriptionError(f"FixedStepMaster stepSize = {step!r} must be a finite number of at least "
                                     f"{MIN_STEP:g} s")
    return start, stop, step


def _tolerance(annotation: Element, component: str) -> float | None:
    """The ``tolerance`` of a component's ModelExchange annotation, or None (its range is checked
    where it is used, whatever gives it)."""
    text = annotation.get("tolerance")
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise SystemDescriptionError(f"component {component}: ModelExchange tolerance = {text!r} is not a "
                                     "number") from None


def _refuse_unsupported(system: Element) -> None:
    """What of SSP 1.0 the master does not run, refused by name before anything else."""
    if system is None:
        raise SystemDescriptionError("SystemStructure.ssd has no System")
    for unsupported, what in (("ssd:Elements/ssd:System", "a nested system"),
                              ("ssd:Elements/ssd:SignalDictionaryReference", "a SignalDictionaryReference")):
        found = system.find(unsupported, SSD_NAMESPACES)
        if found is not None:
            raise SystemDescriptionError(f"system {system.get('name')}: {what} "
                                         f"({found.get('name') or found.get('source') or ''}) "
                                         "is not supported: the master runs one flat system of FMU components")


# SHA-256 of an .ssp -> the System read from it, for the last few .ssp files of this process.
_READ: dict[str, System] = {}


_READ_KEPT = 8


def load_system(ssp_path, fmus: dict[str, Path] | None = None, model_exchange=(),
                tolerance: float | None = None) -> System:
    """Read, schema-validate and check an .ssp without instantiating any FMU.

    An .ssp with the same content (and the same replacements) as one read before in this
    process is not read again: the caller gets its own copy of that System. Close it (or use
    it as a context manager) when done.

    Args:
        ssp_path (str | os.PathLike): the ``.ssp`` file.
        fmus: a component to an FMU file that stands in for the one in the .ssp, checked
            against the connections and bindings it must serve.
        model_exchange (Iterable[str]): components to run as Model Exchange, integrated by the master, as are
            those the SSD annotates so (``pc:ModelExchange``) and those whose FMU offers
            nothing else.
        tolerance: the relative tolerance of every such integration (over the annotation's and
            the FMU's DefaultExperiment's).

    Returns:
        The checked system: its components, connections, bindings and experiment.

    Raises:
        SystemDescriptionError: the file is not an .ssp, fails the schemas, or its
            connections, units or bindings do not fit its FMUs.
        ReplacementError: a replacement in ``fmus`` does not fit; every misfit is listed.
    """
    ssp_path = Path(ssp_path)
    if not ssp_path.is_file():
        raise SystemDescriptionError(f"{ssp_path}: no such .ssp file")
    replacements = {name: Path(path) for name, path in (fmus or {}).items()}
    for name, path in replacements.items():
        if not path.is_file():
            raise ReplacementError(f"the FMU given for component {name}, {path}, is not a file")
    digest = file_digest(ssp_path) + "".join(f"|{name}={file_digest(path)}"
                                             for name, path in sorted(replacements.items()))
    known = _READ.get(digest)
    if known is None:
        known = _read_system(ssp_path, replacements)
        _READ[digest] = known
        while len(_READ) > _READ_KEPT:
            del _READ[next(iter(_READ))]
    else:
        _unpacked(ssp_path)  # marks its folder used (and unpacks it again if the cache lost a file)
    system = known.copy()
    system.ssp_path = ssp_path
    unknown = sorted(set(model_exchange) - set(system.components))
    if unknown:
        raise SystemDescriptionError(f"no component {', '.join(unknown)} to run as Model Exchange (components: "
                                     f"{', '.join(system.components)})")
    for name, component in system.components.items():
        if name in model_exchange or (tolerance is not None and component.integrated):
            integrate_as_model_exchange(component, tolerance, "--model-exchange")
    return system


def _unpacked(ssp_path: Path) -> Path:
    try:
        return unpacked(ssp_path)
    except ArchiveError as error:
        raise SystemDescriptionError(str(error)) from None


def _read_system(ssp_path: Path, replacements: dict[str, Path]) -> System:
    root = read_description(ssp_path)
    system = root.find("ssd:System", SSD_NAMESPACES)
    _refuse_unsupported(system)
    shapes = take_array_connectors(root)
    validate_description(root, ssp_path)
    ssd_units = parse_units(root.find("ssd:Units", SSD_NAMESPACES), SSD_NAMESPACES["ssc"])
    unzip_dir = _unpacked(ssp_path)
    components = {}
    unbound: dict[str, list[str]] = {}  # a replacement's bindings that name no variable of its FMU
    for element in system.iterfind("ssd:Elements/ssd:Component", SSD_NAMESPACES):
        name, source = element.get("name"), element.get("source")
        if name in components:
            raise SystemDescriptionError(f"component name {name!r} is used twice")
        if "." in name:
            raise SystemDescriptionError(f"component name {name!r} holds a '.': its parameters could not be "
                                         "named (COMPONENT.VARIABLE)")
        if element.get("type", FMU_TYPE) != FMU_TYPE:
            raise SystemDescriptionError(f"component {name}: type {element.get('type')!r} is not supported "
                                         f"(only {FMU_TYPE})")
        if name in replacements:
            fmu_path = replacements[name]
            try:
                component = read_component(name, fmu_path, str(fmu_path))
            except SystemDescriptionError as error:
                raise ReplacementError(str(error)) from None
        else:
            fmu_path = inside(unzip_dir, source, f"component {name}")
            if not fmu_path.is_file():
                raise SystemDescriptionError(f"component {name}: FMU file {source!r} is not in {ssp_path.name}")
            component = read_component(name, fmu_path, source)
        unbound[name] = []
        for where, parameter, value, units, mapped in parameter_sets(element, unzip_dir, ssd_units,
                                                                      f"component {name}"):
            try:
                bind(component, parameter, value, units, where, mapped)
            except SystemDescriptionError as error:
                if name not in replacements:
                    raise
                unbound[name].append(str(error))
        annotation = element.find("ssd:Annotations/ssc:Annotation/pc:ModelExchange", SSD_NAMESPACES)
        if annotation is not None:
            integrate_as_model_exchange(component, _tolerance(annotation, name), "the SSD's ModelExchange annotation")
        components[name] = component
    unknown = sorted(set(replacements) - set(components))
    if unknown:
        raise ReplacementError(f"no component {', '.join(unknown)} to replace (components: {', '.join(components)})")
    bind_system_parameters(system, components, unzip_dir, ssd_units, {name: unbound[name] for name in replacements})
    declared = complete_connectors(connector_units(root, shapes), components)
    connections = resolve_aliases(read_connections(system, shapes), components)
    check_array_connectors(shapes, components, set(replacements))
    converted = []
    for name in replacements:
        problems = misfits(components[name], connections, declared, ssd_units) + unbound[name]
        if problems:
            raise ReplacementError(f"{replacements[name]} cannot stand in for component {name}:"
                                   + "".join(f"\n  - {problem}" for problem in problems))
        # The SSD's connectors carry the units of the FMU it was written for; a replacement's own
        # (convertible, as misfits checked) take their place, so connections convert to them.
        for (component_name, connector), (kind, type_name, unit) in list(declared.items()):
            variable = components[name].variables.get(connector)
            if component_name == name and variable is not None and unit is not None and variable.unit is not None:
                declared[(component_name, connector)] = (kind, type_name, variable.unit)
                if variable.unit != unit:
                    converted.append(f"{name}.{connector} is in {variable.unit}, its connector in {unit}")
    connections = check_connections(components, connections, declared, ssd_units)
    start, stop, step = _experiment(root)
    return System(ssp_path, unzip_dir, components, connections, start,
                  stop if stop is not None else start + 1.0,
                  step if step is not None else _step_of_the_fmus(components, ssp_path),
                  evaluation_order(components, connections), inputs_at_start(components, connections), converted)


def _step_of_the_fmus(components: dict[str, Component], ssp_path: Path) -> float:
    """Without a FixedStepMaster stepSize in the SSD: the smallest stepSize of the FMUs'
    DefaultExperiments."""
    steps = [c.default_step for c in components.values() if c.default_step is not None]
    if not steps:
        raise SystemDescriptionError(f"{ssp_path.name} gives no communication step: its DefaultExperiment has no "
                                     "FixedStepMaster stepSize annotation and no FMU has a DefaultExperiment stepSize")
    step = min(steps)
    if not (math.isfinite(step) and step >= MIN_STEP):
        raise SystemDescriptionError(f"the FMUs' DefaultExperiment stepSize {step!r} must be a finite number of at "
                                     f"least {MIN_STEP:g} s")
    return step


def write_with_replacements(ssp_path, fmus: dict[str, Path], target: Path) -> Path:
    """``ssp_path`` with the FMU files of the components in ``fmus`` replaced, as one .ssp at
    ``target`` (checked as load_system checks them first; the same inputs give the same bytes):
    what a run elsewhere, on a cluster's worker, can be handed whole."""
    with load_system(ssp_path, fmus):
        pass
    with load_system(ssp_path) as original:
        sources = {name: original.components[name].fmu_path.relative_to(original.unzip_dir.resolve()).as_posix()
                   for name in fmus}
        for name, source in sources.items():
            sharing = [other for other, c in original.components.items()
                       if other not in fmus and c.fmu_path == original.components[name].fmu_path]
            if sharing:
                raise ReplacementError(f"component {name} shares its FMU file {source} with {', '.join(sharing)}: "
                                       "replace them together")
    replaced = {source: Path(fmus[name]).read_bytes() for name, source in sources.items()}
    partial = target.with_name(f".{target.name}.partial")
    with zipfile.ZipFile(ssp_path) as original_zip, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as out:
        for item in sorted(original_zip.infolist(), key=lambda info: info.filename):
            if item.is_dir():
                continue
            data = replaced.get(item.filename, None)
            fixed = zipfile.ZipInfo(item.filename, date_time=(1980, 1, 1, 0, 0, 0))
            fixed.compress_type = zipfile.ZIP_DEFLATED
            out.writestr(fixed, original_zip.read(item.filename) if data is None else data)
    partial.replace(target)
    return target
