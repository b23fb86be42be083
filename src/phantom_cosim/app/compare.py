"""phantom-cosim compare: result folders of `run` side by side, their metrics in one table and
their tip, error and torque in one figure.

Runs are of one task when their planners' desired paths (``p_ref`` of the planner, at every
row) are the same; runs of different tasks, and runs that stopped before their end, are refused
unless asked for, with what differs.
"""

from __future__ import annotations

import csv
import json
import stat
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

    @property
    def complete(self) -> bool:
        """False when the run stopped before its end (interrupted or failed); a metrics.json
        without the key counts as complete."""
        return self.metrics.get("complete", True)

    def vector(self, role: str, name: str) -> np.ndarray:
        """``name[1..3]`` of the component that has the role's connectors."""
        inputs, outputs = ROLE_CONNECTORS[role]
        for prefix in {column.rpartition(".")[0] for column in self.columns}:
            owned = {column.rpartition(".")[2] for column in self.columns if column.startswith(prefix + ".")}
            if outputs <= owned:
                return np.column_stack([self.columns[f"{prefix}.{name}[{i}]"] for i in (1, 2, 3)])
        raise CompareError(f"{shown(self.folder)}/results.csv has no {role} (no columns {', '.join(sorted(outputs))})")


def shown(folder: Path) -> str:
    """A folder's name as messages and the table show it: on one line, quoted when it holds a
    character that would not print as itself (a newline would cut a line of the table)."""
    text = str(folder)
    return text if text.isprintable() else repr(text)


def _regular_file(folder: Path, name: str) -> Path:
    """``folder/name``, refused unless it is a regular file: a FIFO or a device would block or
    never end when read."""
    path = folder / name
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise CompareError(f"{shown(folder)} is not the folder of a run: {name} is missing") from None
    except OSError as error:
        raise CompareError(f"{shown(folder)}: {name} cannot be read ({error.strerror})") from None
    if not stat.S_ISREG(mode):
        raise CompareError(f"{shown(folder)}: {name} is not a regular file")
    return path


def read_run(folder: Path) -> Run:
    folder = Path(folder)
    metrics_file, results_file = _regular_file(folder, "metrics.json"), _regular_file(folder, "results.csv")
    try:
        metrics = json.loads(metrics_file.read_text())
    except (ValueError, OSError) as error:
        raise CompareError(f"{shown(folder)}/metrics.json cannot be read as JSON ({error})") from None
    _check_metrics(folder, metrics)
    try:
        with open(results_file, newline="") as stream:
            rows = csv.reader(stream)
            header, first_row = next(rows, None), next(rows, None)
        data = None if first_row is None else np.loadtxt(results_file, delimiter=",", skiprows=1, ndmin=2)
    except (ValueError, OSError) as error:
        raise CompareError(f"{shown(folder)}/results.csv cannot be read ({error})") from None
    if data is None:
        raise CompareError(f"{shown(folder)}/results.csv has no rows" + (", only its header" if header else
                                                                         ": it is empty"))
    if data.shape[1] != len(header):
        raise CompareError(f"{shown(folder)}/results.csv has {data.shape[1]} columns of values and "
                           f"{len(header)} names in its header")
    return Run(folder, metrics, data[:, 0], {name: data[:, i] for i, name in enumerate(header) if i})


def task_difference(first: Run, other: Run) -> str | None:
    """What makes ``other`` a run of another task than ``first``, or None: another duration (of
    runs that both finished), or desired paths that differ at the times both recorded (runs may
    record at other intervals)."""
    finished = first.complete and other.complete
    if (finished and abs(first.time[-1] - other.time[-1]) > 1e-9) or abs(first.time[0] - other.time[0]) > 1e-9:
        return (f"{shown(other.folder)} runs from t = {other.time[0]:g} to {other.time[-1]:g} s, "
                f"{shown(first.folder)} from {first.time[0]:g} to {first.time[-1]:g} s")
    common, mine, theirs = np.intersect1d(np.round(first.time, 9), np.round(other.time, 9), return_indices=True)
    if not len(common):
        return f"{shown(first.folder)} and {shown(other.folder)} recorded at no common time"
    gap = np.abs(first.vector("planner", "p_ref")[mine] - other.vector("planner", "p_ref")[theirs]).max(axis=1)
    if gap.max() > PATH_TOLERANCE:
        at = int(np.argmax(gap > PATH_TOLERANCE))
        return (f"the desired paths of {shown(first.folder)} and {shown(other.folder)} differ by up to "
                f"{gap.max() * 1e3:.3g} mm, from t = {common[at]:g} s on")
    return None


def incompleteness(run: Run) -> str:
    """That ``run`` stopped before its end, why, and what its metrics cover."""
    error = run.metrics.get("error")
    reason = error.splitlines()[0] if isinstance(error, str) and error.strip() else "it did not finish"
    return (f"{shown(run.folder)} is an incomplete run ({reason}): its metrics cover t = {run.time[0]:g} to "
            f"{run.time[-1]:g} s only")


