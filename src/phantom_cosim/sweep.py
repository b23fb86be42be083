"""Many independent runs of the .ssp: parameter sweeps, executed serially or on Dask.

A case is a dict of ``component.variable`` overrides (optionally with waypoints); each case
runs in a worker process (all pythonfmu FMUs of a process share one interpreter, so a
worker runs one case at a time) and gives one row of metrics. Rows do not depend on where
or in which order the cases ran.
"""

from __future__ import annotations

import csv
import hashlib
import itertools
import json
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from .master import run_system
from .parameters import ParameterValueError, find_parameter, parameter_value, resolve_parameters
from .results import SimulationError
from .system import SystemDescriptionError, load_system
from .metrics import compute_metrics
from .scenario import ScenarioError, task_values

AXES = ("x", "y", "z")
TABLE_NAME = "sweep.csv"
CASES_NAME = "cases.json"


class SweepSpecError(ValueError):
    """A --vary specification that cannot be read."""


@dataclass(frozen=True)
class Variation:
    """Values of one parameter: explicit, a range, or a +- percentage of its default."""

    name: str
    values: tuple | None = None            # explicit list
    low: float | None = None               # range or percentage bounds (absolute or relative)
    high: float | None = None
    count: int | None = None
    relative: bool = False

    def grid(self, default: float | None) -> list:
        if self.values is not None:
            return list(self.values)
        low, high = self._bounds(default)
        return np.linspace(low, high, self.count).tolist()

    def sample(self, default: float | None, rng: np.random.Generator):
        if self.values is not None:
            return self.values[int(rng.integers(len(self.values)))]
        low, high = self._bounds(default)
        return float(rng.uniform(low, high))

    def _bounds(self, default):
        if not self.relative:
            return self.low, self.high
        if default is None or not isinstance(default, (int, float)):
            raise SweepSpecError(f"{self.name}: a percentage needs a numeric default")
        return default * (1.0 + self.low), default * (1.0 + self.high)


def parse_variation(text: str) -> Variation:
    """NAME=a,b,c | NAME=low:high:count | NAME=+-P%[:count] (count defaults to 5)."""
    name, separator, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    if not separator or "." not in name or not spec:
        raise SweepSpecError(f"{text!r}: expected COMPONENT.VARIABLE=SPEC")
    try:
        if spec.startswith("+-"):
            percent, _, count = spec[2:].partition(":")
            if not percent.endswith("%"):
                raise ValueError
            fraction = float(percent[:-1]) / 100.0
            return Variation(name, low=-fraction, high=fraction, count=int(count or 5), relative=True)
        if ":" in spec:
            parts = spec.split(":")
            low, high = float(parts[0]), float(parts[1])
            count = int(parts[2]) if len(parts) > 2 else 5
            if count < 1:
                raise ValueError
            return Variation(name, low=low, high=high, count=count)
        return Variation(name, values=tuple(_literal(v) for v in spec.split(",")))
    except ValueError:
        raise SweepSpecError(f"{text!r}: SPEC is a,b,c or low:high[:count] or +-P%[:count]") from None


def _literal(text: str):
    text = text.strip()
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    number = float(text)
    return int(number) if number.is_integer() and "." not in text and "e" not in text.lower() else number


def make_cases(ssp, variations: list[Variation], random_count: int | None = None,
               seed: int = 0) -> list[dict]:
    """The grid (cartesian product) of the variations, or ``random_count`` random draws."""
    with load_system(ssp) as system:
        values = resolve_parameters(system)
        defaults = {}
        for variation in variations:
            component, variable = find_parameter(system, variation.name)
            defaults[variation.name] = parameter_value(system, values, component.name, variable.name)
    if random_count is not None:
        rng = np.random.default_rng(seed)
        return [{v.name: v.sample(defaults[v.name], rng) for v in variations} for _ in range(random_count)]
    grids = [v.grid(defaults[v.name]) for v in variations]
    return [dict(zip((v.name for v in variations), combination)) for combination in itertools.product(*grids)]


# -- one run ------------------------------------------------------------------------------

def case_values(system, case: dict) -> dict[str, dict[str, object]]:
    """Parameter values of a case: ``component.variable`` overrides and optionally a task as
    ``waypoints`` and ``speed``."""
    case = dict(case)
    return task_values(system, case, case.pop("waypoints", None), case.pop("speed", None))


