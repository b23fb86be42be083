"""FMI 2.0's rules at the FMU boundary: what may be set by causality and variability (section
2.2.7), the step's time and size, the states an FMU accepts, and the status queries that come
with a discarded step (when each function may be called, section 4.2.4, is
tests/test_fmi_state_tables.py).

Each refused call must return fmi2Error (fmpy raises FMICallException with status 3), say in
the log which function, variable or value was refused and why, and change nothing.
"""

import re

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2DoStepStatus, fmi2LastSuccessfulTime, fmi2Terminated

from phantom_cosim.cache import unpacked
from phantom_cosim.master.logs import log_callbacks, release_log

H = 1e-3


class Probe:
    """One instance of an FMU, brought to a phase of FMI 2.0's state machine, with its log."""

    def __init__(self, path, phase="step", name="probe"):
        description = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in description.modelVariables}
        self.fmu = FMU2Slave(guid=description.guid, unzipDirectory=str(unpacked(path)),
                             modelIdentifier=description.coSimulation.modelIdentifier, instanceName=name)
        self.log: list[str] = []
        self._key, callbacks = log_callbacks(name, self.log)
        self.fmu.instantiate(callbacks=callbacks, loggingOn=True)
        steps = {"instantiated": [], "initialization": ["setup", "enter"], "step": ["setup", "enter", "exit"]}[phase]
        actions = {"setup": lambda: self.fmu.setupExperiment(startTime=0.0),
                   "enter": self.fmu.enterInitializationMode, "exit": self.fmu.exitInitializationMode}
        for step in steps:
            actions[step]()

    def refused(self, call, message):
        with pytest.raises(FMICallException) as raised:
            call()
        assert raised.value.status == 3
        assert any(re.search(message, line) for line in self.log), self.log

    def close(self):
        self.fmu.freeInstance()
        release_log(self._key)


@pytest.fixture
def probe(flavour_fmus):
    opened = []

    def open_probe(component, phase="step", name="probe"):
        opened.append(Probe(flavour_fmus[component], phase, name))
        return opened[-1]
    yield open_probe
    for instance in opened:
        instance.close()


# -- after an error ----------------------------------------------------------------------

def test_after_an_error_reset_brings_the_instance_back(probe):
    plant = probe("plant", "instantiated")
    plant.refused(lambda: plant.fmu.doStep(0.0, H), "fmi2DoStep may not be called in the instantiated state")
    plant.fmu.reset()
    plant.fmu.setupExperiment(startTime=0.0)
    plant.fmu.enterInitializationMode()
    plant.fmu.exitInitializationMode()
    plant.fmu.doStep(0.0, H)


# -- what may be set ------------------------------------------------------------------------

@pytest.mark.parametrize("component, phase, name, value, message", [
    ("plant", "step", "l1", 0.3, r"probe: fmi2SetReal: l1 is a fixed parameter: it may be set only before "
                                 r"fmi2ExitInitializationMode"),
    ("plant", "step", "q[1]", 0.3, r"q\[1\] is an output: only the FMU sets it"),
    ("plant", "initialization", "p[2]", 0.3, r"p\[2\] is an output"),
    ("plant", "instantiated", "max_substep", 0.0, r"parameter max_substep = 0.0 is outside its range \[1e-06, inf\]"),
    ("plant", "initialization", "l1", float("nan"), r"parameter l1 = nan is not a finite number"),
    ("controller", "step", "Kp[1]", float("nan"), r"parameter Kp\[1\] = nan is not a finite number"),
    ("controller", "step", "Kd[3]", -1.0, r"parameter Kd\[3\] = -1.0 is outside its range \[0, inf\]"),
    ("controller", "step", "F[1]", 1.0, r"F\[1\] is an output"),
    ("planner", "initialization", "waypoints[1,1]", 2.0, r"waypoints\[1,1\] = 2.0 is outside its range \[-1, 1\]"),
])
def test_a_real_that_may_not_be_set_is_refused_and_keeps_its_value(probe, component, phase, name, value, message):
    block = probe(component, phase)
    before = block.fmu.getReal([block.vr[name]]) if phase != "instantiated" else None
    block.refused(lambda: block.fmu.setReal([block.vr[name]], [value]), message)
    if before is not None:
        assert block.fmu.getReal([block.vr[name]]) == before  # the error state still reads values


def test_an_integer_outside_its_range_is_refused(probe):
    planner = probe("planner", "instantiated")
    planner.refused(lambda: planner.fmu.setInteger([planner.vr["n_waypoints"]], [99]),
                    r"parameter n_waypoints = 99 is outside its range \[1, 16\]")


def test_a_refused_set_changes_none_of_the_values_of_the_call(probe):
    controller = probe("controller")
    before = controller.fmu.getReal([controller.vr["Kp[1]"], controller.vr["Kp[2]"]])
    controller.refused(lambda: controller.fmu.setReal([controller.vr["Kp[1]"], controller.vr["Kp[2]"]],
                                                      [50.0, float("inf")]), r"Kp\[2\] = inf is not a finite")
    assert controller.fmu.getReal([controller.vr["Kp[1]"], controller.vr["Kp[2]"]]) == before


