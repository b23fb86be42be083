"""Task metrics of a closed-loop run: completion time, tracking error, torque, limit margin."""

from __future__ import annotations

import numpy as np

from ..master.observers import Observer
from ..master.parameters import parameter_values, parameter_vector
from ..model import CONTINUOUS_TORQUE, JointLimits
from ..naming import element_names
from .roles import MissingRoleError, role_component, roles_of
from .task_parameters import joint_limits

DEFAULT_COMPLETION_TOLERANCE = 2e-3  # m: the tip counts as arrived within 2 mm of the last waypoint

# The one figure of a run's tracking that run, check and tune print, named and defined once: the
# per-axis "mean |error|" averaged over the axes. The tip's distance |p_ref - p| (a norm) is
# another figure, plotted by check.png, and named so wherever it appears.
TRACKING_ERROR_DEFINITION = "the mean over x, y, z of each axis's mean |p_ref - p| over the run"
TIP_DISTANCE_LABEL = "tip distance ||p_ref - p|| (mm)"


def tracking_error_m(error_mean_abs_m) -> float:
    """The tracking error (m) of a run's per-axis mean |p_ref - p|: see TRACKING_ERROR_DEFINITION."""
    return float(np.mean(error_mean_abs_m))


def plant_limits(plant: dict) -> tuple[JointLimits, np.ndarray]:
    """The joint and torque limits the plant ran with (its defaults when not recorded)."""
    if "q_min[1]" not in plant:
        return JointLimits(), np.array(CONTINUOUS_TORQUE)
    return joint_limits(plant), parameter_vector(plant, "tau_max")


class MetricsAccumulator:
    """The metrics of a run from its rows, fed in blocks as they come (bounded memory).

    The trajectory lasts until the planner first reports ``done``; errors e = p_ref - p are
    averaged over it. The task completes at the first time the planner is done and after which
    the tip stays within ``completion_tolerance`` of the last waypoint. Limits are the plant's
    own parameters (its defaults for a plant that has none).
    """

    def __init__(self, names: list[str], parameters: dict, roles: dict[str, str],
                 completion_tolerance: float = DEFAULT_COMPLETION_TOLERANCE):
        index = {name: i for i, name in enumerate(names)}
        planner, controller, plant = (role_component(roles, r) for r in ("planner", "controller", "plant"))
        self._p_ref = [index[n] for n in element_names(f"{planner}.p_ref")]
        self._p = [index[n] for n in element_names(f"{plant}.p")]
        self._q = [index[n] for n in element_names(f"{plant}.q")]
        self._tau = [index[n] for n in element_names(f"{controller}.tau")]
        self._done = index[f"{planner}.done"]
        self.tolerance = completion_tolerance
        self.limits, self.tau_max = plant_limits(parameters.get(plant, {}))
        self.rows = 0
        self.end_time: float | None = None
        self.trajectory_end: float | None = None
        self.completion: float | None = None  # candidate: the first inside row after the last outside one
        self._error_sum = np.zeros(3)
        self._error_abs_sum = np.zeros(3)
        self._error_abs_max = np.full(3, -np.inf)
        self._error_rows = 0
        self._tau_peak = np.zeros(3)
        self._margin_min = np.inf
        self._margin_min_time = None

    def add(self, block: np.ndarray) -> None:
        """Rows (time first, then the columns of ``names``) in time order."""
        if not len(block):
            return
        time = block[:, 0]
        p_ref, p = block[:, self._p_ref], block[:, self._p]
        done = block[:, self._done] > 0.5
        if self.trajectory_end is None:
            finished = np.flatnonzero(done)
            during = slice(0, finished[0] + 1) if len(finished) else slice(0, len(block))
            if len(finished):
                self.trajectory_end = float(time[finished[0]])
            error = (p_ref - p)[during]
            self._error_sum += error.sum(axis=0)
            self._error_abs_sum += np.abs(error).sum(axis=0)
            self._error_abs_max = np.maximum(self._error_abs_max, np.abs(error).max(axis=0))
            self._error_rows += len(error)
        # After done, p_ref holds the last waypoint.
        outside = np.flatnonzero((np.linalg.norm(p - p_ref, axis=1) > self.tolerance) | ~done)
        if len(outside):
            last = outside[-1]
            self.completion = float(time[last + 1]) if last + 1 < len(block) else None
        elif self.completion is None:
            self.completion = float(time[0])
        margins = self.limits.margin(block[:, self._q])
        worst = int(np.argmin(margins))
        if margins[worst] < self._margin_min:
            self._margin_min, self._margin_min_time = float(margins[worst]), float(time[worst])
        self._tau_peak = np.maximum(self._tau_peak, np.abs(block[:, self._tau]).max(axis=0))
        self.rows += len(block)
        self.end_time = float(time[-1])

    def metrics(self, complete: bool, error: str | None, log: list[str]) -> dict:
        """Plain JSON-ready values."""
        metrics = {"complete": complete, "error": error, "warnings": list(log), "rows": self.rows,
                   "end_time_s": self.end_time, "completion_tolerance_m": self.tolerance}
        if not self.rows:
            return metrics
        metrics.update({
            "trajectory_end_time_s": self.trajectory_end,
            "completion_time_s": self.completion if self.trajectory_end is not None else None,
            "error_mean_m": (self._error_sum / self._error_rows).tolist(),
            "error_mean_abs_m": (self._error_abs_sum / self._error_rows).tolist(),
            "error_max_abs_m": self._error_abs_max.tolist(),
            "tau_peak_abs_Nm": self._tau_peak.tolist(),
            "tau_limit_Nm": self.tau_max.tolist(),
            "tau_limit_exceeded": (self._tau_peak > self.tau_max).tolist(),
            "joint_limit_margin_min_rad": self._margin_min,
            "joint_limit_margin_min_time_s": self._margin_min_time,
            "joint_limits_left": bool(self._margin_min < 0.0),
        })
        return metrics


