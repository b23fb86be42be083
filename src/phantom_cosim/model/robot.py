"""The PHANToM Premium 1.5 arm: kinematics and rigid-body dynamics in one class.

Kinematics in the frame of the report (MECH 544 Project III, section 2.1): origin at the tip
when q = 0, x lateral, y up, z toward the user. Dynamics tau = M(q) qdd + C(q, qd) qd + N(q)
from Cavusoglu, Feygin & Tendick, Presence 11(6), 2002, with the sign of C32 that follows
from the Christoffel symbols of M (see docs/phantom-model.md).

Method names follow the Robotics Toolbox (fkine, jacob0, ikine, inertia, coriolis, gravload,
accel). Every method takes one configuration, shape (3,), or k of them, shape (k, 3), and
returns the result for each: (3,) or (k, 3) for vectors, (3, 3) or (k, 3, 3) for matrices.
One configuration is computed with the math module's functions, k of them with numpy's, which
may differ from those in the last bit.
"""

from __future__ import annotations

import math

import numpy as np

from .parameters import JointLimits, ParameterError, RobotParameters


class UnreachableError(ValueError):
    """A tip position that the arm cannot reach; ``reason`` says why."""

    def __init__(self, p, reason: str):
        self.p = tuple(float(v) for v in p)
        self.reason = reason
        x, y, z = self.p
        super().__init__(f"point ({x:.6g}, {y:.6g}, {z:.6g}) m is unreachable: {reason}")


def _columns(q):
    """(q1, q2, q3) as floats for one configuration, as arrays over k; and whether it was one.

    An object array of k configurations is kept as it is: the C generator passes symbols that
    way, and the k-path's numpy functions call their methods (``np.sin(x)`` is ``x.sin()``).
    """
    q = np.asarray(q)
    if q.dtype != object:
        q = q.astype(float)
    if q.shape == (3,):
        return tuple(q.tolist()), True
    if q.ndim != 2 or q.shape[1] != 3:
        raise ValueError(f"expected shape (3,) or (k, 3), got {q.shape}")
    return (q[:, 0], q[:, 1], q[:, 2]), False


def _sin_cos(angles, single: bool):
    functions = (math.sin, math.cos) if single else (np.sin, np.cos)
    return [f(angle) for angle in angles for f in functions]


def _vector(components, single: bool) -> np.ndarray:
    if single:
        return np.array(components, dtype=float)
    k = next(len(c) for c in components if np.ndim(c))
    return np.stack([np.broadcast_to(c, (k,)) for c in components], axis=-1)


def _matrix(rows, single: bool) -> np.ndarray:
    if single:
        return np.array(rows, dtype=float)
    k = next(len(c) for row in rows for c in row if np.ndim(c))
    return np.stack([np.stack([np.broadcast_to(c, (k,)) for c in row], axis=-1) for row in rows], axis=-2)


