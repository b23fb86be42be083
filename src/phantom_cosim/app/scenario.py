"""A task given as waypoints: checked for reachability and turned into parameter overrides."""

from __future__ import annotations

import numpy as np

from ..master.grid import grid_point_at_or_after
from ..master.parameters import (
    ParameterValueError,
    component_parameter_values,
    parameter_values,
    parameter_vector,
    resolve_parameters,
)
from ..model import (
    ROBOT_PARAMETERS,
    WAYPOINT_CAPACITY,
    JointLimits,
    LinePath,
    ParameterError,
    PhantomRobot,
    TrajectoryError,
    UnreachableError,
)
from ..naming import element_name
from .roles import roles_of
from .task_parameters import joint_limits, robot_parameters, waypoint_table

SAMPLES_PER_SEGMENT = 50
# A run without a given stop time lasts until this long after the trajectory's end (the default
# task's 2 s and this make the SSD's 3 s).
TASK_SETTLE_TIME = 1.0


class ScenarioError(ValueError):
    """Waypoints that the planner cannot hold or the arm cannot reach."""


def parse_waypoints(text: str) -> list[tuple[float, float, float]]:
    """'x,y,z; x,y,z; ...' (m) -> list of points."""
    points = []
    for index, chunk in enumerate(text.split(";"), start=1):
        if not chunk.strip():
            continue
        parts = chunk.split(",")
        try:
            point = tuple(float(v) for v in parts)
        except ValueError:
            raise ScenarioError(f"waypoint {index} {chunk.strip()!r}: coordinates must be numbers") from None
        if len(point) != 3:
            raise ScenarioError(f"waypoint {index} {chunk.strip()!r}: expected x,y,z, got {len(point)} values")
        points.append(point)
    return points


# The last few (waypoints, robot, limits) found reachable: a sweep or tuning worker checks one
# task again and again, with only its gains changed.
_REACHABLE: dict[tuple, None] = {}
_REACHABLE_KEPT = 16


def check_reachable(waypoints, robot: PhantomRobot, limits: JointLimits = JointLimits()) -> None:
    """Raise ScenarioError unless every waypoint, and points along every segment, is reachable.

    The error names the waypoint (or segment), its coordinates and the reason.
    """
    points = np.array(waypoints, dtype=float)
    key = (points.shape, points.tobytes(), robot.params, limits)
    if key in _REACHABLE:
        return
    _check_points(points, robot, limits)
    _REACHABLE[key] = None
    while len(_REACHABLE) > _REACHABLE_KEPT:
        del _REACHABLE[next(iter(_REACHABLE))]


def _check_points(points: np.ndarray, robot: PhantomRobot, limits: JointLimits) -> None:
    for index, point in enumerate(points, start=1):
        try:
            robot.ikine(point, limits)
        except UnreachableError as error:
            raise ScenarioError(f"waypoint {index} {error}") from None
    for index in range(len(points) - 1):
        for fraction in np.linspace(0.0, 1.0, SAMPLES_PER_SEGMENT + 1)[1:-1]:
            point = points[index] + fraction * (points[index + 1] - points[index])
            try:
                robot.ikine(point, limits)
            except UnreachableError as error:
                raise ScenarioError(
                    f"segment {index + 1} (waypoint {index + 1} to {index + 2}) passes through an "
                    f"unreachable {error}") from None


def waypoint_parameters(waypoints, speed: float, robot: PhantomRobot, limits: JointLimits = JointLimits(),
                        roles: dict[str, str] | None = None) -> dict[str, object]:
    """Planner table, speed and a plant start at rest at the IK of the first waypoint, for the
    components in those roles (by default named planner and plant)."""
    planner, plant = (roles or {}).get("planner", "planner"), (roles or {}).get("plant", "plant")
    points = np.array(waypoints, dtype=float)
    if not 1 <= len(points) <= WAYPOINT_CAPACITY:
        raise ScenarioError(f"{len(points)} waypoints given; the planner holds 1 to {WAYPOINT_CAPACITY}")
    try:
        LinePath(points, speed)
    except TrajectoryError as error:
        raise ScenarioError(str(error)) from None
    check_reachable(points, robot, limits)
    q_start = robot.ikine(points[0], limits)
    overrides: dict[str, object] = {f"{planner}.n_waypoints": len(points), f"{planner}.speed": float(speed)}
    for i, point in enumerate(points):
        for j, value in enumerate(point):
            overrides[f"{planner}.{element_name('waypoints', i + 1, j + 1)}"] = float(value)
    for j in range(3):
        overrides[f"{plant}.{element_name('q_start', j + 1)}"] = float(q_start[j])
        overrides[f"{plant}.{element_name('qd_start', j + 1)}"] = 0.0
    return overrides


def task_of(system, values) -> tuple[list, float, PhantomRobot, JointLimits] | None:
    """(waypoints, speed, the plant's robot, joint limits) a run will use, if the system is this
    project's loop."""
    roles = roles_of(system)
    if "planner" not in roles or "plant" not in roles:
        return None
    planner, plant = (component_parameter_values(system, values, roles[role]) for role in ("planner", "plant"))
    if "n_waypoints" not in planner or "l1" not in plant or "q_min[1]" not in plant:
        return None
    try:
        robot = PhantomRobot(robot_parameters(plant).validated(roles["plant"]))
    except ParameterError as error:  # the FMU would refuse it too, but only once instantiated
        raise ParameterValueError(str(error)) from None
    return waypoint_table(planner), planner["speed"], robot, joint_limits(plant)


def check_task(system, values) -> None:
    """Refuse, before any FMU runs, a planner path the plant cannot reach."""
    task = task_of(system, values)
    if task is not None:
        waypoints, _, robot, limits = task
        check_reachable(waypoints, robot, limits)


