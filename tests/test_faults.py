"""Bad input and faults: clear errors naming component, variable, value and range; nothing lost."""

import json
import os
import re
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from helpers import COMMAND, edited_ssp, wait_until
from phantom_cosim.app.metrics import compute_metrics
from phantom_cosim.app.scenario import ScenarioError, check_task
from phantom_cosim.fmu.build import FMU_SOURCE_DIR, build_block_fmu
from phantom_cosim.master.execution import Execution
from phantom_cosim.master.observers import MemoryRecorder, Observer
from phantom_cosim.master.parameters import ParameterValueError, resolve_parameters
from phantom_cosim.master.results import SimulationError, SimulationInterrupted
from phantom_cosim.master.run import simulate
from phantom_cosim.master.ssp import load_system
from phantom_cosim.master.stopping import SIGNALS
from phantom_cosim.model import ParameterError, PhantomRobot, RobotParameters


def cli(args, cwd):
    return subprocess.run(COMMAND + args, cwd=cwd, capture_output=True, text=True, timeout=300)


# -- parameters and trajectories ----------------------------------------------------------

@pytest.mark.parametrize("overrides, message", [
    ({"planner.waypoints[2,1]": 0.5}, r"waypoint 2 point \(0.5, 0, 0.04\) m is unreachable: distance .* outside the "
                                      r"workspace shell"),
    ({"planner.waypoints[3,2]": 0.1, "planner.waypoints[3,3]": -0.3}, r"waypoint 3 point \(0.04, 0.1, -0.3\) m is "
                                                                      r"unreachable: the tip is behind the base axis"),
    ({"planner.waypoints[4,2]": 0.2385, "planner.waypoints[4,3]": 0.1603},
     r"waypoint 4 point \(-0.04, 0.2385, 0.1603\) m is unreachable: parallelogram angle q\[3\] - q\[2\] = 1.3985 rad "
     r"is outside \[-0.93, 0.95\] rad"),
    ({"planner.n_waypoints": 2, "planner.waypoints[1,1]": -0.06, "planner.waypoints[1,2]": 0.17,
      "planner.waypoints[1,3]": -0.2, "planner.waypoints[2,1]": 0.06, "planner.waypoints[2,2]": 0.17,
      "planner.waypoints[2,3]": -0.2, "plant.q_min[2]": -3.0, "plant.q_max[2]": 3.0, "plant.q_min[3]": -3.0,
      "plant.q_max[3]": 3.0, "plant.q3_minus_q2_min": -3.0, "plant.q3_minus_q2_max": 3.0},
     r"segment 1 \(waypoint 1 to 2\) passes through an unreachable point \(.*\) m is unreachable: distance"),
])
def test_unreachable_tasks_are_refused_before_the_run(ssp, overrides, message):
    with load_system(ssp) as system:
        values = resolve_parameters(system, overrides)
        with pytest.raises(ScenarioError, match=message):
            check_task(system, values)


def test_a_task_found_reachable_is_checked_again_for_another_arm_or_other_limits():
    from phantom_cosim.app.scenario import check_reachable
    from phantom_cosim.model import JointLimits

    waypoints = [(0.0, 0.0, 0.0), (0.15, 0.0, 0.0)]
    check_reachable(waypoints, PhantomRobot(RobotParameters()))  # remembered as reachable
    with pytest.raises(ScenarioError, match="waypoint 2 point .* outside the workspace shell"):
        check_reachable(waypoints, PhantomRobot(RobotParameters(l1=0.05, l2=0.05)))
    with pytest.raises(ScenarioError, match="waypoint 2 point"):
        check_reachable(waypoints, PhantomRobot(RobotParameters()), JointLimits(q_max=(0.1, 1.97, 2.92)))
    check_reachable(waypoints, PhantomRobot(RobotParameters()))


def test_cli_refuses_an_unreachable_waypoint_with_a_usage_error(ssp, tmp_path):
    completed = cli(["run", "--ssp", str(ssp), "--out", "x", "--param", "planner.waypoints[2,1]=0.5"], tmp_path)
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
    assert "waypoint 2 point (0.5, 0, 0.04) m is unreachable" in completed.stderr


