"""Connections: read with their transformations, checked against the connectors the SSD and the
FMUs declare (types, causality, units, converted as SSP units are), each input driven once; and
the order in which the components are evaluated.

Array connectors are written as SSP 2.0 writes them, a connector with ``ssc:Dimension size``
children (``q`` with a Dimension of 3), in an SSD otherwise SSP 1.0: the master reads them as
their elements (``q[1]``..``q[3]``, as the FMUs name the scalars of a vector or the elements
of an FMI 3.0 array) and a connection between two array connectors as one connection per
element.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ...naming import array_element_names
from ..parameters import ParameterValueError, typed_value
from ..types import CONNECTOR_TYPES, EXCHANGED
from ..units import Unit, UnitError, conversion
from .archive import Element
from .model import (
    SSD_NAMESPACES,
    Component,
    Connection,
    ReplacementError,
    SystemDescriptionError,
    Variable,
    check_array_size,
)


def take_array_connectors(root: Element) -> dict[tuple[str, str], list[int]]:
    """(component, connector) -> shape of each SSP 2.0 array connector, its ssc:Dimension
    elements removed from the tree (fmpy ships the SSP 1.0 schema only, which has no
    Dimension)."""
    shapes = {}
    for component in root.iterfind("ssd:System/ssd:Elements/ssd:Component", SSD_NAMESPACES):
        for connector in component.iterfind("ssd:Connectors/ssd:Connector", SSD_NAMESPACES):
            dimensions = connector.findall("ssc:Dimension", SSD_NAMESPACES)
            if not dimensions:
                continue
            where = f"component {component.get('name')}: array connector {connector.get('name')}"
            shape = []
            for dimension in dimensions:
                size = dimension.get("size")
                if size is None or not size.isdigit() or int(size) < 1:
                    raise SystemDescriptionError(f"{where}: each Dimension needs a fixed size of at least 1 "
                                                 f"(size = {size!r}; sizeFrom is not supported)")
                shape.append(int(size))
                connector.remove(dimension)
            if len(shape) > 2:
                raise SystemDescriptionError(f"{where}: {len(shape)} dimensions; the master runs vectors and "
                                             "matrices")
            check_array_size(shape, where)
            shapes[(component.get("name"), connector.get("name"))] = shape
    return shapes


def described_shape(shape: list[int] | None) -> str:
    """A shape as messages name it: a scalar, an array of 3, an array of 16 x 3."""
    return "a scalar" if not shape else "an array of " + " x ".join(map(str, shape))


def fmu_shape(component: Component, name: str) -> list[int] | None:
    """The shape of the FMU's variable ``name`` (or an alias of it) as its element names give it:
    [] for a scalar, [3] for ``name[1]``..``name[3]``, [16, 3] for ``name[i,j]``; None if none."""
    if component.resolve(name) in component.variables:
        return []
    indices = []
    for element in [*component.variables, *component.aliases]:
        if element.startswith(name + "[") and element.endswith("]"):
            texts = element[len(name) + 1:-1].split(",")
            if all(text.isdigit() for text in texts):
                indices.append([int(text) for text in texts])
    if not indices or len({len(index) for index in indices}) != 1:
        return None
    return [max(index[k] for index in indices) for k in range(len(indices[0]))]


def check_array_connectors(shapes: dict[tuple[str, str], list[int]], components: dict[str, Component],
                           replaced: set[str]) -> None:
    """Refuse an array connector whose shape is not that of the FMU's variable, naming both (a
    ReplacementError for the ``replaced`` components)."""
    for (component_name, connector), shape in shapes.items():
        component = components.get(component_name)
        if component is None:
            continue
        theirs = fmu_shape(component, connector)
        if theirs != shape:
            fmu = component.fmu_path.name
            held = f"has no variable {connector}" if theirs is None else f"'s {connector} is {described_shape(theirs)}"
            error = ReplacementError if component_name in replaced else SystemDescriptionError
            raise error(f"component {component_name}: array connector {connector} is declared "
                        f"{described_shape(shape)}, but {fmu}{' ' if theirs is None else ''}{held}")


def connector_units(root: Element, shapes: dict[tuple[str, str], list[int]]
                    ) -> dict[tuple[str, str], tuple[str, str, str | None]]:
    """(component, connector) -> (kind, type, unit) as declared in the SSD; an array connector
    (``shapes``) as its elements."""
    connectors = {}
    for component in root.iterfind("ssd:System/ssd:Elements/ssd:Component", SSD_NAMESPACES):
        for connector in component.iterfind("ssd:Connectors/ssd:Connector", SSD_NAMESPACES):
            type_name, unit = None, None
            for candidate in CONNECTOR_TYPES:
                element = connector.find(f"ssc:{candidate}", SSD_NAMESPACES)
                if element is not None:
                    type_name, unit = candidate, element.get("unit")
            key = (component.get("name"), connector.get("name"))
            for name in array_element_names(key[1], shapes.get(key, [])):
                connectors[(key[0], name)] = (connector.get("kind"), type_name, unit)
    return connectors


def linear_transformation(element: Element, where: str) -> tuple[float, float]:
    """(factor, offset) of an ssc:LinearTransformation, both finite numbers."""
    try:
        factor, offset = float(element.get("factor", 1.0)), float(element.get("offset", 0.0))
    except ValueError:
        raise SystemDescriptionError(f"{where}: LinearTransformation factor and offset must be numbers") from None
    if not (math.isfinite(factor) and math.isfinite(offset)):
        raise SystemDescriptionError(f"{where}: LinearTransformation factor and offset must be finite")
    return factor, offset


def mapping_table(element: Element, where: str) -> dict:
    """source -> target of an ssc:IntegerMappingTransformation or BooleanMappingTransformation."""
    kind = "Integer" if element.tag.endswith("IntegerMappingTransformation") else "Boolean"
    try:
        return {typed_value(entry.get("source"), kind, where): typed_value(entry.get("target"), kind, where)
                for entry in element.iterfind("ssc:MapEntry", SSD_NAMESPACES)}
    except ParameterValueError as error:
        raise SystemDescriptionError(str(error)) from None


TRANSFORMATIONS = ("LinearTransformation", "BooleanMappingTransformation", "IntegerMappingTransformation",
                   "EnumerationMappingTransformation")


def read_connections(system: Element, shapes: dict[tuple[str, str], list[int]]) -> list[Connection]:
    """The connections with their transformations; one between array connectors (``shapes``)
    as one per element."""
    connections = []
    for element in system.iterfind("ssd:Connections/ssd:Connection", SSD_NAMESPACES):
        c = Connection(element.get("startElement"), element.get("startConnector"), element.get("endElement"),
                       element.get("endConnector"))
        for transformation in TRANSFORMATIONS:
            found = element.find(f"ssc:{transformation}", SSD_NAMESPACES)
            if found is None:
                continue
            if transformation in ("IntegerMappingTransformation", "BooleanMappingTransformation"):
                c = replace(c, table=tuple(mapping_table(found, str(c)).items()))
            elif transformation == "LinearTransformation":
                scale, shift = linear_transformation(found, str(c))
                c = replace(c, scale=scale, shift=shift)
            else:
                raise SystemDescriptionError(f"{c}: {transformation} is not supported")
        start_shape = shapes.get((c.start_component, c.start_variable))
        end_shape = shapes.get((c.end_component, c.end_variable))
        if start_shape is None and end_shape is None:
            connections.append(c)
            continue
        if start_shape != end_shape:
            raise SystemDescriptionError(f"{c}: joins {described_shape(start_shape)} to {described_shape(end_shape)}; "
                                         "an array connector connects to an array connector of its shape")
        connections.extend(replace(c, start_variable=start, end_variable=end)
                           for start, end in zip(array_element_names(c.start_variable, start_shape),
                                                 array_element_names(c.end_variable, end_shape)))
    return connections


def unit_named(name: str, component: Component, ssd_units: dict[str, Unit], where: str) -> Unit:
    unit = component.units.get(name) or ssd_units.get(name)
    if unit is None:
        raise SystemDescriptionError(f"{where}: unit {name!r} is defined neither in the SSD nor in "
                                     f"{component.fmu_path.name}")
    return unit


def check_connections(components: dict[str, Component], connections: list[Connection],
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
                base = variable_name.partition("[")[0]
                elements = [name for component, name in declared if component == component_name
                            and name.startswith(base + "[")]
                hint = f" (its connector {base} has the elements {', '.join(elements)})" if elements else ""
                raise SystemDescriptionError(
                    f"{c}: component {component_name} declares no connector {variable_name!r}{hint}")
            variable = components[component_name].variables.get(variable_name)
            if variable is None or variable.causality != causality:
                raise SystemDescriptionError(
                    f"{c}: {component_name}.{variable_name} is not an {causality} of "
                    f"{components[component_name].fmu_path.name}")
        for component_name, variable_name, _ in ends:
            variable = components[component_name].variables[variable_name]
            if not variable.exchanged:
                raise SystemDescriptionError(f"{c}: {component_name}.{variable_name} is a {variable.fmi_type} "
                                             f"variable, which the master does not exchange ({EXCHANGED})")
        _, start_type, start_unit = declared[(c.start_component, c.start_variable)]
        _, end_type, end_unit = declared[(c.end_component, c.end_variable)]
        if start_type != end_type:
            raise SystemDescriptionError(f"{c}: type mismatch, {start_type} -> {end_type}")
        if (c.scale, c.shift) != (1.0, 0.0) and start_type != "Real":
            raise SystemDescriptionError(f"{c}: a LinearTransformation needs Real connectors, not {start_type}")
        if c.table is not None and start_type not in ("Integer", "Boolean"):
            raise SystemDescriptionError(f"{c}: a mapping transformation needs Integer or Boolean connectors, "
                                         f"not {start_type}")
        # A value of an end without a unit is taken as it is (SSP and FMI define no conversion to or from it).
        if start_unit != end_unit and start_unit is not None and end_unit is not None:
            if (c.scale, c.shift) != (1.0, 0.0):
                raise SystemDescriptionError(f"{c}: a LinearTransformation between different units "
                                             f"({start_unit} -> {end_unit}) is not supported")
            try:
                scale, shift = conversion(unit_named(start_unit, components[c.start_component], ssd_units, str(c)),
                                          unit_named(end_unit, components[c.end_component], ssd_units, str(c)))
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
        if type_name != variable.type:
            raise SystemDescriptionError(
                f"component {component_name}: connector {connector_name} is declared {type_name} but the "
                f"FMU's variable is {variable.fmi_type}")
        if unit != variable.unit:
            raise SystemDescriptionError(
                f"component {component_name}: connector {connector_name} has unit {unit!r} but the "
                f"FMU declares {variable.unit!r}")
    for component in components.values():
        arrays: dict[int, tuple[Variable, list[str]]] = {}  # FMI 3.0 input array -> its connected elements
        for variable in component.of_causality("input"):
            key = (component.name, variable.name)
            if variable.element is not None:
                connected = arrays.setdefault(variable.value_reference, (variable, []))[1]
                if key in drivers:
                    connected.append(variable.name)
        for variable, connected in arrays.values():
            elements = component.elements(variable)
            if connected and len(connected) < len(elements):
                raise SystemDescriptionError(
                    f"component {component.name}: of the FMI 3.0 input array {elements[0].name.partition('[')[0]} "
                    f"only {', '.join(connected)} are connected; the master sets an array whole, so connect every "
                    "element or none")
    return checked


def inputs_at_start(components: dict[str, Component], connections: list[Connection]) -> list[str]:
    """The inputs (COMPONENT.VARIABLE) neither connected nor bound: each keeps its start value,
    which FMI requires every input to have."""
    connected = {(c.end_component, c.end_variable) for c in connections}
    return [f"{component.name}.{variable.name}" for component in components.values()
            for variable in component.of_causality("input")
            if (component.name, variable.name) not in connected and variable.name not in component.bindings]


def complete_connectors(declared: dict, components: dict[str, Component]) -> dict:
    """The connectors with their names resolved through the FMUs' aliases and, where the SSD
    gives no type or no unit, the FMU variable's (SSP 1.0: a unit not supplied is the
    variable's)."""
    completed = {}
    for (component_name, connector), (kind, type_name, unit) in declared.items():
        component = components.get(component_name)
        name = component.resolve(connector) if component is not None else connector
        variable = component.variables.get(name) if component is not None else None
        if variable is not None:
            type_name = variable.type if type_name is None else type_name
            unit = variable.unit if unit is None else unit
        completed[(component_name, name)] = (kind, type_name, unit)
    return completed


