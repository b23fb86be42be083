"""What a Python-free FMU offers a host that integrates it with its own solver (FMI's Model
Exchange): its continuous states, the variables holding their derivatives (some added to the
Python FMU's variables: they are no variable of a stepped FMU) and what each reads, as the model
description writers (FMI 2.0 and 3.0) and variables.c need them."""

from __future__ import annotations

from dataclasses import dataclass, field

from . import equations


@dataclass(frozen=True)
class Local:
    """A Real variable the Python-free FMU adds after the Python FMU's: a state derivative."""

    name: str  # as the model description names it: der(qd[1])
    c_name: str  # its vector's name in C (variables.h's R_<c_name>), the elements consecutive
    description: str
    unit: str


@dataclass(frozen=True)
class Continuous:
    """A block's continuous-time interface, by variable names."""

    states: list[str]
    derivatives: list[str]  # of each state, the variable holding it
    derivative_dependencies: list[list[str]]  # of each derivative, the states and inputs it reads
    output_dependencies: dict[str, list[str]]  # of each output, the states and inputs it reads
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


INTERFACES = {"PhantomPlant": _plant}


def interface(model_name: str) -> Continuous | None:
    """The block's continuous-time interface, or None when it is stepped only."""
    make = INTERFACES.get(model_name)
    return make() if make else None
