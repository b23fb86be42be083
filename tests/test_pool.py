"""Instances reused between runs (fmi2Reset) give the runs that fresh instances give."""

import numpy as np

from phantom_cosim.master.execution import Execution
from phantom_cosim.master.instances import InstancePool
from phantom_cosim.master.observers import MemoryRecorder
from phantom_cosim.master.parameters import resolve_parameters
from phantom_cosim.master.results import SimulationError
from phantom_cosim.master.run import run_system, simulate
from phantom_cosim.master.ssp import load_system

STOP = 0.6


def test_a_pooled_run_is_bit_identical_to_a_fresh_one_and_reuses_the_instances(ssp):
    # A tiny torque limit makes the plant log a warning: the log must survive the reset too.
    changed = {"controller.Kp[1]": 150.0, "plant.tau_max[2]": 1e-3}
    fresh = simulate(ssp, stop_time=STOP, parameters=changed)
    pool = InstancePool()
    with load_system(ssp) as system:
        first = Execution(system, resolve_parameters(system), pool=pool)
        first.initialize()
        first.simulate_until(0.3)
        first.close()
        values = resolve_parameters(system, changed)
        second = Execution(system, values, pool=pool)
        second.initialize()
        assert all(second.instances[n] is first.instances[n] for n in system.order)
        second.close()
        pooled = run_system(system, values, stop_time=STOP, pool=pool)
    assert np.array_equal(pooled.data, fresh.data)
    assert pooled.log == fresh.log and any("exceeds the actuator limit" in m for m in fresh.log)


def test_an_instance_that_failed_is_not_reused_and_the_next_run_is_unaffected(ssp):
    pool = InstancePool()
    with load_system(ssp) as system:
        refused = resolve_parameters(system, {"plant.max_substep": 1e-3})
        refused["plant"]["tau_max[1]"] = -1.0  # refused by the plant when it leaves initialization mode
        execution = Execution(system, refused, pool=pool)
        try:
            execution.initialize()
            raise AssertionError("the plant accepted tau_max[1] = -1")
        except SimulationError as error:
            assert "tau_max[1]" in str(error)
        failed = execution.instances["plant"]
        execution.close()
        after = run_system(system, resolve_parameters(system), stop_time=STOP, pool=pool)
        reused = Execution(system, resolve_parameters(system), pool=pool)
        reused.initialize()
        assert reused.instances["plant"] is not failed
        reused.close()
    assert np.array_equal(after.data, simulate(ssp, stop_time=STOP).data)


def _held_run(system, pool=None) -> np.ndarray:
    """A run holding plant.tau[3] for its first 30 steps (the Python exchange then sets every input)."""
    execution = Execution(system, resolve_parameters(system), pool=pool)
    recorder = execution.add_observer(MemoryRecorder())
    with execution:
        execution.initialize()
        execution.set("plant.tau[3]", 0.01)
        execution.step(30)
        execution.release("plant.tau[3]")
        execution.simulate_until(STOP)
    return recorder.result().data


def test_a_system_run_again_reuses_its_exchanges_and_step_plan_with_no_override_left(native_ssp):
    """The connected instances go back to the pool with their step plan; an input the first run
    held against its connection (and never released) follows the connection again in the next."""
    with load_system(native_ssp) as system:
        fresh = _held_run(system)
        pool = InstancePool()
        first = Execution(system, resolve_parameters(system), pool=pool)
        first.initialize()
        first.set("plant.tau[2]", 0.0)
        first.step(20)
        first.close()
        again = load_system(native_ssp)  # another copy of the same system: the same FMUs and connections
        second = Execution(again, resolve_parameters(again), pool=pool)
        second.initialize()
        assert second.step_plan is not None and second.step_plan is first.step_plan
        assert all(second.instances[n] is first.instances[n] for n in system.order)
        second.close()
        pooled = _held_run(again, pool)
    assert np.array_equal(pooled, fresh)