@pytest.mark.parametrize("overrides, message", [
    ({"plant.l2": -0.17}, r"plant.l2 = -0.17 m is outside its range \[0, inf\] m"),
    ({"controller.ma": float("nan")}, "controller.ma = nan is not a finite number"),
    ({"planner.n_waypoints": 17}, r"planner.n_waypoints = 17 is outside its range \[1, 16\]"),
    ({"plant.Iaxx": "heavy"}, r"parameter plant.Iaxx: 'heavy' is not a valid Real value"),
    ({"controller.Kd[2]": -1}, r"controller.Kd\[2\] = -1.0 N.s/m is outside its range \[0, inf\]"),
    # Found by the fuzz test: 1e-200 s sub-steps meant 1e197 RK4 steps per communication step.
    ({"plant.max_substep": 1e-200}, r"plant.max_substep = 1e-200 s is outside its range \[1e-06, inf\] s"),
])
def test_impossible_parameters_are_refused_before_instantiation(ssp, overrides, message):
    with load_system(ssp) as system:
        with pytest.raises(ParameterValueError, match=message):
            resolve_parameters(system, overrides)


@pytest.mark.parametrize("overrides, message", [
    ({"plant.mbe": 0.0}, r"plant: parameter mbe = 0.0 kg is outside the allowed range \(0, inf\] kg"),
    ({"planner.speed": 0.0}, r"planner: parameter speed = 0.0 m/s is outside the allowed range \(0, inf\] m/s"),
    ({"plant.tau_max[2]": 0.0}, r"plant: parameter tau_max\[2\] = 0.0 N.m is outside the allowed range"),
    ({"plant.q_max[1]": -2.0}, r"plant: parameter q_max\[1\] = -2.0 rad is outside the allowed range \(-1.5708, inf\]"),
])
def test_values_the_fmus_refuse_fail_at_initialization_with_their_message(flavour_ssp, overrides, message):
    with pytest.raises(SimulationError, match=message) as caught:
        simulate(flavour_ssp, stop_time=0.01, parameters=overrides)
    assert caught.value.result.data.shape[0] == 0


def test_indefinite_mass_matrix_is_refused():
    # Positive masses and inertias always give a positive definite M for this model; a
    # parameter set that skipped the range checks (here a negative inertia) is caught.
    params = RobotParameters(Ibexx=-5e-3)
    with pytest.raises(ParameterError, match="mass matrix indefinite: M22 = "):
        PhantomRobot(params).check_positive_definite("plant")
    PhantomRobot(RobotParameters()).check_positive_definite("plant")


def test_parameters_carry_their_range_in_the_model_description(fmus):
    from fmpy import read_model_description
    variables = {v.name: v for v in read_model_description(str(fmus["plant"])).modelVariables}
    assert variables["l1"].min == "0.0"
    assert variables["q_max[2]"].min == "-3.141592653589793" and variables["q_max[2]"].max == "3.141592653589793"
    planner = {v.name: v for v in read_model_description(str(fmus["planner"])).modelVariables}
    assert (planner["n_waypoints"].min, planner["n_waypoints"].max) == ("1", "16")


# -- limits -------------------------------------------------------------------------------

def test_leaving_the_torque_limit_is_logged_and_reported(flavour_ssp, tmp_path):
    result = simulate(flavour_ssp, stop_time=0.5, parameters={"plant.tau_max[1]": 0.1})
    assert any(re.match(r"plant: torque tau\[1\] = 0.18\d+ N.m at t = 0 s exceeds the actuator limit 0.1 N.m", m)
               for m in result.log), result.log
    metrics = compute_metrics(result)
    assert metrics["tau_limit_exceeded"] == [True, False, False]
    completed = cli(["run", "--ssp", str(flavour_ssp), "--out", "t", "--stop-time", "0.5",
                     "--param", "plant.tau_max[1]=0.1"], tmp_path)
    assert completed.returncode == 0
    assert "TORQUE LIMIT EXCEEDED on joint 1" in completed.stdout
    assert "exceeds the actuator limit" in completed.stderr


def test_saturation_clips_the_applied_torque(flavour_fmus):
    from phantom_cosim.master.single_fmu import SingleFmu

    def after(tau, **parameters):
        fmu = SingleFmu(flavour_fmus["plant"], parameters)
        fmu.set_vector("tau", tau)
        for k in range(20):
            fmu.step(k * 1e-3, 1e-3)
        q = fmu.get_vector("q")
        fmu.close()
        return q

    clipped = after([1.0, -1.0, 0.02], saturate_torque=True, **{"tau_max[1]": 0.1, "tau_max[2]": 0.05})
    assert np.array_equal(clipped, after([0.1, -0.05, 0.02]))
    assert not np.allclose(clipped, after([1.0, -1.0, 0.02]))


