"""Robot parameters of the PHANToM Premium 1.5 model and their physical ranges.

Values: Cavusoglu, Feygin & Tendick, Presence 11(6), 2002, as collected in
``docs/phantom-model.md``. Joint limits: the tighter published set quoted there.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np

# name -> (default, unit, description); lengths l5/l6 are signed offsets, the others positive.
ROBOT_PARAMETERS: dict[str, tuple[float, str, str]] = {
    "l1": (0.215, "m", "upper arm length"),
    "l2": (0.170, "m", "forearm length"),
    "l3": (0.0325, "m", "centre-of-mass offset of link c"),
    "l5": (-0.0368, "m", "centre-of-mass offset of link be (signed)"),
    "l6": (0.0527, "m", "centre-of-mass offset of link df (signed)"),
    "ma": (0.0202, "kg", "mass of link a (forearm)"),
    "mc": (0.0249, "kg", "mass of link c"),
    "mbe": (0.2359, "kg", "mass of link be"),
    "mdf": (0.1906, "kg", "mass of link df"),
    "Iaxx": (0.4864e-4, "kg.m2", "inertia of link a about x"),
    "Iayy": (0.001843e-4, "kg.m2", "inertia of link a about y"),
    "Iazz": (0.4864e-4, "kg.m2", "inertia of link a about z"),
    "Icxx": (0.959e-4, "kg.m2", "inertia of link c about x"),
    "Icyy": (0.959e-4, "kg.m2", "inertia of link c about y"),
    "Iczz": (0.0051e-4, "kg.m2", "inertia of link c about z"),
    "Ibexx": (11.09e-4, "kg.m2", "inertia of link be about x"),
    "Ibeyy": (10.06e-4, "kg.m2", "inertia of link be about y"),
    "Ibezz": (0.591e-4, "kg.m2", "inertia of link be about z"),
    "Idfxx": (7.11e-4, "kg.m2", "inertia of link df about x"),
    "Idfyy": (0.629e-4, "kg.m2", "inertia of link df about y"),
    "Idfzz": (6.246e-4, "kg.m2", "inertia of link df about z"),
    "Ibaseyy": (11.87e-4, "kg.m2", "inertia of the base about y"),
    "g": (9.81, "m/s2", "gravitational acceleration along -y"),
}

SIGNED_PARAMETERS = frozenset({"l5", "l6"})
NON_NEGATIVE_PARAMETERS = frozenset({"g"})


class ParameterError(ValueError):
    """A parameter value outside its physical range; the message names it and the range."""


def allowed_range(name: str) -> tuple[float, float, bool]:
    """(lower, upper, lower_inclusive) of a robot parameter."""
    if name in SIGNED_PARAMETERS:
        return -math.inf, math.inf, True
    if name in NON_NEGATIVE_PARAMETERS:
        return 0.0, math.inf, True
    return 0.0, math.inf, False


def check_value(component: str, name: str, value: float, lower: float, upper: float,
                lower_inclusive: bool = True, unit: str = "") -> None:
    """Raise ParameterError naming component, variable, value and allowed range."""
    unit_text = f" {unit}" if unit else ""
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"{component}: parameter {name} = {value!r} is not a finite number")
    too_low = value < lower or (value == lower and not lower_inclusive)
    if too_low or value > upper:
        bracket = "[" if lower_inclusive else "("
        raise ParameterError(
            f"{component}: parameter {name} = {value!r}{unit_text} is outside the allowed range "
            f"{bracket}{lower:g}, {upper:g}]{unit_text}")


@dataclass(frozen=True)
class RobotParameters:
    """Link lengths, masses, inertias and gravity of the PHANToM model (SI units)."""

    l1: float = ROBOT_PARAMETERS["l1"][0]
    l2: float = ROBOT_PARAMETERS["l2"][0]
    l3: float = ROBOT_PARAMETERS["l3"][0]
    l5: float = ROBOT_PARAMETERS["l5"][0]
    l6: float = ROBOT_PARAMETERS["l6"][0]
    ma: float = ROBOT_PARAMETERS["ma"][0]
    mc: float = ROBOT_PARAMETERS["mc"][0]
    mbe: float = ROBOT_PARAMETERS["mbe"][0]
    mdf: float = ROBOT_PARAMETERS["mdf"][0]
    Iaxx: float = ROBOT_PARAMETERS["Iaxx"][0]
    Iayy: float = ROBOT_PARAMETERS["Iayy"][0]
    Iazz: float = ROBOT_PARAMETERS["Iazz"][0]
    Icxx: float = ROBOT_PARAMETERS["Icxx"][0]
    Icyy: float = ROBOT_PARAMETERS["Icyy"][0]
    Iczz: float = ROBOT_PARAMETERS["Iczz"][0]
    Ibexx: float = ROBOT_PARAMETERS["Ibexx"][0]
    Ibeyy: float = ROBOT_PARAMETERS["Ibeyy"][0]
    Ibezz: float = ROBOT_PARAMETERS["Ibezz"][0]
    Idfxx: float = ROBOT_PARAMETERS["Idfxx"][0]
    Idfyy: float = ROBOT_PARAMETERS["Idfyy"][0]
    Idfzz: float = ROBOT_PARAMETERS["Idfzz"][0]
    Ibaseyy: float = ROBOT_PARAMETERS["Ibaseyy"][0]
    g: float = ROBOT_PARAMETERS["g"][0]

    def validated(self, component: str = "model") -> "RobotParameters":
        """Return self after checking every value against its physical range."""
        for field in fields(self):
            lower, upper, inclusive = allowed_range(field.name)
            check_value(component, field.name, getattr(self, field.name), lower, upper,
                        inclusive, ROBOT_PARAMETERS[field.name][1])
        return self


# Continuous joint torque: motor 28.6 mN.m times the cable ratios 13.3 / 11.2 / 11.2
# (docs/phantom-model.md, public PHANToM Premium 1.5 data).
CONTINUOUS_TORQUE = (0.0286 * 13.3, 0.0286 * 11.2, 0.0286 * 11.2)


@dataclass(frozen=True)
class JointLimits:
    """Joint ranges (rad) and the parallelogram coupling q2 - below <= q3 <= q2 + above."""

    q_min: tuple[float, float, float] = (-1.5708, -1.07, -0.4)
    q_max: tuple[float, float, float] = (1.5708, 1.97, 2.92)
    q3_minus_q2_min: float = -0.93
    q3_minus_q2_max: float = 0.95

    def violation(self, q) -> str | None:
        """Why q breaks a limit (joint, value, range), or None when q is inside."""
        for i in range(3):
            if not self.q_min[i] <= q[i] <= self.q_max[i]:
                return (f"joint q[{i + 1}] = {q[i]:.4f} rad is outside its limits "
                        f"[{self.q_min[i]:g}, {self.q_max[i]:g}] rad")
        coupling = q[2] - q[1]
        if not self.q3_minus_q2_min <= coupling <= self.q3_minus_q2_max:
            return (f"parallelogram angle q[3] - q[2] = {coupling:.4f} rad is outside "
                    f"[{self.q3_minus_q2_min:g}, {self.q3_minus_q2_max:g}] rad")
        return None

    def margin(self, q):
        """Smallest distance (rad) of q to any limit, negative when a limit is exceeded; q is one
        configuration (3,) or k of them (k, 3), giving a float or k of them."""
        q = np.asarray(q, dtype=float)
        coupling = q[..., 2] - q[..., 1]
        distances = ([q[..., i] - self.q_min[i] for i in range(3)] + [self.q_max[i] - q[..., i] for i in range(3)]
                     + [coupling - self.q3_minus_q2_min, self.q3_minus_q2_max - coupling])
        # The smallest of the eight, element by element: a minimum over a stacked (k, 8) array's
        # last axis took 0.3 ms for a run's 2600 rows.
        return functools.reduce(np.minimum, distances)
