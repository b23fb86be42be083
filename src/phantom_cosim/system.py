"""Reading and checking an .ssp: components, connections, experiment, evaluation order.

Everything is checked before any FMU is instantiated: connections to unknown components or
connectors, inputs driven twice or not at all, type, unit and causality mismatches, and
algebraic loops through direct feedthrough.
"""

from __future__ import annotations

import shutil
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

from .model import DEFAULT_STEP
from .parameters import ParameterValueError, parameter_variable, typed_value

SSD_NAMESPACES = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "pc": "https://github.com/phantom-cosim/ssp",
}
TYPES = ("Real", "Integer", "Boolean")


class SystemDescriptionError(ValueError):
    """The .ssp cannot be simulated as written; the message names the offending element."""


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

    def of_causality(self, causality: str) -> list[Variable]:
        return [v for v in self.variables.values() if v.causality == causality]


@dataclass(frozen=True)
class Connection:
    start_component: str
    start_variable: str
    end_component: str
    end_variable: str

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

    def close(self) -> None:
        shutil.rmtree(self.unzip_dir, ignore_errors=True)

    def __enter__(self) -> "System":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _read_component(name: str, fmu_path: Path) -> Component:
    from fmpy import read_model_description

    description = read_model_description(str(fmu_path))
    if description.coSimulation is None:
        raise SystemDescriptionError(f"component {name}: {fmu_path.name} is not a co-simulation FMU")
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
    return Component(name, fmu_path, description.guid,
                     description.coSimulation.modelIdentifier, variables, feedthrough)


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


def _experiment(root: ElementTree.Element) -> tuple[float, float | None, float | None]:
    experiment = root.find("ssd:DefaultExperiment", SSD_NAMESPACES)
    if experiment is None:
        return 0.0, None, None
    start = float(experiment.get("startTime", 0.0))
    stop = float(experiment.get("stopTime")) if experiment.get("stopTime") is not None else None
    master = experiment.find("ssd:Annotations/ssc:Annotation/pc:FixedStepMaster", SSD_NAMESPACES)
    step = float(master.get("stepSize")) if master is not None else None
    return start, stop, step


def _check_connections(components: dict[str, Component], connections: list[Connection],
                       declared: dict) -> None:
    drivers: dict[tuple[str, str], list[Connection]] = {}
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
        if start_unit != end_unit:
            raise SystemDescriptionError(f"{c}: unit mismatch, {start_unit!r} -> {end_unit!r}")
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


def load_system(ssp_path) -> System:
    """Read, schema-validate and check an .ssp without instantiating any FMU."""
    from fmpy import extract
    from fmpy.ssp.ssd import read_ssd

    ssp_path = Path(ssp_path)
    if not ssp_path.is_file():
        raise SystemDescriptionError(f"{ssp_path}: no such .ssp file")
    try:
        ssd = read_ssd(str(ssp_path))
        with zipfile.ZipFile(ssp_path) as archive:
            root = ElementTree.fromstring(archive.read("SystemStructure.ssd"))
    except Exception as error:  # fmpy raises bare Exception on schema errors
        raise SystemDescriptionError(f"{ssp_path.name}: {error}") from None
    unzip_dir = Path(extract(str(ssp_path)))
    try:
        components = {}
        for element in ssd.system.elements:
            fmu_path = unzip_dir / element.source
            if not fmu_path.is_file():
                raise SystemDescriptionError(
                    f"component {element.name}: FMU file {element.source!r} is not in {ssp_path.name}")
            component = _read_component(element.name, fmu_path)
            for binding in element.parameterBindings:
                for parameter_set in binding.parameterValues:
                    for parameter in parameter_set.parameters:
                        where = f"component {element.name}, parameter set {binding.source or parameter_set.name}"
                        try:
                            variable = parameter_variable(component, parameter.name, where)
                            component.bindings[parameter.name] = typed_value(
                                parameter.value, variable.type, f"{where}: {parameter.name}")
                        except ParameterValueError as error:
                            raise SystemDescriptionError(str(error)) from None
            components[element.name] = component
        connections = [Connection(c.startElement, c.startConnector, c.endElement, c.endConnector)
                       for c in ssd.system.connections]
        _check_connections(components, connections, _connector_units(root))
        start, stop, step = _experiment(root)
        return System(ssp_path, unzip_dir, components, connections, start,
                      stop if stop is not None else start + 1.0,
                      step if step is not None else DEFAULT_STEP,
                      _evaluation_order(components, connections))
    except BaseException:
        shutil.rmtree(unzip_dir, ignore_errors=True)
        raise
