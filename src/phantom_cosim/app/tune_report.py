"""What a tuning writes: tune.json, its two figures and the summary printed at its end."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..outputs import save_figure, write_atomically
from .metrics import TRACKING_ERROR_DEFINITION
from .roles import role_vector
from .tune import GAIN_NAMES, Tuner, stop_time_of
from .tune_cost import Evaluation, joint_torques, tracking_error_mm, within_actuator_limits


def _validation_errors(ssp: Path, gains: np.ndarray, waypoints, speed: float, step):
    """Time and p_ref - p of one in-process run (for the plot)."""
    from ..master.run import run_system
    from ..master.ssp import load_system
    from .scenario import task_values

    with load_system(ssp) as system:
        values = task_values(system, dict(zip(GAIN_NAMES, map(float, gains))), waypoints, speed)
        result = run_system(system, values, stop_time=stop_time_of([waypoints], speed), step=step)
    return result.time, role_vector(result, "planner", "p_ref") - role_vector(result, "plant", "p")


def write_tuning_report(tuner: Tuner, before: Evaluation, best: Evaluation, validation, out_dir: Path,
                        search: dict | None = None) -> str:
    """tune.json, tune_progress.png and tune_validation.png in out_dir; returns a summary."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    held_out_before = tuner.evaluate(tuner.start, [validation])
    held_out_after = tuner.evaluate(best.gains, [validation])
    report = {
        "cost": "mean over axes of the mean |p_ref - p| over the trajectory (mm) + 0.25 * mean over axes "
                "of the max |p_ref - p| (mm) + 100 * sum of max(0, peak|tau|/(0.85 tau_max) - 1) + 100 if "
                "failed, incomplete or outside the joint limits",
        "start_gains": dict(zip(GAIN_NAMES, tuner.start.tolist())),
        "tuned_gains": dict(zip(GAIN_NAMES, best.gains.tolist())),
        "search": {**(search or {"method": "nelder-mead"}), "stopped_by": tuner.stop_reason},
        "tuned_gains_at_bounds": tuner.bound_reached(best.gains),
        "evaluations": len(tuner.evaluations),
        "tuning_trajectories": [[list(p) for p in w] for w in tuner.trajectories],
        "validation_trajectory": [list(p) for p in validation],
        "speed_m_s": tuner.speed,
        "tuning": {"start_cost": before.cost, "tuned_cost": best.cost,
                   "start_rows": before.rows, "tuned_rows": best.rows},
        "tracking_error": TRACKING_ERROR_DEFINITION,
        "validation": {"start_cost": held_out_before.cost, "tuned_cost": held_out_after.cost,
                       "start_tracking_error_mm": tracking_error_mm(held_out_before.rows[0]),
                       "tuned_tracking_error_mm": tracking_error_mm(held_out_after.rows[0]),
                       "tuned_within_actuator_limits": within_actuator_limits(held_out_after.rows[0]),
                       "start_row": held_out_before.rows[0], "tuned_row": held_out_after.rows[0]},
    }
    write_atomically(out_dir / "tune.json", json.dumps(report, indent=2) + "\n")

    figure, ax = plt.subplots(figsize=(7, 3.5))
    costs = [e.cost for e in tuner.evaluations]
    ax.semilogy(range(1, len(costs) + 1), costs, ".", label="evaluation")
    ax.semilogy(range(1, len(costs) + 1), np.minimum.accumulate(costs), "-", label="best so far")
    ax.axhline(before.cost, color="gray", linestyle="--", label="start (the system's gains)")
    ax.set_xlabel("evaluation")
    ax.set_ylabel("cost (mm; +100 per penalty)")
    method = {"nelder-mead": "Nelder-Mead", "cmaes": "CMA-ES"}[(search or {}).get("method", "nelder-mead")]
    ax.set_title(f"Gain tuning: cost of each evaluation ({method})")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    figure.tight_layout()
    save_figure(figure, out_dir / "tune_progress.png", dpi=100)
    plt.close(figure)

    figure, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7))
    for label, gains, style in (("the system's gains", tuner.start, "--"), ("tuned gains", best.gains, "-")):
        time, error = _validation_errors(tuner.ssp, gains, validation, tuner.speed, tuner.step)
        for i, ax in enumerate(axes):
            ax.plot(time, error[:, i] * 1e3, style, label=label)
    for ax, axis in zip(axes, "xyz"):
        ax.set_ylabel(f"e{axis} (mm)")
        ax.grid(True, alpha=0.3)
    for ax in axes:
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time (s)")
    figure.suptitle("Held-out trajectory: desired minus actual tip position")
    figure.tight_layout()
    save_figure(figure, out_dir / "tune_validation.png", dpi=100)
    plt.close(figure)

    at_bounds = tuner.bound_reached(best.gains)
    lines = [f"search stopped by {tuner.stop_reason}",
             f"{'gain':<22}{'start':>10}{'tuned':>12}"]
    for name, old, new in zip(GAIN_NAMES, tuner.start, best.gains):
        bound = f"  at its {at_bounds[name]}" if name in at_bounds else ""
        lines.append(f"{name:<22}{old:>10.4g}{new:>12.4g}{bound}")
    if best is before or np.array_equal(best.gains, tuner.start):
        lines.append("no evaluation did better than the start: the tuned gains are the system's")
    varied = f" and {len(tuner.variations)} variations" if len(tuner.variations) > 1 else ""
    lines.append(f"cost on the tuning trajectories{varied}: {before.cost:.4f} -> {best.cost:.4f}")
    old, new = (tracking_error_mm(e.rows[0]) for e in (held_out_before, held_out_after))
    torques = joint_torques(held_out_after.rows[0])
    peaks, limits = (", ".join(f"{torque[k]:.3f}" for torque in torques) for k in (0, 1))
    lines.append(f"held-out trajectory: tracking error {old:.4f} mm -> {new:.4f} mm ({_change(old, new)}); "
                 f"peak |tau| {peaks} N.m, limits {limits} N.m"
                 + ("" if within_actuator_limits(held_out_after.rows[0]) else "  OVER THE LIMITS"))
    lines.append(f"(tracking error: {TRACKING_ERROR_DEFINITION})")
    lines.append(f"results in {out_dir}/: tune.json, tune_progress.png, tune_validation.png")
    return "\n".join(lines)


def _change(old: float, new: float) -> str:
    """'11.1x lower', or 'higher by 1.0 %' when the tuned gains did worse."""
    if new < old:
        return f"{old / new:.1f}x lower"
    return f"higher by {100 * (new - old) / old:.1f} %" if new > old else "unchanged"
