"""`phantom-cosim check` (a test bench for one block) and `phantom-cosim compare` (runs side by side)."""

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from helpers import COMMAND
from phantom_cosim.app.check import run_checks

REPOSITORY = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def stiff_pid(tmp_path_factory):
    """A controller with other gains (Kp twice the report's in x and y), built as a user would."""
    from phantom_cosim.fmu.build import build_block_fmu

    folder = tmp_path_factory.mktemp("stiff")
    for script in (REPOSITORY / "examples" / "stiff_pid.py", REPOSITORY / "fmus" / "controller" / "cartesian_pid.py"):
        shutil.copy(script, folder)
    return build_block_fmu([folder / "stiff_pid.py", folder / "cartesian_pid.py"], "StiffPid", folder / "StiffPid.fmu")


def statuses(checks):
    return {c.name: c.status for c in checks}


@pytest.mark.parametrize("role", ["planner", "controller", "plant"])
def test_the_projects_python_free_blocks_pass_every_check_as_their_roles(native_fmus, native_ssp, role):
    checks, _ = run_checks(native_fmus[role], role, native_ssp)
    assert set(statuses(checks).values()) == {"pass"}, [(c.name, c.detail) for c in checks if c.status != "pass"]
    assert len(checks) == 8


def test_the_planner_offered_as_the_controller_fails_its_interface_naming_what_is_missing(fmus, native_ssp):
    checks, loops = run_checks(fmus["planner"], "controller", native_ssp)
    interface = next(c for c in checks if c.name.startswith("interface"))
    assert interface.status == "fail" and not loops
    assert "p_ref[1] is an output, the system needs an input" in interface.detail
    assert "no variable tau[1] (an output the system connects" in interface.detail


def test_the_example_fmu_script_run_as_a_program_says_what_it_is():
    completed = subprocess.run([sys.executable, str(REPOSITORY / "examples" / "stiff_pid.py")], capture_output=True,
                               text=True, timeout=60)
    assert completed.returncode == 1 and "Traceback" not in completed.stderr
    assert "is an FMU script, not a program: build it into an FMU beside a copy of " \
           "fmus/controller/cartesian_pid.py" in completed.stderr


def test_a_controller_with_other_gains_fails_the_reference_and_passes_as_its_own(stiff_pid, ssp):
    from phantom_cosim.app.reference import LoopSetup, simulate_in_process
    from phantom_cosim.master.parameters import resolve_parameters
    from phantom_cosim.master.ssp import load_system

    judged = statuses(run_checks(stiff_pid, "controller", ssp)[0])
    assert judged["reference: the CartesianPid cross-check"] == "fail"
    checks, loops = run_checks(stiff_pid, "controller", ssp, interface_only=True)
    assert set(statuses(checks).values()) == {"pass", "report"}
    (candidate, metrics, _), (_, reference_metrics, _) = loops["default task"]
    # The loop the check ran is the one of the report's PID with Kp doubled in x and y, computed
    # here without FMUs, and it tracks differently from the reference block's.
    with load_system(ssp) as system:
        setup = LoopSetup.from_system(system, resolve_parameters(system))
    setup.gains = (setup.gains[0] * [2.0, 2.0, 1.0], *setup.gains[1:])
    independent = simulate_in_process(setup, candidate.time)
    assert np.max(np.abs(candidate.vector("plant.p") - independent["p"])) <= 1e-12
    assert np.max(np.abs(np.array(metrics["error_mean_abs_m"]) - reference_metrics["error_mean_abs_m"])) > 1e-5


def test_the_check_command_writes_its_report_and_exits_by_its_verdict(stiff_pid, native_ssp, tmp_path):
    def check(*options):
        return subprocess.run([*COMMAND, "check", str(stiff_pid), "--ssp", str(native_ssp), *options], cwd=tmp_path,
                              capture_output=True, text=True, timeout=300)
    judged = check("--out", "judged")
    assert judged.returncode == 1, judged.stderr
    assert "StiffPid.fmu as the controller" in judged.stdout  # the role found by its connectors
    assert "FAIL   reference: the CartesianPid cross-check" in judged.stdout
    assert "the system's parameter sets give Kp[1], Kp[2] other values than the FMU's start values" in judged.stdout
    own = check("--interface-only", "--out", "own")
    assert own.returncode == 0, own.stdout + own.stderr
    report = json.loads((tmp_path / "own" / "check.json").read_text())
    assert report["passed"] is True and report["role"] == "controller"
    assert (tmp_path / "own" / "check.png").stat().st_size > 10_000
    # "tracking error" is one figure, defined where it is printed: the mean of the per-axis means.
    loop = next(c for c in report["checks"] if c["name"] == "closed loop: default task")
    printed = re.search(r"tracking error (\S+) mm \(reference (\S+) mm\)", loop["detail"])
    figures = loop["numbers"]["error_mean_abs_m"]
    assert float(printed[1]) == round(np.mean(figures["candidate"]) * 1e3, 3)
    assert float(printed[2]) == round(np.mean(figures["reference"]) * 1e3, 3)
    assert "(tracking error: the mean over x, y, z of each axis's mean |p_ref - p| over the run)" in own.stdout
    assert report["tracking_error"] == "the mean over x, y, z of each axis's mean |p_ref - p| over the run"
    assert check("--as", "pilot").returncode == 2


