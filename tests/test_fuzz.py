"""Random parameter overrides and waypoint lists: every case runs or fails with a clear error."""

import math
import re

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from phantom_cosim.master import ParameterValueError, SimulationError, load_system, resolve_parameters, run_system
from phantom_cosim.scenario import ScenarioError, check_task, task_of, waypoint_parameters

REAL_PARAMETERS = ["plant.l1", "plant.l2", "plant.ma", "plant.mbe", "plant.Iaxx", "plant.g", "plant.l5",
                   "plant.tau_max[1]", "plant.max_substep", "plant.q_max[2]", "plant.q_start[3]",
                   "controller.Kp[1]", "controller.Ki[3]", "controller.Kd[2]", "controller.l1",
                   "planner.speed", "planner.waypoints[2,1]", "planner.waypoints[3,3]"]
values = st.one_of(
    st.floats(-1.0, 1.0), st.floats(1e-6, 1e3), st.floats(0.01, 0.5), st.floats(0.01, 0.5),
    st.sampled_from([0.0, -0.0, math.nan, math.inf, -math.inf, 1e300, -1e-300]),
    st.sampled_from(["abc", "1e-3", "true"]))
overrides = st.dictionaries(
    st.one_of(st.sampled_from(REAL_PARAMETERS), st.sampled_from(["planner.n_waypoints", "plant.saturate_torque",
                                                                 "plant.nope", "controler.Kp[1]"])),
    st.one_of(values, st.integers(-3, 20)), max_size=4)
waypoint_lists = st.one_of(st.none(), st.lists(
    st.tuples(*[st.floats(-0.25, 0.25)] * 3), min_size=0, max_size=6))


@pytest.fixture(scope="module")
def system(ssp):
    with load_system(ssp) as loaded:
        yield loaded


def run_case(system, case_overrides, waypoints):
    """What `phantom-cosim run --param ... --waypoints ...` does, on a 0.05 s run."""
    resolved = resolve_parameters(system, case_overrides)
    if waypoints is not None:
        _, speed, l1, l2, limits = task_of(system, resolved)
        resolved = resolve_parameters(system, waypoint_parameters(waypoints, speed, l1, l2, limits) | case_overrides)
    check_task(system, resolved)
    return run_system(system, resolved, stop_time=0.05)


@settings(max_examples=300, deadline=20000, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case_overrides=overrides, waypoints=waypoint_lists)
def test_random_inputs_run_or_fail_clearly(system, case_overrides, waypoints):
    try:
        result = run_case(system, case_overrides, waypoints)
    except ParameterValueError as error:
        event("refused: parameter value")
        assert any(name.split(".")[0] in str(error) or name in str(error) for name in case_overrides) \
            or "step" in str(error), str(error)
    except ScenarioError as error:
        event("refused: trajectory")
        assert re.search(r"waypoint|segment|speed", str(error)), str(error)
    except SimulationError as error:
        event("failed in an FMU")
        assert re.match(r"(planner|controller|plant) at t = ", str(error)), str(error)
    else:
        event("ran")
        assert result.complete and len(result.time) == 51


