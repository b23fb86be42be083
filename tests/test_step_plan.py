"""The per-step FMI calls made natively (step_plan.c) against the same calls made from Python."""

import numpy as np
import pytest

from phantom_cosim.master import step_plan
from phantom_cosim.master.execution import Execution
from phantom_cosim.master.observers import MemoryRecorder
from phantom_cosim.master.parameters import resolve_parameters
from phantom_cosim.master.ssp import load_system

STOP = 0.8


def run(ssp, native: bool, changes=None, timing=None):
    with load_system(ssp) as system:
        execution = Execution(system, resolve_parameters(system, changes), timing=timing)
        recorder = execution.add_observer(MemoryRecorder())
        with execution:
            execution.initialize()
            if not native:
                execution.step_plan = None
            plan = execution.step_plan
            execution.simulate_until(STOP)
        return recorder.result().data, plan


def test_the_default_loop_runs_natively_and_gives_the_bits_of_the_python_exchange(ssp):
    native, plan = run(ssp, native=True, changes={"controller.gravity_compensation": True})
    python, _ = run(ssp, native=False, changes={"controller.gravity_compensation": True})
    assert plan is not None, step_plan.unavailable()
    assert np.array_equal(native, python)


def test_timed_calls_go_through_python(ssp):
    timing = {}
    _, plan = run(ssp, native=True, timing=timing)
    assert plan is None and timing["plant doStep"] > 0


def test_an_override_runs_through_python_and_the_plan_resumes_after_release(ssp):
    with Execution.from_ssp(ssp) as execution:
        execution.initialize()
        plan = execution.step_plan
        assert plan is not None, step_plan.unavailable()
        native_exchanges = []  # one entry per point exchanged natively, alone or in a stretch of steps
        exchange, run_grid = plan.exchange, plan.run_grid
        plan.exchange = lambda: native_exchanges.append(execution.time) or exchange()

        def counted_run_grid(*arguments):
            done, failure, reached = run_grid(*arguments)
            native_exchanges.extend([None] * (done + reached))
            return done, failure, reached

        plan.run_grid = counted_run_grid
        execution.simulate_until(0.1)
        before = len(native_exchanges)
        execution.set("plant.tau[2]", 0.0)
        execution.simulate_until(0.15)
        held = execution.get("plant.tau[2]")
        during = len(native_exchanges) - before
        execution.release("plant.tau[2]")
        execution.simulate_until(0.2)
        after = len(native_exchanges) - before - during
        released = execution.get("plant.tau[2]")
        controller_tau = execution.get("controller.tau[2]")
    assert held == 0.0 and released == controller_tau != 0.0
    assert (before, during, after) == (100, 0, 50)  # native, Python while held, native again


def test_without_a_compiler_the_python_exchange_runs(ssp, tmp_path, monkeypatch):
    monkeypatch.setenv("PHANTOM_COSIM_CACHE", str(tmp_path / "empty-cache"))
    monkeypatch.setenv("CC", "no-such-compiler")
    monkeypatch.setattr(step_plan, "_library", None)
    monkeypatch.setattr(step_plan, "_unavailable", None)
    with pytest.warns(RuntimeWarning, match="no C compiler 'no-such-compiler'"):
        data, plan = run(ssp, native=True)
    assert plan is None and "no C compiler 'no-such-compiler'" in step_plan.unavailable()
    assert np.array_equal(data, run(ssp, native=False)[0])
