"""Parameter sweeps: a grid or a random sample of cases, a resumable table, plots.

Each case is one run of :mod:`phantom_cosim.app.runs`; its row goes into ``sweep.csv`` as soon as it
finishes, in any order, serially or on Dask.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ..master.parameters import find_parameter, parameter_value, resolve_parameters
from ..master.ssp import load_system
from ..outputs import append_whole, save_figure, write_atomically
from .roles import require_roles
from .runs import AXES, METRIC_COLUMNS, STATUSES, Executor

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
            return Variation(name, low=-fraction, high=fraction, count=_count(count or "5"), relative=True)
        if ":" in spec:
            parts = spec.split(":")
            if len(parts) > 3:
                raise ValueError
            low, high = float(parts[0]), float(parts[1])
            return Variation(name, low=low, high=high, count=_count(parts[2] if len(parts) > 2 else "5"))
        return Variation(name, values=tuple(_literal(v) for v in spec.split(",")))
    except ValueError:
        raise SweepSpecError(f"{text!r}: SPEC is a,b,c or low:high[:count] or +-P%[:count]") from None


def _count(text: str) -> int:
    """A grid's number of points: a whole number of at least 1."""
    count = int(text)
    if count < 1:
        raise ValueError
    return count


def _literal(text: str):
    text = text.strip()
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    number = float(text)
    return int(number) if number.is_integer() and "." not in text and "e" not in text.lower() else number


# At most this many runs in one sweep (at 30 ms a run, 8 hours on one worker): a grid larger
# than that is almost surely a typing slip, and listing it would exhaust the memory first.
MAX_CASES = 1_000_000


def make_cases(ssp, variations: list[Variation], random_count: int | None = None,
               seed: int = 0) -> list[dict]:
    """The grid (cartesian product) of the variations, or ``random_count`` random draws."""
    if random_count is not None and not 1 <= random_count <= MAX_CASES:
        raise SweepSpecError(f"{random_count} random draws: give 1 to {MAX_CASES:,}")
    sizes = [len(v.values) if v.values is not None else v.count for v in variations]
    if random_count is None and math.prod(sizes) > MAX_CASES:
        raise SweepSpecError(f"the grid has {math.prod(sizes):,} cases ({' x '.join(map(str, sizes))}); a sweep runs "
                             f"at most {MAX_CASES:,}: give fewer points, or draw --random cases")
    names = [v.name for v in variations]
    twice = sorted({name for name in names if names.count(name) > 1})
    if twice:
        raise SweepSpecError(f"{', '.join(twice)} varied twice: give each parameter one --vary "
                             f"(a list of values: NAME=A,B,C)")
    with load_system(ssp) as system:
        require_roles(system, "a sweep")
        values = resolve_parameters(system)
        defaults = {}
        for variation in variations:
            component, variable = find_parameter(system, variation.name)
            if variable.type != "Boolean" and any(isinstance(v, bool) for v in variation.values or ()):
                raise SweepSpecError(f"{variation.name} is a {variable.type} parameter: true or false is not "
                                     "one of its values")
            defaults[variation.name] = parameter_value(system, values, component.name, variable.name)
    if random_count is not None:
        rng = np.random.default_rng(seed)
        return [{v.name: v.sample(defaults[v.name], rng) for v in variations} for _ in range(random_count)]
    grids = [v.grid(defaults[v.name]) for v in variations]
    return [dict(zip((v.name for v in variations), combination)) for combination in itertools.product(*grids)]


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


def sweep_definition(ssp, cases: list[dict], stop_time, step) -> dict:
    """What a sweep's rows depend on: the .ssp's content, the times and the cases."""
    return {"ssp_sha256": hashlib.sha256(Path(ssp).read_bytes()).hexdigest(), "stop_time": stop_time,
            "step": step, "cases": json.loads(json.dumps(cases, sort_keys=True))}


DEFINITION_LABELS = {"ssp_sha256": "the .ssp (by content)", "stop_time": "--stop-time", "step": "--step",
                     "cases": "the cases (--vary/--random/--seed)"}


