"""Reading and checking an .ssp: components, connections, experiment, evaluation order.

Everything is checked before any FMU is instantiated: connections to unknown components or
connectors, inputs driven twice or not at all, type, unit and causality mismatches, and
algebraic loops through direct feedthrough.
"""

from __future__ import annotations

import copy
import math
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from xml.etree import ElementTree

from ..cache import file_digest, unpacked
from ..model import DEFAULT_STEP
from .parameters import ParameterValueError, parameter_variable, typed_value
from .units import Unit, UnitError, conversion, fmu_units, parse_units

SSD_NAMESPACES = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "pc": "https://github.com/phantom-cosim/ssp",
}
FMU_TYPE = "application/x-fmu-sharedlibrary"
# The shortest communication step: 1 MHz, a thousand times the report's servo rate.
MIN_STEP = 1e-6
TYPES = ("Real", "Integer", "Boolean")


class SystemDescriptionError(ValueError):
    """The .ssp cannot be simulated as written; the message names the offending element."""


# The parts of the loop that metrics, plots and task checks look for: by the FMU's model name,
# else by the connectors that part has (inputs, outputs).
ROLE_MODELS = {"planner": "LinePlanner", "controller": "CartesianPid", "plant": "PhantomPlant"}
ROLE_CONNECTORS = {"planner": (set(), {"p_ref[1]", "v_ref[1]", "done"}),
                   "controller": ({"p_ref[1]", "p[1]"}, {"F[1]", "tau[1]"}),
                   "plant": ({"tau[1]"}, {"q[1]", "p[1]"})}


@dataclass
class Variable:
    name: str
    value_reference: int
    type: str
    causality: str
    variability: str
    unit: str | None
    start: object
    minimum: float | None
    maximum: float | None


@dataclass
class Component:
    name: str
    fmu_path: Path
    guid: str
    model_identifier: str
    variables: dict[str, Variable]
    # output name -> names of the inputs it depends on within the same instant
    feedthrough: dict[str, set[str]]
    bindings: dict[str, object] = field(default_factory=dict)
    units: dict[str, Unit] = field(default_factory=dict)

    def of_causality(self, causality: str) -> list[Variable]:
        return [v for v in self.variables.values() if v.causality == causality]


@dataclass(frozen=True)
class Connection:
    start_component: str
    start_variable: str
    end_component: str
    end_variable: str
    # The end gets scale * start + shift: a LinearTransformation, or a change of unit.
    scale: float = 1.0
    shift: float = 0.0
    # Or, for Integer and Boolean connectors, a MappingTransformation: (source, target) pairs.
    table: tuple[tuple[int | bool, int | bool], ...] | None = None

    def __str__(self) -> str:
        return (f"connection {self.start_component}.{self.start_variable} -> "
                f"{self.end_component}.{self.end_variable}")


@dataclass
class System:
    """An .ssp unpacked and checked: components, connections, experiment, evaluation order."""

    ssp_path: Path
    unzip_dir: Path
    components: dict[str, Component]
    connections: list[Connection]
    start_time: float
    stop_time: float
    step: float
    order: list[str]

    @property
    def roles(self) -> dict[str, str]:
        """Role ('planner', 'controller', 'plant') -> component name, for each role that exactly
        one component's FMU plays (by model identifier, whatever the instance is called)."""
        roles = {}
        for role, model in ROLE_MODELS.items():
            playing = [name for name, c in self.components.items() if c.model_identifier == model]
            if not playing:
                inputs, outputs = ROLE_CONNECTORS[role]
                playing = [name for name, c in self.components.items()
                           if inputs <= {v.name for v in c.of_causality("input")}
                           and outputs <= {v.name for v in c.of_causality("output")}]
            if len(playing) == 1:
                roles[role] = playing[0]
        return roles

    def close(self) -> None:
        """Nothing to release: the unpacked folder belongs to the cache (:mod:`phantom_cosim.cache`)."""

    def __enter__(self) -> "System":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _read_component(name: str, fmu_path: Path, source: str) -> Component:
    from fmpy import read_model_description

    where = f"component {name}: {source}"
    if not zipfile.is_zipfile(fmu_path):
        raise SystemDescriptionError(f"{where} is not an FMU (not a zip archive; empty or truncated?)")
    try:
        with zipfile.ZipFile(fmu_path) as archive:
            members = set(archive.namelist())
            archive.testzip()
        if "modelDescription.xml" not in members:
            raise SystemDescriptionError(f"{where} has no modelDescription.xml")
        description = read_model_description(str(fmu_path))
    except SystemDescriptionError:
        raise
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
    return Component(name, fmu_path, description.guid, identifier, variables, feedthrough,
                     units=fmu_units(description))


