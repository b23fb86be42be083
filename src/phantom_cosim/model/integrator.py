"""Fixed-step RK4 integration of the arm under a torque held over a communication step."""

from __future__ import annotations

import math

import numpy as np

from .robot import PhantomRobot

# Shortest sub-step accepted (s). It bounds the work of one communication step (1000 RK4
# steps per ms); 1 ms sub-steps already sit 25x inside the plant's stated accuracy.
MIN_SUBSTEP = 1e-6


# The relative slack that keeps h = k * max_substep from rounding up to k + 1 sub-steps.
SUBSTEP_SLACK = 1e-12

# The most sub-steps one communication step may take: 10^7 finish in seconds in C (minutes in
# Python); a step of 1e12 s in 1 ms sub-steps (1e15 of them) would never return.
MAX_SUBSTEPS = 10_000_000


class TooManySubsteps(ValueError):
    """A step that needs more than MAX_SUBSTEPS sub-steps."""


def substep_count(h: float, max_substep: float) -> int:
    """Number of equal RK4 sub-steps so that none is longer than max_substep; TooManySubsteps
    past MAX_SUBSTEPS."""
    ratio = h / max_substep * (1.0 - SUBSTEP_SLACK)
    if ratio > MAX_SUBSTEPS:
        raise TooManySubsteps(
            f"the step h = {h:g} s needs {ratio:.3g} RK4 sub-steps of at most max_substep = {max_substep:g} s, "
            f"more than the {MAX_SUBSTEPS} one step may take: take steps of at most {MAX_SUBSTEPS * max_substep:g} "
            f"s or a longer max_substep")
    return max(1, math.ceil(ratio))


def integrate_held_torque(robot: PhantomRobot, q, qd, tau, h: float,
                          max_substep: float) -> tuple[np.ndarray, np.ndarray]:
    """State (q, qd) after h seconds of constant torque tau, by classic RK4 sub-steps.

    The stages run on plain floats: for three joints, numpy's per-call overhead would
    cost more than the arithmetic.
    """
    n = substep_count(h, max_substep)
    dt = h / n
    accel = robot.accel_scalar
    state = (float(q[0]), float(q[1]), float(q[2]), float(qd[0]), float(qd[1]), float(qd[2]))
    t1, t2, t3 = float(tau[0]), float(tau[1]), float(tau[2])
    for _ in range(n):
        state = rk4_substep(accel, *state, t1, t2, t3, dt)
    return np.array(state[:3]), np.array(state[3:])


def rk4_substep(accel, q1, q2, q3, v1, v2, v3, t1, t2, t3, dt):
    """(q, qd) after one classic RK4 step of length dt of dq/dt = qd, dqd/dt = accel(q, qd, tau),
    as six numbers; accel takes and returns the joints' numbers one by one."""
    half = 0.5 * dt
    sixth = dt / 6.0
    a1, a2, a3 = accel(q1, q2, q3, v1, v2, v3, t1, t2, t3)
    w1, w2, w3 = v1 + half * a1, v2 + half * a2, v3 + half * a3
    b1, b2, b3 = accel(q1 + half * v1, q2 + half * v2, q3 + half * v3, w1, w2, w3, t1, t2, t3)
    x1, x2, x3 = v1 + half * b1, v2 + half * b2, v3 + half * b3
    c1, c2, c3 = accel(q1 + half * w1, q2 + half * w2, q3 + half * w3, x1, x2, x3, t1, t2, t3)
    y1, y2, y3 = v1 + dt * c1, v2 + dt * c2, v3 + dt * c3
    d1, d2, d3 = accel(q1 + dt * x1, q2 + dt * x2, q3 + dt * x3, y1, y2, y3, t1, t2, t3)
    return (q1 + sixth * (v1 + 2.0 * w1 + 2.0 * x1 + y1),
            q2 + sixth * (v2 + 2.0 * w2 + 2.0 * x2 + y2),
            q3 + sixth * (v3 + 2.0 * w3 + 2.0 * x3 + y3),
            v1 + sixth * (a1 + 2.0 * b1 + 2.0 * c1 + d1),
            v2 + sixth * (a2 + 2.0 * b2 + 2.0 * c2 + d2),
            v3 + sixth * (a3 + 2.0 * b3 + 2.0 * c3 + d3))
