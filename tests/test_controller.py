"""The Cartesian PID, pure and as the CartesianPid FMU, against hand-computed values."""

import numpy as np
import pytest

from phantom_cosim.master.single_fmu import SingleFmu
from phantom_cosim.model import PhantomRobot, RobotParameters, pid

L1, L2 = 0.215, 0.170
KP, KI, KD = np.array([100.0, 200.0, 31.0]), np.array([25.0, 100.0, 14.5]), np.array([6.85, 4.0, 1.85])

# At q = 0 the Jacobian is diag(l1, l1, l2), so every value below follows by hand.
P_REF, V_REF = np.array([0.01, -0.02, 0.005]), np.array([0.1, 0.0, -0.05])
P, QD = np.array([0.002, 0.001, -0.001]), np.array([0.2, -0.1, 0.3])
ERROR = P_REF - P                                            # (0.008, -0.021, 0.006)
ERROR_RATE = V_REF - np.array([L1 * 0.2, L1 * -0.1, L2 * 0.3])  # (0.057, 0.0215, -0.101)
FORCE = KP * ERROR + KD * ERROR_RATE                         # no integral yet
TAU = np.array([L1, L1, L2]) * FORCE


def test_report_gains_are_the_defaults():
    assert pid.REPORT_KP == tuple(KP) and pid.REPORT_KI == tuple(KI) and pid.REPORT_KD == tuple(KD)


def test_pure_controller_matches_hand_values():
    law = pid.CartesianPidLaw(PhantomRobot(RobotParameters()))
    force, tau = law.outputs(P_REF, V_REF, P, np.zeros(3), QD)
    assert force == pytest.approx([1.19045, -4.114, -0.00085], abs=1e-12)
    assert force == pytest.approx(FORCE, abs=1e-12)
    assert tau == pytest.approx(TAU, abs=1e-12)


def controller(fmus, **parameters):
    fmu = SingleFmu(fmus["controller"], parameters)
    fmu.set_vector("p_ref", P_REF)
    fmu.set_vector("v_ref", V_REF)
    fmu.set_vector("p", P)
    fmu.set_vector("q", np.zeros(3))
    fmu.set_vector("qd", QD)
    return fmu


def test_fmu_outputs_match_hand_values(fmus):
    fmu = controller(fmus)
    assert fmu.get_vector("F") == pytest.approx(FORCE, abs=1e-12)
    assert fmu.get_vector("tau") == pytest.approx(TAU, abs=1e-12)
    fmu.close()


def test_fmu_integral_accumulates_the_held_error(fmus):
    fmu = controller(fmus)
    h = 0.01
    for k in range(3):
        fmu.step(k * h, h)
    assert fmu.get_vector("F") == pytest.approx(FORCE + KI * ERROR * 3 * h, abs=1e-12)
    fmu.close()


def test_fmu_gravity_feed_forward_adds_the_published_gravity_load(fmus):
    fmu = controller(fmus, gravity_compensation=True)
    # docs/phantom-model.md: N2 = -0.01630 cos(q2), N3 = -0.07376 sin(q3) N.m; at q = 0: (0, -0.01630, 0)
    assert fmu.get_vector("tau") == pytest.approx(TAU + [0.0, -0.01630, 0.0], abs=5e-6)
    fmu.close()


def test_fmu_gains_are_parameters(fmus):
    fmu = controller(fmus, **{"Kp[1]": 0.0, "Kd[1]": 0.0, "Kp[3]": 10.0})
    assert fmu.get_vector("F") == pytest.approx([0.0, FORCE[1], 10.0 * ERROR[2] + KD[2] * ERROR_RATE[2]],
                                                abs=1e-12)
    fmu.close()


def test_fmu_uses_its_robot_lengths_for_the_jacobian(fmus):
    fmu = controller(fmus, l1=0.3)
    # J(0) = diag(l1, l1, l2): the error rate and the torque use the new l1.
    rate = V_REF - np.array([0.3 * 0.2, 0.3 * -0.1, L2 * 0.3])
    force = KP * ERROR + KD * rate
    assert fmu.get_vector("tau") == pytest.approx(np.array([0.3, 0.3, L2]) * force, abs=1e-12)
    fmu.close()
