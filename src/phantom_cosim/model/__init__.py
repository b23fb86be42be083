"""Pure model code of the PHANToM co-simulation (numpy only, no FMI).

Every submodule is imported here on purpose: all pythonfmu FMUs of a process share one
interpreter, so the first FMU to load must bring the whole package into ``sys.modules``
while its unzip folder still exists.
"""

from . import integrator, parameters, pid, planner, robot  # noqa: F401
from .integrator import MIN_SUBSTEP, TooManySubsteps, integrate_held_torque, substep_count
from .parameters import (
                         CONTINUOUS_TORQUE,
                         ROBOT_PARAMETERS,
                         JointLimits,
                         ParameterError,
                         RobotParameters,
                         allowed_range,
                         check_value,
)
from .pid import REPORT_KD, REPORT_KI, REPORT_KP, CartesianPidLaw
from .planner import (
                         DEFAULT_SPEED,
                         DEFAULT_START_TIME,
                         DEFAULT_STEP,
                         DEFAULT_STOP_TIME,
                         DEFAULT_WAYPOINTS,
                         SWITCH_TIME_TOLERANCE,
                         WAYPOINT_CAPACITY,
                         LinePath,
                         TrajectoryError,
                         TrajectorySample,
)
from .robot import PhantomRobot, UnreachableError

__all__ = [
    "PhantomRobot", "MIN_SUBSTEP", "TooManySubsteps", "integrate_held_torque", "substep_count", "UnreachableError",
    "CONTINUOUS_TORQUE", "ROBOT_PARAMETERS", "JointLimits", "ParameterError", "RobotParameters",
    "allowed_range", "check_value", "REPORT_KD", "REPORT_KI", "REPORT_KP", "CartesianPidLaw",
    "DEFAULT_SPEED", "DEFAULT_START_TIME", "DEFAULT_STEP", "DEFAULT_STOP_TIME", "DEFAULT_WAYPOINTS",
    "SWITCH_TIME_TOLERANCE", "WAYPOINT_CAPACITY", "LinePath", "TrajectoryError", "TrajectorySample",
]
