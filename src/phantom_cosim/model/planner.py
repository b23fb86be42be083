"""Line-segment trajectory of the report (section 2.5): p = p0 + v t on each segment."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

# Default task: three sides of an 8 x 5 cm rectangle 4 cm in front of the rest pose (q3 about
# 0.27 rad, where gravity loads joint 3), 0.21 m at 0.105 m/s: 2.0 s.
DEFAULT_WAYPOINTS = ((-0.04, 0.0, 0.04), (0.04, 0.0, 0.04), (0.04, 0.05, 0.04), (-0.04, 0.05, 0.04))
DEFAULT_SPEED = 0.105
# Rows of the planner FMU's waypoint table.
WAYPOINT_CAPACITY = 16
# The default experiment of the task and of every FMU: the 2.0 s trajectory and 1 s to settle,
# at the report's 1 kHz servo rate.
DEFAULT_START_TIME = 0.0
DEFAULT_STOP_TIME = 3.0
DEFAULT_STEP = 1e-3
# Hosts that add up t += h reach k h only to within round-off (2000 steps of 1 ms end at
# 1.99999999999989 s, 1.1e-13 s early): a time this close, relative to max(1 s, t), to a
# switch time or to the end time is that time, so the segment does not depend on how the host
# computes time. 1e-11 leaves that drift 100 times inside and a time 1 ns away outside.
SWITCH_TIME_TOLERANCE = 1e-11


class TrajectoryError(ValueError):
    """Waypoints or speed that do not define a trajectory."""


@dataclass(frozen=True)
class TrajectorySample:
    """Reference at one time: position (m), velocity (m/s), 1-based segment, finished flag."""

    p: np.ndarray
    v: np.ndarray
    segment: int
    done: bool


class LinePath:
    """Waypoints visited in order at a constant speed; stateless in t.

    Before t = 0 the first waypoint is held; from the end time on, the last one, with
    zero velocity. At a switch time the new segment applies.
    """

    def __init__(self, waypoints, speed: float):
        points = np.array(waypoints, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3 or len(points) < 1:
            raise TrajectoryError(f"waypoints must be an (n, 3) array with n >= 1, got shape {points.shape}")
        if not np.all(np.isfinite(points)):
            row = int(np.argwhere(~np.isfinite(points))[0][0])
            raise TrajectoryError(f"waypoint {row + 1} {points[row].tolist()} has a non-finite coordinate")
        if not (math.isfinite(speed) and speed > 0.0):
            raise TrajectoryError(f"speed = {speed!r} m/s must be a finite number > 0")
        rows = points.tolist()
        with np.errstate(invalid="ignore", divide="ignore"):  # 0 / 0 of coincident waypoints: refused below
            motions = [segment_motion(start, end, float(speed)) for start, end in zip(rows, rows[1:])]
        for i, (length, _, _) in enumerate(motions):
            if length == 0.0:
                raise TrajectoryError(f"waypoints {i + 1} and {i + 2} coincide at {rows[i]} m")
        self.waypoints = points
        self.speed = float(speed)
        self.durations = np.array([duration for _, duration, _ in motions])
        self.switch_times = np.concatenate([[0.0], np.cumsum(self.durations)])
        self.velocities = np.array([velocity for _, _, velocity in motions]).reshape(-1, 3)
        # The same numbers as Python floats: sample() runs once per step, and numpy's per-call
        # overhead on 3-vectors costs more than the arithmetic (the results are the same bits).
        self._switch_list = self.switch_times.tolist()
        self._waypoint_rows = self.waypoints.tolist()
        self._velocity_rows = self.velocities.tolist()

    @property
    def n_segments(self) -> int:
        return len(self.waypoints) - 1

    @property
    def end_time(self) -> float:
        return self._switch_list[-1]

    def snapped(self, t: float) -> float:
        """t, or the switch time (or end time) within SWITCH_TIME_TOLERANCE of it."""
        switches = self._switch_list
        i = bisect.bisect_left(switches, t)
        tolerance = SWITCH_TIME_TOLERANCE * max(1.0, abs(t))
        for j in (i - 1, i):
            if 0 <= j < len(switches) and abs(t - switches[j]) <= tolerance:
                return switches[j]
        return t

    def sample(self, t: float) -> TrajectorySample:
        """Reference position and velocity at time t (s)."""
        t = self.snapped(t)
        if self.n_segments == 0 or t >= self._switch_list[-1]:
            return TrajectorySample(self.waypoints[-1].copy(), np.zeros(3), self.n_segments, True)
        if t < 0.0:
            return TrajectorySample(self.waypoints[0].copy(), np.zeros(3), 1, False)
        i = bisect.bisect_right(self._switch_list, t) - 1
        elapsed = t - self._switch_list[i]
        start, velocity = self._waypoint_rows[i], self._velocity_rows[i]
        p = np.array(position_on_segment(start, velocity, elapsed))
        return TrajectorySample(p, np.array(velocity), i + 1, False)


# Arithmetic only, on numbers or on the C generator's symbols.
def segment_motion(start, end, speed):
    """Length (m), duration (s) and velocity (m/s, 3 numbers) of the segment start -> end."""
    dx, dy, dz = end[0] - start[0], end[1] - start[1], end[2] - start[2]
    length = np.sqrt(dx * dx + dy * dy + dz * dz)
    duration = length / speed
    return length, duration, (dx / duration, dy / duration, dz / duration)


def position_on_segment(start, velocity, elapsed):
    """The point (3 numbers) reached ``elapsed`` seconds after ``start`` at ``velocity``."""
    return (start[0] + velocity[0] * elapsed, start[1] + velocity[1] * elapsed,
            start[2] + velocity[2] * elapsed)
