"""Sweeps and tuning: specifications, identical rows on any executor, failures, resume, tuning."""

import csv
import io
import json
import re
import subprocess

import numpy as np
import pytest

from helpers import COMMAND, edited_ssp, stopped_by_signal
from phantom_cosim.app.runs import Executor
from phantom_cosim.app.sweep import read_table, run_sweep
from phantom_cosim.app.sweep_cases import SweepSpecError, make_cases, parse_variation
from phantom_cosim.app.tune import DEFAULT_VALIDATION, LOG_LOWER, LOG_UPPER, Tuner
from phantom_cosim.app.tune_cost import tracking_error_mm, within_actuator_limits
from phantom_cosim.model import CONTINUOUS_TORQUE

STOP = 2.3


def test_variation_specifications(ssp):
    assert parse_variation("controller.Kp[3]=20,31,40").grid(None) == [20, 31, 40]
    assert parse_variation("controller.Kp[3]=20:40:3").grid(None) == [20.0, 30.0, 40.0]
    assert parse_variation("plant.ma=+-10%:3").grid(0.0202) == pytest.approx([0.01818, 0.0202, 0.02222])
    assert parse_variation("controller.gravity_compensation=true,false").grid(None) == [True, False]


def test_grid_points_are_the_decimals_the_spec_means_not_their_round_off():
    """0.0303 * 0.8 computes to 0.024239999999999998, which legends and sweep.csv would show;
    the point is 0.02424, a relative change of at most a few units of the last bit."""
    grid = parse_variation("plant.ma=+-20%:3").grid(0.0303)
    assert [repr(point) for point in grid] == ["0.02424", "0.0303", "0.03636"]
    assert grid == pytest.approx(np.linspace(0.0303 * 0.8, 0.0303 * 1.2, 3).tolist(), rel=1e-15)
    assert [repr(point) for point in parse_variation("x.y=0:0.7:8").grid(None)] == [
        "0.0", "0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7"]
    for bad in ("controller.Kp[3]", "Kp=1", "plant.ma=+-10:3", "plant.ma=a:b"):
        with pytest.raises(SweepSpecError):
            parse_variation(bad)


@pytest.mark.parametrize("spec", ["plant.ma=+-10%:0", "plant.ma=1:2:3:4", "plant.ma=1:2:0", "plant.ma=1:2:x"])
def test_a_grid_of_no_point_or_with_a_part_too_many_is_refused(spec):
    with pytest.raises(SweepSpecError):
        parse_variation(spec)


@pytest.mark.parametrize("variations, random_count, message", [
    (["controller.Kp[1]=1:2:100000", "controller.Kp[2]=1:2:100000"], None,
     r"the grid has 10,000,000,000 cases \(100000 x 100000\); a sweep runs at most 1,000,000"),
    (["controller.Kp[1]=1:2"], 10**9, r"1000000000 random draws: give 1 to 1,000,000"),
])
def test_a_sweep_too_large_to_list_is_refused_at_once(ssp, variations, random_count, message):
    import time

    start = time.perf_counter()
    with pytest.raises(SweepSpecError, match=message):
        make_cases(ssp, [parse_variation(v) for v in variations], random_count)
    assert time.perf_counter() - start < 5  # refused before any case is listed


def test_random_draws_need_one_at_least_and_booleans_need_a_boolean_parameter(ssp):
    with pytest.raises(SweepSpecError, match="-3 random draws: give 1 to 1,000,000"):
        make_cases(ssp, [parse_variation("plant.ma=0.01:0.03")], random_count=-3)
    with pytest.raises(SweepSpecError, match=r"controller.Kp\[1\] is a Real parameter: true or false"):
        make_cases(ssp, [parse_variation("controller.Kp[1]=true")])
    assert make_cases(ssp, [parse_variation("controller.gravity_compensation=true,false")]) == [
        {"controller.gravity_compensation": True}, {"controller.gravity_compensation": False}]


def test_a_parameter_varied_twice_is_refused(ssp):
    with pytest.raises(SweepSpecError, match=r"controller.Kp\[1\] varied twice"):
        make_cases(ssp, [parse_variation("controller.Kp[1]=50,100"), parse_variation("controller.Kp[1]=60")])


def test_grid_and_random_cases(ssp):
    cases = make_cases(ssp, [parse_variation("plant.ma=+-50%:3"), parse_variation("controller.Kp[1]=50,100")])
    assert len(cases) == 6
    assert sorted({c["plant.ma"] for c in cases}) == pytest.approx([0.0101, 0.0202, 0.0303])
    draws = make_cases(ssp, [parse_variation("plant.ma=0.01:0.03")], random_count=4, seed=7)
    assert draws == make_cases(ssp, [parse_variation("plant.ma=0.01:0.03")], random_count=4, seed=7)
    assert all(0.01 <= d["plant.ma"] <= 0.03 for d in draws) and len({d["plant.ma"] for d in draws}) == 4
    with pytest.raises(Exception, match="did you mean Kp"):
        make_cases(ssp, [parse_variation("controller.kp[1]=1,2")])