def run_case(ssp, case: dict, stop_time: float | None = None, step: float | None = None) -> dict:
    """Simulate one case; returns its row (metrics, or the error that stopped it)."""
    row: dict = {}
    try:
        with load_system(ssp) as system:
            result = run_system(system, case_values(system, case), stop_time=stop_time, step=step)
        metrics = compute_metrics(result)
        row["status"] = "ok"
        row["error"] = ""
    except SimulationError as error:
        metrics = compute_metrics(error.result)
        row["status"], row["error"] = "failed", str(error)
    except (ParameterValueError, ScenarioError, SystemDescriptionError) as error:
        metrics = None
        row["status"], row["error"] = "refused", str(error)
    row.update(flatten_metrics(metrics))
    return row


_SSP_CACHE: dict[str, str] = {}


def run_case_from_bytes(ssp_bytes: bytes, case: dict, stop_time, step) -> dict:
    """:func:`run_case` on a worker that may not see the client's files: the .ssp travels
    as bytes and is written once per worker process."""
    digest = hashlib.sha256(ssp_bytes).hexdigest()
    path = _SSP_CACHE.get(digest)
    if path is None or not os.path.exists(path):
        folder = tempfile.mkdtemp(prefix="phantom_cosim_worker_")
        path = os.path.join(folder, f"{digest[:16]}.ssp")
        with open(path, "wb") as stream:
            stream.write(ssp_bytes)
        _SSP_CACHE[digest] = path
    return run_case(path, case, stop_time, step)


METRIC_COLUMNS = (["completion_time_s", "trajectory_end_time_s"]
                  + [f"error_mean_{a}_m" for a in AXES] + [f"error_mean_abs_{a}_m" for a in AXES]
                  + [f"error_max_abs_{a}_m" for a in AXES] + [f"tau_peak_{j}_Nm" for j in (1, 2, 3)]
                  + ["tau_limit_exceeded", "joint_limit_margin_min_rad", "complete"])


def flatten_metrics(metrics: dict | None) -> dict:
    row = {name: "" for name in METRIC_COLUMNS}
    if not metrics or "error_mean_m" not in metrics:
        return row
    for key, label in (("error_mean_m", "error_mean"), ("error_mean_abs_m", "error_mean_abs"),
                       ("error_max_abs_m", "error_max_abs")):
        for axis, value in zip(AXES, metrics[key]):
            row[f"{label}_{axis}_m"] = value
    for joint, value in zip((1, 2, 3), metrics["tau_peak_abs_Nm"]):
        row[f"tau_peak_{joint}_Nm"] = value
    row["completion_time_s"] = "" if metrics["completion_time_s"] is None else metrics["completion_time_s"]
    row["trajectory_end_time_s"] = ("" if metrics["trajectory_end_time_s"] is None
                                    else metrics["trajectory_end_time_s"])
    row["tau_limit_exceeded"] = any(metrics["tau_limit_exceeded"])
    row["joint_limit_margin_min_rad"] = metrics["joint_limit_margin_min_rad"]
    row["complete"] = metrics["complete"]
    return row


# -- executing many runs ------------------------------------------------------------------

class Executor:
    """Runs cases serially in this process (workers=0) or on Dask (a LocalCluster of worker
    processes, or an existing scheduler)."""

    def __init__(self, workers: int = 0, scheduler: str | None = None):
        self.client = None
        self.cluster = None
        self._scattered: dict[Path, object] = {}  # .ssp path -> its bytes on the cluster
        if scheduler is not None or workers > 0:
            from dask.distributed import Client, LocalCluster

            if scheduler is not None:
                self.client = Client(scheduler)
            else:
                self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                            dashboard_address=None)
                self.client = Client(self.cluster)

    def map(self, ssp: Path, cases: dict[int, dict], stop_time, step) -> Iterable[tuple[int, dict]]:
        """Yield (case index, row) as runs finish."""
        if self.client is None:
            for index, case in cases.items():
                yield index, run_case(ssp, case, stop_time, step)
            return
        from dask.distributed import as_completed

        ssp = Path(ssp)
        if ssp not in self._scattered:
            self._scattered[ssp] = self.client.scatter(ssp.read_bytes(), broadcast=True)
        ssp_data = self._scattered[ssp]
        futures = {self.client.submit(run_case_from_bytes, ssp_data, case, stop_time, step, pure=False): index
                   for index, case in cases.items()}
        try:
            for future in as_completed(futures):
                yield futures[future], future.result()
        finally:
            for future in futures:
                future.cancel()

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Progress:
    """One status line on stderr: runs done, failed, elapsed and estimated time left."""

    def __init__(self, total: int, already_done: int = 0, stream=sys.stderr):
        self.total, self.done, self.failed = total, already_done, 0
        self.start, self.started_with = time.monotonic(), already_done
        self.stream = stream

    def update(self, row: dict) -> None:
        self.done += 1
        self.failed += row["status"] != "ok"
        elapsed = time.monotonic() - self.start
        rate = (self.done - self.started_with) / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else math.inf
        width = 30
        filled = int(width * self.done / self.total) if self.total else width
        bar = "#" * filled + "-" * (width - filled)
        self.stream.write(f"\r[{bar}] {self.done}/{self.total} runs, {self.failed} failed, "
                          f"{elapsed:.0f} s elapsed, {'?' if math.isinf(left) else f'{left:.0f}'} s left ")
        if self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def case_columns(cases: list[dict]) -> list[str]:
    columns = []
    for case in cases:
        for key in case:
            if key not in columns:
                columns.append(key)
    return columns