def _platform() -> str:
    import fmpy

    return fmpy.platform


def _library_suffix() -> str:
    import fmpy

    return fmpy.sharedLibraryExtension


def _connector_units(root: ElementTree.Element) -> dict[tuple[str, str], tuple[str, str, str | None]]:
    """(component, connector) -> (kind, type, unit) as declared in the SSD."""
    connectors = {}
    for component in root.iterfind("ssd:System/ssd:Elements/ssd:Component", SSD_NAMESPACES):
        for connector in component.iterfind("ssd:Connectors/ssd:Connector", SSD_NAMESPACES):
            type_name, unit = None, None
            for candidate in TYPES:
                element = connector.find(f"ssc:{candidate}", SSD_NAMESPACES)
                if element is not None:
                    type_name, unit = candidate, element.get("unit")
            connectors[(component.get("name"), connector.get("name"))] = (
                connector.get("kind"), type_name, unit)
    return connectors


def _time_attribute(element, name: str, default=None) -> float | None:
    text = element.get(name) if element is not None else None
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise SystemDescriptionError(f"DefaultExperiment {name} = {text!r} is not a number") from None


def _experiment(root: ElementTree.Element) -> tuple[float, float | None, float | None]:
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


def _not_plain_relative(path: str) -> bool:
    """An absolute path, one with a drive letter or with backslashes: none may name a file of the .ssp."""
    return path.startswith("/") or "\\" in path or path[1:2] == ":"


def _inside(unzip_dir: Path, source: str, where: str) -> Path:
    """The file ``source`` names inside the unpacked .ssp; anything outside is refused."""
    if not source or _not_plain_relative(source) or "://" in source:
        raise SystemDescriptionError(f"{where}: source {source!r} must be a relative path inside the .ssp")
    path = (unzip_dir / source).resolve()
    if not path.is_relative_to(unzip_dir.resolve()):
        raise SystemDescriptionError(f"{where}: source {source!r} points outside the .ssp")
    return path


def _read_xml(unzip_dir: Path, source: str, where: str) -> ElementTree.Element:
    """The root element of the XML file ``source`` inside the unpacked .ssp."""
    try:
        return ElementTree.parse(_inside(unzip_dir, source, where)).getroot()
    except (OSError, ElementTree.ParseError) as error:
        raise SystemDescriptionError(f"{where}: {source} cannot be read: {error}") from None


def _linear_transformation(element: ElementTree.Element, where: str) -> tuple[float, float]:
    """(factor, offset) of an ssc:LinearTransformation, both finite numbers."""
    try:
        factor, offset = float(element.get("factor", 1.0)), float(element.get("offset", 0.0))
    except ValueError:
        raise SystemDescriptionError(f"{where}: LinearTransformation factor and offset must be numbers") from None
    if not (math.isfinite(factor) and math.isfinite(offset)):
        raise SystemDescriptionError(f"{where}: LinearTransformation factor and offset must be finite")
    return factor, offset


def _mapping_table(element: ElementTree.Element, where: str) -> dict:
    """source -> target of an ssc:IntegerMappingTransformation or BooleanMappingTransformation."""
    kind = "Integer" if element.tag.endswith("IntegerMappingTransformation") else "Boolean"
    try:
        return {typed_value(entry.get("source"), kind, where): typed_value(entry.get("target"), kind, where)
                for entry in element.iterfind("ssc:MapEntry", SSD_NAMESPACES)}
    except ParameterValueError as error:
        raise SystemDescriptionError(str(error)) from None


TRANSFORMATIONS = ("LinearTransformation", "BooleanMappingTransformation", "IntegerMappingTransformation",
                   "EnumerationMappingTransformation")


