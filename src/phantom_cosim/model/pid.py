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
        jacobian = self.robot.jacob0(q)
        error = np.asarray(p_ref, dtype=float) - np.asarray(p, dtype=float)
        error_rate = np.asarray(v_ref, dtype=float) - jacobian @ np.asarray(qd, dtype=float)
        force = self.Kp * error + self.Ki * self.integral + self.Kd * error_rate
        tau = jacobian.T @ force
        if self.gravity_compensation:
            tau = tau + self.robot.gravload(q)
        return force, tau

    def advance(self, p_ref, p, h: float) -> None:
        """Accumulate the error p_ref - p held over a sample period of h seconds."""
        self.integral = self.integral + (np.asarray(p_ref, dtype=float) - np.asarray(p, dtype=float)) * h
