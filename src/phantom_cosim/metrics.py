"""Task metrics of a closed-loop run: completion time, tracking error, torque, limit margin."""

from __future__ import annotations

import numpy as np

from .model import CONTINUOUS_TORQUE, JointLimits
from .parameters import joint_limits, parameter_vector

DEFAULT_COMPLETION_TOLERANCE = 2e-3  # m: the tip counts as arrived within 2 mm of the last waypoint


def plant_limits(result) -> tuple[JointLimits, np.ndarray]:
    """The joint and torque limits the plant ran with (its defaults when not recorded)."""
    plant = result.parameters.get("plant", {})
    if "q_min[1]" not in plant:
        return JointLimits(), np.array(CONTINUOUS_TORQUE)
    return joint_limits(plant), parameter_vector(plant, "tau_max")


def compute_metrics(result, completion_tolerance: float = DEFAULT_COMPLETION_TOLERANCE) -> dict:
    """Metrics of a master result (complete or partial), as plain JSON-ready values.

    The trajectory lasts until the planner reports ``done``; errors e = p_ref - p are averaged
    over it. The task completes at the first time the planner is done and after which the tip
    stays within ``completion_tolerance`` of the last waypoint. Limits are the plant's own
    parameters (its defaults for a plant that has none).
    """
    time = result.time
    metrics = {"complete": result.complete, "error": result.error, "warnings": list(result.log),
               "rows": int(len(time)),
               "end_time_s": float(time[-1]) if len(time) else None,
               "completion_tolerance_m": completion_tolerance}
    if not len(time):
        return metrics
    p_ref, p = result.vector("planner.p_ref"), result.vector("plant.p")
    done = result["planner.done"] > 0.5
    trajectory_end = float(time[np.argmax(done)]) if done.any() else None
    during = time <= trajectory_end if trajectory_end is not None else np.ones(len(time), bool)
    error = (p_ref - p)[during]

    completion = None
    if trajectory_end is not None:
        away = np.linalg.norm(p - p_ref[-1], axis=1) > completion_tolerance
        outside = np.flatnonzero(away | ~done)
        first_inside = outside[-1] + 1 if len(outside) else 0
        if first_inside < len(time):
            completion = float(time[first_inside])
    limits, tau_max = plant_limits(result)
    q = result.vector("plant.q")
    margins = np.array([limits.margin(qi) for qi in q])
    tau_peak = np.abs(result.vector("controller.tau")).max(axis=0)
    metrics.update({
        "trajectory_end_time_s": trajectory_end,
        "completion_time_s": completion,
        "error_mean_m": error.mean(axis=0).tolist(),
        "error_mean_abs_m": np.abs(error).mean(axis=0).tolist(),
        "error_max_abs_m": np.abs(error).max(axis=0).tolist(),
        "tau_peak_abs_Nm": tau_peak.tolist(),
        "tau_limit_Nm": tau_max.tolist(),
        "tau_limit_exceeded": (tau_peak > tau_max).tolist(),
        "joint_limit_margin_min_rad": float(margins.min()),
        "joint_limit_margin_min_time_s": float(time[np.argmin(margins)]),
        "joint_limits_left": bool(margins.min() < 0.0),
    })
    return metrics


def _time_or_not_reached(seconds: float | None) -> str:
    return "not reached" if seconds is None else f"{seconds:.3f} s"


def summary_table(metrics: dict) -> str:
    """A short terminal table of the metrics."""
    lines = []
    status = "complete" if metrics["complete"] else f"INCOMPLETE: {metrics['error']}"
    end = metrics["end_time_s"]
    lines.append(f"run: {status}, {metrics['rows']} rows" + ("" if end is None else f" to t = {end:.6g} s"))
    if "error_mean_m" not in metrics:
        return "\n".join(lines)
    lines.append(f"trajectory end: {_time_or_not_reached(metrics['trajectory_end_time_s'])}; task completion "
                 f"(within {metrics['completion_tolerance_m'] * 1e3:g} mm): "
                 f"{_time_or_not_reached(metrics['completion_time_s'])}")
    lines.append(f"{'':<22}{'x / joint 1':>13}{'y / joint 2':>13}{'z / joint 3':>13}")
    for label, key, scale in (("mean error (mm)", "error_mean_m", 1e3),
                              ("mean |error| (mm)", "error_mean_abs_m", 1e3),
                              ("max |error| (mm)", "error_max_abs_m", 1e3),
                              ("peak |tau| (N.m)", "tau_peak_abs_Nm", 1.0)):
        lines.append(f"{label:<22}" + "".join(f"{v * scale:>13.4f}" for v in metrics[key]))
    lines.append(f"{'torque limit (N.m)':<22}" + "".join(f"{v:>13.4f}" for v in metrics["tau_limit_Nm"]))
    if any(metrics["tau_limit_exceeded"]):
        joints = [str(i + 1) for i, over in enumerate(metrics["tau_limit_exceeded"]) if over]
        lines.append(f"TORQUE LIMIT EXCEEDED on joint {', '.join(joints)}")
    margin = metrics["joint_limit_margin_min_rad"]
    lines.append(f"smallest joint-limit margin: {margin:.4f} rad at t = "
                 f"{metrics['joint_limit_margin_min_time_s']:.3f} s"
                 + ("  JOINT LIMITS LEFT" if metrics["joint_limits_left"] else ""))
    paced = metrics.get("real_time")
    if paced is not None:
        lines.append(f"real time x{paced['factor']:g}: {paced['steps_late']} of {paced['steps']} steps late "
                     f"(worst by {paced['worst_lateness_s'] * 1e6:.0f} us); step start jitter p50 "
                     f"{paced['start_jitter_p50_s'] * 1e6:.1f} us, p99 {paced['start_jitter_p99_s'] * 1e6:.1f} us")
    return "\n".join(lines)
