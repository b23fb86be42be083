"""Fixed-step RK4 integration of the arm under a torque held over a communication step."""

from __future__ import annotations

import math

import numpy as np

from .dynamics import PhantomDynamics


def substep_count(h: float, max_substep: float) -> int:
    """Number of equal RK4 sub-steps so that none is longer than max_substep."""
    # The small relative slack keeps h = k * max_substep from rounding up to k + 1.
    return max(1, math.ceil(h / max_substep * (1.0 - 1e-12)))


def integrate_held_torque(dynamics: PhantomDynamics, q, qd, tau, h: float,
                          max_substep: float) -> tuple[np.ndarray, np.ndarray]:
    """State (q, qd) after h seconds of constant torque tau, by classic RK4 sub-steps."""
    n = substep_count(h, max_substep)
    dt = h / n
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    accel = dynamics.accel
    for _ in range(n):
        k1q, k1v = qd, accel(q, qd, tau)
        k2q = qd + 0.5 * dt * k1v
        k2v = accel(q + 0.5 * dt * k1q, k2q, tau)
        k3q = qd + 0.5 * dt * k2v
        k3v = accel(q + 0.5 * dt * k2q, k3q, tau)
        k4q = qd + dt * k3v
        k4v = accel(q + dt * k3q, k4q, tau)
        q = q + dt / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q)
        qd = qd + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v)
    return q, qd