def stop_time_for(system, values, requested: float | None = None, step: float | None = None) -> float:
    """``requested`` if given; else the end of the planner's trajectory plus TASK_SETTLE_TIME, on
    the grid of ``step`` (the SSD's by default: no shorter last step); else, for a system without
    a planner, the SSD's stop time."""
    if requested is not None:
        return requested
    task = task_of(system, values)
    if task is None:
        return system.stop_time
    waypoints, speed, _, _ = task
    end = system.start_time + LinePath(waypoints, speed).end_time + TASK_SETTLE_TIME
    return grid_point_at_or_after(system.start_time, end, step or system.step)


def task_values(system, overrides: dict, waypoints=None, speed: float | None = None):
    """Parameter values for a run: the .ssp's, the overrides, and a task given as waypoints
    and/or a speed. Waypoints given here are a new task: the plant starts at rest on the first
    of them (at its inverse kinematics) unless a start of its own is overridden. Nothing else
    moves the start: the plant starts where the .ssp (or the FMU) puts it, as under any other
    master (see :func:`start_off_path`). The task is checked for reachability."""
    values = resolve_parameters(system, overrides)
    task = task_of(system, values)
    if task is not None and (waypoints is not None or speed is not None):
        task_waypoints, task_speed, robot, limits = task
        implied = waypoint_parameters(task_waypoints if waypoints is None else waypoints,
                                      task_speed if speed is None else speed, robot, limits, roles_of(system))
        if waypoints is None:  # a new speed along the same path keeps the start
            planner = roles_of(system)["planner"] + "."
            implied = {name: value for name, value in implied.items() if name.startswith(planner)}
        values = resolve_parameters(system, implied | dict(overrides))
    check_task(system, values)
    return values


# A tip this far from the first waypoint at the start (m) is not on it: the inverse kinematics
# of a waypoint puts the tip back on it within about 1e-15 m.
START_TOLERANCE = 1e-9


def start_off_path(system, values) -> str | None:
    """A warning when the plant's tip starts away from the planner's first waypoint (a moved
    waypoint or arm length with the start left where it was), with the start that would be on it."""
    task = task_of(system, values)
    if task is None:
        return None
    waypoints, _, robot, limits = task
    roles = roles_of(system)
    plant = parameter_values(system, values)[roles["plant"]]
    if "q_start[1]" not in plant:
        return None
    q_start = parameter_vector(plant, "q_start")
    gap = float(np.linalg.norm(robot.fkine(q_start) - np.asarray(waypoints[0], dtype=float)))
    if gap <= START_TOLERANCE:
        return None
    on_path = robot.ikine(np.asarray(waypoints[0], dtype=float), limits)
    given = " ".join(f"--param {roles['plant']}.{element_name('q_start', i + 1)}={on_path[i]:.17g}" for i in range(3))
    return (f"the plant's tip starts {gap * 1e3:.3g} mm from the planner's first waypoint {tuple(waypoints[0])} m "
            f"({roles['plant']}.q_start = {', '.join(f'{q:.6g}' for q in q_start)} rad), so the run starts with that "
            f"error; to start on the waypoint give {given} (or bind it in the plant's parameter set)")


# Beyond these a value is almost surely in another unit (mm/s, cm): warned of, not refused. A
# PHANToM Premium 1.5's tip moves at most about 1 m/s by hand; its links are 0.215 m.
PLAUSIBLE_SPEED = 1.0  # m/s
PLAUSIBLE_LENGTH_FACTOR = 5.0  # times the published link length, either way


def implausible_task(system, values) -> list[str]:
    """Warnings for a task that will run but is almost surely mistyped: a start off the path, a
    planner speed or a link length far outside the device's range, or a start that asks the
    actuators for more than their limits (the controller's damping against the first segment's
    speed, with the arm at rest)."""
    task = task_of(system, values)
    if task is None:
        return []
    waypoints, speed, robot, _ = task
    roles = roles_of(system)
    warnings = [warning for warning in (start_off_path(system, values),) if warning]
    if speed > PLAUSIBLE_SPEED:
        warnings.append(f"{roles['planner']}.speed = {speed:g} m/s is far above what the arm moves at "
                        f"(at most about {PLAUSIBLE_SPEED:g} m/s): is it in another unit?")
    for name in ("l1", "l2"):
        length, published = getattr(robot.params, name), ROBOT_PARAMETERS[name][0]
        if not published / PLAUSIBLE_LENGTH_FACTOR <= length <= published * PLAUSIBLE_LENGTH_FACTOR:
            warnings.append(f"{roles['plant']}.{name} = {length:g} m is far from the PHANToM's {published:g} m: "
                            "is it in another unit?")
    everything = parameter_values(system, values)
    controller, plant = everything.get(roles.get("controller")), everything[roles["plant"]]
    if controller is None or "Kd[1]" not in controller or len(waypoints) < 2:
        return warnings
    start = np.array(waypoints[0], dtype=float)
    direction = np.array(waypoints[1], dtype=float) - start
    length = float(np.linalg.norm(direction))
    if length == 0.0:
        return warnings
    force = parameter_vector(controller, "Kd") * speed * direction / length
    q_start = parameter_vector(plant, "q_start")
    torque = robot.jacob0(q_start).T @ force
    limits = parameter_vector(plant, "tau_max")
    for joint in np.flatnonzero(np.abs(torque) > limits):
        warnings.append(f"at its start the task asks joint {joint + 1} for {abs(torque[joint]):.3g} N.m, above its "
                        f"limit {limits[joint]:.3g} N.m (the controller's damping against {speed:g} m/s along the "
                        "first segment): is a value in another unit?")
    return warnings
