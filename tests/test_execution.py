"""The step-wise Execution: stored results, stepping, overrides, observers, real-time pacing."""

import json
import time
from pathlib import Path

import numpy as np
import pytest

from helpers import edited_ssp
from phantom_cosim import (
    CsvRecorder,
    Execution,
    MemoryRecorder,
    Observer,
    ParameterValueError,
    ProgressObserver,
    SimulationError,
    StepTimer,
    simulate,
)

# Results of the master as it was before the Execution existed (tests/data/master_results.json:
# every 100th row and the last, written from runs whose bits equalled that master's): the
# Execution must reproduce them to round-off. A numpy or libm update may move the last bits, so
# the comparison allows 1e-12 (m, rad, N, N.m); bit identity on one machine is checked by
# test_state.py::test_two_runs_give_bit_identical_results.
STORED = json.loads((Path(__file__).parent / "data" / "master_results.json").read_text())


@pytest.mark.parametrize("case", sorted(STORED))
def test_simulate_reproduces_the_results_stored_before_the_execution(ssp, case):
    stored = STORED[case]
    result = simulate(ssp, **stored["arguments"])
    assert result.names == stored["columns"]
    assert result.data.shape[0] == stored["rows"]
    rows = sorted(int(k) for k in stored["sampled_rows"])
    expected = np.array([stored["sampled_rows"][str(k)] for k in rows])
    np.testing.assert_allclose(result.data[rows], expected, rtol=0, atol=1e-12)


# -- stepping -------------------------------------------------------------------------------

def recorded_run(ssp, drive, **options):
    """An Execution with an in-memory recorder, driven by ``drive(execution)``."""
    with Execution.from_ssp(ssp, **options) as execution:
        recorder = execution.add_observer(MemoryRecorder())
        execution.initialize()
        drive(execution)
    return recorder.result()


def test_step_simulate_until_and_simulate_give_the_same_bits(ssp, default_run):
    def drive(execution):
        for _ in range(10):
            execution.step()
        execution.step(490)
        execution.simulate_until(1.25)
        execution.step(750)
        execution.simulate_until(3.0)

    stepped = recorded_run(ssp, drive)
    assert stepped.names == default_run.names
    assert np.array_equal(stepped.data, default_run.data)


def test_simulate_until_between_grid_points_returns_to_the_grid(ssp):
    times = []

    def drive(execution):
        execution.simulate_until(0.0105)
        times.append(execution.time)
        execution.step()
        times.append(execution.time)

    result = recorded_run(ssp, drive)
    assert times == [0.0105, 0.011]
    assert result.time[-3:].tolist() == [0.01, 0.0105, 0.011]


def test_a_new_execution_cannot_step_before_initialize(ssp):
    with Execution.from_ssp(ssp) as execution:
        with pytest.raises(RuntimeError, match="initialize"):
            execution.step()


# -- overrides ------------------------------------------------------------------------------

def test_an_override_holds_an_input_against_its_connection_until_released(ssp, default_run):
    """An actuator drop-out: plant.tau[2] held at 0 for 50 ms from t = 0.5 s."""
    seen = {}

    def drive(execution):
        execution.simulate_until(0.5)
        execution.set("plant.tau[2]", 0.0)
        assert execution.overrides == {"plant.tau[2]": 0.0}
        execution.simulate_until(0.55)
        seen["held"] = execution.get("plant.tau[2]")
        seen["commanded"] = execution.get("controller.tau[2]")
        execution.release("plant.tau[2]")
        seen["released"] = execution.get("plant.tau[2]")
        execution.simulate_until(1.0)

    result = recorded_run(ssp, drive)
    assert seen["held"] == 0.0 and seen["commanded"] != 0.0
    assert seen["released"] == seen["commanded"]  # the connection's value, at once
    k_start, k_end = 500, 550
    assert np.array_equal(result.data[:k_start + 1], default_run.data[:k_start + 1])
    gap = np.linalg.norm(result.vector("plant.p") - default_run.vector("plant.p")[:len(result.time)], axis=1)
    assert gap[k_end] > 1e-3  # 50 ms without joint 2's torque: the tip falls more than 1 mm away
    assert gap[700] < 0.2e-3  # and 150 ms after the release the controller has it back


def test_tunable_gains_change_between_steps(ssp, default_run):
    """All nine gains set to 0 at t = 1 s: F = Kp e + Ki int(e) + Kd de/dt is 0 from there on."""
    def drive(execution):
        execution.simulate_until(1.0)
        for gain in ("Kp", "Ki", "Kd"):
            for i in (1, 2, 3):
                execution.set(f"controller.{gain}[{i}]", 0.0)
        assert execution.get("controller.F[1]") == 0.0
        execution.simulate_until(1.1)

    result = recorded_run(ssp, drive)
    force = result.vector("controller.F")
    assert np.array_equal(result.data[:1001], default_run.data[:1001])
    assert np.all(force[1001:] == 0.0) and np.any(default_run.vector("controller.F")[1001:1101] != 0.0)


