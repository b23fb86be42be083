"""A parameter sweep's resumable table: its cases run, each row into ``sweep.csv`` as soon as it finishes.

Each case (of :mod:`.sweep_cases`) is one run of :mod:`phantom_cosim.app.runs`, in any order, serially or on
Dask; :mod:`.sweep_plots` draws the table.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
from pathlib import Path
from typing import Callable

from ..outputs import append_whole, write_atomically
from .runs import METRIC_COLUMNS, STATUSES, Executor
from .sweep_cases import SweepSpecError

TABLE_NAME = "sweep.csv"
CASES_NAME = "cases.json"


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
