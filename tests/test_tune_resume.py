"""A tuning keeps every evaluation as it goes (--out/tune_evaluations.jsonl) and continues with
--resume to the result an uninterrupted one gives (Nelder-Mead is deterministic given its
evaluations); a checkpoint of another tuning, or one left without --resume, is refused."""

import json
import re
import signal
import subprocess

import numpy as np
import pytest

from helpers import COMMAND, stopped_by_signal

TUNE = ["tune", "--workers", "0", "--trajectory", "-0.03,0,0.04; 0.03,0,0.04"]


def tune(ssp, out, *options, cwd):
    return subprocess.run(COMMAND + TUNE + ["--ssp", str(ssp), "--out", str(out), *options], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.slow
def test_a_resumed_tuning_ends_where_an_uninterrupted_one_does(ssp, tmp_path):
    whole = tune(ssp, "whole", "--max-evaluations", "8", cwd=tmp_path)
    assert whole.returncode == 0, whole.stderr
    first = tune(ssp, "parts", "--max-evaluations", "4", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    second = tune(ssp, "parts", "--max-evaluations", "8", "--resume", cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    expected, resumed = (json.loads((tmp_path / name / "tune.json").read_text()) for name in ("whole", "parts"))
    assert resumed["tuned_gains"] == expected["tuned_gains"] and resumed["evaluations"] == expected["evaluations"] == 8
    assert resumed["tuning"]["tuned_cost"] == expected["tuning"]["tuned_cost"]
    lines = (tmp_path / "parts" / "tune_evaluations.jsonl").read_text().splitlines()
    assert len(lines) == 1 + 1 + 8  # the settings, the start, the search's evaluations


def test_a_checkpoint_left_in_the_folder_is_not_overwritten_without_resume(ssp, tmp_path):
    (tmp_path / "t").mkdir()
    stored = '{"settings": {}}\n{"gains": [1, 2, 3, 4, 5, 6, 7, 8, 9], "cost": 1.0, "rows": []}\n'
    (tmp_path / "t" / "tune_evaluations.jsonl").write_text(stored)
    completed = tune(ssp, "t", "--max-evaluations", "2", cwd=tmp_path)
    assert completed.returncode == 2 and "holds the evaluations of an earlier tuning: continue it with --resume" \
        in completed.stderr
    assert (tmp_path / "t" / "tune_evaluations.jsonl").read_text() == stored


def test_a_checkpoint_of_a_tuning_that_evaluated_nothing_is_started_afresh(ssp, tmp_path):
    """What a tuning leaves when its cluster did not start: its settings and no evaluation."""
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "tune_evaluations.jsonl").write_text('{"settings": {"speed": 0.2}}\n')
    completed = tune(ssp, "t", "--max-evaluations", "2", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    lines = (tmp_path / "t" / "tune_evaluations.jsonl").read_text().splitlines()
    assert json.loads(lines[0])["settings"]["speed"] != 0.2 and len(lines) == 1 + 1 + 2


def test_resuming_with_other_settings_names_what_differs(ssp, tmp_path):
    (tmp_path / "t").mkdir()
    checkpoint = tmp_path / "t" / "tune_evaluations.jsonl"
    checkpoint.write_text(json.dumps({"settings": {"speed": 0.2}}) + "\n")
    completed = tune(ssp, "t", "--max-evaluations", "2", "--resume", cwd=tmp_path)
    assert completed.returncode == 2, completed.stderr
    assert "is of a tuning with other settings (method, speed, ssp, trajectories, variations)" in completed.stderr


@pytest.mark.slow
def test_a_tuning_stopped_by_sigterm_keeps_its_evaluations_and_says_how_to_resume(ssp, tmp_path):
    checkpoint = tmp_path / "t" / "tune_evaluations.jsonl"
    returncode, stderr = stopped_by_signal(TUNE + ["--ssp", str(ssp), "--out", "t", "--max-evaluations", "50"],
                                           tmp_path, checkpoint, 3, signal.SIGTERM, 300)
    assert returncode == 143, stderr
    assert "the evaluations so far are in t/tune_evaluations.jsonl; continue with: phantom-cosim tune" in stderr
    assert "--resume" in stderr and "Traceback" not in stderr
    assert len(checkpoint.read_text().splitlines()) >= 3
    resumed = tune(ssp, "t", "--max-evaluations", "3", "--resume", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr


CMAES = ["--method", "cmaes", "--population", "6", "--seed", "3"]


def test_a_cmaes_tuning_resumed_ends_where_an_uninterrupted_one_does(native_ssp, tmp_path):
    whole = tune(native_ssp, "whole", *CMAES, "--max-evaluations", "19", cwd=tmp_path)
    assert whole.returncode == 0, whole.stderr
    first = tune(native_ssp, "parts", *CMAES, "--max-evaluations", "7", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    second = tune(native_ssp, "parts", *CMAES, "--max-evaluations", "19", "--resume", cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    expected, resumed = (json.loads((tmp_path / name / "tune.json").read_text()) for name in ("whole", "parts"))
    assert expected["search"] == {"method": "cmaes", "population": 6, "seed": 3, "stopped_by": (
        "the budget: 19 evaluations done, and one more generation of 6 would pass --max-evaluations 19")}
    assert "search stopped by the budget: 19 evaluations done" in whole.stdout
    assert resumed["search"] == expected["search"]
    assert expected["evaluations"] == 1 + 3 * 6  # the start, then three generations
    assert resumed["tuned_gains"] == expected["tuned_gains"] and resumed["evaluations"] == expected["evaluations"]
    other_seed = tune(native_ssp, "seed4", *CMAES[:-1], "4", "--max-evaluations", "19", cwd=tmp_path)
    assert json.loads((tmp_path / "seed4" / "tune.json").read_text())["tuned_gains"] != expected["tuned_gains"]
    assert other_seed.returncode == 0


def test_a_cmaes_tuning_gives_the_same_gains_serially_and_on_workers_in_batches(native_ssp, tmp_path):
    serial = tune(native_ssp, "serial", *CMAES, "--max-evaluations", "13", cwd=tmp_path)
    assert serial.returncode == 0, serial.stderr
    command = [c if c != "0" else "2" for c in TUNE]  # --workers 2
    batched = subprocess.run(COMMAND + command + ["--ssp", str(native_ssp), "--out", "batched", *CMAES,
                                                  "--max-evaluations", "13", "--batch", "4"],
                             cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert batched.returncode == 0, batched.stderr
    first, second = (json.loads((tmp_path / name / "tune.json").read_text()) for name in ("serial", "batched"))
    assert first["tuned_gains"] == second["tuned_gains"] and first["tuning"] == second["tuning"]


@pytest.mark.parametrize("options, message", [
    (["--population", "1"], "1 candidates: give at least 2"),
    (["--population", "8", "--max-evaluations", "8"], "--max-evaluations 8 is less than the start and one "
                                                      "generation of 8 candidates"),
    (["--seed", "0"], "0 as a seed: give 1 to 4294967295"),
    (["--seed", str(2**40)], f"{2**40} as a seed: give 1 to 4294967295"),  # CMA-ES takes 32-bit seeds
    (["--seed", str(2**64)], f"{2**64} as a seed: give 1 to 4294967295"),
])
def test_a_population_search_that_cannot_run_is_refused(native_ssp, tmp_path, options, message):
    completed = tune(native_ssp, "t", "--method", "cmaes", *options, cwd=tmp_path)
    assert completed.returncode == 2 and message in completed.stderr, completed.stderr
    assert not (tmp_path / "t").exists()


def test_a_robust_tuning_averages_its_cost_over_the_declared_plant_variations(native_ssp, tmp_path):
    from phantom_cosim.app.tune_cost import trajectory_cost

    completed = tune(native_ssp, "t", "--vary", "plant.ma=+-20%:3", "--max-evaluations", "3", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    assert "cost on the tuning trajectories and 3 variations" in completed.stdout
    report = json.loads((tmp_path / "t" / "tune.json").read_text())
    masses = [v["plant.ma"] for v in report["search"]["variations"]]
    assert masses == pytest.approx([0.0202 * 0.8, 0.0202, 0.0202 * 1.2])
    rows = report["tuning"]["start_rows"]  # one trajectory, three masses
    assert len(rows) == 3 and len({row["error_mean_abs_z_m"] for row in rows}) == 3
    assert report["tuning"]["start_cost"] == pytest.approx(np.mean([trajectory_cost(row) for row in rows]))


def test_a_variation_the_start_gains_cannot_run_is_refused_before_the_search(native_ssp, tmp_path):
    completed = tune(native_ssp, "t", "--vary", "plant.tau_max[2]=0.32,0.0", "--max-evaluations", "3", cwd=tmp_path)
    assert completed.returncode == 2, completed.stderr
    assert "with the system's gains the run of tuning trajectory 1 with plant.tau_max[2] = 0 fails" in completed.stderr
    assert not (tmp_path / "t").exists()


def test_a_variation_that_makes_the_task_unreachable_is_refused_naming_it(native_ssp, tmp_path):
    completed = tune(native_ssp, "t", "--vary", "plant.l1=0.02", "--vary", "plant.l2=0.02", "--max-evaluations", "3",
                     cwd=tmp_path)
    assert completed.returncode == 2, completed.stderr
    assert ("the run of tuning trajectory 1 with plant.l1 = 0.02, plant.l2 = 0.02 fails (waypoint 1 point "
            "(-0.03, 0, 0.04) m is unreachable") in completed.stderr


def test_tuning_judges_torque_against_each_runs_own_actuator_limits(native_ssp):
    """plant.tau_max[1] = 0.05 N.m: the start's peak on joint 1 is far above it, so the run is
    over its limits (as its metrics say) and pays the penalty; the published limit would pass it."""
    from phantom_cosim.app.runs import Executor
    from phantom_cosim.app.tune import Tuner
    from phantom_cosim.app.tune_cost import PENALTY, TORQUE_HEADROOM, trajectory_cost, within_actuator_limits
    from phantom_cosim.model import CONTINUOUS_TORQUE

    trajectory = [(-0.03, 0.0, 0.04), (0.03, 0.0, 0.04)]
    with Executor(0) as serial:
        nominal, weak = (Tuner(native_ssp, serial, [trajectory], variations=[variation]).evaluate_many(
            [np.array([100, 200, 31, 25, 100, 14.5, 6.85, 4, 1.85])])[0].rows[0]
            for variation in ({}, {"plant.tau_max[1]": 0.05}))
    assert weak["tau_limit_1_Nm"] == 0.05 and nominal["tau_limit_1_Nm"] == CONTINUOUS_TORQUE[0]
    peak = weak["tau_peak_1_Nm"]
    assert 0.05 < peak < CONTINUOUS_TORQUE[0] and weak["tau_limit_exceeded"] is True
    assert within_actuator_limits(nominal) and not within_actuator_limits(weak)
    penalty = PENALTY * (peak / (TORQUE_HEADROOM * 0.05) - 1)
    assert trajectory_cost(weak) == pytest.approx(trajectory_cost(nominal) + penalty, rel=1e-9)


def test_the_search_starts_from_the_systems_gains(native_ssp, tmp_path):
    from helpers import edited_ssp

    stiffer = edited_ssp(native_ssp, tmp_path / "stiffer.ssp", lambda name, data: data.replace(
        b'name="Kp[1]"><ssv:Real value="100.0"', b'name="Kp[1]"><ssv:Real value="150.0"')
        if name == "resources/controller.ssv" else data)
    completed = tune(stiffer, "t", "--max-evaluations", "1", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    report = json.loads((tmp_path / "t" / "tune.json").read_text())
    assert report["start_gains"]["controller.Kp[1]"] == 150.0 == report["tuned_gains"]["controller.Kp[1]"]
    assert report["start_gains"]["controller.Kp[2]"] == 200.0
    zero = edited_ssp(native_ssp, tmp_path / "zero.ssp", lambda name, data: data.replace(
        b'name="Kp[1]"><ssv:Real value="100.0"', b'name="Kp[1]"><ssv:Real value="0"')
        if name == "resources/controller.ssv" else data)
    refused = tune(zero, "z", "--max-evaluations", "1", cwd=tmp_path)
    assert refused.returncode == 2 and "controller.Kp[1] = 0; the search scales the gains" in refused.stderr


@pytest.mark.parametrize("options", [["--population", "12"], ["--seed", "3"], ["--population", "4", "--seed", "1"]])
def test_the_options_of_cmaes_are_refused_with_nelder_mead(native_ssp, tmp_path, options):
    """Nelder-Mead has neither a population nor random draws: the options would be ignored."""
    completed = tune(native_ssp, "t", "--method", "nelder-mead", *options, cwd=tmp_path)
    given = " and ".join(option for option in options if option.startswith("--"))
    assert completed.returncode == 2, completed.stderr
    assert (f"{given}: for --method cmaes only (nelder-mead has no population and draws no random numbers)"
            in completed.stderr)
    assert not (tmp_path / "t").exists()


def test_resuming_from_a_checkpoint_that_is_not_one_exits_2_naming_it(native_ssp, tmp_path):
    (tmp_path / "bytes").mkdir()
    (tmp_path / "bytes" / "tune_evaluations.jsonl").write_bytes(bytes(range(128, 256)) * 4)
    (tmp_path / "folder" / "tune_evaluations.jsonl").mkdir(parents=True)
    damaged = tune(native_ssp, "bytes", "--max-evaluations", "2", "--resume", cwd=tmp_path)
    assert damaged.returncode == 2 and "Traceback" not in damaged.stderr, damaged.stderr
    assert "bytes/tune_evaluations.jsonl is not a tuning checkpoint ('utf-8' codec can't decode" in damaged.stderr
    folder = tune(native_ssp, "folder", "--max-evaluations", "2", "--resume", cwd=tmp_path)
    assert folder.returncode == 2 and "Traceback" not in folder.stderr, folder.stderr
    assert "tune_evaluations.jsonl there is a folder where this command writes a file" in folder.stderr


def test_a_full_disk_stops_a_tuning_with_whole_evaluations_and_the_command_that_resumes_it(native_ssp, tmp_path):
    import resource

    whole = tune(native_ssp, "whole", "--max-evaluations", "8", cwd=tmp_path)
    assert whole.returncode == 0, whole.stderr  # and the FMUs are unpacked in the cache from here on
    # Bytes a file may grow to: a disk that fills halfway through the evaluations.
    limit = (tmp_path / "whole" / "tune_evaluations.jsonl").stat().st_size // 2
    cut = subprocess.run(COMMAND + TUNE + ["--ssp", str(native_ssp), "--out", "cut", "--max-evaluations", "8"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=600,
                         preexec_fn=lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit)))
    assert cut.returncode == 1 and "Traceback" not in cut.stderr, cut.stderr
    assert re.search(r"cannot write cut/tune_evaluations.jsonl: File too large \(its \d+ evaluations before are "
                     r"kept\); once there is room, continue with: .* --resume", cut.stderr), cut.stderr
    checkpoint = (tmp_path / "cut" / "tune_evaluations.jsonl").read_text()
    assert checkpoint.endswith("\n") and 2 < len(checkpoint.splitlines()) < 1 + 8
    resumed = tune(native_ssp, "cut", "--max-evaluations", "8", "--resume", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    expected, continued = (json.loads((tmp_path / name / "tune.json").read_text()) for name in ("whole", "cut"))
    assert continued["tuned_gains"] == expected["tuned_gains"] and continued["tuning"] == expected["tuning"]