def test_leaving_the_joint_limits_is_logged_and_reported(flavour_ssp):
    # Without control the over-counterbalanced arm swings up out of its limits.
    zero_gains = {f"controller.{g}[{i}]": 0.0 for g in ("Kp", "Ki", "Kd") for i in (1, 2, 3)}
    result = simulate(flavour_ssp, stop_time=1.5, parameters=zero_gains)
    assert any("the arm leaves its joint limits" in m for m in result.log), result.log
    metrics = compute_metrics(result)
    assert metrics["joint_limits_left"] is True and metrics["joint_limit_margin_min_rad"] < 0


# -- failures during a run ----------------------------------------------------------------

@pytest.fixture(scope="module")
def faulty_ssp(ssp, tmp_path_factory):
    """The .ssp with its plant replaced by FaultyPlant (same interface, fails on demand)."""
    work = tmp_path_factory.mktemp("faulty")
    scripts = [Path(__file__).parent / "faulty" / "faulty_plant.py", FMU_SOURCE_DIR / "plant" / "phantom_plant.py"]
    fmu = build_block_fmu(scripts, "FaultyPlant", work / "FaultyPlant.fmu")
    return edited_ssp(ssp, work / "faulty.ssp",
                      lambda name, data: Path(fmu).read_bytes() if name.endswith("PhantomPlant.fmu") else data)


@pytest.fixture
def unzip_root(tmp_path, monkeypatch):
    root = tmp_path / "unzip"
    root.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(root))
    return root


@pytest.mark.parametrize("mode, last_row, message", [
    (1, 0.05, r"plant at t = 0.05 s: fmi2DoStep failed with status 3 \(error\)\. \(FMU log: plant: fmi2DoStep "
              r"failed: RuntimeError: deliberate failure at t = 0.05 s \(in do_step, .*faulty_plant.py:\d+\)"),
    (3, 0.05, r"plant at t = 0.05 s: fmi2DoStep failed with status 2 \(discard\)\. \(FMU log: plant: deliberate "
              r"discard at t = 0.05 s\)"),
    # The NaN appears in the plant's output at 0.05 s, so the last complete row is 0.049 s.
    (2, 0.049, r"controller at t = 0.05 s: signal plant.p\[1\] -> controller.p\[1\] = nan is not finite"),
])
def test_a_failing_fmu_is_reported_and_earlier_rows_are_kept(faulty_ssp, unzip_root, mode, last_row, message):
    with pytest.raises(SimulationError, match=message) as caught:
        simulate(faulty_ssp, stop_time=0.2, parameters={"plant.fault_mode": mode})
    result = caught.value.result
    assert result.time[-1] == pytest.approx(last_row) and len(result.time) == round(last_row / 1e-3) + 1
    assert np.all(np.isfinite(result.data))
    assert list(unzip_root.iterdir()) == []  # nothing left in the temporary folder


@pytest.mark.parametrize("mode", [1, 2, 3])
def test_a_failure_inside_a_native_stretch_of_steps_ends_the_run_as_one_step_at_a_time_does(faulty_ssp, mode):
    outcomes = []
    for stretches in (True, False):
        with load_system(faulty_ssp) as system:
            execution = Execution(system, resolve_parameters(system, {"plant.fault_mode": mode}))
            recorder = execution.add_observer(MemoryRecorder())
            if not stretches:
                execution.add_observer(Observer())  # a live observer: every step on its own
            with execution:
                execution.initialize()
                run_grid, stretched = execution.step_plan.run_grid, []
                execution.step_plan.run_grid = lambda *arguments: stretched.append(1) or run_grid(*arguments)
                with pytest.raises(SimulationError) as caught:
                    execution.simulate_until(0.2)
                outcomes.append((bool(stretched), str(caught.value), execution.time, recorder.result().data))
    (stretched, message, end, rows), (alone_stretched, alone_message, alone_end, alone_rows) = outcomes
    assert stretched and not alone_stretched
    assert message == alone_message and end == alone_end
    assert np.array_equal(rows, alone_rows)


def test_cli_writes_partial_results_and_marks_them_incomplete(faulty_ssp, tmp_path):
    completed = cli(["run", "--ssp", str(faulty_ssp), "--out", "f", "--stop-time", "0.2",
                     "--param", "plant.fault_mode=2"], tmp_path)
    assert completed.returncode == 1 and "Traceback" not in completed.stderr
    assert "signal plant.p[1] -> controller.p[1] = nan is not finite" in completed.stderr
    rows = (tmp_path / "f" / "results.csv").read_text().splitlines()
    assert len(rows) == 51 and rows[-1].startswith("0.049")
    metrics = json.loads((tmp_path / "f" / "metrics.json").read_text())
    assert metrics["complete"] is False and "nan is not finite" in metrics["error"]


