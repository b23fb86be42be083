"""Declaring variables (scalars, vectors, matrices, Integer and Boolean) and writing the
complete model description.

pythonfmu 0.7.0 writes no units, no min/max, no output dependencies and no InitialUnknowns;
:meth:`Declarations.to_xml` adds them to what it generates, leaving the value references
untouched.

Every Real vector input and output lives in one float64 array, the value table (inputs
first). In step mode the project's FMU binary reads and writes those elements in place,
without calling Python (see :meth:`Declarations.fmi_value_table`); the block's attributes are
views of that array, and assigning to one copies into it. Integer and Boolean outputs stay
plain attributes, mirrored into an int array on every assignment, which the binary reads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.etree.ElementTree import Element, SubElement

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, Integer, Real

from ..naming import element_name

# Unit name -> FMI 2.0 BaseUnit attributes: exponents of the SI base units, and a factor where
# the unit is not coherent.
UNIT_DEFINITIONS: dict[str, dict[str, float]] = {
    "m": {"m": 1},
    "mm": {"m": 1, "factor": 0.001},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "s": {"s": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N/(m.s)": {"kg": 1, "s": -3},
    "N.s/m": {"kg": 1, "s": -1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
}

PARAMETER = Fmi2Causality.parameter
INPUT = Fmi2Causality.input
OUTPUT = Fmi2Causality.output


@dataclass(frozen=True)
class Declared:
    """What the FMI rules and the model description need of one variable beyond pythonfmu's:
    its name, causality, variability, range and unit."""

    name: str
    causality: object
    variability: object
    minimum: float = -math.inf
    maximum: float = math.inf
    unit: str | None = None
    integral: bool = False  # an Integer or Boolean: min and max are written as integers

    def attributes(self) -> dict[str, str]:
        """The unit, min and max as attributes of the model description's type element."""
        written = {} if self.unit is None else {"unit": self.unit}
        for key, bound in (("min", self.minimum), ("max", self.maximum)):
            if math.isfinite(bound):
                written[key] = str(int(bound)) if self.integral else _format_real(bound)
        return written


def _format_real(value: float) -> str:
    """The shortest text that reads back as the same double (pythonfmu writes 16 digits)."""
    return repr(float(value))