def _connections(system: ElementTree.Element) -> list[Connection]:
    connections = []
    for element in system.iterfind("ssd:Connections/ssd:Connection", SSD_NAMESPACES):
        c = Connection(element.get("startElement"), element.get("startConnector"), element.get("endElement"),
                       element.get("endConnector"))
        for transformation in TRANSFORMATIONS:
            found = element.find(f"ssc:{transformation}", SSD_NAMESPACES)
            if found is None:
                continue
            if transformation in ("IntegerMappingTransformation", "BooleanMappingTransformation"):
                c = replace(c, table=tuple(_mapping_table(found, str(c)).items()))
            elif transformation == "LinearTransformation":
                scale, shift = _linear_transformation(found, str(c))
                c = replace(c, scale=scale, shift=shift)
            else:
                raise SystemDescriptionError(f"{c}: {transformation} is not supported")
        connections.append(c)
    return connections


def _unit(name: str, component: Component, ssd_units: dict[str, Unit], where: str) -> Unit:
    unit = component.units.get(name) or ssd_units.get(name)
    if unit is None:
        raise SystemDescriptionError(f"{where}: unit {name!r} is defined neither in the SSD nor in "
                                     f"{component.fmu_path.name}")
    return unit


def _check_connections(components: dict[str, Component], connections: list[Connection],
                       declared: dict, ssd_units: dict[str, Unit]) -> list[Connection]:
    """The connections, checked, each with the unit conversion it needs."""
    drivers: dict[tuple[str, str], list[Connection]] = {}
    checked = []
    for c in connections:
        ends = ((c.start_component, c.start_variable, "output"), (c.end_component, c.end_variable, "input"))
        for component_name, variable_name, causality in ends:
            if component_name not in components:
                raise SystemDescriptionError(
                    f"{c}: unknown component {component_name!r} (components: {', '.join(components)})")
            if (component_name, variable_name) not in declared:
                raise SystemDescriptionError(
                    f"{c}: component {component_name} declares no connector {variable_name!r}")
            variable = components[component_name].variables.get(variable_name)
            if variable is None or variable.causality != causality:
                raise SystemDescriptionError(
                    f"{c}: {component_name}.{variable_name} is not an {causality} of "
                    f"{components[component_name].fmu_path.name}")
        _, start_type, start_unit = declared[(c.start_component, c.start_variable)]
        _, end_type, end_unit = declared[(c.end_component, c.end_variable)]
        if start_type != end_type:
            raise SystemDescriptionError(f"{c}: type mismatch, {start_type} -> {end_type}")
        if (c.scale, c.shift) != (1.0, 0.0) and start_type != "Real":
            raise SystemDescriptionError(f"{c}: a LinearTransformation needs Real connectors, not {start_type}")
        if c.table is not None and start_type not in ("Integer", "Boolean"):
            raise SystemDescriptionError(f"{c}: a mapping transformation needs Integer or Boolean connectors, "
                                         f"not {start_type}")
        if start_unit != end_unit:
            if start_unit is None or end_unit is None:
                raise SystemDescriptionError(f"{c}: unit {start_unit!r} -> {end_unit!r}: one end has no unit")
            if (c.scale, c.shift) != (1.0, 0.0):
                raise SystemDescriptionError(f"{c}: a LinearTransformation between different units "
                                             f"({start_unit} -> {end_unit}) is not supported")
            try:
                scale, shift = conversion(_unit(start_unit, components[c.start_component], ssd_units, str(c)),
                                          _unit(end_unit, components[c.end_component], ssd_units, str(c)))
            except UnitError as error:
                raise SystemDescriptionError(f"{c}: {error}") from None
            c = replace(c, scale=scale, shift=shift)
        checked.append(c)
        drivers.setdefault((c.end_component, c.end_variable), []).append(c)
    for (component_name, variable_name), driving in drivers.items():
        if len(driving) > 1:
            sources = ", ".join(f"{d.start_component}.{d.start_variable}" for d in driving)
            raise SystemDescriptionError(
                f"input {component_name}.{variable_name} is driven {len(driving)} times ({sources})")
    for (component_name, connector_name), (kind, type_name, unit) in declared.items():
        variable = components[component_name].variables.get(connector_name)
        if variable is None:
            raise SystemDescriptionError(
                f"component {component_name}: connector {connector_name!r} is not a variable of "
                f"{components[component_name].fmu_path.name}")
        if kind != variable.causality:
            raise SystemDescriptionError(
                f"component {component_name}: connector {connector_name} is declared {kind!r} but the "
                f"FMU's variable is {variable.causality!r}")
        if unit != variable.unit:
            raise SystemDescriptionError(
                f"component {component_name}: connector {connector_name} has unit {unit!r} but the "
                f"FMU declares {variable.unit!r}")
    for component in components.values():
        for variable in component.of_causality("input"):
            key = (component.name, variable.name)
            if key not in drivers and variable.name not in component.bindings:
                raise SystemDescriptionError(
                    f"input {component.name}.{variable.name} is neither connected nor bound to a value")
    return checked


