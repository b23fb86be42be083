"""What a Python-free FMU offers a host that integrates it with its own solver (FMI's Model
Exchange): its continuous states, the variables holding their derivatives (some added to the
Python FMU's variables: they are no variable of a stepped FMU) and what each reads, as the model
description writers (FMI 2.0 and 3.0) and variables.c need them."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from xml.etree import ElementTree

from . import equations


@dataclass(frozen=True)
class Local:
    """A Real variable the Python-free FMU adds after the Python FMU's: a continuous state or a
    state derivative that the stepped FMU keeps to itself."""

    name: str  # as the model description names it: der(qd[1])
    c_name: str  # its vector's name in C (variables.h's R_<c_name>), the elements consecutive
    description: str
    unit: str

    @property
    def array(self) -> str:
        """The FMI 3.0 array it is an element of: der(qd)."""
        return re.sub(r"\[\d+\]", "", self.name)


@dataclass(frozen=True)
class Continuous:
    """A block's continuous-time interface, by variable names."""

    states: list[str]
    derivatives: list[str]  # of each state, the variable holding it
    # What each derivative and output reads, from the traces; the writers keep the states and
    # inputs among them (the knowns of FMI 2.0 section 3.3.4), an output's beside those the
    # stepped FMU declares.
    derivative_dependencies: list[list[str]]
    output_dependencies: dict[str, list[str]]
    added: list[Local] = field(default_factory=list)
    directional_derivatives: bool = False  # the block computes exact directional derivatives
    units: dict[str, dict[str, int]] = field(default_factory=dict)  # units the added variables use


def _plant() -> Continuous:
    q, qd, tau = ([f"{name}[{i}]" for i in (1, 2, 3)] for name in ("q", "qd", "tau"))
    known = q + qd + tau
    derivatives, tip = equations.plant_dependencies()
    added = [Local(f"der(qd[{i}])", "der_qd", f"joint acceleration, element {i}", "rad/s2") for i in (1, 2, 3)]
    outputs = {name: [name] for name in q + qd}
    outputs.update({f"p[{i + 1}]": [known[j] for j in reads] for i, reads in enumerate(tip)})
    return Continuous(states=q + qd, derivatives=qd + [v.name for v in added],
                      derivative_dependencies=[[known[j] for j in reads] for reads in derivatives],
                      output_dependencies=outputs, added=added, directional_derivatives=True,
                      units={"rad/s2": {"rad": 1, "s": -2}})


def _controller() -> Continuous:
    integral = [Local(f"integral[{i}]", "integral", f"integral of the tip position error, element {i}", "m.s")
                for i in (1, 2, 3)]
    rates = [Local(f"der(integral[{i}])", "der_integral", f"tip position error p_ref - p, element {i}", "m")
             for i in (1, 2, 3)]
    derivatives, outputs = equations.controller_dependencies()
    return Continuous(states=[v.name for v in integral], derivatives=[v.name for v in rates],
                      derivative_dependencies=derivatives, output_dependencies=outputs, added=integral + rates,
                      units={"m.s": {"m": 1, "s": 1}})


def _planner() -> Continuous:
    """No continuous state: the segment switches are time events."""
    return Continuous(states=[], derivatives=[], derivative_dependencies=[], output_dependencies={})


INTERFACES = {"PhantomPlant": _plant, "CartesianPid": _controller, "LinePlanner": _planner}


def interface(model_name: str) -> Continuous | None:
    """The block's continuous-time interface, or None when it is stepped only."""
    make = INTERFACES.get(model_name)
    return make() if make else None


def declare_units(units: ElementTree.Element, continuous: Continuous) -> None:
    """The units the added variables use, into a model description's <UnitDefinitions>."""
    for name, exponents in continuous.units.items():
        if all(unit.get("name") != name for unit in units):
            ElementTree.SubElement(ElementTree.SubElement(units, "Unit", name=name), "BaseUnit",
                                   {key: str(value) for key, value in exponents.items()})
