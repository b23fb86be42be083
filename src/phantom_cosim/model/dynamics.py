"""Rigid-body dynamics tau = M(q) qdd + C(q, qd) qd + N(q) of the PHANToM Premium 1.5.

Model of Cavusoglu, Feygin & Tendick, Presence 11(6), 2002, with the sign of C32 that
follows from the Christoffel symbols of M (see ``docs/phantom-model.md``).
"""

from __future__ import annotations

import math

import numpy as np

from .parameters import ParameterError, RobotParameters


class PhantomDynamics:
    """Inertia, Coriolis and gravity terms, with the parameter combinations precomputed."""

    def __init__(self, params: RobotParameters = RobotParameters()):
        p = params
        self.params = params
        self.A = (4 * p.Iayy + 4 * p.Iazz + 8 * p.Ibaseyy + 4 * p.Ibeyy + 4 * p.Ibezz
                  + 4 * p.Icyy + 4 * p.Iczz + 4 * p.Idfyy + 4 * p.Idfzz
                  + 4 * p.l1 ** 2 * p.ma + p.l2 ** 2 * p.ma + p.l1 ** 2 * p.mc
                  + 4 * p.l3 ** 2 * p.mc) / 8
        self.B = (4 * p.Ibeyy - 4 * p.Ibezz + 4 * p.Icyy - 4 * p.Iczz
                  + p.l1 ** 2 * (4 * p.ma + p.mc)) / 8
        self.D = (4 * p.Iayy - 4 * p.Iazz + 4 * p.Idfyy - 4 * p.Idfzz
                  - p.l2 ** 2 * p.ma - 4 * p.l3 ** 2 * p.mc) / 8
        self.E = p.l1 * (p.l2 * p.ma + p.l3 * p.mc)
        self.M22 = p.Ibexx + p.Icxx + p.l1 ** 2 * p.ma + p.l1 ** 2 * p.mc / 4
        self.M33 = p.Iaxx + p.Idfxx + p.l2 ** 2 * p.ma / 4 + p.l3 ** 2 * p.mc
        self.gravity2 = p.g * (p.l1 * p.ma + p.l5 * p.mbe + p.l1 * p.mc / 2)
        self.gravity3 = p.g * (p.l2 * p.ma / 2 + p.l3 * p.mc - p.l6 * p.mdf)

    def check_positive_definite(self, component: str = "model") -> None:
        """Raise ParameterError unless M(q) is positive definite for every q.

        M is block diagonal: M11(q2, q3) and the 2x2 block, whose determinant is smallest,
        M22 M33 - E^2 / 4, when sin(q2 - q3) = +-1. M11 is checked on a 5-degree grid.
        """
        if not (self.M22 > 0.0 and self.M22 * self.M33 - self.E ** 2 / 4 > 0.0):
            raise ParameterError(
                f"{component}: these parameters make the mass matrix indefinite: M22 = {self.M22:.4g}, "
                f"M33 = {self.M33:.4g}, coupling E/2 = {self.E / 2:.4g} kg.m2 "
                "(need M22 > 0 and M22 M33 > E^2/4)")
        grid = np.radians(np.arange(-180.0, 180.0, 5.0))
        q2, q3 = np.meshgrid(grid, grid)
        m11 = self._configuration_terms(np.sin(q2), np.cos(q2), np.sin(q3), np.cos(q3))[0]
        worst = np.unravel_index(np.argmin(m11), m11.shape)
        if m11[worst] <= 0.0:
            raise ParameterError(
                f"{component}: these parameters make the mass matrix indefinite: M11 = "
                f"{m11[worst]:.4g} kg.m2 at q2 = {q2[worst]:.3f}, q3 = {q3[worst]:.3f} rad")

    def inertia(self, q) -> np.ndarray:
        """Mass matrix M(q) (kg.m2)."""
        m11, m23, _, _, _ = self._configuration_terms(*_sines_cosines(q))
        return np.array([[m11, 0.0, 0.0], [0.0, self.M22, m23], [0.0, m23, self.M33]])

    def coriolis(self, q, qd) -> np.ndarray:
        """Coriolis and centrifugal matrix C(q, qd) (kg.m2/s)."""
        _, _, a2, a3, h = self._configuration_terms(*_sines_cosines(q))
        return np.array([
            [a2 * qd[1] + a3 * qd[2], a2 * qd[0], a3 * qd[0]],
            [-a2 * qd[0], 0.0, h * qd[2]],
            [-a3 * qd[0], -h * qd[1], 0.0],
        ])

    def gravload(self, q) -> np.ndarray:
        """Gravity torque N(q) (N.m): the torque that holds the arm at rest."""
        return np.array([0.0, self.gravity2 * math.cos(q[1]), self.gravity3 * math.sin(q[2])])

    def potential_energy(self, q) -> float:
        """Gravitational potential V(q) (J), up to a constant, with dV/dq = N(q)."""
        return self.gravity2 * math.sin(q[1]) - self.gravity3 * math.cos(q[2])

    def accel(self, q, qd, tau) -> np.ndarray:
        """Forward dynamics qdd = M^-1 (tau - C qd - N) (rad/s2)."""
        return np.array(self.accel_scalar(q[0], q[1], q[2], qd[0], qd[1], qd[2], tau[0], tau[1], tau[2]))

    def accel_scalar(self, q1, q2, q3, qd1, qd2, qd3, tau1, tau2, tau3) -> tuple[float, float, float]:
        """:meth:`accel` on plain floats, for the integrator's inner loop.

        M12 = M13 = 0, so joint 1 decouples and the 2x2 block is solved in closed form.
        """
        s2, c2 = math.sin(q2), math.cos(q2)
        s3, c3 = math.sin(q3), math.cos(q3)
        m11, m23, a2, a3, h = self._configuration_terms(s2, c2, s3, c3)
        rhs1 = tau1 - 2 * (a2 * qd2 + a3 * qd3) * qd1
        rhs2 = tau2 + a2 * qd1 * qd1 - h * qd3 * qd3 - self.gravity2 * c2
        rhs3 = tau3 + a3 * qd1 * qd1 + h * qd2 * qd2 - self.gravity3 * s3
        det = self.M22 * self.M33 - m23 * m23
        return (rhs1 / m11,
                (self.M33 * rhs2 - m23 * rhs3) / det,
                (self.M22 * rhs3 - m23 * rhs2) / det)

    def _configuration_terms(self, s2, c2, s3, c3):
        """M11, M23 and the Coriolis coefficients a2, a3, h from sin/cos of q2 and q3.

        Plain arithmetic, so it serves floats (the integrator) and arrays (the grid check).
        """
        half_e = self.E / 2
        m11 = self.A + self.B * (c2 * c2 - s2 * s2) + self.D * (c3 * c3 - s3 * s3) + self.E * c2 * s3
        m23 = -half_e * (s2 * c3 - c2 * s3)           # -E/2 sin(q2 - q3)
        a2 = -(self.B * 2 * s2 * c2 + half_e * s2 * s3)
        a3 = -self.D * 2 * s3 * c3 + half_e * c2 * c3
        h = half_e * (c2 * c3 + s2 * s3)               # E/2 cos(q2 - q3)
        return m11, m23, a2, a3, h


def _sines_cosines(q) -> tuple[float, float, float, float]:
    return math.sin(q[1]), math.cos(q[1]), math.sin(q[2]), math.cos(q[2])