def _evaluation_order(components: dict[str, Component], connections: list[Connection]) -> list[str]:
    """Components sorted so that every direct-feedthrough input is set from a fresh output."""
    waits_for = {name: set() for name in components}
    for c in connections:
        end = components[c.end_component]
        if any(c.end_variable in inputs for inputs in end.feedthrough.values()):
            waits_for[c.end_component].add(c.start_component)
    order = []
    remaining = dict(waits_for)
    while remaining:
        ready = [name for name, needs in remaining.items() if needs <= set(order)]
        if not ready:
            raise SystemDescriptionError(
                f"algebraic loop through direct feedthrough among: {', '.join(remaining)}")
        order.extend(ready)
        for name in ready:
            del remaining[name]
    return order


SSV_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")


@dataclass(frozen=True)
class MappingEntry:
    """One ssm:MappingEntry: the target name and what is done to the value on the way."""

    target: str
    suppress_unit_conversion: bool = False
    linear: tuple[float, float] | None = None   # (factor, offset) of a LinearTransformation
    table: dict | None = None                   # an Integer or Boolean MappingTransformation


def _mapping(binding: ElementTree.Element, unzip_dir: Path, where: str) -> dict[str, MappingEntry]:
    """The binding's ParameterMapping (an .ssm file or inline): source name -> entry."""
    element = binding.find("ssd:ParameterMapping", SSD_NAMESPACES)
    if element is None:
        return {}
    source = element.get("source")
    if source:
        mapping = _read_xml(unzip_dir, source, f"{where}: parameter mapping")
    else:
        mapping = element.find("ssm:ParameterMapping", SSD_NAMESPACES)
        if mapping is None:
            raise SystemDescriptionError(f"{where}: ParameterMapping has neither a source nor an ssm:ParameterMapping")
    entries = {}
    for entry in mapping.iterfind("ssm:MappingEntry", SSD_NAMESPACES):
        label = f"{where}: mapping {entry.get('source')} -> {entry.get('target')}"
        linear, table = None, None
        for child in entry:
            kind = child.tag.rsplit("}", 1)[-1]
            if kind == "LinearTransformation":
                linear = _linear_transformation(child, label)
            elif kind in ("IntegerMappingTransformation", "BooleanMappingTransformation"):
                table = _mapping_table(child, label)
            elif kind != "Annotations":
                raise SystemDescriptionError(f"{label}: {kind} is not supported")
        entries[entry.get("source")] = MappingEntry(entry.get("target"),
                                                    entry.get("suppressUnitConversion", "false") == "true",
                                                    linear, table)
    return entries


def _binding_value(element: ElementTree.Element, variable: Variable, component: Component, units: dict[str, Unit],
                   where: str, mapped: MappingEntry | None = None):
    """A parameter set's value for ``variable``, in the variable's type and unit, through the
    mapping entry's transformation if there is one."""
    kind = element.tag.rsplit("}", 1)[-1]
    if kind not in ("Real", "Integer", "Boolean"):
        raise SystemDescriptionError(f"{where}: ssv:{kind} values are not supported")
    # SSP lets an Integer stand for a Real; any other pair of types is refused.
    if kind != variable.type and not (kind == "Integer" and variable.type == "Real"):
        raise SystemDescriptionError(f"{where}: an ssv:{kind} value for a {variable.type} parameter")
    try:
        value = typed_value(element.get("value"), kind, where)
        value = typed_value(value, variable.type, where)
    except ParameterValueError as error:
        raise SystemDescriptionError(str(error)) from None
    unit = element.get("unit")
    suppress = mapped is not None and mapped.suppress_unit_conversion
    if kind == "Real" and unit is not None and unit != variable.unit and not suppress:
        if variable.unit is None:
            raise SystemDescriptionError(f"{where}: value in {unit!r} for a parameter without unit")
        source = units.get(unit) or component.units.get(unit)
        if source is None:
            raise SystemDescriptionError(f"{where}: unit {unit!r} is defined neither in the parameter set, the SSD "
                                         f"nor {component.fmu_path.name}")
        try:
            scale, shift = conversion(source, _unit(variable.unit, component, units, where))
        except UnitError as error:
            raise SystemDescriptionError(f"{where}: {error}") from None
        value = scale * value + shift
    if mapped is not None and mapped.linear is not None:
        if variable.type != "Real":
            raise SystemDescriptionError(f"{where}: a LinearTransformation needs a Real parameter")
        value = mapped.linear[0] * value + mapped.linear[1]
    if mapped is not None and mapped.table is not None:
        value = mapped.table.get(value, value)
    return value


