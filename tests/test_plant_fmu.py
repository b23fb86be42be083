"""The PhantomPlant FMU through fmpy against an independent scipy integration."""

import numpy as np
import pytest

from phantom_cosim.app.reference import held_torque_reference
from phantom_cosim.master.single_fmu import SingleFmu
from phantom_cosim.model import PhantomRobot, RobotParameters

ROBOT = PhantomRobot(RobotParameters())
Q_START = np.array([0.1, 0.2, 0.3])
# 1e-8 rad is 2 nm at the tip, far below anything the closed loop resolves; RK4 with
# 1 ms sub-steps is expected around 1e-10 rad on this 1 s history (error ~ dt^4).
TOLERANCE_RAD = 1e-8


def torque_history(t):
    return np.array([0.05 * np.sin(3 * t), -0.0163 + 0.01 * np.sin(4 * t), -0.01 * np.cos(2 * t)])


def torques(h, n_steps):
    return np.array([torque_history(k * h) for k in range(n_steps)])


def reference_solution(h, n_steps):
    """Angles at each communication point from scipy (DOP853, rtol 1e-12), torque held per step."""
    return held_torque_reference(ROBOT, Q_START, np.zeros(3), torques(h, n_steps), h)[:, :3]


def simulate_plant(path, h, n_steps, **parameters):
    start = {f"q_start[{i + 1}]": v for i, v in enumerate(Q_START)} | parameters
    fmu = SingleFmu(path, start)
    angles, tips = [fmu.get_vector("q")], [fmu.get_vector("p")]
    for k, tau in enumerate(torques(h, n_steps)):
        fmu.set_vector("tau", tau)
        fmu.step(k * h, h)
        angles.append(fmu.get_vector("q"))
        tips.append(fmu.get_vector("p"))
    fmu.close()
    return np.array(angles), np.array(tips)


@pytest.mark.parametrize("h", [1e-3, 0.05])
def test_plant_follows_the_reference_for_any_communication_step(fmus, h):
    n_steps = round(1.0 / h)
    angles, tips = simulate_plant(fmus["plant"], h, n_steps)
    reference = reference_solution(h, n_steps)
    assert np.ptp(reference, axis=0).max() > 0.1, "the history must move the arm"
    assert np.max(np.abs(angles - reference)) < TOLERANCE_RAD
    for q, p in zip(angles, tips):
        assert np.allclose(p, ROBOT.fkine(q), rtol=0, atol=1e-15)


def test_coarse_substeps_are_measurably_worse(fmus):
    # The comparison can fail: 10 ms sub-steps leave an error well above the tolerance.
    h, n_steps = 0.05, 20
    angles, _ = simulate_plant(fmus["plant"], h, n_steps, max_substep=1e-2)
    assert np.max(np.abs(angles - reference_solution(h, n_steps))) > 100 * TOLERANCE_RAD


def test_start_state_and_parameters_take_effect(fmus):
    start = {"q_start[1]": 0.0, "q_start[2]": 0.4, "q_start[3]": 0.0, "qd_start[3]": 0.5, "l1": 0.2}
    fmu = SingleFmu(fmus["plant"], start)
    assert fmu.get_vector("q") == pytest.approx([0.0, 0.4, 0.0])
    assert fmu.get_vector("qd") == pytest.approx([0.0, 0.0, 0.5])
    short_arm = PhantomRobot(RobotParameters(l1=0.2, l2=0.17))
    assert fmu.get_vector("p") == pytest.approx(short_arm.fkine([0.0, 0.4, 0.0]))
    fmu.close()


def test_default_start_is_at_rest_on_the_planner_default_first_waypoint(fmus):
    plant, planner = SingleFmu(fmus["plant"]), SingleFmu(fmus["planner"])
    assert plant.get_vector("p") == pytest.approx(planner.get_vector("p_ref"), abs=1e-12)
    assert np.array_equal(plant.get_vector("qd"), np.zeros(3))
    plant.close()
    planner.close()
