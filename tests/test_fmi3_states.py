"""FMI 3.0's own co-simulation state machine on the FMI 3.0 FMUs (section 4.2, without Event
Mode: hasEventMode="false"), not FMI 2.0's: start values readable from the instantiated state,
a discarded step leaving the instance in Step Mode, no Configuration or Reconfiguration Mode
(no parameter is structural), and every message in FMI 3.0's terms."""

import math
from xml.etree import ElementTree

import pytest
from fmpy.fmi1 import FMICallException

from phantom_cosim.cache import unpacked
from test_fmi3 import Block3, H


@pytest.fixture
def block3(fmi3_fmus):
    opened = []

    def open_block(component, name="probe"):
        opened.append(Block3(fmi3_fmus[component], name))
        return opened[-1]
    yield open_block
    for block in opened:
        block.close()


def test_start_values_are_readable_in_the_instantiated_state(block3, fmi3_fmus):
    plant = block3("plant")
    description = ElementTree.parse(unpacked(fmi3_fmus["plant"]) / "modelDescription.xml").getroot()
    declared = next(v for v in description.find("ModelVariables") if v.get("name") == "q_start")
    assert plant.get("q_start").tolist() == [float(x) for x in declared.get("start").split()]
    assert plant.fmu.getFloat64([0]) == [0.0]  # time
    assert plant.log == []


def test_a_discarded_step_leaves_step_mode_and_can_be_retried(block3):
    plant = block3("plant")
    plant.start()
    plant.set("tau", [math.nan, 0.0, 0.0])
    with pytest.raises(FMICallException) as raised:
        plant.fmu.doStep(0.0, H)
    assert raised.value.status == 2  # fmi3Discard
    plant.set("tau", [0.0, 0.0, 0.0])
    plant.fmu.doStep(0.0, H)  # from the same point: nothing of the discarded step was done
    assert plant.fmu.getFloat64([0]) == [H]


@pytest.mark.parametrize("moment", ["instantiated", "step"])
def test_configuration_mode_is_refused_as_no_parameter_is_structural(block3, moment):
    controller = block3("controller")
    if moment == "step":
        controller.start()
    controller.refused(controller.fmu.enterConfigurationMode,
                       r"probe: fmi3EnterConfigurationMode: CartesianPid has no structural parameter")


def test_exit_configuration_mode_is_refused_in_every_state_it_never_enters(block3):
    controller = block3("controller")
    controller.start()
    controller.refused(controller.fmu.exitConfigurationMode, "fmi3ExitConfigurationMode may not be called in Step Mode")


def test_messages_name_fmi3_functions_and_states_only(block3):
    planner = block3("planner")
    planner.refused(lambda: planner.fmu.doStep(0.0, H), "fmi3DoStep may not be called in the Instantiated state")
    # FMI 3.0.2 2.3.1 has no error state: "If any function called in super state FMUStateSettable
    # returns fmi3Error, the FMU enters state Terminated."
    planner.refused(lambda: planner.fmu.doStep(0.0, H), r"fmi3DoStep may not be called in the Terminated state "
                                                        r"\(entered by fmi3Terminate or an fmi3Error; only fmi3Reset, "
                                                        r"fmi3SetFMUState and fmi3FreeInstance")
    planner.fmu.reset()
    planner.start()
    planner.refused(planner.fmu.exitInitializationMode, "fmi3ExitInitializationMode may not be called in Step Mode")
    assert planner.log and not any("fmi2" in line for line in planner.log), planner.log


def test_no_message_text_of_the_fmi3_binaries_names_an_fmi2_function(fmi3_fmus):
    for fmu in fmi3_fmus.values():
        for binary in (unpacked(fmu) / "binaries").rglob("*.so"):
            assert binary.read_bytes().count(b"fmi2") == 0, binary.name