def run(args, cwd):
    return subprocess.run([*COMMAND, *args], cwd=cwd, capture_output=True, text=True, timeout=300)


def test_compare_shows_gravity_compensation_taking_the_z_error_from_2_mm_to_under_0_1(native_ssp, tmp_path):
    for out, extra in (("base", []), ("gc", ["--param", "controller.gravity_compensation=true"])):
        assert run(["run", "--ssp", str(native_ssp), "--out", out, *extra], tmp_path).returncode == 0
    compared = run(["compare", "base", "gc"], tmp_path)
    assert compared.returncode == 0, compared.stderr
    rows = {row["metric"]: row for row in json.loads((tmp_path / "compare" / "compare.json").read_text())["metrics"]}
    base, gc = rows["mean error z (mm)"]["values"]
    assert base == pytest.approx(-2.0, abs=0.1) and abs(gc) < 0.1  # the report's -2.0 mm, then gone
    assert rows["mean error z (mm)"]["minus_first"][0] == pytest.approx(gc - base)
    assert "mean error z (mm)" in compared.stdout and (tmp_path / "compare" / "compare.png").is_file()


def test_compare_refuses_runs_of_different_tasks_unless_told(native_ssp, tmp_path):
    for out, extra in (("base", []), ("other", ["--waypoints", "-0.03,0,0.04; 0.03,0.02,0.05",
                                                 "--stop-time", "3"])):
        assert run(["run", "--ssp", str(native_ssp), "--out", out, *extra], tmp_path).returncode == 0
    refused = run(["compare", "base", "other"], tmp_path)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert "the desired paths of base and other differ by up to" in refused.stderr
    assert "--any-task" in refused.stderr and not (tmp_path / "compare").exists()
    assert run(["compare", "base", "other", "--any-task"], tmp_path).returncode == 0
    assert run(["compare", "base", "missing"], tmp_path).returncode == 2
    # The same task recorded every 10 ms is the same task.
    assert run(["run", "--ssp", str(native_ssp), "--out", "coarse", "--output-interval", "0.01"],
               tmp_path).returncode == 0
    assert run(["compare", "base", "coarse", "--out", "coarse-vs-base"], tmp_path).returncode == 0


def test_a_run_with_a_replacement_says_which_of_its_own_values_the_system_overrides(stiff_pid, native_ssp, tmp_path):
    warned = run(["run", "--ssp", str(native_ssp), "--fmu", f"controller={stiff_pid}", "--stop-time", "0.1"],
                 tmp_path)
    assert warned.returncode == 0, warned.stderr
    assert ("warning: the system's parameter sets give controller.Kp[1], controller.Kp[2] other values than "
            "StiffPid.fmu's own start values") in warned.stderr
    given = run(["run", "--ssp", str(native_ssp), "--fmu", f"controller={stiff_pid}", "--stop-time", "0.1",
                 "--param", "controller.Kp[1]=200", "--param", "controller.Kp[2]=400"], tmp_path)
    assert given.returncode == 0 and "parameter sets give" not in given.stderr
    # A sweep warns the same way, of what it does not vary.
    swept = run(["sweep", "--ssp", str(native_ssp), "--fmu", f"controller={stiff_pid}", "--stop-time", "0.05",
                 "--workers", "0", "--vary", "controller.Kp[1]=150,200"], tmp_path)
    assert swept.returncode == 0, swept.stderr
    assert ("warning: the system's parameter sets give controller.Kp[2] other values than StiffPid.fmu's own start "
            "values") in swept.stderr


def test_an_fmi3_controller_passes_every_check_in_the_fmi3_system(fmi3_fmus, fmi3_ssp):
    checks, _ = run_checks(fmi3_fmus["controller"], "controller", fmi3_ssp)
    assert set(statuses(checks).values()) == {"pass"}, [(c.name, c.detail) for c in checks if c.status != "pass"]


def test_check_says_what_it_was_given_instead_of_an_fmu_or_an_ssp(native_fmus, native_ssp, tmp_path):
    controller = str(native_fmus["controller"])
    (tmp_path / "notes.fmu").write_text("not a zip")
    for given, said in ((["/dev/zero"], "/dev/zero: is not a regular file (a device, pipe or socket)"),
                        ([str(tmp_path)], f"{tmp_path}: is a folder, not an FMU file"),
                        ([str(tmp_path / "notes.fmu")], "notes.fmu: is not an FMU (not a zip archive"),
                        ([str(tmp_path / "missing.fmu")], "missing.fmu: no such file"),
                        ([controller, "--ssp", controller], f"--ssp {controller}: CartesianPid.fmu has no "
                                                            "SystemStructure.ssd")):
        refused = run(["check", *given, "--out", "out"], tmp_path)
        assert refused.returncode == 2 and said in refused.stderr, refused.stderr
        assert "Traceback" not in refused.stderr and not (tmp_path / "out").exists()


def test_check_takes_its_output_folder_for_itself(native_fmus, native_ssp, tmp_path):
    import os

    from phantom_cosim.outputs import FolderLock

    (tmp_path / "out").mkdir()
    with FolderLock(tmp_path / "out"):
        refused = run(["check", str(native_fmus["controller"]), "--ssp", str(native_ssp), "--out", "out"], tmp_path)
    assert refused.returncode == 2, refused.stderr
    assert f"output folder out is in use by process {os.getpid()}" in refused.stderr
    assert not (tmp_path / "out" / "check.json").exists()
