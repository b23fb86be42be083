"""Forward/inverse kinematics and Jacobian against analytic and numerical facts."""

import math

import numpy as np
import pytest

from phantom_cosim.model import JointLimits, RobotParameters, UnreachableError, fkine, ikine, jacob0

L1, L2 = RobotParameters().l1, RobotParameters().l2
LIMITS = JointLimits()


def random_joint_angles(rng, n):
    """Joint angles inside the limits with the tip in front of the base axis."""
    found = []
    while len(found) < n:
        q = rng.uniform(LIMITS.q_min, LIMITS.q_max)
        reach = L1 * math.cos(q[1]) + L2 * math.sin(q[2])
        if LIMITS.violation(q) is None and reach > 1e-3:
            found.append(q)
    return np.array(found)


def test_tip_is_at_the_origin_in_the_zero_pose():
    assert np.array_equal(fkine([0.0, 0.0, 0.0], L1, L2), np.zeros(3))


def test_zero_pose_geometry():
    # q = 0: upper arm along -z from the shoulder, forearm straight down: the shoulder sits at
    # (0, l2, -l1); rotating q2 by +90 deg lifts the elbow to y = l2 + l1 with z = -l1.
    p = fkine([0.0, math.pi / 2, 0.0], L1, L2)
    assert p == pytest.approx([0.0, L1, -L1], abs=1e-15)


def test_inverse_kinematics_round_trip():
    q = random_joint_angles(np.random.default_rng(1), 5000)
    worst = max(np.max(np.abs(ikine(fkine(qi, L1, L2), L1, L2) - qi)) for qi in q)
    assert worst < 1e-9


def test_jacobian_matches_central_differences():
    rng = np.random.default_rng(2)
    eps = 1e-6
    for q in random_joint_angles(rng, 200):
        numeric = np.column_stack([
            (fkine(q + eps * e, L1, L2) - fkine(q - eps * e, L1, L2)) / (2 * eps) for e in np.eye(3)])
        assert np.allclose(jacob0(q, L1, L2), numeric, atol=1e-9, rtol=0)


@pytest.mark.parametrize("point, reason", [
    ((0.5, 0.0, 0.0), "outside the workspace shell"),
    ((0.0, L2, -L1 + 0.0), "outside the workspace shell"),   # the shoulder itself
    ((0.0, 0.3, -L1), "on the base axis"),
    ((0.0, 0.1, -0.3), "behind the base axis"),
    ((math.nan, 0.0, 0.0), "not finite"),
])
def test_unreachable_points_are_rejected_with_the_reason(point, reason):
    with pytest.raises(UnreachableError, match=reason) as caught:
        ikine(point, L1, L2)
    assert caught.value.p == pytest.approx(point, nan_ok=True)


def test_point_beyond_the_joint_limits_names_the_limit():
    # Geometrically reachable, but q3 - q2 = 1.3 rad breaks the parallelogram limit 0.95 rad.
    point = fkine([0.0, 0.3, 1.6], L1, L2)
    with pytest.raises(UnreachableError, match=r"parallelogram angle q\[3\] - q\[2\] = 1.3000"):
        ikine(point, L1, L2)
    assert ikine(point, L1, L2, limits=None) == pytest.approx([0.0, 0.3, 1.6], abs=1e-12)


def test_single_joint_limit_is_named():
    point = fkine([0.0, -1.2, -0.39], L1, L2)
    with pytest.raises(UnreachableError, match=r"joint q\[2\] = -1.2000 rad is outside its limits \[-1.07, 1.97\]"):
        ikine(point, L1, L2)
