"""The FMU binary's in-place value access in step mode (BlockSlave.fmi_value_table) against
values known from outside it: what was set, the PID law written out, and the Python path."""

from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from phantom_cosim.fmu.build import build_block_fmu
from phantom_cosim.master.single_fmu import SingleFmu
from phantom_cosim.model import REPORT_KD, REPORT_KP


def references(fmu, *names):
    return [fmu.variables[name].value_reference for name in names]


def test_a_call_mixing_table_and_other_variables_gives_each_its_value(fmus):
    plant = SingleFmu(fmus["plant"], {"max_substep": 2.5e-4, "q_start[2]": 0.2})
    plant.set_vector("tau", [0.01, -0.02, 0.03])
    plant.step(0.0, 1e-3)
    q_vrs = references(plant, "q[1]", "q[2]", "q[3]")
    alone = plant.fmu.getReal(q_vrs)  # every vr in the table
    mixed = plant.fmu.getReal(q_vrs[:1] + references(plant, "max_substep", "tau[2]") + q_vrs[1:])
    assert mixed == [alone[0], 2.5e-4, -0.02, alone[1], alone[2]]
    plant.close()


def test_controller_outputs_follow_inputs_and_gains_set_in_step_mode(fmus):
    """At t = 0 the integral is 0; with qd = 0 the law is F = Kp (p_ref - p) + Kd v_ref,
    whatever the Jacobian."""
    controller = SingleFmu(fmus["controller"])
    p_ref, p, v_ref = np.array([0.01, -0.02, 0.03]), np.array([0.002, 0.001, -0.004]), np.array([0.1, 0.0, -0.05])
    controller.set_vector("p_ref", p_ref)
    controller.set_vector("p", p)
    controller.set_vector("v_ref", v_ref)
    controller.set_vector("q", [0.1, 0.2, 0.3])
    controller.set_vector("qd", [0.0, 0.0, 0.0])
    law = np.array(REPORT_KP) * (p_ref - p) + np.array(REPORT_KD) * v_ref
    np.testing.assert_allclose(controller.get_vector("F"), law, rtol=1e-14)
    controller.set("Kp[2]", 500.0)  # a tunable gain: not in the table
    kp = np.array(REPORT_KP)
    kp[1] = 500.0
    np.testing.assert_allclose(controller.get_vector("F"), kp * (p_ref - p) + np.array(REPORT_KD) * v_ref, rtol=1e-14)
    controller.set_vector("p", p_ref)  # zero error: only the derivative term is left
    np.testing.assert_allclose(controller.get_vector("F"), np.array(REPORT_KD) * v_ref, rtol=1e-14)
    controller.close()


def test_after_reset_the_table_holds_the_new_instances_values(fmus):
    plant = SingleFmu(fmus["plant"], {"q_start[1]": 0.3})
    plant.step(0.0, 1e-3)
    plant.fmu.reset()
    plant.fmu.setupExperiment(startTime=0.0)
    plant.fmu.enterInitializationMode()
    plant.set_vector("q_start", [-0.1, 0.25, 0.4])
    plant.fmu.exitInitializationMode()
    assert plant.get_vector("q").tolist() == [-0.1, 0.25, 0.4]
    plant.set_vector("tau", [0.5, 0.6, 0.7])
    assert plant.get_vector("tau").tolist() == [0.5, 0.6, 0.7]
    plant.close()


@pytest.fixture(scope="module")
def bad_table_fmu(tmp_path_factory):
    work = tmp_path_factory.mktemp("bad_table")
    return build_block_fmu([Path(__file__).parent / "faulty" / "bad_table.py"], "BadTable", work / "BadTable.fmu")


def test_a_value_table_pointing_outside_its_values_is_refused(bad_table_fmu, tmp_path):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    from phantom_cosim.master.logs import log_callbacks, release_log

    description = read_model_description(str(bad_table_fmu))
    fmu = FMU2Slave(guid=description.guid, unzipDirectory=extract(str(bad_table_fmu), str(tmp_path / "unzip")),
                    modelIdentifier="BadTable", instanceName="bad")
    log: list[str] = []
    key, callbacks = log_callbacks("bad", log)
    fmu.instantiate(callbacks=callbacks, loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert log == ["bad: fmi2ExitInitializationMode: fmi_value_table() of BadTable is malformed: a slot lies outside "
                   "the value array"]
    with pytest.raises(FMICallException):  # in the error state: no step, only reset, free, restore
        fmu.doStep(0.0, 1e-3)
    fmu.freeInstance()
    release_log(key)


def test_integer_and_boolean_outputs_follow_the_path_and_a_restored_state(fmus):
    """Two 10 mm segments at 0.1 m/s: segment 1 until 0.1 s, segment 2 until 0.2 s, then done."""
    planner = SingleFmu(fmus["planner"], {"n_waypoints": 3, "speed": 0.1,
                                          **{f"waypoints[{i},{j}]": v for i, row in enumerate(
                                              [(0.0, 0.0, 0.05), (0.01, 0.0, 0.05), (0.01, 0.01, 0.05)], 1)
                                             for j, v in enumerate(row, 1)}})
    seen, h = {}, 0.01
    for k in range(25):
        if k == 12:
            saved = planner.fmu.getFMUstate()
        planner.step(k * h, h)
        seen[round((k + 1) * h, 6)] = (planner.get("segment"), planner.get("done"))
    assert seen[0.05] == (1, False) and seen[0.15] == (2, False) and seen[0.25] == (2, True)
    planner.fmu.setFMUstate(saved)  # back to t = 0.12 s
    assert (planner.get("segment"), planner.get("done")) == (2, False)
    planner.fmu.freeFMUstate(saved)
    planner.close()
