"""M(q), C(q, qd), N(q) and the forward dynamics against the published figures and physics."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from phantom_cosim.model import JointLimits, PhantomRobot, RobotParameters

ROBOT = PhantomRobot(RobotParameters())
LIMITS = JointLimits()


def random_states(seed, n):
    rng = np.random.default_rng(seed)
    q = rng.uniform(LIMITS.q_min, LIMITS.q_max, size=(n, 3))
    qd = rng.uniform(-3.0, 3.0, size=(n, 3))
    return q, qd


def test_mass_matrix_at_zero_matches_the_published_values():
    # docs/phantom-model.md: M(0) = diag(3.573e-3, 2.426e-3, 0.932e-3) kg.m2
    assert np.allclose(ROBOT.inertia(np.zeros(3)), np.diag([3.573e-3, 2.426e-3, 0.932e-3]),
                       rtol=0, atol=1e-6)


def test_gravity_coefficients_match_the_published_values():
    # N2 = -0.01630 cos(q2), N3 = -0.07376 sin(q3) N.m
    q = np.array([0.3, 0.0, np.pi / 2])
    assert ROBOT.gravload(q) == pytest.approx([0.0, -0.01630, -0.07376], abs=5e-6)


def test_mass_matrix_is_positive_definite_over_the_workspace():
    q, _ = random_states(3, 2000)
    smallest = np.inf
    for qi in q:
        smallest = min(smallest, np.linalg.eigvalsh(ROBOT.inertia(qi))[0])
    # docs: smallest eigenvalue about 8.4e-4 kg.m2
    assert 7.5e-4 < smallest < 9.5e-4


def test_mass_matrix_derivative_minus_twice_coriolis_is_skew_symmetric():
    q, qd = random_states(4, 300)
    eps = 1e-6
    for qi, qdi in zip(q, qd):
        m_dot = (ROBOT.inertia(qi + eps * qdi) - ROBOT.inertia(qi - eps * qdi)) / (2 * eps)
        n = m_dot - 2 * ROBOT.coriolis(qi, qdi)
        assert np.allclose(n + n.T, 0.0, atol=1e-9)


def test_gravity_is_the_gradient_of_the_potential():
    q, _ = random_states(5, 200)
    eps = 1e-6
    for qi in q:
        gradient = [(ROBOT.potential_energy(qi + eps * e) - ROBOT.potential_energy(qi - eps * e))
                    / (2 * eps) for e in np.eye(3)]
        assert np.allclose(gradient, ROBOT.gravload(qi), atol=1e-9)


def test_closed_form_accel_equals_the_matrix_solution():
    q, qd = random_states(6, 500)
    tau = np.random.default_rng(7).uniform(-0.3, 0.3, size=(500, 3))
    for qi, qdi, ti in zip(q, qd, tau):
        expected = np.linalg.solve(ROBOT.inertia(qi),
                                   ti - ROBOT.coriolis(qi, qdi) @ qdi - ROBOT.gravload(qi))
        assert np.allclose(ROBOT.accel(qi, qdi, ti), expected, rtol=1e-10, atol=1e-10)


def test_holding_torque_at_rest_is_the_gravity_load():
    q, _ = random_states(8, 200)
    for qi in q:
        assert np.allclose(ROBOT.accel(qi, np.zeros(3), ROBOT.gravload(qi)), 0.0, atol=1e-12)


def test_unforced_frictionless_arm_conserves_energy():
    def energy(x):
        q, qd = x[:3], x[3:]
        return 0.5 * qd @ ROBOT.inertia(q) @ qd + ROBOT.potential_energy(q)

    x0 = np.array([0.2, 0.1, 0.4, 1.0, -0.5, 0.8])
    solution = solve_ivp(lambda t, x: np.concatenate([x[3:], ROBOT.accel(x[:3], x[3:], np.zeros(3))]),
                         (0.0, 2.0), x0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    energies = [energy(solution.sol(t)) for t in np.linspace(0.0, 2.0, 201)]
    swing = np.ptp(solution.y[:3], axis=1)
    assert np.all(swing > 0.5), "the arm must actually move for the test to mean anything"
    assert np.ptp(energies) < 1e-9 * (abs(energies[0]) + 0.5 * x0[3:] @ x0[3:])


def test_arm_is_over_counterbalanced():
    # docs: with zero torque q2 and q3 drift positive from the zero pose.
    accel = ROBOT.accel(np.array([0.0, 0.0, 0.3]), np.zeros(3), np.zeros(3))
    assert accel[1] > 0 and accel[2] > 0


def test_k_states_at_once_give_what_each_gives_alone():
    q, qd = random_states(11, 40)
    tau = np.random.default_rng(12).uniform(-0.3, 0.3, size=(40, 3))
    batches = (ROBOT.inertia(q), ROBOT.coriolis(q, qd), ROBOT.gravload(q), ROBOT.accel(q, qd, tau),
               ROBOT.potential_energy(q))
    assert [b.shape for b in batches] == [(40, 3, 3), (40, 3, 3), (40, 3), (40, 3), (40,)]
    for k in range(40):
        alone = (ROBOT.inertia(q[k]), ROBOT.coriolis(q[k], qd[k]), ROBOT.gravload(q[k]),
                 ROBOT.accel(q[k], qd[k], tau[k]), ROBOT.potential_energy(q[k]))
        for batch, single in zip(batches, alone):
            assert np.allclose(batch[k], single, rtol=1e-13, atol=1e-15)
