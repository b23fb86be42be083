"""The time grid of an execution: t_k = start + k h with an integer k, and its checks."""

from __future__ import annotations

import math

from .parameters import ParameterValueError
from .ssp.model import MIN_STEP

# A point within this fraction of a step of the grid is on it (as the stop time may be).
GRID_TOLERANCE = 1e-9


# Largest step count the grid start + k h counts exactly (k in a float's 53-bit mantissa).
MAX_STEPS = 2 ** 53


def grid_index(start: float, t: float, step: float) -> int:
    """The last grid point start + k step at or before t (within GRID_TOLERANCE of a step)."""
    return math.floor((t - start) / step + GRID_TOLERANCE)


def grid_point_at_or_after(start: float, t: float, step: float) -> float:
    """The first grid point start + k step at or after t (within GRID_TOLERANCE of a step)."""
    return start + math.ceil((t - start) / step - GRID_TOLERANCE) * step


def check_step(step: float) -> None:
    """Refuse a communication step that is not a finite number of at least MIN_STEP."""
    if not (math.isfinite(step) and step > 0.0):
        raise ParameterValueError(f"step = {step!r} s must be a finite number > 0")
    if step < MIN_STEP:
        raise ParameterValueError(f"step = {step!r} s is below the shortest step the master takes, {MIN_STEP:g} s")


def check_grid(start: float, stop: float, step: float) -> None:
    """Refuse a run the time grid start + k h cannot carry, before anything starts."""
    check_step(step)
    if not (math.isfinite(stop) and stop > start):
        raise ParameterValueError(f"stop time {stop!r} s must be finite and after the start time {start!r} s")
    steps = (stop - start) / step
    if steps > MAX_STEPS:
        raise ParameterValueError(f"{steps:.3g} steps of {step!r} s to {stop!r} s are more than the time grid "
                                  f"counts exactly (2^53 = {MAX_STEPS:.3g})")
