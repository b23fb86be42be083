"""Long runs and faults: bounded memory, streamed and whole files, signals, the output folder."""

import json
import os
import re
import resource
import signal
import subprocess
import threading
import tracemalloc

import numpy as np
import pytest

from helpers import COMMAND, wait_until
from phantom_cosim import simulate
from phantom_cosim.outputs import LOCK_NAME, FolderLock


def cli(args, cwd, **options):
    return subprocess.run(COMMAND + args, cwd=cwd, capture_output=True, text=True, timeout=600, **options)


def whole_csv(path):
    """The rows of a CSV file that must consist of whole lines, each with every column."""
    text = path.read_text()
    assert text.endswith("\n")
    lines = text.splitlines()
    width = lines[0].count(",")
    assert all(line.count(",") == width and line.split(",")[-1] != "" for line in lines)
    return np.array([[float(v) for v in line.split(",")] for line in lines[1:]]).reshape(-1, width + 1)


# -- memory ---------------------------------------------------------------------------------

def allocation_peak(ssp, tmp_path, stop, keep_rows):
    tracemalloc.start()
    try:
        simulate(ssp, stop_time=stop, results_file=tmp_path / f"{stop}.csv", keep_rows=keep_rows)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.slow
def test_a_streamed_run_allocates_the_same_whatever_its_length(ssp, tmp_path):
    short, long = (allocation_peak(ssp, tmp_path, stop, keep_rows=False) for stop in (1.0, 4.0))
    kept_short, kept_long = (allocation_peak(ssp, tmp_path, stop, keep_rows=True) for stop in (1.0, 4.0))
    # Holding 3000 more rows of doubles takes 3000 x 8 bytes per column more: the measure sees it.
    columns = len(simulate(ssp, stop_time=0.001).names)
    assert kept_long - kept_short > 0.8 * 3000 * 8 * columns
    assert long - short < 0.2e6
    assert len(whole_csv(tmp_path / "4.0.csv")) == 4001


def test_a_run_that_keeps_no_rows_gives_its_metrics_on_the_way(ssp, default_run, tmp_path):
    from phantom_cosim.app.metrics import MetricsObserver, compute_metrics

    observer = MetricsObserver()
    streamed = simulate(ssp, results_file=tmp_path / "r.csv", keep_rows=False, observers=(observer,))
    assert len(streamed.time) == 0
    metrics, expected = observer.metrics(streamed.error, streamed.log), compute_metrics(default_run)
    for key in ("trajectory_end_time_s", "completion_time_s", "tau_peak_abs_Nm", "rows"):
        assert metrics[key] == expected[key]
    assert np.allclose(metrics["error_mean_m"], expected["error_mean_m"], rtol=1e-12, atol=0)
    assert np.array_equal(whole_csv(tmp_path / "r.csv"), default_run.data)


# -- what is refused before a run -----------------------------------------------------------

@pytest.mark.parametrize("args, message", [
    (["--step", "1e-12"], r"step = 1e-12 s is below the shortest step the master takes, 1e-06 s"),
    (["--stop-time", "1e20"], r"1e\+23 steps of 0.001 s to 1e\+20 s are more than the time grid counts exactly"),
    (["--output-interval", "0.0015"], r"output interval 0.0015 s must be a whole number of steps of 0.001 s"),
    (["--stop-time", "1e9"], r"results.csv would need about 4.2e\+05 GB \(1000000000001 rows\) and out has .* GB "
                             r"free; shorten the run or record less often with --output-interval"),
])
def test_a_run_the_time_grid_cannot_carry_is_refused_before_it_starts(ssp, tmp_path, args, message):
    import re

    completed = cli(["run", "--ssp", str(ssp), "--out", "out"] + args, tmp_path)
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert re.search(message, completed.stderr), completed.stderr
    assert not (tmp_path / "out").exists()


def test_output_interval_records_every_kth_step(ssp, tmp_path):
    completed = cli(["run", "--ssp", str(ssp), "--out", "out", "--stop-time", "0.5", "--output-interval", "0.01"],
                    tmp_path)
    assert completed.returncode == 0, completed.stderr
    rows = whole_csv(tmp_path / "out" / "results.csv")
    assert np.allclose(rows[:, 0], np.arange(51) * 0.01, rtol=0, atol=1e-12)
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["output_interval_s"] == 0.01
    # The metrics saw every step; what was recorded is said as such.
    assert (metrics["rows"], metrics["results_rows"]) == (501, 51)
    assert "run: complete, 501 points, 51 rows in results.csv to t = 0.5 s" in completed.stdout


