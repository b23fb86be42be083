"""Forward/inverse kinematics and Jacobian against analytic and numerical facts."""

import math

import numpy as np
import pytest

from phantom_cosim.model import JointLimits, PhantomRobot, RobotParameters, UnreachableError

ROBOT = PhantomRobot()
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
    assert np.array_equal(ROBOT.fkine([0.0, 0.0, 0.0]), np.zeros(3))


def test_zero_pose_geometry():
    # q = 0: upper arm along -z from the shoulder, forearm straight down: the shoulder sits at
    # (0, l2, -l1); rotating q2 by +90 deg lifts the elbow to y = l2 + l1 with z = -l1.
    p = ROBOT.fkine([0.0, math.pi / 2, 0.0])
    assert p == pytest.approx([0.0, L1, -L1], abs=1e-15)


def test_inverse_kinematics_round_trip():
    q = random_joint_angles(np.random.default_rng(1), 5000)
    worst = max(np.max(np.abs(ROBOT.ikine(ROBOT.fkine(qi)) - qi)) for qi in q)
    assert worst < 1e-12  # 6.0e-15 rad measured over these 5000 configurations


def test_jacobian_matches_central_differences():
    rng = np.random.default_rng(2)
    eps = 1e-6
    for q in random_joint_angles(rng, 200):
        numeric = np.column_stack([
            (ROBOT.fkine(q + eps * e) - ROBOT.fkine(q - eps * e)) / (2 * eps) for e in np.eye(3)])
        assert np.allclose(ROBOT.jacob0(q), numeric, atol=1e-9, rtol=0)


@pytest.mark.parametrize("point, reason", [
    ((0.5, 0.0, 0.0), "outside the workspace shell"),
    ((0.0, L2, -L1 + 0.0), "outside the workspace shell"),   # the shoulder itself
    ((0.0, 0.3, -L1), "on the base axis"),
    ((0.0, 0.1, -0.3), "behind the base axis"),
    ((math.nan, 0.0, 0.0), "not finite"),
])
def test_unreachable_points_are_rejected_with_the_reason(point, reason):
    with pytest.raises(UnreachableError, match=reason) as caught:
        ROBOT.ikine(point)
    assert caught.value.p == pytest.approx(point, nan_ok=True)


def test_the_shoulder_itself_is_refused_when_both_links_are_equal():
    robot = PhantomRobot(RobotParameters(l1=0.2, l2=0.2))
    shoulder = (0.0, 0.2, -0.2)  # (0, l2, -l1): the tip folded back onto it
    with pytest.raises(UnreachableError, match="the tip is at the shoulder"):
        robot.ikine(shoulder, limits=None)


def test_point_beyond_the_joint_limits_names_the_limit():
    # Geometrically reachable, but q3 - q2 = 1.3 rad breaks the parallelogram limit 0.95 rad.
    point = ROBOT.fkine([0.0, 0.3, 1.6])
    with pytest.raises(UnreachableError, match=r"parallelogram angle q\[3\] - q\[2\] = 1.3000"):
        ROBOT.ikine(point)
    assert ROBOT.ikine(point, limits=None) == pytest.approx([0.0, 0.3, 1.6], abs=1e-12)


def test_single_joint_limit_is_named():
    point = ROBOT.fkine([0.0, -1.2, -0.39])
    with pytest.raises(UnreachableError, match=r"joint q\[2\] = -1.2000 rad is outside its limits \[-1.07, 1.97\]"):
        ROBOT.ikine(point)


def test_k_configurations_at_once_give_what_each_gives_alone():
    q = random_joint_angles(np.random.default_rng(7), 50)
    p = ROBOT.fkine(q)
    assert p.shape == (50, 3) and ROBOT.jacob0(q).shape == (50, 3, 3)
    for qi, pi, ji in zip(q, p, ROBOT.jacob0(q)):
        assert np.allclose(pi, ROBOT.fkine(qi), rtol=0, atol=1e-15)
        assert np.allclose(ji, ROBOT.jacob0(qi), rtol=0, atol=1e-15)
    assert np.allclose(ROBOT.ikine(p), q, rtol=0, atol=1e-10)


def test_the_drawn_links_have_the_arm_lengths_and_end_at_the_tip():
    q = random_joint_angles(np.random.default_rng(3), 20)
    shoulder, elbow, tip = np.moveaxis(ROBOT.link_points(q), -2, 0)
    assert np.allclose(np.linalg.norm(elbow - shoulder, axis=1), L1, rtol=0, atol=1e-15)
    assert np.allclose(np.linalg.norm(tip - elbow, axis=1), L2, rtol=0, atol=1e-15)
    assert np.allclose(tip, ROBOT.fkine(q), rtol=0, atol=1e-15)
    assert np.allclose(ROBOT.link_points(q[0]), ROBOT.link_points(q)[0], rtol=0, atol=1e-15)
