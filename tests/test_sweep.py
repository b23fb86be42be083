"""Sweeps and tuning: specifications, identical rows on any executor, failures, resume, tuning."""

import csv
import json
import subprocess

import numpy as np
import pytest

from helpers import COMMAND
from phantom_cosim.model import CONTINUOUS_TORQUE
from phantom_cosim.runs import Executor
from phantom_cosim.sweep import SweepSpecError, make_cases, parse_variation, read_table, run_sweep
from phantom_cosim.tune import DEFAULT_VALIDATION, REPORT_GAINS, Tuner, tracking_error_mm, within_actuator_limits

STOP = 2.3


def test_variation_specifications(ssp):
    assert parse_variation("controller.Kp[3]=20,31,40").grid(None) == [20, 31, 40]
    assert parse_variation("controller.Kp[3]=20:40:3").grid(None) == [20.0, 30.0, 40.0]
    assert parse_variation("plant.ma=+-10%:3").grid(0.0202) == pytest.approx([0.01818, 0.0202, 0.02222])
    assert parse_variation("controller.gravity_compensation=true,false").grid(None) == [True, False]
    for bad in ("controller.Kp[3]", "Kp=1", "plant.ma=+-10:3", "plant.ma=a:b"):
        with pytest.raises(SweepSpecError):
            parse_variation(bad)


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
         {"plant.mbe": 0.0},                                   # refused by the FMU at initialization
         {"controller.gravity_compensation": True}]


def test_rows_do_not_depend_on_the_executor_and_failures_are_recorded(ssp, tmp_path):
    with Executor(0) as serial:
        rows = run_sweep(ssp, CASES, tmp_path / "serial", serial, stop_time=STOP)
    with Executor(2) as cluster:
        run_sweep(ssp, CASES, tmp_path / "cluster", cluster, stop_time=STOP)
    assert (tmp_path / "serial" / "sweep.csv").read_bytes() == (tmp_path / "cluster" / "sweep.csv").read_bytes()
    # An existing cluster, reached by its scheduler address as --scheduler does.
    from dask.distributed import LocalCluster
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as existing:
        with Executor(scheduler=existing.scheduler_address) as remote:
            run_sweep(ssp, CASES, tmp_path / "remote", remote, stop_time=STOP)
    assert (tmp_path / "remote" / "sweep.csv").read_bytes() == (tmp_path / "serial" / "sweep.csv").read_bytes()
    status = [r["status"] for r in rows]
    assert status == ["ok", "ok", "refused", "failed", "ok"]
    assert "plant.l1 = -1.0 m is outside its range" in rows[2]["error"]
    assert "parameter mbe = 0.0 kg is outside the allowed range" in rows[3]["error"]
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
    with pytest.raises(SweepSpecError, match="started with other cases"):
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


def test_tuned_gains_beat_the_report_on_a_held_out_trajectory(ssp, tmp_path):
    with Executor(2) as cluster:
        tuner = Tuner(ssp, cluster, log=lambda message: None)
        best = tuner.run(max_evaluations=30)
        before = tuner.evaluate(REPORT_GAINS, [DEFAULT_VALIDATION])
        after = tuner.evaluate(best.gains, [DEFAULT_VALIDATION])
    assert DEFAULT_VALIDATION not in tuner.trajectories
    # At least twice lower tracking error out of sample, with the torque inside the actuator limits.
    assert tracking_error_mm(after.rows[0]) < 0.5 * tracking_error_mm(before.rows[0])
    row = after.rows[0]
    assert within_actuator_limits(row)
    assert all(row[f"tau_peak_{j}_Nm"] <= limit for j, limit in zip((1, 2, 3), CONTINUOUS_TORQUE))


def test_cli_tune_reports_gains_metrics_and_plots(ssp, tmp_path):
    completed = subprocess.run(COMMAND + ["tune", "--ssp", str(ssp), "--out", "t", "--max-evaluations", "3",
                                          "--workers", "0"],
                               cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert "held-out trajectory: tracking error" in completed.stdout
    report = json.loads((tmp_path / "t" / "tune.json").read_text())
    assert report["evaluations"] == 3 and report["report_gains"]["controller.Kp[1]"] == 100.0
    assert np.isfinite(report["validation"]["tuned_cost"])
    for name in ("tune_progress.png", "tune_validation.png"):
        assert (tmp_path / "t" / name).exists()
