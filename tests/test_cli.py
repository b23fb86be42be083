"""The README's main command and the run options, in a subprocess as a user runs them."""

import csv
import json
import re
import subprocess

import numpy as np
import pytest

from helpers import COMMAND

PLOTS = ["force.png", "tip_position.png", "joint_angles.png", "tracking_error.png"]


def run(args, cwd, timeout=300):
    return subprocess.run(COMMAND + args, cwd=cwd, capture_output=True, text=True, timeout=timeout)


def read_rows(path):
    with open(path, newline="") as stream:
        rows = list(csv.reader(stream))
    return rows[0], np.array(rows[1:], dtype=float)


def test_readme_main_command_writes_results_metrics_and_plots(tmp_path):
    # The README's command, with the build folder in the test's folder instead of the checkout.
    completed = run(["run", "--build-dir", str(tmp_path / "build")], cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    # the build it starts: this machine's platform only, each FMU as it is done, what the FMUs carry
    assert "3 FMUs in 3 flavours with binaries for linux64, and" in completed.stderr
    assert len(re.findall(r"^phantom-cosim:   \w+/\w+\.fmu \(.*\): \d+\.\d s$", completed.stderr, re.MULTILINE)) == 9
    assert "phantom-cosim: PhantomCosim.ssp: its FMUs (fmus/) carry binaries for linux64\n" in completed.stderr
    out = tmp_path / "results"
    header, rows = read_rows(out / "results.csv")
    assert header[0] == "time" and "plant.p[1]" in header and "controller.F[3]" in header
    assert rows[-1, 0] == 3.0 and len(rows) == 3001
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"] is True
    for key in ("completion_time_s", "error_mean_m", "error_mean_abs_m", "error_max_abs_m",
                "tau_peak_abs_Nm", "joint_limit_margin_min_rad"):
        assert key in metrics
    from PIL import Image

    sizes = set()
    for name in PLOTS:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        sizes.add(Image.open(out / name).size)
    assert len(sizes) == 1  # every figure has the same three-panel layout
    assert "mean error (mm)" in completed.stdout
    tracking = re.search(r"tracking error: (\S+) mm \(the mean over x, y, z of each axis's mean \|p_ref - p\|",
                         completed.stdout)
    assert tracking and float(tracking[1]) == round(np.mean(metrics["error_mean_abs_m"]) * 1e3, 4)


def test_waypoints_start_the_plant_at_rest_on_the_first_one(ssp, tmp_path):
    completed = run(["run", "--ssp", str(ssp), "--out", "w", "--stop-time", "1.5",
                     "--waypoints", "0.02,0.01,0.03; -0.02,0.03,0.05", "--speed", "0.05",
                     "--param", "controller.gravity_compensation=true"], cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    header, rows = read_rows(tmp_path / "w" / "results.csv")
    p0 = rows[0, [header.index(f"plant.p[{i}]") for i in (1, 2, 3)]]
    assert p0 == pytest.approx([0.02, 0.01, 0.03], abs=1e-12)
    assert rows[0, [header.index(f"plant.qd[{i}]") for i in (1, 2, 3)]].tolist() == [0.0, 0.0, 0.0]
    metrics = json.loads((tmp_path / "w" / "metrics.json").read_text())
    # 0.049 m at 0.05 m/s
    assert metrics["trajectory_end_time_s"] == pytest.approx(np.linalg.norm([0.04, 0.02, 0.02]) / 0.05, abs=1e-3)


@pytest.mark.parametrize("step", [None, 0.0007])
def test_a_task_runs_to_a_point_of_the_grid_after_its_settling_time_with_no_shorter_last_step(ssp, step):
    from phantom_cosim.app.scenario import TASK_SETTLE_TIME, stop_time_for, task_values
    from phantom_cosim.master.ssp import load_system
    from phantom_cosim.model import LinePath

    waypoints = [(-0.03, 0.0, 0.04), (0.03, 0.02, 0.05)]  # the --help example: its path ends at 1.2806 s
    with load_system(ssp) as system:
        stop = stop_time_for(system, task_values(system, {}, waypoints, 0.05), step=step)
        h = step or system.step
        start = system.start_time
    settled = start + LinePath(waypoints, 0.05).end_time + TASK_SETTLE_TIME
    steps = (stop - start) / h
    assert abs(steps - round(steps)) < 1e-9 and settled <= stop < settled + h


def test_fail_on_limits_makes_a_run_past_the_torque_limits_exit_3_with_every_result_written(ssp, tmp_path):
    fast = ["run", "--ssp", str(ssp), "--speed", "1"]
    allowed = run(fast + ["--out", "allowed"], cwd=tmp_path)
    assert allowed.returncode == 0 and "TORQUE LIMIT EXCEEDED" in allowed.stdout
    failing = run(fast + ["--out", "failing", "--fail-on-limits"], cwd=tmp_path)
    assert failing.returncode == 3
    metrics = json.loads((tmp_path / "failing" / "metrics.json").read_text())
    over = [j for j, (peak, limit) in enumerate(zip(metrics["tau_peak_abs_Nm"], metrics["tau_limit_Nm"]), 1)
            if peak > limit]
    assert over and all(f"joint {j} torque peaked at" in failing.stderr for j in over)
    assert "(--fail-on-limits; the results are written)" in failing.stderr
    assert (tmp_path / "failing" / "results.csv").read_bytes() == (tmp_path / "allowed" / "results.csv").read_bytes()
    within = run(["run", "--ssp", str(ssp), "--out", "within", "--fail-on-limits"], cwd=tmp_path)
    assert within.returncode == 0, within.stderr


@pytest.mark.parametrize("args, message", [
    (["--param", "controller.Kp[1]"], "is not COMPONENT.VARIABLE=VALUE"),
    (["--param", "controller.kp[1]=5"], r"has no parameter 'kp\[1\]'; did you mean Kp\[1\], Kp\[3\], Kp\[2\]\?"),
    (["--param", "controller.Kp=200"], r"controller has no parameter 'Kp'; it is an array of 3 elements, set one at "
                                        r"a time: Kp\[1\] \.\. Kp\[3\] \(e\.g\. controller\.Kp\[1\]=\.\.\.\)"),
    (["--param", "planner.waypoints=0"], r"array of 48 elements, set one at a time: waypoints\[1,1\] \.\. "
                                          r"waypoints\[16,3\]"),
    (["--param", "controller.gravity_compensation=yes"],
     r"'yes' is not a valid Boolean value: give true or false \(any case\), or 1 or 0"),
    # millimetres for metres: the hint only where the point read as millimetres is reachable
    (["--waypoints", "0,0,40; 40,0,40"], r"outside the workspace shell \[0.045, 0.385\] m \(coordinates are in "
                                          r"metres: read as millimetres, the point would be inside it\)"),
    (["--step", "-0.001"], "must be a finite number > 0 s"),
    (["--waypoints", "0,0,0.03; 0.5,0,0"], r"waypoint 2 point \(0.5, 0, 0\) m is unreachable: .*workspace shell "
                                            r"\[0.045, 0.385\] m$"),
    (["--waypoints", "0,0,0.03; 0,0.1"], "waypoint 2 '0,0.1': expected x,y,z"),
    (["--real-time", "1e-300"], r"real-time factor 1e-300: give a number from 0.001 to 1000"),  # overflowed
    (["--real-time", "1e-12"], r"real-time factor 1e-12: give a number from 0.001 to 1000"),  # 30 years a step
])
def test_bad_arguments_are_usage_errors_without_traceback(ssp, tmp_path, args, message):
    completed = run(["run", "--ssp", str(ssp), "--out", "bad"] + args, cwd=tmp_path)
    assert completed.returncode == 2
    assert "Traceback" not in completed.stderr
    assert re.search(message, completed.stderr), completed.stderr
    assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize("command", [COMMAND, [__import__("sys").executable, "-m", "phantom_cosim"]])
def test_version_from_the_script_and_from_python_dash_m(command):
    from phantom_cosim import __version__

    completed = subprocess.run(command + ["--version"], capture_output=True, text=True, timeout=60)
    assert completed.returncode == 0 and completed.stdout.strip() == f"phantom-cosim {__version__}"


def test_a_closed_pipe_ends_the_command_quietly(ssp, tmp_path):
    process = subprocess.Popen(COMMAND + ["run", "--ssp", str(ssp), "--out", "out", "--stop-time", "0.2"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    process.stdout.close()  # the reader is gone before the summary is written, as with `| head -0`
    stderr = process.stderr.read().decode()
    assert process.wait(timeout=300) == 141 and "Traceback" not in stderr and "BrokenPipe" not in stderr


def test_without_a_stop_time_the_run_follows_the_task(ssp, tmp_path):
    # 0.21 m of path at 0.05 m/s end at 4.2 s; one second to settle: 5.2 s, 5201 rows.
    completed = run(["run", "--ssp", str(ssp), "--out", "out", "--speed", "0.05"], tmp_path)
    assert completed.returncode == 0, completed.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["rows"] == 5201 and metrics["end_time_s"] == pytest.approx(5.2)
    assert metrics["trajectory_end_time_s"] == pytest.approx(4.2)


def test_a_new_arm_length_keeps_the_joint_start_and_says_how_far_off_the_path_the_tip_starts(ssp, tmp_path):
    """The start is the .ssp's, whatever else changes (as under every other master); the run says
    how far from the first waypoint the tip is and which start is on it."""
    from phantom_cosim.model import PhantomRobot, RobotParameters

    completed = run(["run", "--ssp", str(ssp), "--out", "out", "--stop-time", "0.01", "--param", "plant.l1=0.23"],
                    tmp_path)
    assert completed.returncode == 0, completed.stderr
    with open(tmp_path / "out" / "results.csv", newline="") as stream:
        first = next(csv.DictReader(stream))
    q0 = [float(first[f"plant.q[{i}]"]) for i in (1, 2, 3)]
    longer = PhantomRobot(RobotParameters(l1=0.23))
    tip = longer.fkine(q0)
    assert [float(first[f"plant.p[{i}]"]) for i in (1, 2, 3)] == pytest.approx(tip, abs=1e-12)
    gap_mm = np.linalg.norm(tip - [-0.04, 0.0, 0.04]) * 1e3
    assert gap_mm > 1.0  # off the waypoint, not by rounding
    warned = re.search(r"tip starts ([0-9.]+) mm from the planner's first waypoint .* give (--param .*?) \(or",
                       completed.stderr)
    assert warned and float(warned[1]) == pytest.approx(gap_mm, rel=1e-2), completed.stderr
    suggested = [float(v) for v in re.findall(r"q_start\[\d\]=(\S+)", warned[2])]
    assert longer.fkine(suggested) == pytest.approx([-0.04, 0.0, 0.04], abs=1e-12)


@pytest.mark.slow
def test_animate_writes_the_arm_following_its_task(ssp, tmp_path):
    from PIL import Image

    completed = run(["run", "--ssp", str(ssp), "--out", "out", "--stop-time", "0.5", "--animate"], tmp_path)
    assert completed.returncode == 0, completed.stderr
    with Image.open(tmp_path / "out" / "arm.gif") as animation:
        assert animation.format == "GIF"
        durations = []
        for frame in range(animation.n_frames):
            animation.seek(frame)
            durations.append(animation.info["duration"])
    # Real time: the frames between the first and the last span the 0.5 s simulated.
    assert sum(durations[:-1]) == pytest.approx(500, abs=1)
    assert (tmp_path / "out" / "arm.png").is_file()
    assert "writing out/arm.gif" in completed.stderr


@pytest.mark.slow
def test_a_second_ctrl_c_while_the_outputs_are_written_stops_at_once_and_leaves_no_partial_file(ssp, tmp_path):
    import signal
    import time

    from helpers import wait_until

    process = subprocess.Popen(COMMAND + ["run", "--ssp", str(ssp), "--out", "out", "--stop-time", "120", "--animate"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_until(lambda: (tmp_path / "out").exists(), 120)
    time.sleep(2.0)  # well into the run: the out folder is made just before it starts
    process.send_signal(signal.SIGINT)
    said = []
    for line in process.stderr:  # what it says while it writes, line by line
        said.append(line)
        if "arm.gif" in line:
            break
    assert re.search(r"interrupted at t = [0-9.]+ s: writing the metrics and plots of the rows so far",
                     "".join(said)), said
    process.send_signal(signal.SIGINT)
    _, rest = process.communicate(timeout=120)
    assert process.returncode == 130, rest
    assert "Traceback" not in rest
    assert not [p.name for p in (tmp_path / "out").iterdir() if "partial" in p.name]
    assert not (tmp_path / "out" / "arm.gif").exists()


def test_on_a_terminal_the_interrupt_message_starts_a_line_of_its_own_after_the_progress_line(ssp, tmp_path):
    import os
    import pty
    import signal
    import time

    controller, terminal = pty.openpty()
    process = subprocess.Popen(COMMAND + ["run", "--ssp", str(ssp), "--out", "out", "--real-time"], cwd=tmp_path,
                               stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=terminal)
    os.close(terminal)
    said = b""
    deadline = time.monotonic() + 120
    while b"s elapsed" not in said and time.monotonic() < deadline:  # a second into the real-time run
        said += os.read(controller, 4096)
    process.send_signal(signal.SIGINT)
    while True:
        try:
            chunk = os.read(controller, 4096)
        except OSError:  # the terminal's other end closed: the process is gone
            break
        if not chunk:
            break
        said += chunk
    os.close(controller)
    assert process.wait(timeout=60) == 130
    text = said.decode()
    assert re.search(r"\033\[K\r?\nphantom-cosim: interrupted at t = [0-9.]+ s: writing the metrics", text), text[-500:]


@pytest.mark.parametrize("command", ["run", "sweep", "tune"])
def test_an_ssp_that_is_no_file_is_refused_as_a_bad_argument(tmp_path, command):
    (tmp_path / "folder.ssp").mkdir()
    extra = ["--vary", "controller.Kp[1]=1,2"] if command == "sweep" else []
    for ssp, message in ((tmp_path / "missing.ssp", "missing.ssp: no such .ssp file"),
                         (tmp_path / "folder.ssp", "folder.ssp is a folder, not an .ssp file")):
        completed = run([command, "--ssp", str(ssp), *extra], cwd=tmp_path)
        assert completed.returncode == 2, completed.stderr
        assert message in completed.stderr and "Traceback" not in completed.stderr


@pytest.mark.parametrize("command", ["run", "sweep", "tune"])
def test_one_component_given_two_fmus_is_refused_naming_both(tmp_path, command):
    """The last --fmu of a component would silently win over the first."""
    completed = run([command, "--fmu", "controller=A.fmu", "--fmu", "plant=P.fmu", "--fmu", "controller=B.fmu",
                     "--out", "out"], cwd=tmp_path)
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert completed.stderr.splitlines()[-1] == (f"phantom-cosim {command}: error: --fmu: component controller given "
                                                 "twice (A.fmu, then B.fmu): give one FMU per component")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("arguments, message", [
    (["--trajectory", "0.5,0,0.04; 0.04,0,0.04"],
     "tuning trajectory 1: waypoint 1 point (0.5, 0, 0.04) m is unreachable"),
    (["--trajectory", ""], "tuning trajectory 1: 0 waypoints given"),
    (["--validate", "0,0,0.3; 0.01,0,0.3"], "validation trajectory: waypoint 1 point (0, 0, 0.3) m is unreachable"),
    (["--max-evaluations", "0"], "--max-evaluations 0: give at least 1"),
    (["--vary", "controller.Kp[1]=50,100"], "--vary controller.Kp[1]: the search sets the controller's gains"),
    # The plant's state goes non-finite: its step fails (before, the controller's next step noticed).
    (["--speed", "1e6"], "with the system's gains the run of tuning trajectory 1 fails (plant at t = "),
    (["--step", "0.05"], "with the system's gains the run of tuning trajectory 1 fails (plant at t = "),
])
def test_a_tuning_that_could_only_fail_is_refused_before_it_searches(ssp, tmp_path, arguments, message):
    completed = run(["tune", "--ssp", str(ssp), "--workers", "0", "--out", "t", *arguments], cwd=tmp_path)
    assert completed.returncode == 2, completed.stderr
    assert message in completed.stderr and "evaluations" not in completed.stderr.replace("--max-evaluations", "")
    assert not (tmp_path / "t").exists()


def test_a_reused_out_folder_loses_only_the_files_of_an_earlier_run_that_this_one_did_not_write(ssp, tmp_path):
    """An arm.gif of an earlier --animate run would pass for this run's; a file of the user's stays."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "arm.gif").write_bytes(b"GIF89a of an earlier run")
    (out / "notes.txt").write_text("mine")
    completed = run(["run", "--ssp", str(ssp), "--stop-time", "0.1", "--out", str(out)], cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    assert not (out / "arm.gif").exists() and (out / "notes.txt").read_text() == "mine"
    assert f"removed from {out}/ what an earlier run wrote and this one did not: arm.gif" in completed.stdout
    again = run(["run", "--ssp", str(ssp), "--stop-time", "0.1", "--out", str(out)], cwd=tmp_path)
    assert "removed from" not in again.stdout  # nothing left over the second time


@pytest.mark.parametrize("options, warnings", [
    (["--speed", "100"], ["planner.speed = 100 m/s is far above what the arm moves at",
                          "at its start the task asks joint 1 for 175 N.m, above its limit 0.38 N.m"]),
    (["--param", "plant.l1=21.5"], ["plant.l1 = 21.5 m is far from the PHANToM's 0.215 m"]),
    ([], []),
])
def test_values_almost_surely_in_another_unit_are_warned_of_before_the_run(ssp, tmp_path, options, warnings):
    """A warning, not a refusal: the run goes on (exit 0). 175 N.m: J^T (Kd v_ref) at the start."""
    completed = run(["run", "--ssp", str(ssp), "--stop-time", "0.01", "--out", str(tmp_path / "out"), *options],
                    cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    for warning in warnings:
        assert f"phantom-cosim: warning: {warning}" in completed.stderr
    if not warnings:
        assert "phantom-cosim: warning" not in completed.stderr


def test_the_progress_line_moves_every_second_of_a_slow_run_and_at_each_tenth_of_a_fast_one(capsys):
    from phantom_cosim.app.cli_run import ProgressLine

    wall = iter([0.0, 0.2, 1.3, 1.5, 2.6, 2.7, 2.8, 3.0])  # seconds, one per call (the first at creation)
    report = ProgressLine(60.0, clock=lambda: next(wall))
    for t in (0.001, 0.002, 0.003, 0.004, 6.0, 6.1):  # a run in real time: 0 % for seconds
        report(t)
    report.end_line()  # stopped there: what follows starts on a line of its own
    report.end_line()  # and only one line is ended
    lines = capsys.readouterr().err.split("\r")[1:]
    # the time left at the pace so far: 0.002 s of 60 in 1.3 s leaves 1.3 * 29999 s; 6 s of 60 in 2.7 s, 24.3 s
    assert lines == ["simulating:   0 % (t = 0.001 s)\033[K",
                     "simulating:   0 % (t = 0.002 s), 1 s elapsed, about 38999 s left\033[K",
                     "simulating:   0 % (t = 0.004 s), 3 s elapsed, about 38997 s left\033[K",
                     "simulating:  10 % (t = 6.000 s), 3 s elapsed, about 24 s left\033[K\n"]