def interrupt_when_running(delay, send=lambda: os.kill(os.getpid(), signal.SIGINT)):
    """A progress callback that, ``delay`` seconds after the run started, calls ``send`` from
    another thread (by default SIGINT to this process), so that it lands wherever the loop is
    (mostly in FMU code)."""
    started = threading.Event()

    def interrupt():
        started.wait()
        time.sleep(delay)
        send()

    threading.Thread(target=interrupt, daemon=True).start()
    return lambda t: started.set()


def test_ctrl_c_with_the_signals_on_stops_the_run_between_steps_and_keeps_the_rows(ssp, default_run):
    with SIGNALS.on_signals(), pytest.raises(SimulationInterrupted, match=r"^interrupted at t = [0-9.]+ s$") as caught:
        simulate(ssp, stop_time=60.0, progress=interrupt_when_running(0.1))
    result = caught.value.result
    # Interrupted between two steps, not inside an FMU: no FMU failed, and the rows are those
    # of the uninterrupted run.
    # (the default run covers its first 3 s; a fast machine may pass them before the signal)
    shared = min(len(result.time), len(default_run.time))
    assert len(result.time) > 10 and np.array_equal(result.data[:shared], default_run.data[:shared])
    assert not any("Fatal" in message for message in result.log)


def test_a_stop_requested_from_another_thread_in_a_loop_of_single_steps_stops_it(ssp, default_run):
    """Each step(1) is its own call: the request must outlive the call it arrived in."""
    with Execution.from_ssp(ssp) as execution:
        recorder = execution.add_observer(MemoryRecorder())
        execution.initialize()
        threading.Timer(0.1, execution.request_stop).start()
        with pytest.raises(SimulationInterrupted) as caught:
            for _ in range(60000):
                execution.step(1)
    assert caught.value.signum == signal.SIGINT
    rows = recorder.result().data
    shared = min(len(rows), len(default_run.time))
    assert 10 < len(rows) < 60000 and np.array_equal(rows[:shared], default_run.data[:shared])


class StopAt(Observer):
    """Requests a stop when it sees time ``t``, as an observer may."""

    def __init__(self, t):
        self.t, self.execution = t, None

    def start(self, execution):
        self.execution = execution

    def record(self, t, signals):
        if t >= self.t:
            self.execution.request_stop(signal.SIGTERM)


def test_a_stop_requested_at_the_last_point_ends_the_run_interrupted_not_complete(ssp):
    with Execution.from_ssp(ssp) as execution:
        execution.add_observer(StopAt(0.05))
        execution.initialize()
        with pytest.raises(SimulationInterrupted, match=r"^interrupted by SIGTERM at t = 0.05 s$"):
            execution.simulate_until(0.05)


def test_cli_ctrl_c_writes_the_rows_and_exits_130(ssp, tmp_path):
    process = subprocess.Popen(COMMAND + ["run", "--ssp", str(ssp), "--out", "i", "--stop-time", "120"],
                               cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_until(lambda: (tmp_path / "i").exists(), 120)
    time.sleep(2.0)  # well into the run: the out folder is made just before it starts
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and re.search(r"interrupted at t = [0-9.]+ s; the rows before are written", stderr)
    metrics = json.loads((tmp_path / "i" / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["error"].startswith("interrupted at t = ")
    rows = (tmp_path / "i" / "results.csv").read_text().splitlines()
    assert len(rows) - 1 == metrics["rows"] > 0


def test_the_plant_discards_a_step_with_a_non_finite_torque(flavour_ssp):
    from fmpy.fmi1 import FMICallException

    from phantom_cosim.master.instances import FmuInstance  # the master's log capture
    with load_system(flavour_ssp) as system:
        instance = FmuInstance(system.components["plant"])
        instance.initialize(0.0, {})
        instance.fmu.setReal([system.components["plant"].variables["tau[2]"].value_reference], [float("inf")])
        with pytest.raises(FMICallException, match="status 2"):
            instance.fmu.doStep(0.0, 1e-3)
        assert instance.log == ["plant: input tau[2] = inf at t = 0 s is not finite"]
        instance.close()
