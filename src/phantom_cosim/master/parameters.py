"""Parameter values of a run: the .ssv bindings, then overrides, checked against each FMU.

Values are converted to the variable's FMI type and checked against its min/max before
anything is instantiated; an unknown name gets the closest valid ones.
"""

from __future__ import annotations

import difflib
import math
from typing import TYPE_CHECKING

import numpy as np

from ..naming import element_names
from .types import EXCHANGED, fmi_type

if TYPE_CHECKING:
    from .ssp.model import Component, System, Variable


class ParameterValueError(ValueError):
    """A parameter override that names no parameter or has an invalid value."""


def typed_value(value, type_name: str, where: str):
    """A value of the SSP connector type (Real, Integer, Boolean, String, Enumeration), from a
    string (SSV, CLI) or a Python value; an Enumeration as its integer value."""
    try:
        if type_name == "Real":
            return float(value)
        if type_name in ("Integer", "Enumeration"):
            if isinstance(value, str):
                try:
                    return int(value.strip())  # exact, however large (Int64, UInt64)
                except ValueError:
                    value = float(value)  # "4.0", "1e3"
            if isinstance(value, float) and not value.is_integer():
                raise ValueError
            return int(value)
        if type_name == "String":
            if not isinstance(value, str):
                raise TypeError
            return value
        if type_name != "Boolean":
            raise ParameterValueError(f"{where}: a {type_name} value cannot be given (the master: {EXCHANGED})")
        text = value.strip().lower() if isinstance(value, str) else value
        if text in ("true", "1", True, 1):
            return True
        if text in ("false", "0", False, 0):
            return False
        raise ParameterValueError(f"{where}: {value!r} is not a valid Boolean value: give true or false "
                                  "(any case), or 1 or 0")
    except ParameterValueError:
        raise
    except (TypeError, ValueError, OverflowError):
        raise ParameterValueError(f"{where}: {value!r} is not a valid {type_name} value") from None


def variable_value(variable: Variable, value, where: str):
    """A value for ``variable``: of its type, an Enumeration's given by item name or value, an
    integer within its FMI type's range."""
    if variable.type == "Enumeration" and isinstance(value, str) and variable.items and value.strip() in variable.items:
        return variable.items[value.strip()]
    typed = typed_value(value, variable.type, where)
    kind = fmi_type_of(variable)
    if kind.low is not None and not kind.low <= typed <= kind.high:
        raise ParameterValueError(f"{where}: {typed!r} is outside the range [{kind.low}, {kind.high}] of its "
                                  f"type {kind.name}")
    if variable.type == "Enumeration" and variable.items and typed not in variable.items.values():
        items = ", ".join(f"{name}={number}" for name, number in variable.items.items())
        raise ParameterValueError(f"{where}: {value!r} is no item of its enumeration ({items})")
    return typed


def fmi_type_of(variable: Variable):
    """The FMI type of ``variable`` (master.types)."""
    return fmi_type(variable.fmi_version, variable.fmi_type)


def parameter_variable(component: Component, name: str, where: str) -> Variable:
    """The parameter or input ``name`` (or an alias of one) of ``component``; an error suggests
    the closest names."""
    variable = component.variables.get(component.resolve(name))
    if variable is not None and not variable.exchanged and variable.causality in ("parameter", "input"):
        raise ParameterValueError(f"{where}: {component.name}.{name} is a {variable.fmi_type} variable, which the "
                                  f"master does not set ({EXCHANGED})")
    if variable is not None and variable.causality == "structuralParameter":
        raise ParameterValueError(f"{where}: {component.name}.{name} is a structural parameter, which the master "
                                  "does not set (it enters no Configuration Mode): the arrays it sizes keep their size")
    if variable is None or variable.causality not in ("parameter", "input"):
        close = []
        for causality in ("parameter", "input"):  # inputs are suggested only when no parameter is close
            names = [v.name for v in component.variables.values() if v.causality == causality]
            same_letters = [n for n in names if n.lower() == name.lower()]
            close = same_letters + [n for n in difflib.get_close_matches(name, names, n=3) if n not in same_letters]
            if close:
                break
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        elements = [v.name for v in component.variables.values()
                    if v.causality in ("parameter", "input") and v.name.startswith(f"{name}[")]
        if elements:  # an array is set element by element
            hint = (f"; it is an array of {len(elements)} elements, set one at a time: "
                    f"{elements[0]}{f' .. {elements[-1]}' if len(elements) > 1 else ''} "
                    f"(e.g. {component.name}.{elements[0]}=...)")
        raise ParameterValueError(f"{where}: {component.name} has no parameter {name!r}{hint}")
    return variable


