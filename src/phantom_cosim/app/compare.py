"""phantom-cosim compare: result folders of `run` side by side, their metrics in one table and
their tip, error and torque in one figure.

Runs are of one task when their planners' desired paths (``p_ref`` of the planner, at every
row) are the same; runs of different tasks are refused unless asked for, with what differs.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .roles import ROLE_CONNECTORS

PATH_TOLERANCE = 1e-9  # m: desired paths closer than this are one task


class CompareError(ValueError):
    """Folders that cannot be compared, and why."""


@dataclass
class Run:
    folder: Path
    metrics: dict
    time: np.ndarray
    columns: dict[str, np.ndarray]

    def vector(self, role: str, name: str) -> np.ndarray:
        """``name[1..3]`` of the component that has the role's connectors."""
        inputs, outputs = ROLE_CONNECTORS[role]
        for prefix in {column.rpartition(".")[0] for column in self.columns}:
            owned = {column.rpartition(".")[2] for column in self.columns if column.startswith(prefix + ".")}
            if outputs <= owned:
                return np.column_stack([self.columns[f"{prefix}.{name}[{i}]"] for i in (1, 2, 3)])
        raise CompareError(f"{self.folder}/results.csv has no {role} (no columns {', '.join(sorted(outputs))})")


def read_run(folder: Path) -> Run:
    folder = Path(folder)
    try:
        metrics = json.loads((folder / "metrics.json").read_text())
        with open(folder / "results.csv", newline="") as stream:
            header = next(csv.reader(stream))
        data = np.loadtxt(folder / "results.csv", delimiter=",", skiprows=1, ndmin=2)
    except FileNotFoundError as error:
        raise CompareError(f"{folder} is not the folder of a run: {Path(error.filename).name} is missing") from None
    except (ValueError, StopIteration, OSError) as error:
        raise CompareError(f"{folder}: its results cannot be read ({error})") from None
    return Run(folder, metrics, data[:, 0], {name: data[:, i] for i, name in enumerate(header) if i})


def task_difference(first: Run, other: Run) -> str | None:
    """What makes ``other`` a run of another task than ``first``, or None: another duration, or
    desired paths that differ at the times both recorded (runs may record at other intervals)."""
    if abs(first.time[-1] - other.time[-1]) > 1e-9 or abs(first.time[0] - other.time[0]) > 1e-9:
        return (f"{other.folder} runs from t = {other.time[0]:g} to {other.time[-1]:g} s, {first.folder} from "
                f"{first.time[0]:g} to {first.time[-1]:g} s")
    common, mine, theirs = np.intersect1d(np.round(first.time, 9), np.round(other.time, 9), return_indices=True)
    if not len(common):
        return f"{first.folder} and {other.folder} recorded at no common time"
    gap = np.abs(first.vector("planner", "p_ref")[mine] - other.vector("planner", "p_ref")[theirs]).max(axis=1)
    if gap.max() > PATH_TOLERANCE:
        at = int(np.argmax(gap > PATH_TOLERANCE))
        return (f"the desired paths of {first.folder} and {other.folder} differ by up to {gap.max() * 1e3:.3g} mm, "
                f"from t = {common[at]:g} s on")
    return None


# (label, metrics key, index into its list or None, scale to the label's unit)
ROWS = [("completion (s)", "completion_time_s", None, 1.0)] + [
    (f"mean error {axis} (mm)", "error_mean_m", i, 1e3) for i, axis in enumerate("xyz")] + [
    (f"mean |error| {axis} (mm)", "error_mean_abs_m", i, 1e3) for i, axis in enumerate("xyz")] + [
    (f"max |error| {axis} (mm)", "error_max_abs_m", i, 1e3) for i, axis in enumerate("xyz")] + [
    (f"peak |tau| {j + 1} (N.m)", "tau_peak_abs_Nm", j, 1.0) for j in range(3)] + [
    ("joint-limit margin (rad)", "joint_limit_margin_min_rad", None, 1.0)]


def metric_table(runs: list[Run]) -> tuple[str, list[dict]]:
    """The table (text) and its rows: each run's value, and each later run's minus the first's."""
    rows = []
    for label, key, index, scale in ROWS:
        values = []
        for run in runs:
            value = run.metrics.get(key)
            value = value[index] if index is not None and value is not None else value
            values.append(None if value is None else float(value) * scale)
        rows.append({"metric": label, "values": values,
                     "minus_first": [None if v is None or values[0] is None else v - values[0] for v in values[1:]]})
    names = [run.folder.name or str(run.folder) for run in runs]
    header = ["metric", *names, *[f"{name} - {names[0]}" for name in names[1:]]]
    width = max(12, *(len(h) for h in header[1:]))
    lines = [f"{header[0]:26}" + "".join(f"{h:>{width + 2}}" for h in header[1:])]
    for row in rows:
        missing = "not reached" if row["metric"].startswith("completion") else "-"
        cells = [(missing if v is None else f"{v:.4f}") for v in row["values"] + row["minus_first"]]
        lines.append(f"{row['metric']:26}" + "".join(f"{c:>{width + 2}}" for c in cells))
    return "\n".join(lines), rows


def compare_runs(folders: list[Path], out_dir: Path, any_task: bool = False) -> tuple[str, list[Path]]:
    """Read the runs, refuse runs of different tasks unless ``any_task``, write compare.json and
    compare.png; returns the table and the files written."""
    runs = [read_run(folder) for folder in folders]
    differences = [d for d in (task_difference(runs[0], run) for run in runs[1:]) if d]
    if differences and not any_task:
        raise CompareError("; ".join(differences) + ": runs of different tasks (compare them anyway with --any-task)")
    table, rows = metric_table(runs)
    from ..outputs import write_atomically

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_atomically(out_dir / "compare.json", json.dumps(
        {"runs": [str(run.folder) for run in runs], "same_task": not differences, "metrics": rows}, indent=2) + "\n")
    return table, [out_dir / "compare.json", _figure(runs, out_dir)]


def _figure(runs: list[Run], out_dir: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..outputs import save_figure

    figure, axes = plt.subplots(3, 3, sharex=True, figsize=(12, 8))
    styles = ["-", "--", ":", "-."]
    for k, run in enumerate(runs):
        tip, desired, torque = run.vector("plant", "p"), run.vector("planner", "p_ref"), run.vector("controller", "tau")
        style = {"linestyle": styles[k % len(styles)], "color": f"C{k}", "label": run.folder.name or str(run.folder)}
        for i, axis in enumerate("xyz"):
            axes[0, i].plot(run.time, tip[:, i] * 1e3, **style)
            axes[1, i].plot(run.time, (desired - tip)[:, i] * 1e3, **style)
            axes[2, i].plot(run.time, torque[:, i], **style)
    for i, axis in enumerate("xyz"):
        axes[0, i].set_title(f"tip {axis}{', up' if axis == 'y' else ''}")
        axes[1, i].set_title(f"error {axis} (p_ref - p)")
        axes[2, i].set_title(f"torque, joint {i + 1}")
        axes[2, i].set_xlabel("time (s)")
    for ax, label in zip(axes[:, 0], ("tip (mm)", "error (mm)", "tau (N.m)")):
        ax.set_ylabel(label)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="upper center", ncols=len(labels), fontsize="small")
    figure.tight_layout(rect=(0, 0, 1, 0.96))
    path = save_figure(figure, out_dir / "compare.png", dpi=100)
    plt.close(figure)
    return path