def test_a_tunable_gain_out_of_its_range_is_refused(ssp):
    with Execution.from_ssp(ssp) as execution:
        execution.initialize()
        with pytest.raises(ParameterValueError, match=r"controller.Kp\[1\] = -1.0 N/m is outside its range"):
            execution.set("controller.Kp[1]", -1.0)


@pytest.mark.parametrize("name, value, message", [
    ("plant.ma", 0.1, "plant.ma is a fixed parameter: only inputs and tunable parameters"),
    ("plant.q[1]", 0.1, "plant.q\\[1\\] is an output variable"),
    ("plant.tau[1]", float("nan"), "plant.tau\\[1\\] = nan is not finite"),
    ("plant.nothing", 1.0, "plant has no variable 'nothing'"),
])
def test_what_cannot_be_set_during_a_run_is_refused_by_name(ssp, name, value, message):
    with Execution.from_ssp(ssp) as execution:
        execution.initialize()
        with pytest.raises(ParameterValueError, match=message):
            execution.set(name, value)
        with pytest.raises(ParameterValueError, match="is not overridden"):
            execution.release("plant.tau[1]")


# -- observers ------------------------------------------------------------------------------

def test_observers_see_every_point_and_the_csv_recorder_writes_what_the_result_holds(ssp, tmp_path):
    progress = []
    with Execution.from_ssp(ssp) as execution:
        recorder = execution.add_observer(MemoryRecorder())
        execution.add_observer(CsvRecorder(tmp_path / "streamed.csv", flush_every=7))
        execution.add_observer(ProgressObserver(progress.append))
        timer = execution.add_observer(StepTimer())
        execution.initialize()
        execution.simulate_until(0.2)
    result = recorder.result()
    result.write_csv(tmp_path / "at_the_end.csv")
    assert (tmp_path / "streamed.csv").read_bytes() == (tmp_path / "at_the_end.csv").read_bytes()
    assert progress == result.time[1:].tolist()
    assert len(timer.step_seconds()) == 200 and np.all(timer.step_seconds() > 0)


def test_points_recorded_in_native_stretches_are_the_points_recorded_one_step_at_a_time(ssp, tmp_path):
    outcomes = []
    for stretches in (True, False):
        progress = []
        with Execution.from_ssp(ssp) as execution:
            every_point = execution.add_observer(MemoryRecorder())
            every_third = execution.add_observer(MemoryRecorder(every=3))
            csv = execution.add_observer(CsvRecorder(tmp_path / f"{stretches}.csv", every=3, flush_every=7))
            execution.add_observer(ProgressObserver(progress.append))
            if not stretches:
                execution.add_observer(Observer())  # a live observer: every step on its own
            execution.initialize()
            assert execution.step_plan is not None
            execution.step(1234)  # more than one stretch, the last a short one
            execution.simulate_until(1.5)
        outcomes.append((every_point.result().data, every_third.result().data, csv.path.read_bytes(), progress))
    (all_rows, thirds, table, progress), (alone_rows, alone_thirds, alone_table, alone_progress) = outcomes
    assert np.array_equal(all_rows, alone_rows) and np.array_equal(thirds, alone_thirds) and table == alone_table
    assert np.array_equal(thirds, all_rows[::3]) and len(all_rows) == 1501
    assert alone_progress == all_rows[1:, 0].tolist()
    # In stretches progress comes at the end of each: fewer calls, the same points, the last one included.
    assert set(progress) <= set(alone_progress) and progress[-1] == 1.5 and len(progress) < 10


# -- who failed -------------------------------------------------------------------------------

class FailingObserver(Observer):
    def record(self, t, signals):
        if t >= 0.002:
            raise ValueError("deliberate failure")


def test_an_observer_that_fails_is_named_and_keeps_its_exception_as_the_cause(ssp):
    with Execution.from_ssp(ssp) as execution:
        execution.add_observer(FailingObserver())
        execution.initialize()
        with pytest.raises(SimulationError) as caught:
            execution.simulate_until(0.01)
    assert str(caught.value) == "observer FailingObserver failed at t = 0.002 s: ValueError: deliberate failure"
    assert isinstance(caught.value.__cause__, ValueError)


def test_a_fault_of_the_master_itself_propagates_as_it_is_not_as_an_fmus_failure(ssp):
    def faulty_exchange():
        raise IndexError("a fault in the master's own code")

    with Execution.from_ssp(ssp) as execution:
        execution.initialize()
        execution.step_plan = None  # the Python exchange, here made faulty
        execution._exchange_plan = [("controller", faulty_exchange)]
        with pytest.raises(IndexError, match="a fault in the master's own code"):
            execution.step()
        assert execution.error == "the master failed at t = 0.001 s: IndexError: a fault in the master's own code"


# -- real-time pacing -----------------------------------------------------------------------