def _parameter_sets(owner: ElementTree.Element, unzip_dir: Path, ssd_units: dict[str, Unit], label: str):
    """Each parameter of the owner's ParameterBindings (files or inline), in order, as
    (where, name, typed value element, units, mapping entry or None): the binding's prefix is
    prepended to the name, then its ParameterMapping renames and transforms it. A name listed
    twice in one parameter set is refused; a later binding overrides an earlier one (SSP 1.0)."""
    for binding in owner.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", SSD_NAMESPACES):
        source = binding.get("source")
        where = f"{label}, parameter set {source or '(inline)'}"
        if source is not None:
            parameter_set = _read_xml(unzip_dir, source, label)
        else:
            parameter_set = binding.find("ssd:ParameterValues/ssv:ParameterSet", SSD_NAMESPACES)
            if parameter_set is None:
                continue
        units = {**ssd_units, **parse_units(parameter_set.find("ssv:Units", SSD_NAMESPACES), SSD_NAMESPACES["ssc"])}
        # SSP's prefix is prepended to every name of the set before the names are resolved.
        prefix = binding.get("prefix", "")
        mapping = _mapping(binding, unzip_dir, where)
        seen = set()
        for parameter in parameter_set.iterfind("ssv:Parameters/ssv:Parameter", SSD_NAMESPACES):
            name = prefix + parameter.get("name", "")
            if name in seen:
                raise SystemDescriptionError(f"{where}: {name} is listed twice")
            seen.add(name)
            typed = [child for child in parameter if child.tag.rsplit("}", 1)[-1] in SSV_TYPES]
            if len(typed) != 1:
                raise SystemDescriptionError(f"{where}: {name}: expected one typed value")
            mapped = mapping.get(name)
            yield where, mapped.target if mapped else name, typed[0], units, mapped


def _bind(component: Component, name: str, element, units, where: str, mapped: MappingEntry | None) -> None:
    try:
        variable = parameter_variable(component, name, where)
    except ParameterValueError as error:
        raise SystemDescriptionError(str(error)) from None
    component.bindings[name] = _binding_value(element, variable, component, units, f"{where}: {name}", mapped)


def _system_bindings(system: ElementTree.Element, components: dict[str, Component], unzip_dir: Path,
                     ssd_units: dict[str, Unit]) -> None:
    """System-level bindings name parameters hierarchically (``component.variable``) and take
    precedence over the components' own bindings (SSP 1.0)."""
    label = f"system {system.get('name')}"
    for where, name, element, units, mapped in _parameter_sets(system, unzip_dir, ssd_units, label):
        component_name, dot, variable_name = name.partition(".")
        if not dot or component_name not in components:
            raise SystemDescriptionError(f"{where}: {name!r} names no component's parameter (expected "
                                         f"COMPONENT.VARIABLE with COMPONENT one of {', '.join(components)})")
        _bind(components[component_name], variable_name, element, units, where, mapped)


def _refuse_unsupported(system: ElementTree.Element) -> None:
    """What of SSP 1.0 the master does not run, refused by name before anything else."""
    if system is None:
        raise SystemDescriptionError("SystemStructure.ssd has no System")
    for unsupported, what in (("ssd:Elements/ssd:System", "a nested system"),
                              ("ssd:Elements/ssd:SignalDictionaryReference", "a SignalDictionaryReference")):
        found = system.find(unsupported, SSD_NAMESPACES)
        if found is not None:
            raise SystemDescriptionError(f"system {system.get('name')}: {what} ({found.get('name') or found.get('source') or ''}) "
                                         "is not supported: the master runs one flat system of FMU components")


