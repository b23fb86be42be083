"""Per-axis Cartesian PID of the report (section 2.6.1) and the map to joint torques."""

from __future__ import annotations

import numpy as np

from .robot import PhantomRobot

# The report's hand-tuned gains, per axis x, y, z.
REPORT_KP = (100.0, 200.0, 31.0)
REPORT_KI = (25.0, 100.0, 14.5)
REPORT_KD = (6.85, 4.0, 1.85)


class CartesianPidLaw:
    """F = Kp e + Ki integral(e) + Kd de/dt on e = p_ref - p; tau = J(q)^T F [+ N(q)].

    de/dt is taken as v_ref - J(q) qd, the exact derivative of e, so no numerical
    differentiation is needed. The integral is advanced by forward Euler with the error
    held over each sample period (a sampled-data controller).
    """

    def __init__(self, robot: PhantomRobot, Kp=REPORT_KP, Ki=REPORT_KI, Kd=REPORT_KD,
                 gravity_compensation: bool = False):
        self.robot = robot
        # The gain arrays given are kept, not copied: changing them in place retunes the law
        # (an FMU's tunable gains are such arrays).
        self.Kp = np.asarray(Kp, dtype=float)
        self.Ki = np.asarray(Ki, dtype=float)
        self.Kd = np.asarray(Kd, dtype=float)
        self.gravity_compensation = bool(gravity_compensation)
        self.integral = np.zeros(3)

    def outputs(self, p_ref, v_ref, p, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """PID force F (N) and joint torque tau (N.m) for the current signals."""
        gravity = self.robot.gravload(q) if self.gravity_compensation else None
        return pid_outputs(self.robot.jacob0(q), gravity, self.Kp, self.Ki, self.Kd, self.integral,
                           *(np.asarray(v, dtype=float) for v in (p_ref, v_ref, p, qd)))

    def advance(self, p_ref, p, h: float) -> None:
        """Accumulate the error p_ref - p held over a sample period of h seconds."""
        self.integral = advanced_integral(self.integral, np.asarray(p_ref, dtype=float),
                                          np.asarray(p, dtype=float), h)


def pid_outputs(jacobian, gravity, Kp, Ki, Kd, integral, p_ref, v_ref, p, qd):
    """(F, tau) of the law from arrays: the Jacobian at q, the gravity torque N(q) to add (None
    for none), the gains, the integral and the signals. Array arithmetic only, so the C
    generator evaluates it on symbols."""
    error = p_ref - p
    error_rate = v_ref - jacobian @ qd
    force = Kp * error + Ki * integral + Kd * error_rate
    tau = jacobian.T @ force
    if gravity is not None:
        tau = tau + gravity
    return force, tau


def advanced_integral(integral, p_ref, p, h):
    """The integral after the error p_ref - p was held for h seconds (forward Euler)."""
    return integral + (p_ref - p) * h
