"""The cost of a gain set in tuning, from the metrics rows of its runs.

Cost of a gain set (lower is better), averaged over the tuning trajectories:

    J = mean over x, y, z of the mean |p_ref - p| over the trajectory, in mm
        + 0.25 * mean over x, y, z of the max |p_ref - p|, in mm        (overshoot)
        + 100 * sum over joints of max(0, peak |tau| / (0.85 tau_max) - 1) (actuator limits)
        + 100 if the run failed, never completed, or left the joint limits (unstable loop)

where tau_max is each run's own (the plant's parameter set, or a variation of it).

The torque term keeps 15 % headroom below the actuator limits on the tuning trajectories:
without it the search drives the peaks onto the limits there and past them on trajectories
it has not seen (corners at other angles ask for other torques).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .metrics import tracking_error_m

PENALTY = 100.0
TORQUE_HEADROOM = 0.85  # tune against 85 % of the actuator limits
PEAK_WEIGHT = 0.25      # a little weight on the worst error, against overshoot


@dataclass
class Evaluation:
    """A gain set, its cost and the metrics rows of the runs it is the mean over."""

    gains: np.ndarray
    cost: float
    rows: list[dict] = field(default_factory=list)


def trajectory_cost(row: dict) -> float:
    """J of one run's metrics row (see the module docstring)."""
    if row["status"] != "ok" or row["completion_time_s"] in ("", None) or row["joint_limit_margin_min_rad"] < 0:
        return PENALTY + tracking_error_mm(row)
    worst = float(np.mean([float(row[f"error_max_abs_{a}_m"]) for a in ("x", "y", "z")])) * 1e3
    excess = sum(max(0.0, peak / (TORQUE_HEADROOM * limit) - 1.0) for peak, limit in joint_torques(row))
    return tracking_error_mm(row) + PEAK_WEIGHT * worst + PENALTY * excess


def joint_torques(row: dict) -> list[tuple[float, float]]:
    """(peak |tau|, the run's limit) of each joint (N.m)."""
    return [(float(row[f"tau_peak_{joint}_Nm"]), float(row[f"tau_limit_{joint}_Nm"])) for joint in (1, 2, 3)]


def within_actuator_limits(row: dict) -> bool:
    return row["status"] == "ok" and all(peak <= limit for peak, limit in joint_torques(row))


def tracking_error_mm(row: dict) -> float:
    """The tracking error of a run's row (mm; metrics.TRACKING_ERROR_DEFINITION), PENALTY if it has none."""
    values = [row.get(f"error_mean_abs_{a}_m", "") for a in ("x", "y", "z")]
    if any(v in ("", None) for v in values):
        return PENALTY
    return tracking_error_m([float(v) for v in values]) * 1e3