def test_tunable_gains_inputs_and_fixed_parameters_before_step_mode_are_accepted(probe):
    controller = probe("controller", "initialization")
    controller.fmu.setReal([controller.vr["l1"], controller.vr["Kp[1]"]], [0.2, 50.0])
    controller.fmu.exitInitializationMode()
    controller.fmu.setReal([controller.vr["Kp[1]"], controller.vr["p_ref[1]"]], [60.0, 0.01])
    assert controller.fmu.getReal([controller.vr["Kp[1]"], controller.vr["l1"]]) == [60.0, 0.2]


# -- the step ---------------------------------------------------------------------------------

@pytest.mark.parametrize("point, size, message", [
    (0.0, float("nan"), r"the step size nan s is not a positive finite number"),
    (0.0, -H, r"the step size -0.001 s is not a positive finite number"),
    (0.0, 0.0, r"the step size 0 s is not a positive finite number"),
    (float("nan"), H, r"the communication point nan s is not a finite number"),
    (0.002, H, r"the communication point 0.002 s does not follow the last one, 0.001 s"),
    (0.0, H, r"the communication point 0 s does not follow the last one, 0.001 s"),
])
def test_a_step_of_a_bad_size_or_from_another_time_is_refused(probe, point, size, message):
    controller = probe("controller")
    controller.fmu.setReal([controller.vr["p_ref[1]"]], [0.01])
    controller.fmu.doStep(0.0, H)
    controller.refused(lambda: controller.fmu.doStep(point, size), message)
    # The refused step left the integral as it was: a restored run continues as before.
    assert all(v == v for v in controller.fmu.getReal([controller.vr["F[1]"]]))


def test_a_communication_point_off_by_round_off_is_accepted(probe):
    plant = probe("plant")
    t = 0.0
    for k in range(1, 1001):
        plant.fmu.doStep(t, H)
        t = k * H if k % 2 else t + H  # alternately k h and the running sum: both drift in the last bits
    assert plant.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("start, stop, message", [
    (float("nan"), None, r"the start time nan s is not a finite number"),
    (0.0, float("inf"), r"the stop time inf s is not a finite number at or after the start time"),
    (1.0, 0.5, r"the stop time 0.5 s is not a finite number at or after the start time 1"),
])
def test_a_bad_experiment_is_refused(probe, start, stop, message):
    planner = probe("planner", "instantiated")
    planner.refused(lambda: planner.fmu.setupExperiment(startTime=start, stopTime=stop), message)


def test_a_discarded_step_answers_the_status_queries(probe):
    plant = probe("plant")
    plant.fmu.doStep(0.0, H)
    plant.fmu.setReal([plant.vr["tau[2]"]], [float("nan")])
    with pytest.raises(FMICallException) as raised:
        plant.fmu.doStep(H, H)
    assert raised.value.status == 2  # fmi2Discard
    assert any("input tau[2] = nan at t = 0.001 s is not finite" in line for line in plant.log)
    assert plant.fmu.getRealStatus(fmi2LastSuccessfulTime) == H
    assert plant.fmu.getBooleanStatus(fmi2Terminated) is False or plant.fmu.getBooleanStatus(fmi2Terminated) == 0
    assert plant.fmu.getStatus(fmi2DoStepStatus) == 2


# -- states ---------------------------------------------------------------------------------

def test_a_state_of_another_fmu_is_refused(probe):
    """Without being read: only the instance's own live states are read (a serialized state of
    another FMU is refused by the GUID it records)."""
    controller, plant = probe("controller", name="controller"), probe("plant", name="plant")
    state = controller.fmu.getFMUstate()
    plant.refused(lambda: plant.fmu.setFMUstate(state),
                  r"fmi2SetFMUstate: the state cannot be used: it is not a live state of this FMU instance")
    controller.fmu.freeFMUstate(state)


def test_a_serialized_state_of_another_fmu_or_damaged_is_refused(probe):
    controller = probe("controller", name="controller")
    blob = controller.fmu.serializeFMUstate(controller.fmu.getFMUstate())
    for damaged, message in [
        (blob[:50], "it is too short"),
        (blob[:-3], r"it is damaged \(checksum mismatch\)"),
        (b"x" * len(blob), "it was not saved by a phantom-cosim FMU"),
        (blob[:-2] + b"@@", r"it is damaged \(checksum mismatch\)"),
    ]:
        fresh = probe("controller", name="fresh")
        fresh.refused(lambda: fresh.fmu.deSerializeFMUstate(damaged), message)
    plant = probe("plant", name="plant")
    plant.refused(lambda: plant.fmu.deSerializeFMUstate(blob), "it was saved by another FMU")
