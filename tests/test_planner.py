"""The line-segment planner, pure and as the LinePlanner FMU, against the line equation."""

import numpy as np
import pytest

from phantom_cosim.master.single_fmu import SingleFmu
from phantom_cosim.model import DEFAULT_SPEED, DEFAULT_WAYPOINTS, LinePath, TrajectoryError

WAYPOINTS = np.array([[0.0, 0.0, 0.0], [0.03, 0.04, 0.0], [0.03, 0.04, 0.06], [0.0, 0.0, 0.06]])
SPEED = 0.05
# Segment lengths 0.05, 0.06, 0.05 m at 0.05 m/s: switches at 1.0 s and 2.2 s, end at 3.2 s.
SWITCH_TIMES = [0.0, 1.0, 2.2, 3.2]


def expected(t):
    """p = p0 + v (t - t0) on the active segment, written out from the numbers above."""
    if t >= 3.2:
        return WAYPOINTS[3], np.zeros(3), 3, True
    k = 0 if t < 1.0 else 1 if t < 2.2 else 2
    p0, p1 = WAYPOINTS[k], WAYPOINTS[k + 1]
    v = (p1 - p0) / (SWITCH_TIMES[k + 1] - SWITCH_TIMES[k])
    return p0 + v * (t - SWITCH_TIMES[k]), v, k + 1, False


TIMES = [0.0, 0.4, 1.0 - 1e-9, 1.0, 1.7, 2.2, 3.0, 3.2, 4.0]


@pytest.mark.parametrize("t", TIMES)
def test_pure_planner_follows_the_line_equation(t):
    sample = LinePath(WAYPOINTS, SPEED).sample(t)
    p, v, segment, done = expected(t)
    assert sample.p == pytest.approx(p, abs=1e-12)
    assert sample.v == pytest.approx(v, abs=1e-12)
    assert (sample.segment, sample.done) == (segment, done)


def test_switch_times_and_constant_speed():
    path = LinePath(WAYPOINTS, SPEED)
    assert path.switch_times == pytest.approx(SWITCH_TIMES, abs=1e-12)
    for t in np.linspace(0.0, 3.19, 50):
        assert np.linalg.norm(path.sample(t).v) == pytest.approx(SPEED, rel=1e-12)


@pytest.mark.parametrize("waypoints, speed, message", [
    (WAYPOINTS, 0.0, "speed = 0.0 m/s must be a finite number > 0"),
    (WAYPOINTS[[0, 1, 1]], SPEED, "waypoints 2 and 3 coincide"),
    ([[0.0, np.nan, 0.0], [0.1, 0.0, 0.0]], SPEED, "waypoint 1 .* non-finite"),
    ([[0.0, 0.0]], SPEED, r"shape \(1, 2\)"),
])
def test_bad_trajectories_are_refused(waypoints, speed, message):
    with pytest.raises(TrajectoryError, match=message):
        LinePath(waypoints, speed)


def planner_parameters():
    values = {"n_waypoints": len(WAYPOINTS), "speed": SPEED}
    for i, row in enumerate(WAYPOINTS):
        for j, value in enumerate(row):
            values[f"waypoints[{i + 1},{j + 1}]"] = value
    return values


def test_fmu_outputs_follow_the_line_equation_at_communication_points(fmus):
    fmu = SingleFmu(fmus["planner"], planner_parameters())
    previous = 0.0
    for t in [0.0] + TIMES[1:]:
        if t > previous:
            fmu.step(previous, t - previous)
            previous = t
        p, v, segment, done = expected(t)
        assert fmu.get_vector("p_ref") == pytest.approx(p, abs=1e-12), t
        assert fmu.get_vector("v_ref") == pytest.approx(v, abs=1e-12), t
        assert (fmu.get("segment"), fmu.get("done")) == (segment, done), t
    fmu.close()


def test_fmu_time_is_relative_to_the_start_time(fmus):
    fmu = SingleFmu(fmus["planner"], planner_parameters(), start_time=10.0)
    assert fmu.get_vector("p_ref") == pytest.approx(WAYPOINTS[0])
    fmu.step(10.0, 1.7)
    assert fmu.get_vector("p_ref") == pytest.approx(expected(1.7)[0], abs=1e-12)
    fmu.close()


def test_fmu_defaults_are_the_default_task(fmus):
    fmu = SingleFmu(fmus["planner"])
    assert fmu.get("n_waypoints") == len(DEFAULT_WAYPOINTS)
    assert fmu.get("speed") == DEFAULT_SPEED
    assert fmu.get_vector("p_ref") == pytest.approx(DEFAULT_WAYPOINTS[0])
    fmu.close()