CASES = [{"controller.Kp[3]": 31.0, "plant.ma": 0.0202}, {"controller.Kp[3]": 60.0, "plant.ma": 0.03},
         {"plant.l1": -1.0},                                   # refused before the run
         {"plant.tau_max[2]": 0.0},                            # refused by the FMU at initialization
         {"controller.gravity_compensation": True}]


def test_rows_do_not_depend_on_the_executor_and_failures_are_recorded(ssp, tmp_path):
    with Executor(0) as serial:
        rows = run_sweep(ssp, CASES, tmp_path / "serial", serial, stop_time=STOP)
    for batch in (None, 3):  # runs per Dask task: chosen from the first runs' times, or given
        with Executor(2, batch=batch) as cluster:
            assert cluster.workers == 2  # what a default CMA-ES population is sized by
            run_sweep(ssp, CASES, tmp_path / f"cluster{batch}", cluster, stop_time=STOP)
        table = (tmp_path / f"cluster{batch}" / "sweep.csv").read_bytes()
        assert table == (tmp_path / "serial" / "sweep.csv").read_bytes()
    # An existing cluster, reached by its scheduler address as --scheduler does.
    from dask.distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as existing:
        with Executor(scheduler=existing.scheduler_address) as remote:
            run_sweep(ssp, CASES, tmp_path / "remote", remote, stop_time=STOP)
    assert (tmp_path / "remote" / "sweep.csv").read_bytes() == (tmp_path / "serial" / "sweep.csv").read_bytes()
    status = [r["status"] for r in rows]
    assert status == ["ok", "ok", "refused", "failed", "ok"]
    assert "plant.l1 = -1.0 m is outside its range" in rows[2]["error"]
    assert "parameter tau_max[2] = 0.0 N.m is outside the allowed range" in rows[3]["error"]
    # The report's z signature, and gravity compensation removing it, show in the rows.
    assert rows[0]["error_mean_z_m"] == pytest.approx(-0.0020, abs=0.5e-3)
    assert abs(rows[4]["error_mean_z_m"]) < 0.1e-3


class InterruptingExecutor(Executor):
    """Runs serially and raises KeyboardInterrupt after `after` runs, as a user's Ctrl-C would."""

    def __init__(self, after):
        super().__init__(0)
        self.after, self.ran = after, 0

    def map(self, ssp, cases, stop_time, step):
        for item in super().map(ssp, cases, stop_time, step):
            if self.ran == self.after:
                raise KeyboardInterrupt
            self.ran += 1
            yield item


def test_an_interrupted_sweep_keeps_its_rows_and_resumes(ssp, tmp_path):
    out = tmp_path / "sweep"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(ssp, CASES, out, InterruptingExecutor(after=2), stop_time=STOP)
    assert [r["run"] for r in read_table(out / "sweep.csv")] == ["0", "1"]
    resumed = InterruptingExecutor(after=100)
    run_sweep(ssp, CASES, out, resumed, stop_time=STOP, resume=True)
    assert resumed.ran == 3
    with Executor(0) as serial:
        run_sweep(ssp, CASES, tmp_path / "straight", serial, stop_time=STOP)
    assert (out / "sweep.csv").read_bytes() == (tmp_path / "straight" / "sweep.csv").read_bytes()
    with pytest.raises(SweepSpecError, match=r"the sweep there differs in the cases \(--vary/--random/--seed\)"):
        run_sweep(ssp, CASES[:2], out, Executor(0), stop_time=STOP, resume=True)