class Declarations:
    """Variable declaration and the model description of a BlockSlave (a mixin over Fmi2Slave).

    Subclasses set ``direct_feedthrough``: True when every output depends on every input
    within the same instant (a controller), False when outputs depend on the state only.
    """

    direct_feedthrough = False

    def _init_declarations(self) -> None:
        self.declared: dict[int, Declared] = {}
        self._table_vectors: dict[str, tuple[object, list[int]]] = {}  # name -> (causality, vrs)
        self._table_start: dict[str, int] = {}
        self.reals = np.zeros(0)
        self.inputs = self.reals
        # Set when an input or parameter changes: the outputs of a direct-feedthrough block
        # must be computed again (refresh_outputs) before they are read.
        self.outputs_stale = np.ones(1, dtype=np.uint8)
        self.integers = np.zeros(0, dtype=np.intc)  # mirrors of the Integer and Boolean outputs
        self._integer_vrs: dict[str, int] = {}       # mirrored name -> its vr
        self._views: dict[str, np.ndarray] = {}
        self._mirrors: dict[str, int] = {}           # mirrored name -> position in integers

    def __setattr__(self, name, value):
        # A table vector keeps its storage: the FMU binary holds a pointer to it.
        views = self.__dict__.get("_views")
        if views is not None and name in views:
            views[name][...] = value
            return
        object.__setattr__(self, name, value)
        mirrors = self.__dict__.get("_mirrors")
        if mirrors is not None and name in mirrors:
            self.integers[mirrors[name]] = value

    # -- registration -------------------------------------------------------------------
    def _register(self, variable, unit: str | None, minimum: float | None,
                  maximum: float | None) -> None:
        self.register_variable(variable)
        if unit is not None and unit not in UNIT_DEFINITIONS:
            raise KeyError(f"unit {unit!r} is not declared in UNIT_DEFINITIONS")
        lower = minimum if minimum is not None and math.isfinite(minimum) else -math.inf
        upper = maximum if maximum is not None and math.isfinite(maximum) else math.inf
        self.declared[variable.value_reference] = Declared(variable.name, variable.causality, variable.variability,
                                                           lower, upper, unit, not isinstance(variable, Real))

    def _variability(self, causality, tunable: bool = False):
        if causality == PARAMETER:
            return Fmi2Variability.tunable if tunable else Fmi2Variability.fixed
        return Fmi2Variability.continuous

    def add_real(self, name: str, causality, description: str, unit: str | None = None,
                 minimum: float | None = None, maximum: float | None = None) -> None:
        """A scalar Real stored in attribute ``name``."""
        self._register(
            Real(name, causality=causality, description=description,
                 variability=self._variability(causality),
                 getter=lambda: float(getattr(self, name)),
                 setter=lambda value: setattr(self, name, float(value))),
            unit, minimum, maximum)

    def add_real_vector(self, name: str, causality, description: str, unit: str | None = None,
                        minimum: float | None = None, maximum: float | None = None,
                        tunable: bool = False) -> None:
        """Reals ``name[1]``..``name[n]`` over the numpy vector in attribute ``name``; a tunable
        parameter may be set between steps. Inputs and outputs go into the value table."""
        vrs = []
        for i in range(len(getattr(self, name))):
            variable = Real(element_name(name, i + 1), causality=causality,
                            description=f"{description}, element {i + 1}",
                            variability=self._variability(causality, tunable),
                            getter=lambda i=i: float(getattr(self, name)[i]),
                            setter=lambda value, i=i: getattr(self, name).__setitem__(i, value))
            self._register(variable, unit, minimum, maximum)
            vrs.append(variable.value_reference)
        if causality in (INPUT, OUTPUT):
            self._table_vectors[name] = (causality, vrs)
            self._build_value_table()

    def _build_value_table(self) -> None:
        """One array for every table vector, inputs first, holding their current values."""
        values = {name: np.array(getattr(self, name), dtype=float) for name in self._table_vectors}
        order = sorted(values, key=lambda name: self._table_vectors[name][0] != INPUT)
        reals = np.empty(sum(len(v) for v in values.values()))
        views, start = {}, 0
        for name in order:
            views[name] = reals[start:start + len(values[name])]
            views[name][:] = values[name]
            self._table_start[name] = start
            start += len(values[name])
        self.__dict__.update(views)
        self._views = views
        self.reals = reals
        self.inputs = reals[:sum(len(values[n]) for n in order if self._table_vectors[n][0] == INPUT)]

    def _mirror(self, name: str, variable) -> None:
        """Keep an Integer or Boolean output in ``integers`` too (see __setattr__)."""
        self._integer_vrs[name] = variable.value_reference
        self._mirrors = {n: i for i, n in enumerate(self._integer_vrs)}
        self.integers = np.array([int(getattr(self, n)) for n in self._integer_vrs], dtype=np.intc)

    def fmi_value_table(self):
        """What the project's FMU binary reads and writes in place in step mode:
        ``(reals, get_slots, set_slots, outputs_stale, refresh, integers, integer_slots)``.
        ``get_slots[vr]`` is the position in ``reals`` of a table variable (-1 for any other),
        ``set_slots`` the same for inputs only; ``refresh`` (None unless direct feedthrough) is
        called before a read while ``outputs_stale[0]`` is set; ``integer_slots[vr]`` is the
        position in ``integers`` of a mirrored Integer or Boolean output."""
        get_slots = np.full(max(self.vars) + 1, -1, dtype=np.intc)
        set_slots = get_slots.copy()
        integer_slots = get_slots.copy()
        for name, (causality, vrs) in self._table_vectors.items():
            slots = self._table_start[name] + np.arange(len(vrs))
            get_slots[vrs] = slots
            if causality == INPUT:
                set_slots[vrs] = slots
        for name, vr in self._integer_vrs.items():
            integer_slots[vr] = self._mirrors[name]
        return (self.reals, get_slots, set_slots, self.outputs_stale,
                self.refresh_outputs if self.direct_feedthrough else None, self.integers, integer_slots)

    def add_real_matrix(self, name: str, causality, description: str, unit: str | None = None,
                        minimum: float | None = None, maximum: float | None = None) -> None:
        """Reals ``name[i,j]`` (1-based) over the 2-D numpy array in attribute ``name``."""
        rows, columns = getattr(self, name).shape
        for i in range(rows):
            for j in range(columns):
                self._register(
                    Real(element_name(name, i + 1, j + 1), causality=causality,
                         description=f"{description}, row {i + 1}, column {j + 1}",
                         variability=self._variability(causality),
                         getter=lambda i=i, j=j: float(getattr(self, name)[i, j]),
                         setter=lambda value, i=i, j=j: getattr(self, name).__setitem__((i, j), value)),
                    unit, minimum, maximum)

    def add_integer(self, name: str, causality, description: str,
                    minimum: int | None = None, maximum: int | None = None) -> None:
        self._add_discrete(Integer, int, name, causality, description, minimum, maximum)

    def add_boolean(self, name: str, causality, description: str) -> None:
        self._add_discrete(Boolean, bool, name, causality, description, None, None)

    def _add_discrete(self, kind: type, convert, name: str, causality, description: str,
                      minimum: int | None, maximum: int | None) -> None:
        """An Integer or Boolean ``kind`` in attribute ``name``; an output is mirrored too."""
        variability = Fmi2Variability.fixed if causality == PARAMETER else Fmi2Variability.discrete
        variable = kind(name, causality=causality, description=description, variability=variability,
                        getter=lambda: convert(getattr(self, name)),
                        setter=lambda value: setattr(self, name, convert(value)))
        self._register(variable, None, minimum, maximum)
        if causality == OUTPUT:
            self._mirror(name, variable)

    # -- model description --------------------------------------------------------------
    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:
        root = super().to_xml(model_options)
        self._add_unit_definitions(root)
        for element in root.find("ModelVariables"):
            vr = int(element.get("valueReference"))
            type_element = element[0]
            for key, value in self.declared[vr].attributes().items():
                type_element.set(key, value)
            if type_element.tag == "Real" and type_element.get("start") is not None:
                type_element.set("start", _format_real(self.vars[vr].getter()))
        self._write_model_structure(root)
        return root

    def _add_unit_definitions(self, root: Element) -> None:
        used = sorted({d.unit for d in self.declared.values() if d.unit is not None})
        if not used:
            return
        definitions = Element("UnitDefinitions")
        for unit in used:
            unit_element = SubElement(definitions, "Unit", name=unit)
            SubElement(unit_element, "BaseUnit", {k: str(v) for k, v in UNIT_DEFINITIONS[unit].items()})
        # FMI 2.0 element order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, ...
        position = list(root).index(root.find("CoSimulation")) + 1
        root.insert(position, definitions)

    def _write_model_structure(self, root: Element) -> None:
        structure = root.find("ModelStructure")
        for child in list(structure):
            structure.remove(child)
        variables = list(self.vars.values())
        index_of = {v.value_reference: i + 1 for i, v in enumerate(variables)}
        outputs = [v for v in variables if v.causality == OUTPUT]
        inputs = [v for v in variables if v.causality == INPUT]
        if not outputs:
            return
        dependencies = (" ".join(str(index_of[v.value_reference]) for v in inputs)
                        if self.direct_feedthrough else "")
        outputs_element = SubElement(structure, "Outputs")
        initial_element = SubElement(structure, "InitialUnknowns")
        for v in outputs:
            index = str(index_of[v.value_reference])
            SubElement(outputs_element, "Unknown", index=index, dependencies=dependencies)
            # Outputs are initial="calculated": FMI 2.0 lists them as initial unknowns.
            SubElement(initial_element, "Unknown", index=index)