def _finished_rows(table: Path, columns: list[str], count: int) -> dict[int, dict]:
    """The rows of an earlier table that ran to their end: a whole line (a row without its line
    end was cut by a full disk or a kill, even right after a comma), every column present, a
    known status and a ``complete`` cell; any other row runs again."""
    try:
        text = table.read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        raise SweepSpecError(f"{table} is not a sweep table ({error}): give another --out") from None
    reader = csv.DictReader(io.StringIO(text[:text.rfind("\n") + 1], newline=""))
    finished = {}
    try:
        if reader.fieldnames is not None and reader.fieldnames != columns:
            raise SweepSpecError(f"{table} is not a sweep table of these cases (its columns are not theirs): give "
                                 "another --out")
        for row in reader:
            if (None in row or any(row.get(c) is None for c in columns) or row["status"] not in STATUSES
                    or row["complete"] not in ("True", "False", "")):
                continue
            try:
                index = int(row["run"])
            except ValueError:
                continue
            if 0 <= index < count:
                finished[index] = row
    except csv.Error as error:
        raise SweepSpecError(f"{table} is not a sweep table ({error}): give another --out") from None
    return finished


def _write_table(table: Path, columns: list[str], rows: list[dict]) -> None:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, columns)
    writer.writeheader()
    writer.writerows(rows)
    write_atomically(table, buffer.getvalue())


def run_sweep(ssp, cases: list[dict], out_dir: Path, executor: Executor, stop_time=None, step=None,
              resume: bool = False, progress: Callable[[dict], None] | None = None) -> list[dict]:
    """Run every case; rows are appended to ``out_dir/sweep.csv`` as they finish (so an
    interrupted sweep keeps them), then the table is rewritten, whole, in case order.

    With ``resume`` the cases already in the table are not run again (their rows come back as
    read from the table, as strings); the .ssp, the times and the cases must be those the
    table was started with (refused, saying which differ).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    table, definition_file = out_dir / TABLE_NAME, out_dir / CASES_NAME
    parameter_columns = case_columns(cases)
    columns = ["run"] + parameter_columns + ["status", "error"] + METRIC_COLUMNS
    definition = sweep_definition(ssp, cases, stop_time, step)
    finished: dict[int, dict] = {}
    if table.is_dir():
        raise SweepSpecError(f"{table} is a folder, not a sweep table: give another --out")
    if table.exists() and not resume:
        raise SweepSpecError(f"{table} holds an earlier sweep: continue it with --resume, or give another --out")
    if resume and table.exists():
        try:
            earlier = json.loads(definition_file.read_text())
        except FileNotFoundError:
            raise SweepSpecError(f"{definition_file} is missing, so the sweep in {out_dir} cannot be told from "
                                 "another: give another --out to start afresh") from None
        except (OSError, ValueError) as error:
            earlier = error
        if not isinstance(earlier, dict):
            raise SweepSpecError(f"{definition_file} is damaged ({earlier}), so the sweep in {out_dir} cannot be "
                                 "told from another: give another --out to start afresh")
        differing = [label for key, label in DEFINITION_LABELS.items() if earlier.get(key) != definition[key]]
        if differing:
            raise SweepSpecError(f"{out_dir}: the sweep there differs in {', '.join(differing)}; use another "
                                 "--out, or the same arguments to resume")
        finished = _finished_rows(table, columns, len(cases))
    else:
        write_atomically(definition_file, json.dumps(definition))
    # The table as it stands, whole, before rows are appended to it.
    _write_table(table, columns, [finished[i] for i in sorted(finished)])
    pending = {i: case for i, case in enumerate(cases) if i not in finished}
    line = io.StringIO()
    writer = csv.DictWriter(line, columns)
    with open(table, "ab", buffering=0) as stream:  # unbuffered: a failed write leaves nothing to flush
        for index, row in executor.map(ssp, pending, stop_time, step):
            record = {"run": index, **{k: _cell(v) for k, v in cases[index].items()}, **row}
            line.seek(0)
            line.truncate()
            writer.writerow(record)
            append_whole(stream, line.getvalue().encode("utf-8"), table, f"its {len(finished)} rows before are kept")
            finished[index] = record
            if progress is not None:
                progress(row)
    rows = [finished[i] for i in sorted(finished)]
    _write_table(table, columns, rows)
    return rows


def read_table(path: Path) -> list[dict]:
    with open(path, newline="") as stream:
        return list(csv.DictReader(stream))


def parameter_units(ssp, names: list[str]) -> dict[str, str]:
    """The unit of each ``component.variable`` (empty for none), as the FMUs declare it."""
    with load_system(ssp) as system:
        return {name: find_parameter(system, name)[1].unit or "" for name in names}



# A file name is at most 255 bytes on common file systems; a parameter name may be longer (a
# component may be named anything): past this, a digest of the full name keeps it unique.
LONGEST_PLOT_STEM = 120


def sweep_plot_name(parameter: str) -> str:
    """sweep_<parameter>.png, with only letters, digits, '.', '_' and '-' (controller.Kp[1] ->
    sweep_controller.Kp_1.png), shortened with a digest when the name is long."""
    stem = re.sub(r"[^A-Za-z0-9._-]", "_", parameter.replace("]", "")).strip("_.")
    if len(stem) > LONGEST_PLOT_STEM:
        stem = f"{stem[:LONGEST_PLOT_STEM - 17]}-{hashlib.sha256(parameter.encode()).hexdigest()[:16]}"
    return f"sweep_{stem}.png"


GROUP_MARKERS = ("o", "s", "^", "D", "v", "P")


def _is_number(value) -> bool:
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True


def _groups(rows: list[dict], others: list[str]) -> list[tuple[str, list[dict]]]:
    """The rows split by the values of the other swept parameters, each group labelled with
    them; one unlabelled group when they are too many to tell apart (random draws)."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(str(row[name]) for name in others), []).append(row)
    if not others or len(groups) > len(GROUP_MARKERS):
        return [("", rows)]
    return [(", ".join(f"{name} = {value}" for name, value in zip(others, key)), members)
            for key, members in groups.items()]


