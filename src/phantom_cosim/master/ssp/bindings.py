"""Parameter bindings: parameter sets (.ssv files or inline) of components and of the system,
with prefixes and parameter mappings (.ssm files or inline), into each component's bindings."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..parameters import ParameterValueError, parameter_variable, typed_value, variable_value
from ..units import Unit, UnitError, conversion, parse_units
from .archive import Element, read_xml
from .model import SSD_NAMESPACES, Component, SystemDescriptionError, Variable
from .wiring import linear_transformation, mapping_table, unit_named

SSV_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")


@dataclass(frozen=True)
class MappingEntry:
    """One ssm:MappingEntry: the target name and what is done to the value on the way."""

    target: str
    suppress_unit_conversion: bool = False
    linear: tuple[float, float] | None = None   # (factor, offset) of a LinearTransformation
    table: dict | None = None                   # an Integer or Boolean MappingTransformation


def _mapping(binding: Element, unzip_dir: Path, where: str) -> dict[str, MappingEntry]:
    """The binding's ParameterMapping (an .ssm file or inline): source name -> entry."""
    element = binding.find("ssd:ParameterMapping", SSD_NAMESPACES)
    if element is None:
        return {}
    source = element.get("source")
    if source:
        mapping = read_xml(unzip_dir, source, f"{where}: parameter mapping", "ssm")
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
                linear = linear_transformation(child, label)
            elif kind in ("IntegerMappingTransformation", "BooleanMappingTransformation"):
                table = mapping_table(child, label)
            elif kind != "Annotations":
                raise SystemDescriptionError(f"{label}: {kind} is not supported")
        entries[entry.get("source")] = MappingEntry(entry.get("target"),
                                                    entry.get("suppressUnitConversion", "false") == "true",
                                                    linear, table)
    return entries


def _binding_value(element: Element, variable: Variable, component: Component, units: dict[str, Unit],
                   where: str, mapped: MappingEntry | None = None):
    """A parameter set's value for ``variable``, in the variable's type and unit, through the
    mapping entry's transformation if there is one."""
    kind = element.tag.rsplit("}", 1)[-1]
    if kind == "Binary":
        raise SystemDescriptionError(f"{where}: ssv:Binary values are not supported")
    # SSP lets an Integer stand for a Real; any other pair of types is refused.
    if kind != variable.type and not (kind == "Integer" and variable.type == "Real"):
        raise SystemDescriptionError(f"{where}: an ssv:{kind} value for a {variable.fmi_type} parameter")
    text = element.get("value")
    try:
        if kind == "Enumeration" and text not in (variable.items or {}):
            items = ", ".join(variable.items or {}) or "none declared"
            raise ParameterValueError(f"{where}: {text!r} is no item of its enumeration (items: {items})")
        value = variable_value(variable, typed_value(text, kind, where) if kind == "Integer" else text, where)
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
            scale, shift = conversion(source, unit_named(variable.unit, component, units, where))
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


def parameter_sets(owner: Element, unzip_dir: Path, ssd_units: dict[str, Unit], label: str):
    """Each parameter of the owner's ParameterBindings (files or inline), in order, as
    (where, name, typed value element, units, mapping entry or None): the binding's prefix is
    prepended to the name, then its ParameterMapping renames and transforms it. A name listed
    twice in one parameter set is refused; a later binding overrides an earlier one (SSP 1.0)."""
    for binding in owner.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", SSD_NAMESPACES):
        source = binding.get("source")
        where = f"{label}, parameter set {source or '(inline)'}"
        if source is not None:
            parameter_set = read_xml(unzip_dir, source, label, "ssv")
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


def bind(component: Component, name: str, element, units, where: str, mapped: MappingEntry | None) -> None:
    try:
        variable = parameter_variable(component, name, where)
    except ParameterValueError as error:
        raise SystemDescriptionError(str(error)) from None
    component.bindings[name] = _binding_value(element, variable, component, units, f"{where}: {name}", mapped)


def bind_system_parameters(system: Element, components: dict[str, Component], unzip_dir: Path,
                           ssd_units: dict[str, Unit], unbound: dict[str, list[str]] | None = None) -> None:
    """System-level bindings name parameters hierarchically (``component.variable``) and take
    precedence over the components' own bindings (SSP 1.0). A binding of a component listed in
    ``unbound`` that does not fit goes to its list instead of being refused at once."""
    label = f"system {system.get('name')}"
    for where, name, element, units, mapped in parameter_sets(system, unzip_dir, ssd_units, label):
        component_name, dot, variable_name = name.partition(".")
        if not dot or component_name not in components:
            raise SystemDescriptionError(f"{where}: {name!r} names no component's parameter (expected "
                                         f"COMPONENT.VARIABLE with COMPONENT one of {', '.join(components)})")
        try:
            bind(components[component_name], variable_name, element, units, where, mapped)
        except SystemDescriptionError as error:
            if unbound is None or component_name not in unbound:
                raise
            unbound[component_name].append(str(error))
