"""`phantom-cosim compare` on folders that are not whole runs: each is refused with one line
naming the folder, the file and what is wrong with it, or shown for what it is."""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from helpers import COMMAND
from phantom_cosim.app.compare import CompareError, compare_runs

COLUMNS = ["planner.p_ref", "planner.v_ref", "controller.F", "controller.tau", "plant.q", "plant.p"]
# The metrics `run` writes that compare shows, of a run whose tip reached the end of its path.
METRICS = {"complete": True, "error": None, "completion_time_s": 0.8, "error_mean_m": [1e-4, 2e-4, -2e-3],
           "error_mean_abs_m": [1e-4, 2e-4, 2e-3], "error_max_abs_m": [3e-4, 4e-4, 3e-3],
           "tau_peak_abs_Nm": [0.2, 0.02, 0.02], "joint_limit_margin_min_rad": 0.6}


@pytest.fixture(autouse=True)
def in_tmp_path(tmp_path, monkeypatch):
    """Folders named as a user in their parent gives them, as the messages show them."""
    monkeypatch.chdir(tmp_path)


def write_run(name, metrics=METRICS, end=1.0, height=0.04):
    """A folder as `run` writes it: a tip moving along x at 0.1 m/s from 0 to ``end`` s, at
    ``height`` m."""
    folder = Path(name)
    folder.mkdir()
    time = np.round(np.arange(0.0, end + 5e-4, 0.01), 9)
    header = ["time"] + [f"{name}[{i}]" for name in COLUMNS for i in (1, 2, 3)] + ["planner.done"]
    path = np.column_stack([0.1 * time, 0 * time, 0 * time + height])
    data = np.column_stack([time] + [path] * len(COLUMNS) + [time >= end])
    np.savetxt(folder / "results.csv", data, delimiter=",", header=",".join(header), comments="")
    (folder / "metrics.json").write_text(metrics if isinstance(metrics, str) else json.dumps(metrics))
    return folder


def refusal(*folders) -> str:
    with pytest.raises(CompareError) as refused:
        compare_runs(list(folders), Path("compare"))
    assert not Path("compare").exists()
    return str(refused.value)


@pytest.mark.parametrize("metrics, message", [
    ("[1, 2]", "other/metrics.json holds a list, not the object of metrics `run` writes"),
    ('"done"', "other/metrics.json holds a string, not the object of metrics `run` writes"),
    ({**METRICS, "error_mean_m": "small"}, 'other/metrics.json: error_mean_m is "small", not a list of 3 numbers'),
    ({**METRICS, "error_max_abs_m": [1, 2]}, "other/metrics.json: error_max_abs_m is [1, 2], not a list of 3 numbers"),
    ({**METRICS, "completion_time_s": "0.8 s"}, 'other/metrics.json: completion_time_s is "0.8 s", not a number'),
    ({**METRICS, "complete": "yes"}, 'other/metrics.json: complete is "yes", not true or false'),
    ("{", "other/metrics.json cannot be read as JSON"),
])
def test_metrics_that_are_not_those_run_writes_are_refused_naming_the_file_and_the_metric(metrics, message):
    assert message in refusal(write_run("base"), write_run("other", metrics))


def test_results_without_rows_are_refused():
    base, other = write_run("base"), write_run("other")
    header = (other / "results.csv").read_text().splitlines()[0]
    (other / "results.csv").write_text(header + "\n")
    assert refusal(base, other) == "other/results.csv has no rows, only its header"
    (other / "results.csv").write_text("")
    assert refusal(base, other) == "other/results.csv has no rows: it is empty"


@pytest.mark.parametrize("kind", ["fifo", "device"])
def test_results_that_are_no_regular_file_are_refused_before_they_are_opened(tmp_path, kind):
    """A FIFO nobody writes blocks its reader; /dev/zero never ends."""
    write_run("base")
    other = write_run("other")
    (other / "results.csv").unlink()
    if kind == "fifo":
        os.mkfifo(other / "results.csv")
    else:
        (other / "results.csv").symlink_to("/dev/zero")
    refused = subprocess.run([*COMMAND, "compare", "base", "other"], cwd=tmp_path, capture_output=True, text=True,
                             timeout=120)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert refused.stderr.splitlines()[-1] == "phantom-cosim compare: error: other: results.csv is not a regular file"


def test_an_interrupted_run_is_refused_as_incomplete_not_as_another_task():
    full = write_run("full")
    cut = write_run("cut", {**METRICS, "complete": False, "completion_time_s": None,
                                       "error": "interrupted by SIGTERM at t = 0.5 s"}, end=0.5)
    message = refusal(full, cut)
    assert message == ("cut is an incomplete run (interrupted by SIGTERM at t = 0.5 s): its metrics cover t = 0 to "
                       "0.5 s only (compare them anyway with --any-task)")
    compare_runs([full, cut], Path("anyway"), any_task=True)
    assert json.loads((Path("anyway") / "compare.json").read_text())["incomplete"] == ["cut"]
    # Another task, cut short too: both are said.
    other = write_run("other", {**METRICS, "complete": False, "error": "failed"}, end=0.5, height=0.05)
    assert refusal(full, other) == (
        "other is an incomplete run (failed): its metrics cover t = 0 to 0.5 s only; the desired paths of full and "
        "other differ by up to 10 mm, from t = 0 s on: runs of different tasks (compare them anyway with --any-task)")


def test_a_completion_a_run_lacks_is_not_shown_as_not_reached():
    base = write_run("base", {**METRICS, "completion_time_s": None})
    table, _ = compare_runs([base, write_run("empty", {})], Path("compare"))
    assert table.splitlines()[1].split() == ["completion", "(s)", "not", "reached", "-", "-"]


def test_a_folder_name_with_a_newline_keeps_the_table_and_the_message_on_their_lines():
    from phantom_cosim.app.compare import ROWS

    base, odd = write_run("base"), write_run("two\nlines")
    table, _ = compare_runs([base, odd], Path("shown"))
    assert len(table.splitlines()) == 1 + len(ROWS)
    assert table.splitlines()[0].split() == ["metric", "base", r"'two\nlines'", r"'two\nlines'", "-", "base"]
    (odd / "metrics.json").unlink()
    assert refusal(base, odd) == r"'two\nlines' is not the folder of a run: metrics.json is missing"