# -- signals ----------------------------------------------------------------------------------

@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_keep_the_rows_and_write_the_metrics(ssp, tmp_path, signum):
    process = subprocess.Popen(COMMAND + ["run", "--ssp", str(ssp), "--out", "out", "--stop-time", "600"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    partial = tmp_path / "out" / "results.csv.partial"
    wait_until(lambda: partial.exists() and partial.stat().st_size > 100_000, 60)
    process.send_signal(signum)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 128 + signum, stderr
    assert f"interrupted by {signal.Signals(signum).name} at t = " in stderr and "Traceback" not in stderr
    rows = whole_csv(tmp_path / "out" / "results.csv")
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["complete"] is False and signal.Signals(signum).name in metrics["error"]
    assert metrics["rows"] == len(rows) > 100 and not partial.exists()


def test_a_signal_ignored_when_the_command_started_stays_ignored(ssp, tmp_path):
    """As under nohup: SIGHUP was ignored before phantom-cosim started, so the run goes on."""
    process = subprocess.Popen(COMMAND + ["run", "--ssp", str(ssp), "--out", "out", "--stop-time", "3"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN))
    partial = tmp_path / "out" / "results.csv.partial"
    wait_until(lambda: partial.exists() and partial.stat().st_size > 10_000, 60)
    process.send_signal(signal.SIGHUP)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())["complete"] is True


# -- the output folder ------------------------------------------------------------------------

def test_an_output_folder_that_is_a_file_is_refused_at_once(ssp, tmp_path):
    (tmp_path / "out").write_text("not a folder")
    completed = cli(["run", "--ssp", str(ssp), "--out", "out"], tmp_path)
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert "output folder out exists and is not a folder" in completed.stderr
    assert (tmp_path / "out").read_text() == "not a folder"


def read_only_folder(tmp_path):
    """A folder this process cannot write to: chmod for a user, a read-only tmpfs for root."""
    folder = tmp_path / "read-only"
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        return folder, lambda: folder.chmod(0o755)
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", str(folder)],
                             capture_output=True, text=True)
    if mounted.returncode != 0:
        pytest.skip(f"running as root and cannot mount a read-only tmpfs: {mounted.stderr.strip()}")
    return folder, lambda: subprocess.run(["umount", str(folder)], check=True)


def test_a_read_only_output_folder_is_refused_at_once(ssp, tmp_path):
    folder, restore = read_only_folder(tmp_path)
    try:
        completed = cli(["run", "--ssp", str(ssp), "--out", str(folder)], tmp_path)
    finally:
        restore()
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert f"output folder {folder} is not writable" in completed.stderr


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="no /proc")
def test_an_output_folder_on_a_kernel_file_system_is_refused_for_what_it_is(ssp, tmp_path):
    """/proc is writable for root, and statvfs gives it no blocks: not 'no free space'."""
    completed = cli(["run", "--ssp", str(ssp), "--out", "/proc/phantom-cosim-out", "--stop-time", "0.1"], tmp_path)
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert "output folder /proc/phantom-cosim-out is on a file system that stores no files" in completed.stderr
    assert "free" not in completed.stderr


def limit_file_size(limit):
    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))


def test_a_full_disk_stops_the_run_with_the_file_named_and_keeps_whole_rows(ssp, tmp_path):
    # A 2 MB file-size limit stands for a disk that fills up: the FMUs (under 1 MB) still unpack.
    completed = cli(["run", "--ssp", str(ssp), "--out", "out", "--stop-time", "20"], tmp_path,
                    preexec_fn=limit_file_size(2_000_000))
    assert completed.returncode == 1, completed.stderr
    assert "Traceback" not in completed.stderr
    assert "cannot write" in completed.stderr and "results.csv.partial: File too large" in completed.stderr
    rows = whole_csv(tmp_path / "out" / "results.csv")
    assert 1000 < len(rows) < 20001 and os.path.getsize(tmp_path / "out" / "results.csv") <= 2_000_000
    # The table keeps its name with fewer rows: the message and the metrics say where it is cut.
    cut = re.search(r"results.csv is cut there and holds its first (\d+) rows, to t = (\S+) s", completed.stderr)
    assert cut and int(cut[1]) == len(rows) and float(cut[2]) == rows[-1][0], completed.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["complete"] is False and "File too large" in metrics["error"]
    assert metrics["results_rows"] == len(rows) < metrics["rows"]