class PhantomRobot:
    """The arm with one set of parameters; the parameter combinations are precomputed."""

    def __init__(self, params: RobotParameters = RobotParameters()):
        p = params
        self.params = params
        # Squares as products: ** raises OverflowError where * gives inf (a huge length is a
        # parameter error to report, not a crash).
        self.A = (4 * p.Iayy + 4 * p.Iazz + 8 * p.Ibaseyy + 4 * p.Ibeyy + 4 * p.Ibezz
                  + 4 * p.Icyy + 4 * p.Iczz + 4 * p.Idfyy + 4 * p.Idfzz
                  + 4 * p.l1 * p.l1 * p.ma + p.l2 * p.l2 * p.ma + p.l1 * p.l1 * p.mc
                  + 4 * p.l3 * p.l3 * p.mc) / 8
        self.B = (4 * p.Ibeyy - 4 * p.Ibezz + 4 * p.Icyy - 4 * p.Iczz
                  + p.l1 * p.l1 * (4 * p.ma + p.mc)) / 8
        self.D = (4 * p.Iayy - 4 * p.Iazz + 4 * p.Idfyy - 4 * p.Idfzz
                  - p.l2 * p.l2 * p.ma - 4 * p.l3 * p.l3 * p.mc) / 8
        self.E = p.l1 * (p.l2 * p.ma + p.l3 * p.mc)
        self.M22 = p.Ibexx + p.Icxx + p.l1 * p.l1 * p.ma + p.l1 * p.l1 * p.mc / 4
        self.M33 = p.Iaxx + p.Idfxx + p.l2 * p.l2 * p.ma / 4 + p.l3 * p.l3 * p.mc
        self.gravity2 = p.g * (p.l1 * p.ma + p.l5 * p.mbe + p.l1 * p.mc / 2)
        self.gravity3 = p.g * (p.l2 * p.ma / 2 + p.l3 * p.mc - p.l6 * p.mdf)

    # -- kinematics ---------------------------------------------------------------------------
    def fkine(self, q) -> np.ndarray:
        """Tip position (m) for joint angles q (rad)."""
        (q1, q2, q3), single = _columns(q)
        s1, c1, s2, c2, s3, c3 = _sin_cos((q1, q2, q3), single)
        l1, l2 = self.params.l1, self.params.l2
        reach = l1 * c2 + l2 * s3
        return _vector([s1 * reach, l2 - l2 * c3 + l1 * s2, c1 * reach - l1], single)

    def jacob0(self, q) -> np.ndarray:
        """Jacobian d(x, y, z)/d(q1, q2, q3) of :meth:`fkine`."""
        (q1, q2, q3), single = _columns(q)
        s1, c1, s2, c2, s3, c3 = _sin_cos((q1, q2, q3), single)
        l1, l2 = self.params.l1, self.params.l2
        reach = l1 * c2 + l2 * s3
        return _matrix([
            [c1 * reach, -l1 * s1 * s2, l2 * s1 * c3],
            [0.0, l1 * c2, l2 * s3],
            [-s1 * reach, -l1 * c1 * s2, l2 * c1 * c3],
        ], single)

    def link_points(self, q) -> np.ndarray:
        """Shoulder, elbow and tip positions (m), shape (3, 3) or (k, 3, 3): the upper arm l1
        from the shoulder at (0, l2, -l1), then the forearm l2 to the tip of :meth:`fkine`."""
        (q1, q2, q3), single = _columns(q)
        s1, c1, s2, c2, s3, c3 = _sin_cos((q1, q2, q3), single)
        l1, l2 = self.params.l1, self.params.l2
        shoulder = _vector([0.0, l2, -l1], True) if single else np.tile([0.0, l2, -l1], (len(q1), 1))
        elbow = shoulder + l1 * _vector([s1 * c2, s2, c1 * c2], single)
        tip = elbow + l2 * _vector([s1 * s3, -c3, c1 * s3], single)
        return np.stack([shoulder, elbow, tip], axis=-2)

    def ikine(self, p, limits: JointLimits | None = JointLimits()) -> np.ndarray:
        """Joint angles reaching tip position p, by the report's geometric solution.

        Raises UnreachableError when a point is not finite, outside the workspace shell, on or
        behind the base axis, or when its solution breaks ``limits`` (None skips that check).
        """
        points = np.asarray(p, dtype=float)
        if points.ndim == 2:
            return np.array([self._ikine_one(point, limits) for point in points]).reshape(-1, 3)
        return self._ikine_one(points, limits)

    def _ikine_one(self, p, limits: JointLimits | None) -> np.ndarray:
        if not all(math.isfinite(v) for v in p):
            raise UnreachableError(p, "a coordinate is not finite")
        l1, l2 = self.params.l1, self.params.l2
        xc, yc, zc = p[0], p[1] - l2, p[2] + l1
        r = math.hypot(xc, zc)
        distance = math.hypot(r, yc)
        inner, outer = abs(l1 - l2), l1 + l2
        if not inner <= distance <= outer:
            # Ten times the arm's reach is no slip in metres: most likely millimetres.
            in_millimetres = math.hypot(math.hypot(p[0] / 1e3, p[2] / 1e3 + l1), p[1] / 1e3 - l2)
            hint = (" (coordinates are in metres: read as millimetres, the point would be inside it)"
                    if distance > 10 * outer and inner <= in_millimetres <= outer else "")
            raise UnreachableError(
                p, f"distance {distance:.6g} m from the shoulder is outside the workspace shell "
                   f"[{inner:.6g}, {outer:.6g}] m{hint}")
        if distance == 0.0:  # reachable only when l1 == l2
            raise UnreachableError(p, "the tip is at the shoulder, where the elbow's direction is undefined")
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

    # -- dynamics -----------------------------------------------------------------------------
    def check_positive_definite(self, component: str = "model") -> None:
        """Raise ParameterError unless M(q) is positive definite for every q.

        M is block diagonal: M11(q2, q3) and the 2x2 block, whose determinant is smallest,
        M22 M33 - E^2 / 4, when sin(q2 - q3) = +-1. M11 is checked on a 5-degree grid.
        """
        if not (self.M22 > 0.0 and self.M22 * self.M33 - self.E * self.E / 4 > 0.0):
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
        (_, q2, q3), single = _columns(q)
        s2, c2, s3, c3 = _sin_cos((q2, q3), single)
        m11, m23, _, _, _ = self._configuration_terms(s2, c2, s3, c3)
        return _matrix([[m11, 0.0, 0.0], [0.0, self.M22, m23], [0.0, m23, self.M33]], single)

    def coriolis(self, q, qd) -> np.ndarray:
        """Coriolis and centrifugal matrix C(q, qd) (kg.m2/s)."""
        (_, q2, q3), single = _columns(q)
        (qd1, qd2, qd3), _ = _columns(qd)
        s2, c2, s3, c3 = _sin_cos((q2, q3), single)
        _, _, a2, a3, h = self._configuration_terms(s2, c2, s3, c3)
        return _matrix([
            [a2 * qd2 + a3 * qd3, a2 * qd1, a3 * qd1],
            [-a2 * qd1, 0.0, h * qd3],
            [-a3 * qd1, -h * qd2, 0.0],
        ], single)

    def gravload(self, q) -> np.ndarray:
        """Gravity torque N(q) (N.m): the torque that holds the arm at rest."""
        (_, q2, q3), single = _columns(q)
        _, c2, s3, _ = _sin_cos((q2, q3), single)
        return _vector([0.0, self.gravity2 * c2, self.gravity3 * s3], single)

    def potential_energy(self, q):
        """Gravitational potential V(q) (J), up to a constant, with dV/dq = N(q)."""
        (_, q2, q3), single = _columns(q)
        s2, _, _, c3 = _sin_cos((q2, q3), single)
        return self.gravity2 * s2 - self.gravity3 * c3

    def accel(self, q, qd, tau) -> np.ndarray:
        """Forward dynamics qdd = M^-1 (tau - C qd - N) (rad/s2)."""
        (q1, q2, q3), single = _columns(q)
        (qd1, qd2, qd3), _ = _columns(qd)
        (tau1, tau2, tau3), _ = _columns(tau)
        if single:
            return np.array(self.accel_scalar(q1, q2, q3, qd1, qd2, qd3, tau1, tau2, tau3))
        return _vector(self._accel_terms(np.sin(q2), np.cos(q2), np.sin(q3), np.cos(q3),
                                         qd1, qd2, qd3, tau1, tau2, tau3), False)

    def accel_scalar(self, q1, q2, q3, qd1, qd2, qd3, tau1, tau2, tau3) -> tuple[float, float, float]:
        """:meth:`accel` on plain floats, for the integrator's inner loop."""
        return self._accel_terms(math.sin(q2), math.cos(q2), math.sin(q3), math.cos(q3),
                                 qd1, qd2, qd3, tau1, tau2, tau3)

    def _accel_terms(self, s2, c2, s3, c3, qd1, qd2, qd3, tau1, tau2, tau3):
        """M12 = M13 = 0, so joint 1 decouples and the 2x2 block is solved in closed form."""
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

        Plain arithmetic, so it serves floats (one configuration) and arrays (k of them).
        """
        half_e = self.E / 2
        m11 = self.A + self.B * (c2 * c2 - s2 * s2) + self.D * (c3 * c3 - s3 * s3) + self.E * c2 * s3
        m23 = -half_e * (s2 * c3 - c2 * s3)           # -E/2 sin(q2 - q3)
        a2 = -(self.B * 2 * s2 * c2 + half_e * s2 * s3)
        a3 = -self.D * 2 * s3 * c3 + half_e * c2 * c3
        h = half_e * (c2 * c3 + s2 * s3)               # E/2 cos(q2 - q3)
        return m11, m23, a2, a3, h