def resolve_aliases(connections: list[Connection], components: dict[str, Component]) -> list[Connection]:
    """The connections with every end named by its variable's own name (not an alias of it)."""
    def own(component_name: str, name: str) -> str:
        component = components.get(component_name)
        return component.resolve(name) if component is not None else name
    return [replace(c, start_variable=own(c.start_component, c.start_variable),
                    end_variable=own(c.end_component, c.end_variable)) for c in connections]


def evaluation_order(components: dict[str, Component], connections: list[Connection]) -> list[str]:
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


def misfits(component: Component, connections: list[Connection], declared: dict,
            ssd_units: dict[str, Unit]) -> list[str]:
    """What the connections need of ``component`` that its FMU lacks: each connected connector a
    variable of the right causality and type, in a unit convertible to the connector's."""
    found: dict[str, str] = {}
    for c in connections:
        for component_name, name, causality in ((c.start_component, c.start_variable, "output"),
                                                (c.end_component, c.end_variable, "input")):
            if component_name != component.name or name in found:
                continue
            variable = component.variables.get(name)
            _, connector_type, connector_unit = declared.get((component_name, name), (None, None, None))
            if variable is None:
                found[name] = f"no variable {name} (an {causality} the system connects: {c})"
            elif variable.causality != causality:
                found[name] = f"{name} is an {variable.causality}, the system needs an {causality} ({c})"
            elif connector_type is not None and variable.type != connector_type:
                found[name] = f"{name} is {variable.type}, its connector {connector_type}"
            elif connector_unit is not None and variable.unit not in (None, connector_unit):
                try:
                    conversion(unit_named(variable.unit, component, ssd_units, name),
                               unit_named(connector_unit, component, ssd_units, name))
                except (UnitError, SystemDescriptionError):
                    found[name] = (f"{name} is in {variable.unit}, which does not convert to its connector's "
                                   f"{connector_unit}")
    return list(found.values())