def find_parameter(system: System, key: str) -> tuple[Component, Variable]:
    """The component and parameter (or input) named ``component.variable``, or an error that
    suggests the closest names."""
    component_name, _, variable_name = key.partition(".")
    if component_name not in system.components or not variable_name:
        # Only names that exist are suggested: the whole COMPONENT.VARIABLE of a parameter or input.
        settable = [f"{c.name}.{v.name}" for c in system.components.values() for v in c.variables.values()
                    if v.causality in ("parameter", "input")]
        close = difflib.get_close_matches(key, settable, n=1)
        hint = f"; did you mean {close[0]}?" if close else ""
        raise ParameterValueError(
            f"parameter {key!r}: expected COMPONENT.VARIABLE with COMPONENT one of "
            f"{', '.join(system.components)}{hint}")
    component = system.components[component_name]
    return component, parameter_variable(component, variable_name, f"parameter {key}")


def resolve_parameters(system: System, overrides: dict[str, object] | None = None
                       ) -> dict[str, dict[str, object]]:
    """Values to set per component: the .ssv bindings, then ``component.variable`` overrides.

    Every value is checked against the variable's type and its min/max in the model
    description.

    Args:
        system: a system from ``load_system``.
        overrides: ``component.variable`` to a value (``{"plant.ma": 0.03}``).

    Returns:
        Per component name, its variables' names to the values a run sets.

    Raises:
        ParameterValueError: an unknown name (with the closest ones), a value of the wrong
            type or outside the variable's range, or an override of a connected input.
    """
    values = {name: dict(component.bindings) for name, component in system.components.items()}
    for key, value in (overrides or {}).items():
        component, variable = find_parameter(system, key)
        values[component.name][variable.name] = variable_value(variable, value, f"parameter {key}")
    drivers = {(c.end_component, c.end_variable): c for c in system.connections}
    for component_name, assigned in values.items():
        component = system.components[component_name]
        for name, value in assigned.items():
            driver = drivers.get((component_name, name))
            if driver is not None:
                raise ParameterValueError(
                    f"{component_name}.{name} is an input driven by {driver.start_component}.{driver.start_variable}: "
                    "a value given to it would be overwritten at every step (Execution.set holds an input "
                    "against its connection)")
            check_range(component, component.variables[name], value)
    return values


def check_range(component: Component, variable: Variable, value) -> None:
    if variable.type in ("Boolean", "String"):
        return
    unit = f" {variable.unit}" if variable.unit else ""
    if isinstance(value, float) and not math.isfinite(value):
        raise ParameterValueError(f"{component.name}.{variable.name} = {value!r} is not a finite number")
    low = variable.minimum if variable.minimum is not None else -math.inf
    high = variable.maximum if variable.maximum is not None else math.inf
    if not low <= value <= high:
        raise ParameterValueError(
            f"{component.name}.{variable.name} = {value!r}{unit} is outside its range "
            f"[{low:g}, {high:g}]{unit}")


def inputs_at_start(system: System, values: dict[str, dict[str, object]]) -> dict[str, object]:
    """The inputs a run leaves at the FMUs' start values (COMPONENT.VARIABLE -> start): neither
    connected, bound nor given a value."""
    at_start = {}
    for key in system.inputs_at_start:
        component, _, variable = key.partition(".")
        if variable not in values[component]:
            at_start[key] = system.components[component].variables[variable].start
    return at_start


def parameter_value(system: System, values: dict[str, dict[str, object]], component: str,
                    variable: str):
    """The value a parameter will have: assigned, else the FMU's start value."""
    if variable in values[component]:
        return values[component][variable]
    return system.components[component].variables[variable].start


def parameter_values(system: System, values: dict[str, dict[str, object]]) -> dict[str, dict[str, object]]:
    """Every parameter of every component with the value a run will give it."""
    return {name: component_parameter_values(system, values, name) for name in system.components}


def component_parameter_values(system: System, values: dict[str, dict[str, object]], name: str) -> dict[str, object]:
    """Every parameter of component ``name`` with the value a run will give it."""
    return {v.name: parameter_value(system, values, name, v.name)
            for v in system.components[name].of_causality("parameter")}


# -- readers of one component's values (a dict from parameter_values) ----------------------

def parameter_vector(parameters: dict, name: str, n: int = 3) -> np.ndarray:
    """One component's parameters name[1]..name[n] as an array."""
    return np.array([parameters[element] for element in element_names(name, n)], dtype=float)