def compute_metrics(result, completion_tolerance: float = DEFAULT_COMPLETION_TOLERANCE) -> dict:
    """Metrics of a master result (complete or partial); see :class:`MetricsAccumulator`."""
    accumulator = MetricsAccumulator(result.names, result.parameters, roles_of(result.system), completion_tolerance)
    accumulator.add(result.data)
    return accumulator.metrics(result.complete, result.error, result.log)


def _time_or_not_reached(seconds: float | None) -> str:
    return "not reached" if seconds is None else f"{seconds:.3f} s"


def summary_table(metrics: dict) -> str:
    """A short terminal table of the metrics."""
    lines = []
    status = "complete" if metrics["complete"] else f"INCOMPLETE: {metrics['error']}"
    end = metrics["end_time_s"]
    recorded = metrics.get("results_rows", metrics["rows"])
    counted = (f"{metrics['rows']} rows" if recorded == metrics["rows"]
               else f"{metrics['rows']} points, {recorded} rows in results.csv")
    lines.append(f"run: {status}, {counted}" + ("" if end is None else f" to t = {end:.6g} s"))
    if "error_mean_m" not in metrics:
        if metrics.get("metrics_unavailable"):
            lines.append(f"no task metrics or plots: {metrics['metrics_unavailable']}")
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
    lines.append(f"tracking error: {tracking_error_m(metrics['error_mean_abs_m']) * 1e3:.4f} mm "
                 f"({TRACKING_ERROR_DEFINITION})")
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


class MetricsObserver(Observer):
    """Computes the metrics while a run goes, in blocks of rows, without keeping the rows."""

    live = False

    def __init__(self, completion_tolerance: float = DEFAULT_COMPLETION_TOLERANCE, block_rows: int = 4096):
        self.completion_tolerance = completion_tolerance
        self.block_rows = block_rows
        self.accumulator: MetricsAccumulator | None = None
        self.unavailable: str | None = None
        self._block = None
        self._filled = 0

    def start(self, execution):
        self.unavailable = None
        try:
            self.accumulator = MetricsAccumulator(execution.names, parameter_values(execution.system, execution.values),
                                                  roles_of(execution.system), self.completion_tolerance)
        except MissingRoleError as error:
            self.unavailable = str(error)
        self._block = np.empty((self.block_rows, len(execution.names)))
        self._rows, self._end_time = 0, None

    def record(self, t, signals):
        self._rows += 1
        self._end_time = t
        if self.unavailable is not None:
            return
        row = self._block[self._filled]
        row[0] = t
        row[1:] = signals
        self._filled += 1
        if self._filled == self.block_rows:
            self._flush()

    def _flush(self):
        if self.accumulator is not None:
            self.accumulator.add(self._block[:self._filled])
        self._filled = 0

    def finish(self, execution, error):
        self._flush()

    def metrics(self, error: str | None, log: list[str]) -> dict:
        if self.accumulator is None:
            return {"complete": error is None, "error": error, "warnings": list(log), "rows": self._rows,
                    "end_time_s": self._end_time, "metrics_unavailable": self.unavailable}
        return self.accumulator.metrics(error is None, error, log)
