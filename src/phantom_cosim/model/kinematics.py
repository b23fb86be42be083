"""Forward kinematics, Jacobian and geometric inverse kinematics of the PHANToM.

Frame of the report (MECH 544 Project III, section 2.1): origin at the tip when q = 0,
x lateral, y up, z toward the user.
"""

from __future__ import annotations

import math

import numpy as np

from .parameters import JointLimits


class UnreachableError(ValueError):
    """A tip position that the arm cannot reach; ``reason`` says why."""

    def __init__(self, p, reason: str):
        self.p = tuple(float(v) for v in p)
        self.reason = reason
        x, y, z = self.p
        super().__init__(f"point ({x:.6g}, {y:.6g}, {z:.6g}) m is unreachable: {reason}")


def fkine(q, l1: float, l2: float) -> np.ndarray:
    """Tip position (m) for joint angles q (rad)."""
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    reach = l1 * math.cos(q[1]) + l2 * math.sin(q[2])
    return np.array([
        s1 * reach,
        l2 - l2 * math.cos(q[2]) + l1 * math.sin(q[1]),
        c1 * reach - l1,
    ])


def jacob0(q, l1: float, l2: float) -> np.ndarray:
    """Jacobian d(x, y, z)/d(q1, q2, q3) of :func:`fkine`."""
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s2, c2 = math.sin(q[1]), math.cos(q[1])
    s3, c3 = math.sin(q[2]), math.cos(q[2])
    reach = l1 * c2 + l2 * s3
    return np.array([
        [c1 * reach, -l1 * s1 * s2, l2 * s1 * c3],
        [0.0, l1 * c2, l2 * s3],
        [-s1 * reach, -l1 * c1 * s2, l2 * c1 * c3],
    ])


def ikine(p, l1: float, l2: float, limits: JointLimits | None = JointLimits()) -> np.ndarray:
    """Joint angles reaching tip position p, by the report's geometric solution.

    Raises UnreachableError when p is not finite, outside the workspace shell, on or behind
    the base axis, or when the solution breaks ``limits`` (pass None to skip that check).
    """
    if not all(math.isfinite(v) for v in p):
        raise UnreachableError(p, "a coordinate is not finite")
    xc, yc, zc = p[0], p[1] - l2, p[2] + l1
    r = math.hypot(xc, zc)
    distance = math.hypot(r, yc)
    inner, outer = abs(l1 - l2), l1 + l2
    if not inner <= distance <= outer:
        raise UnreachableError(
            p, f"distance {distance:.6g} m from the shoulder is outside the workspace shell "
               f"[{inner:.6g}, {outer:.6g}] m")
    if r == 0.0:
        raise UnreachableError(p, "the tip is on the base axis, where q[1] is undefined")
    if zc < 0.0:
        raise UnreachableError(
            p, f"the tip is behind the base axis (z + l1 = {zc:.6g} m < 0), which needs |q[1]| > 90 deg")
    q1 = math.atan2(xc, zc)
    d2 = distance * distance
    # Clipping only absorbs round-off: the shell test above keeps both arguments in [-1, 1].
    alpha = math.acos(min(1.0, max(-1.0, (l1 * l1 - l2 * l2 + d2) / (2.0 * l1 * distance))))
    q2 = alpha + math.atan2(yc, r)
    gamma = math.acos(min(1.0, max(-1.0, (l1 * l1 + l2 * l2 - d2) / (2.0 * l1 * l2))))
    q3 = gamma + q2 - math.pi / 2.0
    q = np.array([q1, q2, q3])
    if limits is not None:
        violation = limits.violation(q)
        if violation is not None:
            raise UnreachableError(p, violation)
    return q