# (label, metrics key, index into its list or None, scale to the label's unit)
ROWS = [("completion (s)", "completion_time_s", None, 1.0)] + [
    (f"mean error {axis} (mm)", "error_mean_m", i, 1e3) for i, axis in enumerate("xyz")] + [
    (f"mean |error| {axis} (mm)", "error_mean_abs_m", i, 1e3) for i, axis in enumerate("xyz")] + [
    (f"max |error| {axis} (mm)", "error_max_abs_m", i, 1e3) for i, axis in enumerate("xyz")] + [
    (f"peak |tau| {j + 1} (N.m)", "tau_peak_abs_Nm", j, 1.0) for j in range(3)] + [
    ("joint-limit margin (rad)", "joint_limit_margin_min_rad", None, 1.0)]


# Metrics whose null means the run never got there (a metric a run lacks is shown as -).
REACHED = {"completion_time_s"}
# The JSON types by the names a message gives them.
JSON_KINDS = {dict: "an object", list: "a list", str: "a string", bool: "a boolean", int: "a number",
              float: "a number", type(None): "null"}


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_metrics(folder: Path, metrics) -> None:
    """Refuse a metrics.json that is not the object `run` writes, or whose metrics of the table
    are not numbers (a list of them for the per-axis ones), naming the metric and its value."""
    where = f"{shown(folder)}/metrics.json"
    if not isinstance(metrics, dict):
        raise CompareError(f"{where} holds {JSON_KINDS[type(metrics)]}, not the object of metrics `run` writes")
    if not isinstance(metrics.get("complete", False), bool):
        raise CompareError(f"{where}: complete is {json.dumps(metrics['complete'])[:40]}, not true or false")
    sizes = {}
    for _, key, index, _ in ROWS:
        sizes[key] = None if index is None else max(index + 1, sizes.get(key) or 0)
    for key, size in sizes.items():
        value = metrics.get(key)
        if value is None or (_is_number(value) if size is None else
                             isinstance(value, list) and len(value) == size and all(map(_is_number, value))):
            continue
        expected = "a number" if size is None else f"a list of {size} numbers"
        raise CompareError(f"{where}: {key} is {json.dumps(value)[:40]}, not {expected} (or null)")


def metric_table(runs: list[Run]) -> tuple[str, list[dict]]:
    """The table (text) and its rows: each run's value, and each later run's minus the first's."""
    rows, cells = [], []
    for label, key, index, scale in ROWS:
        values = []
        for run in runs:
            value = run.metrics.get(key)
            value = value[index] if index is not None and value is not None else value
            values.append(None if value is None else float(value) * scale)
        minus_first = [None if v is None or values[0] is None else v - values[0] for v in values[1:]]
        rows.append({"metric": label, "values": values, "minus_first": minus_first})
        shown_values = [f"{v:.4f}" if v is not None else "not reached" if key in REACHED and key in run.metrics
                        else "-" for v, run in zip(values, runs)]
        cells.append(shown_values + ["-" if d is None else f"{d:.4f}" for d in minus_first])
    names = [shown(run.folder.name or run.folder) for run in runs]
    header = ["metric", *names, *[f"{name} - {names[0]}" for name in names[1:]]]
    width = max(12, *(len(h) for h in header[1:]))
    lines = [f"{header[0]:26}" + "".join(f"{h:>{width + 2}}" for h in header[1:])]
    for row, texts in zip(rows, cells):
        lines.append(f"{row['metric']:26}" + "".join(f"{text:>{width + 2}}" for text in texts))
    return "\n".join(lines), rows


def compare_runs(folders: list[Path], out_dir: Path, any_task: bool = False) -> tuple[str, list[Path]]:
    """Read the runs, refuse runs of different tasks unless ``any_task``, write compare.json and
    compare.png; returns the table and the files written."""
    runs = [read_run(folder) for folder in folders]
    incomplete = [run for run in runs if not run.complete]
    differences = [d for d in (task_difference(runs[0], run) for run in runs[1:]) if d]
    if (incomplete or differences) and not any_task:
        raise CompareError("; ".join([*map(incompleteness, incomplete), *differences])
                           + (": runs of different tasks" if differences else "")
                           + " (compare them anyway with --any-task)")
    table, rows = metric_table(runs)
    from ..outputs import write_atomically

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_atomically(out_dir / "compare.json", json.dumps(
        {"runs": [str(run.folder) for run in runs], "same_task": not differences,
         "incomplete": [str(run.folder) for run in incomplete], "metrics": rows}, indent=2) + "\n")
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
        style = {"linestyle": styles[k % len(styles)], "color": f"C{k}", "label": shown(run.folder.name or run.folder)}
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