def _cell(value):
    if isinstance(value, list):
        return json.dumps(value)
    return value


def run_sweep(ssp, cases: list[dict], out_dir: Path, executor: Executor, stop_time=None, step=None,
              resume: bool = False, progress: Callable[[dict], None] | None = None) -> list[dict]:
    """Run every case; rows are appended to ``out_dir/sweep.csv`` as they finish (so an
    interrupted sweep keeps them), then the table is rewritten in case order.

    With ``resume`` the cases already in the table are not run again (their rows come back as
    read from the table, as strings); the case list must be the one the table was started with.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table, cases_file = out_dir / TABLE_NAME, out_dir / CASES_NAME
    parameter_columns = case_columns(cases)
    columns = ["run"] + parameter_columns + ["status", "error"] + METRIC_COLUMNS
    finished: dict[int, dict] = {}
    encoded_cases = json.dumps(cases, sort_keys=True)
    if resume and table.exists():
        if not cases_file.exists() or cases_file.read_text() != encoded_cases:
            raise SweepSpecError(f"{out_dir}: the sweep there was started with other cases; "
                                 "use another --out or the same --vary/--random/--seed")
        with open(table, newline="") as stream:
            for row in csv.DictReader(stream):
                finished[int(row["run"])] = row
    else:
        cases_file.write_text(encoded_cases)
        with open(table, "w", newline="") as stream:
            csv.DictWriter(stream, columns).writeheader()
    pending = {i: case for i, case in enumerate(cases) if i not in finished}
    with open(table, "a", newline="") as stream:
        writer = csv.DictWriter(stream, columns)
        for index, row in executor.map(ssp, pending, stop_time, step):
            record = {"run": index, **{k: _cell(v) for k, v in cases[index].items()}, **row}
            writer.writerow(record)
            stream.flush()
            finished[index] = record
            if progress is not None:
                progress(row)
    rows = [finished[i] for i in sorted(finished)]
    with open(table, "w", newline="") as stream:
        writer = csv.DictWriter(stream, columns)
        writer.writeheader()
        writer.writerows(rows)
    return rows


def read_table(path: Path) -> list[dict]:
    with open(path, newline="") as stream:
        return list(csv.DictReader(stream))


def write_sweep_plots(rows: list[dict], parameters: list[str], out_dir: Path) -> list[Path]:
    """For each swept parameter, the mean |error| per axis, completion time and peak torque."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    ok = [r for r in rows if r["status"] == "ok"]
    for parameter in parameters:
        try:
            x = [float(r[parameter]) for r in ok]
        except (TypeError, ValueError):
            continue  # a non-numeric parameter (a list of waypoints) has no axis
        figure, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7.5))
        for axis in AXES:
            axes[0].plot(x, [float(r[f"error_mean_abs_{axis}_m"]) * 1e3 for r in ok], "o", label=axis)
        axes[0].set_ylabel("mean |error| (mm)")
        axes[0].legend()
        axes[1].plot(x, [float(r["completion_time_s"]) if r["completion_time_s"] not in ("", None) else np.nan
                         for r in ok], "o")
        axes[1].set_ylabel("completion (s)")
        for joint in (1, 2, 3):
            axes[2].plot(x, [float(r[f"tau_peak_{joint}_Nm"]) for r in ok], "o", label=f"joint {joint}")
        axes[2].set_ylabel("peak |tau| (N.m)")
        axes[2].legend()
        axes[2].set_xlabel(parameter)
        for ax in axes:
            ax.grid(True, alpha=0.3)
        figure.suptitle(f"sweep over {parameter} ({len(ok)} runs ok, {len(rows) - len(ok)} failed)")
        figure.tight_layout()
        path = out_dir / f"sweep_{parameter.replace('[', '_').replace(']', '').replace(',', '_')}.png"
        figure.savefig(path, dpi=100)
        plt.close(figure)
        written.append(path)
    return written