def _check_archive(ssp_path: Path) -> None:
    """Refuse a zip that is not one, or whose member names could land outside its folder."""
    if not zipfile.is_zipfile(ssp_path):
        raise SystemDescriptionError(f"{ssp_path.name} is not an .ssp (not a zip archive)")
    with zipfile.ZipFile(ssp_path) as archive:
        for name in archive.namelist():
            if _not_plain_relative(name) or ".." in name.split("/"):
                raise SystemDescriptionError(f"{ssp_path.name}: member {name!r} has an absolute or escaping path")
        if "SystemStructure.ssd" not in archive.namelist():
            raise SystemDescriptionError(f"{ssp_path.name} has no SystemStructure.ssd")


# SHA-256 of an .ssp -> the System read from it, for the last few .ssp files of this process.
_READ: dict[str, System] = {}
_READ_KEPT = 8


def load_system(ssp_path) -> System:
    """Read, schema-validate and check an .ssp without instantiating any FMU.

    An .ssp with the same content as one read before in this process is not read again: the
    caller gets its own copy of that System.
    """
    ssp_path = Path(ssp_path)
    if not ssp_path.is_file():
        raise SystemDescriptionError(f"{ssp_path}: no such .ssp file")
    digest = file_digest(ssp_path)
    known = _READ.get(digest)
    if known is None:
        known = _read_system(ssp_path)
        _READ[digest] = known
        while len(_READ) > _READ_KEPT:
            del _READ[next(iter(_READ))]
    else:
        unpacked(ssp_path)  # marks its folder used (and unpacks it again if the cache lost it)
    system = copy.deepcopy(known)
    system.ssp_path = ssp_path
    return system


def _read_system(ssp_path: Path) -> System:
    from fmpy.ssp.ssd import read_ssd

    _check_archive(ssp_path)
    try:
        with zipfile.ZipFile(ssp_path) as archive:
            root = ElementTree.fromstring(archive.read("SystemStructure.ssd"))
    except ElementTree.ParseError as error:
        raise SystemDescriptionError(f"{ssp_path.name}: SystemStructure.ssd is not XML: {error}") from None
    system = root.find("ssd:System", SSD_NAMESPACES)
    _refuse_unsupported(system)
    try:
        read_ssd(str(ssp_path))  # schema validation against the SSP 1.0 XSDs fmpy ships
    except Exception as error:  # fmpy raises bare Exception on schema errors
        raise SystemDescriptionError(f"{ssp_path.name}: {error}") from None
    ssd_units = parse_units(root.find("ssd:Units", SSD_NAMESPACES), SSD_NAMESPACES["ssc"])
    unzip_dir = unpacked(ssp_path)
    components = {}
    for element in system.iterfind("ssd:Elements/ssd:Component", SSD_NAMESPACES):
        name, source = element.get("name"), element.get("source")
        if name in components:
            raise SystemDescriptionError(f"component name {name!r} is used twice")
        if element.get("type", FMU_TYPE) != FMU_TYPE:
            raise SystemDescriptionError(f"component {name}: type {element.get('type')!r} is not supported "
                                         f"(only {FMU_TYPE})")
        fmu_path = _inside(unzip_dir, source, f"component {name}")
        if not fmu_path.is_file():
            raise SystemDescriptionError(f"component {name}: FMU file {source!r} is not in {ssp_path.name}")
        component = _read_component(name, fmu_path, source)
        for where, parameter, value, units, mapped in _parameter_sets(element, unzip_dir, ssd_units,
                                                                      f"component {name}"):
            _bind(component, parameter, value, units, where, mapped)
        components[name] = component
    _system_bindings(system, components, unzip_dir, ssd_units)
    connections = _check_connections(components, _connections(system), _connector_units(root), ssd_units)
    start, stop, step = _experiment(root)
    return System(ssp_path, unzip_dir, components, connections, start,
                  stop if stop is not None else start + 1.0,
                  step if step is not None else DEFAULT_STEP,
                  _evaluation_order(components, connections))