def test_cli_sweep_writes_table_plots_and_progress(ssp, tmp_path):
    completed = subprocess.run(COMMAND + ["sweep", "--ssp", str(ssp), "--out", "s", "--stop-time", "2.2",
                                          "--vary", "controller.Kp[3]=20,60", "--vary", "plant.l1=0.215,-1",
                                          "--workers", "1"],
                               cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert "4/4 runs, 2 failed" in completed.stderr
    with open(tmp_path / "s" / "sweep.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert [r["status"] for r in rows] == ["ok", "refused", "ok", "refused"]
    assert (tmp_path / "s" / "sweep_controller.Kp_3.png").exists()


def test_a_serial_sweep_stopped_by_sigterm_keeps_its_rows_exits_143_and_says_how_to_resume(ssp, tmp_path):
    import signal

    table = tmp_path / "s" / "sweep.csv"
    returncode, stderr = stopped_by_signal(["sweep", "--ssp", str(ssp), "--out", "s", "--stop-time", "20", "--vary",
                                            "controller.Kp[3]=20,30,40,50,60", "--workers", "0"],
                                           tmp_path, table, 2, signal.SIGTERM, 120)
    assert returncode == 143, stderr
    assert "continue with: phantom-cosim sweep" in stderr and "--resume" in stderr and "Traceback" not in stderr
    assert 1 <= len(read_table(table)) < 5


@pytest.mark.slow
@pytest.mark.parametrize("signum", [2, 15, 1])  # SIGINT, SIGTERM, SIGHUP
def test_a_dask_sweep_stopped_by_a_signal_stops_as_a_serial_one_without_dask_noise(ssp, tmp_path, signum):
    """Rows kept, exit 128 + n, the resume command printed, no traceback and nothing of Dask's
    own logging on stderr (its workers warn of the tasks the stop cancels)."""

    table = tmp_path / "s" / "sweep.csv"
    returncode, stderr = stopped_by_signal(["sweep", "--ssp", str(ssp), "--out", "s", "--stop-time", "2", "--vary",
                                            "controller.Kp[3]=20:60:200", "--workers", "2"],
                                           tmp_path, table, 3, signum, 120)
    assert returncode == 128 + signum, stderr
    assert "continue with: phantom-cosim sweep" in stderr and "--resume" in stderr
    assert "Traceback" not in stderr and "distributed" not in stderr and "WARNING" not in stderr, stderr
    assert 2 <= len(read_table(table)) < 200


@pytest.mark.slow
def test_tuned_gains_beat_the_report_on_a_held_out_trajectory(ssp, tmp_path):
    with Executor(2) as cluster:
        tuner = Tuner(ssp, cluster)
        best = tuner.run(max_evaluations=30)
        before = tuner.evaluate(tuner.start, [DEFAULT_VALIDATION])
        after = tuner.evaluate(best.gains, [DEFAULT_VALIDATION])
    assert DEFAULT_VALIDATION not in tuner.trajectories
    # At least twice lower tracking error out of sample, with the torque inside the actuator limits.
    assert tracking_error_mm(after.rows[0]) < 0.5 * tracking_error_mm(before.rows[0])
    row = after.rows[0]
    assert within_actuator_limits(row)
    assert all(row[f"tau_peak_{j}_Nm"] <= limit for j, limit in zip((1, 2, 3), CONTINUOUS_TORQUE))


def test_a_tuned_gain_on_a_bound_of_the_search_is_named_with_the_bound(ssp):
    tuner = Tuner(ssp, executor=None)
    lower, upper = tuner.start * np.exp(LOG_LOWER), tuner.start * np.exp(LOG_UPPER)
    gains = tuner.start.copy()
    gains[0], gains[3], gains[6] = upper[0], lower[3], lower[6]  # Kp[1] at 20x, Ki[1] at 0.1x, Kd[1] at 1x
    gains[1] = upper[1] * 0.99  # near a bound is not on it
    assert tuner.bound_reached(gains) == {"controller.Kp[1]": "upper bound (20x the start)",
                                          "controller.Ki[1]": "lower bound (0.1x the start)",
                                          "controller.Kd[1]": "lower bound (1x the start)",
                                          "controller.Kd[2]": "lower bound (1x the start)",
                                          "controller.Kd[3]": "lower bound (1x the start)"}


@pytest.mark.slow
def test_cli_tune_reports_gains_metrics_and_plots(ssp, tmp_path):
    completed = subprocess.run(COMMAND + ["tune", "--ssp", str(ssp), "--out", "t", "--max-evaluations", "3",
                                          "--workers", "0"],
                               cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert "held-out trajectory: tracking error" in completed.stdout
    assert re.search(r"^search: 3 evaluations \(3 runs each\) in [0-9]+\.[0-9]{2} s$", completed.stdout, re.MULTILINE)
    assert "search stopped by the budget of 3 evaluations (--max-evaluations)" in completed.stdout
    report = json.loads((tmp_path / "t" / "tune.json").read_text())
    assert report["evaluations"] == 3 and report["start_gains"]["controller.Kp[1]"] == 100.0
    assert report["search"]["stopped_by"] == "the budget of 3 evaluations (--max-evaluations)"
    assert np.isfinite(report["validation"]["tuned_cost"])
    for name in ("tune_progress.png", "tune_validation.png"):
        assert (tmp_path / "t" / name).exists()


# -- long sweeps and faults -----------------------------------------------------------------

TWO = CASES[:2]


@pytest.mark.parametrize("change, message", [
    ({"stop_time": STOP + 0.1}, r"differs in --stop-time;"),
    ({"step": 2e-3}, r"differs in --step;"),
])
def test_resume_refuses_other_times_and_says_what_differs(ssp, tmp_path, change, message):
    with Executor(0) as serial:
        run_sweep(ssp, TWO, tmp_path, serial, stop_time=STOP)
        arguments = {"stop_time": STOP, "step": None} | change
        with pytest.raises(SweepSpecError, match=message):
            run_sweep(ssp, TWO, tmp_path, serial, resume=True, **arguments)


def test_resume_refuses_another_ssp(ssp, tmp_path):
    from helpers import edited_ssp

    def other_gain(name, data):
        return data.replace(b'value="100.0"', b'value="101.0"') if name.endswith("controller.ssv") else data

    other = edited_ssp(ssp, tmp_path / "other.ssp", other_gain)
    with Executor(0) as serial:
        run_sweep(ssp, TWO, tmp_path / "out", serial, stop_time=STOP)
        with pytest.raises(SweepSpecError, match=r"differs in the \.ssp \(by content\)"):
            run_sweep(other, TWO, tmp_path / "out", serial, stop_time=STOP, resume=True)


def test_a_row_cut_short_is_run_again_on_resume(ssp, tmp_path):
    with Executor(0) as serial:
        run_sweep(ssp, TWO, tmp_path / "straight", serial, stop_time=STOP)
        run_sweep(ssp, TWO, tmp_path / "cut", serial, stop_time=STOP)
        table = tmp_path / "cut" / "sweep.csv"
        text = table.read_bytes()
        table.write_bytes(text[:len(text) - 40])  # the last row cut mid-number, as a full disk leaves it
        counting = InterruptingExecutor(after=100)
        run_sweep(ssp, TWO, tmp_path / "cut", counting, stop_time=STOP, resume=True)
    assert counting.ran == 1
    assert table.read_bytes() == (tmp_path / "straight" / "sweep.csv").read_bytes()


def test_a_row_cut_right_after_its_last_comma_is_run_again_on_resume(ssp, tmp_path):
    with Executor(0) as serial:
        run_sweep(ssp, TWO, tmp_path / "straight", serial, stop_time=STOP)
        run_sweep(ssp, TWO, tmp_path / "cut", serial, stop_time=STOP)
    table = tmp_path / "cut" / "sweep.csv"
    text = table.read_bytes()
    table.write_bytes(text[:text.rstrip(b"\r\n").rindex(b",") + 1])  # every cell there but the last, empty
    counting = InterruptingExecutor(after=100)
    run_sweep(ssp, TWO, tmp_path / "cut", counting, stop_time=STOP, resume=True)
    assert counting.ran == 1
    assert table.read_bytes() == (tmp_path / "straight" / "sweep.csv").read_bytes()


@pytest.mark.parametrize("damage", ["deleted", "truncated"])
def test_resume_without_a_readable_definition_says_so_and_invents_no_difference(ssp, tmp_path, damage):
    with Executor(0) as serial:
        run_sweep(ssp, TWO, tmp_path, serial, stop_time=STOP)
        definition = tmp_path / "cases.json"
        if damage == "deleted":
            definition.unlink()
        else:
            definition.write_text(definition.read_text()[:30])
        with pytest.raises(SweepSpecError, match=r"cases\.json is (missing|damaged)") as caught:
            run_sweep(ssp, TWO, tmp_path, serial, stop_time=STOP, resume=True)
    assert "differs" not in str(caught.value)


@pytest.mark.parametrize("kind, message", [
    ("random bytes", r"sweep\.csv is not a sweep table"),
    ("a folder", r"sweep\.csv is a folder, not a sweep table"),
])
def test_a_table_that_is_not_one_is_refused_naming_it(ssp, tmp_path, kind, message):
    import os
    import shutil

    with Executor(0) as serial:
        run_sweep(ssp, TWO, tmp_path, serial, stop_time=STOP)
        table = tmp_path / "sweep.csv"
        table.unlink()
        if kind == "a folder":
            table.mkdir()
        else:
            table.write_bytes(os.urandom(3000))
        with pytest.raises(SweepSpecError, match=message):
            run_sweep(ssp, TWO, tmp_path, serial, stop_time=STOP, resume=True)
        if kind == "a folder":
            with pytest.raises(SweepSpecError, match=message):
                run_sweep(ssp, TWO, tmp_path, serial, stop_time=STOP)
            shutil.rmtree(table)


def worker_processes(executor):
    import os

    return executor.client.run(os.getpid)


@pytest.mark.parametrize("dying, cases, stop", [(1, 4, 4.0), (2, 6, 2.0)], ids=["one worker", "every worker"])
def test_a_run_whose_worker_dies_is_run_again_on_another_or_a_new_one(ssp, tmp_path, dying, cases, stop):
    """When every worker dies at once their copy of the .ssp dies with them: the new workers
    the cluster starts must get it again."""
    import os
    import signal

    cases = [{"controller.Kp[3]": 20.0 + 10 * i} for i in range(cases)]
    with Executor(0) as serial:
        expected = run_sweep(ssp, cases, tmp_path / "serial", serial, stop_time=stop)
    killed = []
    with Executor(2) as cluster:
        pids = list(worker_processes(cluster).values())

        def kill_workers(row):
            if not killed:
                killed.extend(pids[:dying])
                for pid in killed:
                    os.kill(pid, signal.SIGKILL)

        rows = run_sweep(ssp, cases, tmp_path / "cluster", cluster, stop_time=stop, progress=kill_workers)
    assert len(killed) == dying and [r["status"] for r in rows] == ["ok"] * len(cases)
    assert (tmp_path / "cluster" / "sweep.csv").read_bytes() == (tmp_path / "serial" / "sweep.csv").read_bytes()
    assert [r["error_mean_z_m"] for r in rows] == [r["error_mean_z_m"] for r in expected]


def test_when_the_workers_are_lost_for_good_the_sweep_stops_with_its_rows(ssp, tmp_path):
    import os
    import signal

    import dask
    import distributed  # noqa: F401  its config first: set() before it would take the whole section away on exit

    from phantom_cosim.app.runs import WorkersLost

    cases = [{"controller.Kp[3]": 20.0 + 10 * i} for i in range(4)]
    # No second chance for a run whose worker dies: every loss is final.
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with Executor(1) as cluster:
            pid = next(iter(worker_processes(cluster).values()))
            with pytest.raises(WorkersLost, match="lost its workers"):
                run_sweep(ssp, cases, tmp_path, cluster, stop_time=4.0,
                          progress=lambda row: os.kill(pid, signal.SIGKILL))
    rows = read_table(tmp_path / "sweep.csv")
    assert len(rows) >= 1 and all(r["status"] == "ok" for r in rows)


def test_cluster_workers_store_the_ssp_once_in_the_cache(ssp, tmp_path, unpack_cache):
    import hashlib

    with Executor(2) as cluster:
        run_sweep(ssp, TWO, tmp_path, cluster, stop_time=0.5)
        run_sweep(ssp, TWO, tmp_path / "again", cluster, stop_time=0.5)
    received = unpack_cache / "received"
    stored = received / f"{hashlib.sha256(ssp.read_bytes()).hexdigest()}.ssp"
    assert stored.read_bytes() == ssp.read_bytes()
    assert not list(received.glob(".*"))  # no partial file left


def test_a_failing_cluster_shutdown_is_reported_not_raised(capsys):
    class SlowToClose:
        def close(self):
            raise TimeoutError("the scheduler did not answer in 30 s")

    executor = Executor(0)
    executor.client = SlowToClose()
    executor.close()
    assert "closing the Dask SlowToClose failed (TimeoutError: the scheduler did not answer in 30 s)" in \
        capsys.readouterr().err


def test_a_sweep_into_the_table_of_an_earlier_one_is_refused_unless_resumed(ssp, tmp_path):
    command = COMMAND + ["sweep", "--ssp", str(ssp), "--out", "s", "--stop-time", "0.2",
                         "--vary", "controller.Kp[3]=20,60", "--workers", "0"]
    first = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    table = (tmp_path / "s" / "sweep.csv").read_bytes()
    again = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert again.returncode == 2 and "holds an earlier sweep: continue it with --resume" in again.stderr
    assert (tmp_path / "s" / "sweep.csv").read_bytes() == table
    resumed = subprocess.run(command + ["--resume"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr


def test_a_second_sweep_in_the_same_folder_is_stopped(ssp, tmp_path):
    import os

    from phantom_cosim.outputs import FolderLock

    (tmp_path / "s").mkdir()
    with FolderLock(tmp_path / "s"):
        completed = subprocess.run(COMMAND + ["sweep", "--ssp", str(ssp), "--out", "s", "--stop-time", "0.2",
                                              "--vary", "controller.Kp[3]=20,60", "--workers", "0"],
                                   cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert completed.returncode == 2 and f"in use by process {os.getpid()}" in completed.stderr


def test_sweep_plot_names_fit_a_file_system_whatever_the_parameter_is_called():
    """A 300-character component name once failed the plot with ENAMETOOLONG (255 bytes at most)."""
    from phantom_cosim.app.sweep_plots import sweep_plot_name

    assert sweep_plot_name("controller.Kp[3]") == "sweep_controller.Kp_3.png"
    assert sweep_plot_name("planner.waypoints[2,3]") == "sweep_planner.waypoints_2_3.png"
    first, second = sweep_plot_name("p" * 300 + ".l1"), sweep_plot_name("p" * 300 + ".l2")
    assert first != second and len(first.encode()) <= 255 and len(second.encode()) <= 255
    assert "/" not in sweep_plot_name("a/b.c[1]") and "\n" not in sweep_plot_name("a\nb.c")


@pytest.mark.parametrize("address", ["not an address", "http://127.0.0.1:8787"])  # the second: a dashboard's
@pytest.mark.parametrize("command", ["sweep", "tune"])
def test_a_scheduler_address_dask_cannot_read_is_refused_as_an_argument(ssp, tmp_path, capsys, command, address):
    from phantom_cosim.app.cli import main

    with pytest.raises(SystemExit) as exit_status:
        main([command, "--ssp", str(ssp), "--vary", "controller.Kp[1]=10:20:2", "--out", str(tmp_path / "s"),
              "--scheduler", address])
    assert exit_status.value.code == 2
    assert f"{address!r} is not a Dask scheduler address (expected tcp://HOST:PORT)" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


@pytest.mark.parametrize("command", ["sweep", "tune"])
def test_more_local_workers_than_cores_are_refused_before_any_starts(ssp, tmp_path, capsys, command):
    import os

    from phantom_cosim.app.cli import main
    from phantom_cosim.app.local_cluster import local_cores

    cores = len(os.sched_getaffinity(0))  # what taskset or a container leaves this process
    assert local_cores() == cores
    with pytest.raises(SystemExit) as exit_status:
        main([command, "--ssp", str(ssp), "--vary", "controller.Kp[1]=10:20:2", "--out", str(tmp_path / "s"),
              "--workers", str(cores + 1)])
    assert exit_status.value.code == 2
    assert (f"--workers {cores + 1}: this process may run on {cores} core(s) of this machine; give 0 to {cores}, "
            "or send the runs to a --scheduler") in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_a_negative_seed_of_the_random_draws_is_refused(ssp, tmp_path, capsys):
    from phantom_cosim.app.cli import main

    with pytest.raises(SystemExit) as exit_status:
        main(["sweep", "--ssp", str(ssp), "--vary", "controller.Kp[1]=10:20", "--random", "2", "--seed", "-1",
              "--out", str(tmp_path / "s")])
    assert exit_status.value.code == 2 and "-1 as a seed: give at least 0" in capsys.readouterr().err


@pytest.mark.parametrize("kind, message", [
    ("random bytes", r"s/sweep\.csv is not a sweep table \('utf-8' codec can't decode"),
    ("a folder", r"--out .*/s: sweep\.csv there is a folder where this command writes a file"),
])
def test_resuming_a_sweep_whose_table_is_not_one_exits_2_naming_it(ssp, tmp_path, capsys, kind, message):
    from phantom_cosim.app.cli import main

    arguments = ["sweep", "--ssp", str(ssp), "--vary", "controller.Kp[3]=20,60", "--stop-time", str(STOP),
                 "--workers", "0", "--out", str(tmp_path / "s")]
    assert main(arguments) == 0
    table = tmp_path / "s" / "sweep.csv"
    table.unlink()
    if kind == "a folder":
        table.mkdir()
    else:
        table.write_bytes(bytes(range(128, 256)) * 8)
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_status:
        main(arguments + ["--resume"])
    err = capsys.readouterr().err
    assert exit_status.value.code == 2 and re.search(message, err) and "Traceback" not in err, err


def test_a_scheduler_that_does_not_answer_is_named_with_the_time_waited(ssp, tmp_path, capsys, monkeypatch):
    from phantom_cosim.app import runs
    from phantom_cosim.app.cli import main

    monkeypatch.setattr(runs, "SCHEDULER_TIMEOUT", 1.0)
    status = main(["sweep", "--ssp", str(ssp), "--vary", "controller.Kp[1]=10:20:2", "--out", str(tmp_path / "s"),
                   "--scheduler", "tcp://127.0.0.1:1"])
    assert status == 1
    err = capsys.readouterr().err
    assert "no Dask scheduler answered at tcp://127.0.0.1:1 within 1 s" in err and "Traceback" not in err


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_is_a_bar_on_a_terminal_and_a_few_plain_lines_in_a_log():
    from phantom_cosim.app.runs import Progress

    log, terminal = io.StringIO(), _Terminal()
    for stream in (log, terminal):
        progress = Progress(100, stream=stream)
        for _ in range(100):
            progress.update()
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and "#" not in log.getvalue()
    assert 10 <= len(lines) <= 11 and lines[-1].startswith("100/100 runs, 0 failed")
    assert terminal.getvalue().count("\r") == 100 and "[" + "#" * 30 + "] 100/100 runs" in terminal.getvalue()


def test_a_sweep_holds_its_folder_until_its_plots_are_written(ssp, tmp_path, monkeypatch):
    """Another sweep started while the plots are written would replace the table under them."""
    from phantom_cosim.app import sweep_plots
    from phantom_cosim.app.cli import main
    from phantom_cosim.outputs import FolderInUse, FolderLock

    real_plots, seen = sweep_plots.write_sweep_plots, []

    def plots_while_checking_the_lock(rows, names, out_dir, units):
        with pytest.raises(FolderInUse):
            with FolderLock(out_dir):
                pass
        seen.append(True)
        return real_plots(rows, names, out_dir, units)

    monkeypatch.setattr(sweep_plots, "write_sweep_plots", plots_while_checking_the_lock)
    assert main(["sweep", "--ssp", str(ssp), "--vary", "controller.Kp[1]=10,20", "--stop-time", "0.05",
                 "--workers", "0", "--out", str(tmp_path / "s")]) == 0
    assert seen == [True]


def two_plant_ssp(native_ssp, target):
    """The loop with a second plant driven by the same torques: a system a run accepts (with
    no task metrics) but whose one loop a sweep or a tuning cannot tell."""
    def edit(name, data):
        if name != "SystemStructure.ssd":
            return data
        text = data.decode()
        start = text.index('<ssd:Component name="plant"')
        end = text.index("</ssd:Component>", start) + len("</ssd:Component>")
        text = text[:end] + text[start:end].replace('name="plant"', 'name="plant2"') + text[end:]
        driven = "".join(f'<ssd:Connection startElement="controller" startConnector="tau[{i}]" endElement="plant2" '
                         f'endConnector="tau[{i}]"/>' for i in (1, 2, 3))
        return text.replace("</ssd:Connections>", driven + "</ssd:Connections>").encode()
    return edited_ssp(native_ssp, target, edit)


@pytest.mark.parametrize("command", [["sweep", "--vary", "controller.Kp[1]=500,600"],
                                     ["tune", "--max-evaluations", "2"]])
def test_a_sweep_or_tuning_of_a_system_with_two_plants_is_refused_before_any_run(native_ssp, tmp_path, command):
    ssp = two_plant_ssp(native_ssp, tmp_path / "two.ssp")
    completed = subprocess.run([*COMMAND, *command, "--ssp", str(ssp), "--workers", "0", "--out", "out"],
                               cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert completed.returncode == 2, completed.stderr
    assert "exactly one PhantomPlant component (the plant); the system has 2: plant, plant2" in completed.stderr
    assert "Traceback" not in completed.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", [["sweep", "--vary", "controller.Kp[1]=500,600"],
                                     ["tune", "--max-evaluations", "2"]])
def test_workers_that_die_while_the_cluster_starts_end_the_command_with_a_message(native_ssp, tmp_path, command):
    import os

    # Every worker process Dask spawns ends at once, as one killed while it starts.
    (tmp_path / "site").mkdir()
    (tmp_path / "site" / "sitecustomize.py").write_text(
        "import os, sys\nif any('spawn_main' in a for a in sys.orig_argv):\n    os._exit(3)\n")
    environment = dict(os.environ, PYTHONPATH=str(tmp_path / "site"))
    completed = subprocess.run([*COMMAND, *command, "--ssp", str(native_ssp), "--workers", "2", "--out", "out"],
                               cwd=tmp_path, capture_output=True, text=True, timeout=300, env=environment)
    assert completed.returncode == 1, completed.stderr
    assert "Traceback" not in completed.stderr
    assert "error: the Dask cluster of 2 worker process(es) did not start" in completed.stderr
    assert "run serially with --workers 0" in completed.stderr


def test_a_full_disk_stops_a_sweep_with_whole_rows_and_the_command_that_resumes_it(native_ssp, tmp_path):
    import resource

    arguments = [*COMMAND, "sweep", "--ssp", str(native_ssp), "--vary", "controller.Kp[1]=100:1000:12", "--workers",
                 "0", "--stop-time", "0.2"]
    whole = subprocess.run([*arguments, "--out", "whole"], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert whole.returncode == 0, whole.stderr  # and the FMUs are unpacked in the cache from here on
    limit = 4000  # bytes a file may grow to: a disk that fills after a few rows
    cut = subprocess.run([*arguments, "--out", "cut"], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                         preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit)))
    assert cut.returncode == 1 and "Traceback" not in cut.stderr, cut.stderr
    assert re.search(r"cannot write cut/sweep.csv: File too large \(its \d+ rows before are kept\); once there is "
                     r"room, continue with: .* --resume", cut.stderr)
    text = (tmp_path / "cut" / "sweep.csv").read_text()
    assert text.endswith("\n") and 1 < len(read_table(tmp_path / "cut" / "sweep.csv")) < 12
    resumed = subprocess.run([*arguments, "--out", "cut", "--resume"], cwd=tmp_path, capture_output=True, text=True,
                             timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert (tmp_path / "cut" / "sweep.csv").read_bytes() == (tmp_path / "whole" / "sweep.csv").read_bytes()


@pytest.mark.slow
def test_a_scheduler_without_workers_is_refused_before_anything_runs():
    from dask.distributed import LocalCluster

    from phantom_cosim.app.runs import SchedulerUnreachable

    with LocalCluster(n_workers=0, processes=True, dashboard_address=None) as empty:
        with pytest.raises(SchedulerUnreachable, match=r"has no worker \(none joined within 10 s\): start one with "
                                                        r"'dask worker tcp://"):
            Executor(scheduler=empty.scheduler_address)


def _free_port() -> int:
    import socket

    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.mark.slow
def test_a_cluster_of_separate_scheduler_and_worker_processes_gives_the_serial_results(native_ssp, tmp_path):
    """`dask scheduler` and two `dask worker` processes, as a user starts them (not a LocalCluster)."""
    import shutil
    import sys
    from pathlib import Path

    dask = Path(sys.executable).with_name("dask")
    if not dask.exists():
        dask = shutil.which("dask")
    if dask is None:
        pytest.skip("no dask command-line tool next to this Python")
    address = f"tcp://127.0.0.1:{_free_port()}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    processes = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1],
                                   "--no-dashboard"], **quiet)]
    try:
        processes += [subprocess.Popen([str(dask), "worker", address, "--nthreads", "1", "--nworkers", "1",
                                        "--no-dashboard"], **quiet) for _ in range(2)]
        from dask.distributed import Client
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        sweep = ["sweep", "--ssp", str(native_ssp), "--vary", "controller.Kp[1]=60:140:6", "--stop-time", "1"]
        tune = ["tune", "--ssp", str(native_ssp), "--method", "cmaes", "--population", "4", "--max-evaluations", "9",
                "--trajectory", "-0.03,0,0.04; 0.03,0,0.04"]
        for name, arguments in (("sweep", sweep), ("tune", tune)):
            for where, executor in (("serial", ["--workers", "0"]), ("cluster", ["--scheduler", address,
                                                                                  "--batch", "2"])):
                completed = subprocess.run([*COMMAND, *arguments, *executor, "--out", f"{name}-{where}"],
                                           cwd=tmp_path, capture_output=True, text=True, timeout=600)
                assert completed.returncode == 0, completed.stderr
        assert (tmp_path / "sweep-serial" / "sweep.csv").read_bytes() == \
            (tmp_path / "sweep-cluster" / "sweep.csv").read_bytes()
        serial, cluster = (json.loads((tmp_path / f"tune-{where}" / "tune.json").read_text())
                           for where in ("serial", "cluster"))
        assert serial["tuned_gains"] == cluster["tuned_gains"] and serial["tuning"] == cluster["tuning"]
    finally:
        for process in processes:
            process.terminate()
        for process in processes:
            process.wait(timeout=30)


def test_an_automatic_batch_lasts_about_a_tenth_of_a_second_and_leaves_every_worker_two_tasks():
    from phantom_cosim.app.runs import MAX_BATCH, TASK_SECONDS, automatic_batch

    assert automatic_batch(0.005, 1000, 2) == 20  # 20 runs of 5 ms: a task of 0.1 s
    assert automatic_batch(0.5, 1000, 2) == 1  # a long run is a task of its own
    assert automatic_batch(0.001, 20, 4) == 2  # 20 runs left on 4 workers: two tasks each
    assert automatic_batch(1e-9, 10**6, 1) == MAX_BATCH
    for run_seconds in (0.001, 0.004, 0.02):
        for remaining, workers in ((7, 2), (100, 3), (5000, 64)):
            batch = automatic_batch(run_seconds, remaining, workers)
            assert 1 <= batch <= max(1, remaining // (2 * workers))
            assert batch * run_seconds <= TASK_SECONDS + run_seconds


def test_an_ssp_rebuilt_in_place_reaches_the_cluster_anew(native_ssp, tmp_path):
    """The cluster's copy of an .ssp goes by its content, not its path: the same path with other
    gains in its parameter set gives the other gains' run."""
    import shutil

    path = tmp_path / "system.ssp"
    shutil.copy(native_ssp, path)
    with Executor(1) as cluster:
        before = dict(cluster.map(path, {0: {}}, 0.2, None))[0]
        edited_ssp(native_ssp, tmp_path / "stiffer.ssp", lambda name, data: data.replace(
            b'name="Kp[1]"><ssv:Real value="100.0"', b'name="Kp[1]"><ssv:Real value="400.0"')
            if name == "resources/controller.ssv" else data).replace(path)
        after = dict(cluster.map(path, {0: {}}, 0.2, None))[0]
    with Executor(0) as serial:
        expected = dict(serial.map(path, {0: {}}, 0.2, None))[0]
    assert before["status"] == after["status"] == "ok"
    assert after["error_max_abs_x_m"] != before["error_max_abs_x_m"]
    assert after == expected
