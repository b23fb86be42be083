"""The data model of an .ssp as the master runs it: components (an FMU each, with its variables,
feedthrough, units and parameter bindings), connections, the experiment, the evaluation order."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from ..types import EXCHANGED_KINDS
from ..units import Unit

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


class ReplacementError(ValueError):
    """An FMU given to stand in for a component does not fit the system; the message lists why."""


class SystemDescriptionError(ValueError):
    """The .ssp cannot be simulated as written; the message names the offending element."""


# The elements one array variable or array connector may have: each becomes a variable of its
# own and a results column, so a size read from a file is bounded before anything is allocated.
MAX_ARRAY_ELEMENTS = 100_000


def check_array_size(shape: list[int], where: str) -> None:
    """Refuse an array of more than MAX_ARRAY_ELEMENTS elements, naming it and its size."""
    elements = math.prod(shape)
    if elements > MAX_ARRAY_ELEMENTS:
        raise SystemDescriptionError(f"{where}: {' x '.join(map(str, shape))} = {elements:,} elements, more than "
                                     f"the {MAX_ARRAY_ELEMENTS:,} an array may have here")


@dataclass(frozen=True)
class Variable:
    """One variable (or one element of an FMI 3.0 array) of a component's FMU, as read from its
    model description; never changed after, so copies of a System share it."""

    name: str
    value_reference: int
    type: str  # the SSP connector type it connects as (master.types): Real, Integer, Boolean, String, ...
    causality: str
    variability: str
    unit: str | None
    start: object
    minimum: float | None
    maximum: float | None
    # An element of an FMI 3.0 array: its flat (row-major) position in the array whose value
    # reference it shares, and the array's number of elements; None and 1 for a scalar.
    element: int | None = None
    array_size: int = 1
    fmi_type: str = "Real"  # as the model description names it: Float32, Int64, Enumeration, ...
    fmi_version: str = "2.0"  # of the FMU it belongs to: "2.0" or "3.0"
    initial: str | None = None
    items: dict[str, int] | None = None  # an Enumeration's items, name -> value

    @property
    def exchanged(self) -> bool:
        """Whether the master exchanges its values (all but Binary and Clock variables)."""
        return self.type in EXCHANGED_KINDS


@dataclass(frozen=True)
class ModelExchangeInterface:
    """What an FMU's ``<ModelExchange>`` declares that the master's integrator needs."""

    model_identifier: str
    continuous_states: int
    event_indicators: int
    needs_completed_integrator_step: bool
    can_get_and_set_state: bool
    can_serialize_state: bool
    tolerance: float | None  # the FMU's DefaultExperiment tolerance, if it gives one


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
    default_step: float | None = None  # the stepSize of the FMU's DefaultExperiment
    fmi_version: str = "2.0"  # "2.0" or "3.0"
    aliases: dict[str, str] = field(default_factory=dict)  # another name of a variable -> its own name
    model_exchange: ModelExchangeInterface | None = None  # the FMU's Model Exchange interface, if it has one
    # Set when the master integrates the FMU through its Model Exchange interface (and
    # model_identifier is that interface's): the integrator's relative tolerance.
    tolerance: float | None = None

    @property
    def integrated(self) -> bool:
        """Whether the master runs this component as Model Exchange, integrating it itself."""
        return self.tolerance is not None

    def copy(self) -> Component:
        """A copy whose containers (bindings, units, ...) are its own; the variables, units and
        bound values, never changed in place, are shared."""
        return replace(self, variables=dict(self.variables),
                       feedthrough={output: set(inputs) for output, inputs in self.feedthrough.items()},
                       bindings=dict(self.bindings), units=dict(self.units), aliases=dict(self.aliases))

    def resolve(self, name: str) -> str:
        """The variable's own name for ``name``, which may be an alias of it."""
        return self.aliases.get(name, name)

    def of_causality(self, causality: str) -> list[Variable]:
        return [v for v in self.variables.values() if v.causality == causality]

    def exchanged(self, causality: str) -> list[Variable]:
        """The variables of ``causality`` the master exchanges: all but Binary and Clock ones."""
        return [v for v in self.of_causality(causality) if v.exchanged]

    def elements(self, variable: Variable) -> list[Variable]:
        """Every element of the FMI 3.0 array ``variable`` belongs to (those sharing its value
        reference), in order; ``[variable]`` for a scalar."""
        if variable.element is None:
            return [variable]
        return sorted((v for v in self.variables.values() if v.value_reference == variable.value_reference),
                      key=lambda v: v.element)

    def bound_over_starts(self) -> list[str]:
        """The parameters the system's parameter sets give other values than the FMU's own start
        values (what a replacement FMU does not run with, unless overridden)."""
        return sorted(name for name, value in self.bindings.items() if value != self.variables[name].start)

    def array(self, name: str) -> list[Variable]:
        """The elements ``name[1]``.. (or ``name[i,j]``) of a vector or matrix, in order; [] if
        ``name`` is no array of this component (the same for FMI 2.0 scalars and FMI 3.0 arrays)."""
        return [v for v in self.variables.values() if v.name.startswith(name + "[") and v.name.endswith("]")
                and v.name.count("[") == 1]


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
    # Inputs neither connected nor bound (COMPONENT.VARIABLE): they keep the FMU's start values.
    inputs_at_start: list[str] = field(default_factory=list)
    # The connectors of a replacement FMU whose unit differs from the system's (converted on each connection).
    unit_conversions: list[str] = field(default_factory=list)

    def copy(self) -> System:
        """A copy whose components and lists are its own (see :meth:`Component.copy`); the
        connections, never changed, are shared."""
        return replace(self, components={name: c.copy() for name, c in self.components.items()},
                       connections=list(self.connections), order=list(self.order),
                       inputs_at_start=list(self.inputs_at_start), unit_conversions=list(self.unit_conversions))

    def close(self) -> None:
        """Nothing to release: the unpacked folder belongs to the cache (:mod:`phantom_cosim.cache`)."""

    def __enter__(self) -> "System":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
