"""Random parameter overrides and waypoint lists: every case runs or fails with a clear error."""

import math
import re

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from phantom_cosim.app.scenario import ScenarioError, check_task, task_of, waypoint_parameters
from phantom_cosim.master.parameters import ParameterValueError, resolve_parameters
from phantom_cosim.master.results import SimulationError
from phantom_cosim.master.run import run_system
from phantom_cosim.master.ssp import load_system
from phantom_cosim.model import ROBOT_PARAMETERS

VECTORS = [f"{name}[{i}]" for name in ("q_start", "qd_start", "q_min", "q_max", "tau_max") for i in (1, 2, 3)]
GAINS = [f"{name}[{i}]" for name in ("Kp", "Ki", "Kd") for i in (1, 2, 3)]
# Every parameter of the three FMUs, plus names that do not exist.
PARAMETERS = ([f"plant.{n}" for n in list(ROBOT_PARAMETERS) + VECTORS
               + ["max_substep", "q3_minus_q2_min", "q3_minus_q2_max", "saturate_torque"]]
              + [f"controller.{n}" for n in GAINS + ["gravity_compensation", "l1", "l2", "l5", "ma", "g"]]
              + ["planner.speed", "planner.n_waypoints"]
              + [f"planner.waypoints[{i},{j}]" for i in (1, 2, 3, 4, 16) for j in (1, 2, 3)]
              + ["plant.nope", "controler.Kp[1]", "planner.waypoints[17,1]"])
values = st.one_of(
    st.floats(-1.0, 1.0), st.floats(1e-6, 1e3), st.floats(0.01, 0.5), st.floats(0.01, 0.5),
    st.sampled_from([0.0, -0.0, math.nan, math.inf, -math.inf, 1e300, -1e-300]),
    st.sampled_from(["abc", "1e-3", "true"]))
overrides = st.dictionaries(st.sampled_from(PARAMETERS), st.one_of(values, st.integers(-3, 20)), max_size=4)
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
        _, speed, robot, limits = task_of(system, resolved)
        resolved = resolve_parameters(system, waypoint_parameters(waypoints, speed, robot, limits) | case_overrides)
    check_task(system, resolved)
    return run_system(system, resolved, stop_time=0.05)


@settings(max_examples=300, deadline=20000, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(case_overrides=overrides, waypoints=waypoint_lists)
def test_random_inputs_run_or_fail_clearly(system, case_overrides, waypoints):
    try:
        result = run_case(system, case_overrides, waypoints)
    except ParameterValueError as error:
        event("refused: parameter value")
        # The message names the component and the variable of one of the overrides.
        assert any(component in str(error) and variable in str(error)
                   for component, _, variable in (name.partition(".") for name in case_overrides)) \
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