def test_a_paced_run_in_many_calls_counts_each_step_once(ssp):
    with Execution.from_ssp(ssp, real_time=4.0) as execution:
        execution.initialize()
        for k in range(1, 11):
            execution.simulate_until(0.05 * k)
        paced = execution.pacer.statistics()
    assert paced["steps"] == 500


@pytest.mark.parametrize("factor, stop", [(1.0, 0.3), (4.0, 0.8)])
def test_real_time_pacing_takes_the_simulated_time_over_the_factor(ssp, factor, stop):
    started = time.perf_counter()
    result = simulate(ssp, stop_time=stop, real_time=factor)
    wall = time.perf_counter() - started
    paced = result.real_time
    assert paced["factor"] == factor and paced["steps"] == round(stop / 1e-3)  # one start per step
    # Generous: set-up (unzipping, instantiation) comes on top, and this machine is shared.
    assert stop / factor <= wall < stop / factor + 1.5
    assert 0.0 <= paced["start_jitter_p50_s"] <= paced["start_jitter_p99_s"]


@pytest.mark.parametrize("factor", [0.0, 1e-300, 1e-12, 9.9e-4, 1001.0, float("inf"), float("nan")])
def test_a_real_time_factor_outside_a_thousandth_to_a_thousand_is_refused(ssp, factor):
    """1e-300 overflowed the clock; 1e-12 made a millisecond step wait 30 years."""
    with pytest.raises(ParameterValueError, match=rf"real-time factor {factor!r}: give a number from 0.001 to 1000"):
        Execution.from_ssp(ssp, real_time=factor)


@pytest.mark.parametrize("factor", [1e-3, 1e3])
def test_the_bounds_of_the_real_time_factor_are_allowed(ssp, factor):
    with Execution.from_ssp(ssp, real_time=factor) as execution:
        assert execution.pacer.factor == factor


def test_a_signal_ends_a_long_wait_for_a_deadline_before_the_step(ssp):
    """At a thousandth of real time a 20 ms step waits 20 s for its deadline: SIGTERM in the wait
    stops the run there, the step not taken (the wait went on to the deadline, and the step was
    taken, when the signal was not looked at until the step's end)."""
    import os
    import signal
    import threading

    from phantom_cosim.master.results import SimulationInterrupted
    from phantom_cosim.master.stopping import SIGNALS

    with SIGNALS.on_signals(), Execution.from_ssp(ssp, step=0.02, real_time=1e-3) as execution:
        execution.initialize()
        threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGTERM)).start()
        with pytest.raises(SimulationInterrupted, match=r"interrupted by SIGTERM at t = 0.02 s"):
            execution.simulate_until(0.1)  # the first step at once, the second after 20 s
        assert execution.time == 0.02 and execution.pacer.statistics()["steps"] == 1


def test_releasing_an_unconnected_input_gives_back_its_bound_value(ssp, tmp_path):
    """plant.tau[3] without its connection, bound to 0.01 N.m in plant.ssv: held at 0.05, then
    released, it is 0.01 again (not the held value)."""
    connection = b'<ssd:Connection startElement="controller" startConnector="tau[3]" endElement="plant" ' \
                 b'endConnector="tau[3]"/>'
    binding = b'<ssv:Parameter name="tau[3]"><ssv:Real value="0.01" unit="N.m"/></ssv:Parameter>'

    def edit(name, data):
        if name == "SystemStructure.ssd":
            assert connection in data
            return data.replace(connection, b"")
        if name == "resources/plant.ssv":
            return data.replace(b"<ssv:Parameters>", b"<ssv:Parameters>" + binding)
        return data

    with Execution.from_ssp(edited_ssp(ssp, tmp_path / "unconnected.ssp", edit)) as execution:
        execution.initialize()
        execution.simulate_until(0.01)
        assert execution.get("plant.tau[3]") == 0.01
        execution.set("plant.tau[3]", 0.05)
        execution.simulate_until(0.02)
        assert execution.get("plant.tau[3]") == 0.05
        execution.release("plant.tau[3]")
        assert execution.get("plant.tau[3]") == 0.01
        execution.simulate_until(0.03)
        assert execution.get("plant.tau[3]") == 0.01


def test_two_observers_writing_one_file_are_refused_before_anything_runs(ssp, tmp_path):
    """Two CsvRecorders on one path (one named through another folder) would interleave."""
    with Execution.from_ssp(ssp) as execution:
        execution.add_observer(CsvRecorder(tmp_path / "a.csv"))
        with pytest.raises(ValueError, match=r"CsvRecorder would write .*a\.csv, which CsvRecorder of this "
                                             r"execution writes already"):
            execution.add_observer(CsvRecorder(tmp_path / "sub" / ".." / "a.csv"))
        execution.add_observer(CsvRecorder(tmp_path / "b.csv"))  # another file is fine
    with pytest.raises(ValueError, match="writes already"):
        simulate(ssp, stop_time=0.01, results_file=tmp_path / "c.csv", observers=[CsvRecorder(tmp_path / "c.csv")])