def write_sweep_plots(rows: list[dict], parameters: list[str], out_dir: Path,
                      units: dict[str, str] | None = None) -> list[Path]:
    """For each swept parameter, the mean |error| per axis, completion time and peak torque;
    with other parameters swept too, each of their values has its own marker and line."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    written = []
    ok = [r for r in rows if r["status"] == "ok"]
    for parameter in parameters:
        if not all(_is_number(r[parameter]) for r in ok):
            continue  # a non-numeric parameter (a list of waypoints) has no axis
        others = [name for name in parameters if name != parameter]
        groups = _groups(ok, others)
        figure, axes = plt.subplots(3, 1, sharex=True, figsize=(8, 7.5))
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for (label, members), marker in zip(groups, GROUP_MARKERS):
            members = sorted(members, key=lambda r: float(r[parameter]))
            x = [float(r[parameter]) for r in members]
            line = "-" if label else ""
            for color, axis in zip(colors, AXES):
                axes[0].plot(x, [float(r[f"error_mean_abs_{axis}_m"]) * 1e3 for r in members], marker + line,
                             color=color, linewidth=0.8, label=axis if marker == "o" else None)
            axes[1].plot(x, [float(r["completion_time_s"]) if r["completion_time_s"] not in ("", None) else np.nan
                             for r in members], marker + line, color="0.3", linewidth=0.8)
            for color, joint in zip(colors, (1, 2, 3)):
                axes[2].plot(x, [float(r[f"tau_peak_{joint}_Nm"]) for r in members], marker + line, color=color,
                             linewidth=0.8, label=f"joint {joint}" if marker == "o" else None)
        axes[0].set_ylabel("mean |error| (mm)")
        axes[1].set_ylabel("completion (s)")
        axes[2].set_ylabel("peak |tau| (N.m)")
        if groups[0][0]:
            handles = [Line2D([], [], marker=m, color="0.3", linewidth=0.8) for m, _ in zip(GROUP_MARKERS, groups)]
            axes[1].legend(handles, [label for label, _ in groups], loc="upper left", bbox_to_anchor=(1.01, 1.0),
                           fontsize="small")
        unit = (units or {}).get(parameter)
        axes[2].set_xlabel(f"{parameter} ({unit})" if unit else parameter)
        for ax in (axes[0], axes[2]):
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")  # beside the points
        for ax in axes:
            ax.grid(True, alpha=0.3)
        mixed = f"; {', '.join(others)} vary too" if others and not groups[0][0] else ""
        figure.suptitle(f"sweep over {parameter} ({len(ok)} runs ok, {len(rows) - len(ok)} failed{mixed})")
        figure.tight_layout()
        path = out_dir / sweep_plot_name(parameter)
        save_figure(figure, path, dpi=100)
        plt.close(figure)
        written.append(path)
    return written
