"""A task given as waypoints: checked for reachability and turned into parameter overrides."""

from __future__ import annotations

import numpy as np

from .model import WAYPOINT_CAPACITY, JointLimits, LinePath, UnreachableError, ikine
SAMPLES_PER_SEGMENT = 50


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


def waypoint_parameters(waypoints, speed: float, l1: float, l2: float,
                        limits: JointLimits = JointLimits()) -> dict[str, object]:
    """Planner table, speed and a plant start at rest at the IK of the first waypoint.

    Every waypoint, and points along every segment, must be reachable; the error names the
    waypoint (or segment), its coordinates and the reason.
    """
    points = np.array(waypoints, dtype=float)
    if not 1 <= len(points) <= WAYPOINT_CAPACITY:
        raise ScenarioError(f"{len(points)} waypoints given; the planner holds 1 to {WAYPOINT_CAPACITY}")
    path = LinePath(points, speed)
    for index, point in enumerate(points, start=1):
        try:
            ikine(point, l1, l2, limits)
        except UnreachableError as error:
            raise ScenarioError(f"waypoint {index} {error}") from None
    for index in range(path.n_segments):
        for fraction in np.linspace(0.0, 1.0, SAMPLES_PER_SEGMENT + 1)[1:-1]:
            point = points[index] + fraction * (points[index + 1] - points[index])
            try:
                ikine(point, l1, l2, limits)
            except UnreachableError as error:
                raise ScenarioError(
                    f"segment {index + 1} (waypoint {index + 1} to {index + 2}) passes through an "
                    f"unreachable {error}") from None
    q_start = ikine(points[0], l1, l2, limits)
    overrides: dict[str, object] = {"planner.n_waypoints": len(points), "planner.speed": float(speed)}
    for i, point in enumerate(points):
        for j, value in enumerate(point):
            overrides[f"planner.waypoints[{i + 1},{j + 1}]"] = float(value)
    for j in range(3):
        overrides[f"plant.q_start[{j + 1}]"] = float(q_start[j])
        overrides[f"plant.qd_start[{j + 1}]"] = 0.0
    return overrides