def test_a_second_run_in_the_same_folder_is_stopped_and_told_who_holds_it(ssp, tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    with FolderLock(folder):
        completed = cli(["run", "--ssp", str(ssp), "--out", "out", "--stop-time", "0.1"], tmp_path)
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert f"output folder out is in use by process {os.getpid()}" in completed.stderr
    assert not (folder / "results.csv").exists()
    completed = cli(["run", "--ssp", str(ssp), "--out", "out", "--stop-time", "0.1"], tmp_path)
    assert completed.returncode == 0, completed.stderr  # free again once the holder is done
    assert not (folder / LOCK_NAME).exists()  # no stale lock file stays behind


def test_a_lock_file_removed_between_open_and_lock_is_not_taken(tmp_path, monkeypatch):
    """The holder releases (and removes) the file after this process opened it and before it
    locks it, and a newcomer makes a new one: the lock must end on the file the name leads to."""
    import fcntl

    from phantom_cosim import outputs

    folder = tmp_path / "out"
    folder.mkdir()
    real_flock, calls = fcntl.flock, []

    def racing_flock(stream, operation):
        if not calls:
            os.unlink(folder / LOCK_NAME)
            (folder / LOCK_NAME).write_text("process 1 (newcomer)\n")
        calls.append(operation)
        return real_flock(stream, operation)

    monkeypatch.setattr(outputs.fcntl, "flock", racing_flock)
    with FolderLock(folder) as lock:
        assert os.fstat(lock._stream.fileno()).st_ino == os.stat(folder / LOCK_NAME).st_ino
    assert len(calls) == 2  # the removed file was let go and the new one locked


# -- threads ----------------------------------------------------------------------------------

def test_two_runs_in_threads_keep_their_own_numbers_and_logs(ssp):
    weak = {"plant.tau_max[1]": 0.05}  # the plant warns that the torque exceeds this limit
    alone = {name: simulate(ssp, stop_time=0.3, parameters=p) for name, p in (("weak", weak), ("default", {}))}
    results = {}

    def run(name, parameters):
        results[name] = simulate(ssp, stop_time=0.3, parameters=parameters)

    threads = [threading.Thread(target=run, args=a) for a in (("weak", weak), ("default", {}))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for name in ("weak", "default"):
        assert np.array_equal(results[name].data, alone[name].data)
        assert results[name].log == alone[name].log
    assert any("exceeds the actuator limit" in m for m in results["weak"].log)
    assert results["default"].log == []


def test_a_folder_where_the_run_writes_a_file_is_refused_before_the_run(native_ssp, tmp_path):
    (tmp_path / "out" / "results.csv").mkdir(parents=True)
    completed = cli(["run", "--ssp", str(native_ssp), "--out", "out", "--stop-time", "0.01"], tmp_path)
    assert completed.returncode == 2
    assert "results.csv there is a folder where this command writes a file" in completed.stderr
    assert "Traceback" not in completed.stderr
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["results.csv"]


@pytest.mark.parametrize("kind, message", [("a file", "is a file, not a folder"),
                                           ("a missing parent in /proc", "cannot be used")])
def test_an_unusable_cache_folder_is_named_before_anything_runs(native_ssp, tmp_path, kind, message):
    import os
    from pathlib import Path

    cache = tmp_path / "cache-file" if kind == "a file" else Path("/proc/phantom-cosim-cache")
    if kind == "a file":
        cache.write_text("not a folder")
    completed = cli(["run", "--ssp", str(native_ssp), "--out", "out", "--stop-time", "0.01"], tmp_path,
                    env={**os.environ, "PHANTOM_COSIM_CACHE": str(cache)})
    assert completed.returncode == 2
    assert f"PHANTOM_COSIM_CACHE={cache} {message}" in completed.stderr
    assert "Traceback" not in completed.stderr


@pytest.mark.slow
def test_an_output_folder_removed_during_a_run_is_made_again_with_every_row(native_ssp, tmp_path):
    import shutil

    process = subprocess.Popen(COMMAND + ["run", "--ssp", str(native_ssp), "--out", "out", "--stop-time", "60"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_until(lambda: (tmp_path / "out" / "results.csv.partial").exists(), 120)
    shutil.rmtree(tmp_path / "out")
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 0, stderr
    assert "warning: out was removed during the run: made again, with results.csv from the rows kept" in stderr
    times = np.loadtxt(tmp_path / "out" / "results.csv", delimiter=",", skiprows=1, usecols=0)
    assert np.allclose(times, np.arange(60001) * 1e-3, rtol=0, atol=1e-9)  # every row, in order
    assert json.loads((tmp_path / "out" / "metrics.json").read_text())["complete"] is True
