"""The cases of a parameter sweep: --vary specifications read, and their grid or random sample."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ..master.parameters import find_parameter, parameter_value, resolve_parameters
from ..master.ssp import load_system
from .roles import require_roles


class SweepSpecError(ValueError):
    """A --vary specification that cannot be read."""


@dataclass(frozen=True)
class Variation:
    """Values of one parameter: explicit, a range, or a +- percentage of its default."""

    name: str
    values: tuple | None = None            # explicit list
    low: float | None = None               # range or percentage bounds (absolute or relative)
    high: float | None = None
    count: int | None = None
    relative: bool = False

    def grid(self, default: float | None) -> list:
        if self.values is not None:
            return list(self.values)
        low, high = self._bounds(default)
        # A grid point is the decimal number the spec means (0.0303 - 20 % is 0.02424), not the
        # binary round-off of computing it (0.024239999999999998): 15 significant digits.
        return [float(f"{point:.15g}") for point in np.linspace(low, high, self.count).tolist()]

    def sample(self, default: float | None, rng: np.random.Generator):
        if self.values is not None:
            return self.values[int(rng.integers(len(self.values)))]
        low, high = self._bounds(default)
        return float(rng.uniform(low, high))

    def _bounds(self, default):
        if not self.relative:
            return self.low, self.high
        if default is None or not isinstance(default, (int, float)):
            raise SweepSpecError(f"{self.name}: a percentage needs a numeric default")
        return default * (1.0 + self.low), default * (1.0 + self.high)


def parse_variation(text: str) -> Variation:
    """NAME=a,b,c | NAME=low:high:count | NAME=+-P%[:count] (count defaults to 5)."""
    name, separator, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    if not separator or "." not in name or not spec:
        raise SweepSpecError(f"{text!r}: expected COMPONENT.VARIABLE=SPEC")
    try:
        if spec.startswith("+-"):
            percent, _, count = spec[2:].partition(":")
            if not percent.endswith("%"):
                raise ValueError
            fraction = float(percent[:-1]) / 100.0
            return Variation(name, low=-fraction, high=fraction, count=_count(count or "5"), relative=True)
        if ":" in spec:
            parts = spec.split(":")
            if len(parts) > 3:
                raise ValueError
            low, high = float(parts[0]), float(parts[1])
            return Variation(name, low=low, high=high, count=_count(parts[2] if len(parts) > 2 else "5"))
        return Variation(name, values=tuple(_literal(v) for v in spec.split(",")))
    except ValueError:
        raise SweepSpecError(f"{text!r}: SPEC is a,b,c or low:high[:count] or +-P%[:count]") from None


def _count(text: str) -> int:
    """A grid's number of points: a whole number of at least 1."""
    count = int(text)
    if count < 1:
        raise ValueError
    return count


def _literal(text: str):
    text = text.strip()
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    number = float(text)
    return int(number) if number.is_integer() and "." not in text and "e" not in text.lower() else number


# At most this many runs in one sweep (at 30 ms a run, 8 hours on one worker): a grid larger
# than that is almost surely a typing slip, and listing it would exhaust the memory first.
MAX_CASES = 1_000_000


def make_cases(ssp, variations: list[Variation], random_count: int | None = None,
               seed: int = 0) -> list[dict]:
    """The grid (cartesian product) of the variations, or ``random_count`` random draws."""
    if random_count is not None and not 1 <= random_count <= MAX_CASES:
        raise SweepSpecError(f"{random_count} random draws: give 1 to {MAX_CASES:,}")
    sizes = [len(v.values) if v.values is not None else v.count for v in variations]
    if random_count is None and math.prod(sizes) > MAX_CASES:
        raise SweepSpecError(f"the grid has {math.prod(sizes):,} cases ({' x '.join(map(str, sizes))}); a sweep runs "
                             f"at most {MAX_CASES:,}: give fewer points, or draw --random cases")
    names = [v.name for v in variations]
    twice = sorted({name for name in names if names.count(name) > 1})
    if twice:
        raise SweepSpecError(f"{', '.join(twice)} varied twice: give each parameter one --vary "
                             f"(a list of values: NAME=A,B,C)")
    with load_system(ssp) as system:
        require_roles(system, "a sweep")
        values = resolve_parameters(system)
        defaults = {}
        for variation in variations:
            component, variable = find_parameter(system, variation.name)
            if variable.type != "Boolean" and any(isinstance(v, bool) for v in variation.values or ()):
                raise SweepSpecError(f"{variation.name} is a {variable.type} parameter: true or false is not "
                                     "one of its values")
            defaults[variation.name] = parameter_value(system, values, component.name, variable.name)
    if random_count is not None:
        rng = np.random.default_rng(seed)
        return [{v.name: v.sample(defaults[v.name], rng) for v in variations} for _ in range(random_count)]
    grids = [v.grid(defaults[v.name]) for v in variations]
    return [dict(zip((v.name for v in variations), combination)) for combination in itertools.product(*grids)]
