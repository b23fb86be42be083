"""Units as SSP 1.0 and FMI 2.0 define them: SI base-unit exponents, a factor and an offset.

A value v in unit u is ``v * factor_u + offset_u`` in the base unit; converting between two
units of the same exponents goes through that base value.
"""

from __future__ import annotations

from dataclasses import dataclass

BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


@dataclass(frozen=True)
class Unit:
    name: str
    exponents: tuple[int, ...]
    factor: float = 1.0
    offset: float = 0.0

    def dimension(self) -> str:
        parts = [f"{b}^{e}" if e != 1 else b for b, e in zip(BASE_UNITS, self.exponents) if e]
        return " ".join(parts) or "1"


class UnitError(ValueError):
    """A unit that is not defined, or a conversion between units of different dimensions."""


def parse_units(parent, namespace: str) -> dict[str, Unit]:
    """The ``<prefix:Unit>`` elements under the XML element ``parent`` (ssc units in SSD and SSV
    files), none for None."""
    units = {}
    if parent is None:
        return units
    for element in parent.iterfind(f"{{{namespace}}}Unit"):
        base = element.find(f"{{{namespace}}}BaseUnit")
        attributes = base.attrib if base is not None else {}
        units[element.get("name")] = Unit(element.get("name"), tuple(int(attributes.get(b, 0)) for b in BASE_UNITS),
                                          float(attributes.get("factor", 1.0)), float(attributes.get("offset", 0.0)))
    return units


def fmu_units(description) -> dict[str, Unit]:
    """The UnitDefinitions of an FMU (fmpy's model description)."""
    units = {}
    for definition in description.unitDefinitions:
        base = definition.baseUnit
        if base is None:
            units[definition.name] = Unit(definition.name, (0,) * len(BASE_UNITS))
        else:
            units[definition.name] = Unit(definition.name, tuple(int(getattr(base, b, 0) or 0) for b in BASE_UNITS),
                                          float(base.factor or 1.0), float(base.offset or 0.0))
    return units


def conversion(source: Unit, target: Unit) -> tuple[float, float]:
    """(scale, shift) with value_in_target = scale * value_in_source + shift."""
    if source.exponents != target.exponents:
        raise UnitError(f"unit {source.name!r} ({source.dimension()}) cannot be converted to {target.name!r} "
                        f"({target.dimension()})")
    scale = source.factor / target.factor
    return scale, (source.offset - target.offset) / target.factor
