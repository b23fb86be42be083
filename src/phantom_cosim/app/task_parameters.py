"""The PHANToM task's parameters read from one component's values (a dict from
:func:`phantom_cosim.master.parameters.parameter_values`)."""

from __future__ import annotations

from ..master.parameters import parameter_vector
from ..model import ROBOT_PARAMETERS, JointLimits, RobotParameters
from ..naming import element_name


def waypoint_table(planner: dict) -> list[list[float]]:
    """The planner's first n_waypoints rows of waypoints[i,j]."""
    return [[planner[element_name("waypoints", i + 1, j + 1)] for j in range(3)]
            for i in range(planner["n_waypoints"])]


def joint_limits(plant: dict) -> JointLimits:
    """The plant's joint-limit parameters as JointLimits."""
    return JointLimits(tuple(parameter_vector(plant, "q_min")), tuple(parameter_vector(plant, "q_max")),
                       plant["q3_minus_q2_min"], plant["q3_minus_q2_max"])


def robot_parameters(component: dict) -> RobotParameters:
    """The robot constants a component has (the others at their published values)."""
    return RobotParameters(**{name: component[name] for name in ROBOT_PARAMETERS if name in component})
