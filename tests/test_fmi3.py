"""The Python-free FMUs as FMI 3.0 co-simulation FMUs: array variables over the same core and
the same generated model as the FMI 2.0 ones.

A Gauss-Seidel loop of the three in fmpy's FMU3Slave (the project's order: planner, plant,
controller; an input from earlier in the order set before the block's outputs are read, the
others just before the steps) must compute what the project's master computes on the FMI 2.0
Python-free FMUs, and the FMI 3.0 rules must hold: nValues, the arrays' sizes, what may be set
when, the states.
"""

import re
import subprocess
import sys

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, fmi3LogMessageCallback
from fmpy.validation import validate_fmu

from phantom_cosim.app.scenario import waypoint_parameters
from phantom_cosim.app.tune import DEFAULT_VALIDATION, TUNING_SPEED
from phantom_cosim.cache import unpacked
from phantom_cosim.master.run import simulate
from phantom_cosim.model import PhantomRobot

H = 1e-3


class Block3:
    """One FMI 3.0 instance through fmpy, its variables by name (whole arrays), and its log."""

    def __init__(self, path, name="block", instantiate=True):
        description = read_model_description(str(path))
        self.variables = {v.name: v for v in description.modelVariables}
        self.fmu = FMU3Slave(guid=description.guid, unzipDirectory=str(unpacked(path)),
                             modelIdentifier=description.coSimulation.modelIdentifier, instanceName=name)
        self.log: list[str] = []
        self._logger = fmi3LogMessageCallback(
            lambda environment, status, category, message: self.log.append(message.decode()))
        if instantiate:
            self.fmu.instantiate(loggingOn=True, logMessage=self._logger)

    def size(self, name: str) -> int:
        return int(np.prod([int(d.start) for d in self.variables[name].dimensions])) if \
            self.variables[name].dimensions else 1

    def get(self, name: str) -> np.ndarray:
        variable = self.variables[name]
        getter = {"Float64": self.fmu.getFloat64, "Int32": self.fmu.getInt32, "Boolean": self.fmu.getBoolean}
        return np.array(getter[variable.type]([variable.valueReference], self.size(name)))

    def set(self, name: str, values) -> None:
        variable = self.variables[name]
        setter = {"Float64": self.fmu.setFloat64, "Int32": self.fmu.setInt32, "Boolean": self.fmu.setBoolean}
        setter[variable.type]([variable.valueReference], list(np.ravel(values)))

    def start(self, values: dict | None = None) -> None:
        for name, value in (values or {}).items():
            self.set(name, value)
        self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()

    def refused(self, call, message: str) -> None:
        with pytest.raises(FMICallException) as raised:
            call()
        assert raised.value.status == 3
        assert any(re.search(message, line) for line in self.log), self.log

    def close(self) -> None:
        self.fmu.freeInstance()


def array_values(fmi2_fmu, values: dict) -> dict:
    """``values`` of one component, by FMI 2.0 scalar name (``waypoints[2,3]``), as the FMI 3.0
    arrays that hold them, the elements not given at the FMI 2.0 FMU's start values."""
    scalars = read_model_description(str(fmi2_fmu)).modelVariables
    arrays: dict[str, list] = {}
    for variable in scalars:
        base = variable.name.partition("[")[0]
        if base in {name.partition("[")[0] for name in values}:
            value = values.get(variable.name, variable.start)
            arrays.setdefault(base, []).append(float(value) if variable.type == "Real" else value)
    return arrays


def gauss_seidel(fmi3_fmus, fmi2_fmus, parameters: dict, steps: int) -> np.ndarray:
    """The tip after every step of the loop of the three FMI 3.0 FMUs (row 0: the start), with
    ``parameters`` by component and FMI 2.0 name."""
    blocks = {name: Block3(fmi3_fmus[name], name) for name in ("planner", "plant", "controller")}
    for name, block in blocks.items():
        block.start(array_values(fmi2_fmus[name], parameters.get(name, {})))
    planner, plant, controller = blocks["planner"], blocks["plant"], blocks["controller"]
    tips = []
    for k in range(steps + 1):
        p_ref, v_ref = planner.get("p_ref"), planner.get("v_ref")
        p, q, qd = plant.get("p"), plant.get("q"), plant.get("qd")
        tips.append(p)
        if k == steps:
            break
        for name, value in (("p_ref", p_ref), ("v_ref", v_ref), ("p", p), ("q", q), ("qd", qd)):
            controller.set(name, value)
        plant.set("tau", controller.get("tau"))
        for block in blocks.values():
            block.fmu.doStep(k * H, H)
    for block in blocks.values():
        block.close()
    return np.array(tips)


def flat_parameters(ssp, overrides: dict) -> dict[str, dict]:
    from phantom_cosim.master.parameters import resolve_parameters
    from phantom_cosim.master.ssp import load_system

    with load_system(ssp) as system:
        return resolve_parameters(system, overrides)


@pytest.mark.parametrize("task", ["default", pytest.param("held-out", marks=pytest.mark.slow)])
def test_the_fmi3_loop_computes_what_the_fmi2_python_free_and_pythonfmu_systems_compute(
        fmi3_fmus, native_fmus, native_ssp, ssp, task):
    overrides = waypoint_parameters(DEFAULT_VALIDATION, TUNING_SPEED, PhantomRobot()) if task == "held-out" else {}
    steps = 3000
    tips = gauss_seidel(fmi3_fmus, native_fmus, flat_parameters(native_ssp, overrides), steps)
    native = simulate(native_ssp, parameters=overrides, stop_time=steps * H).vector("plant.p")
    python = simulate(ssp, parameters=overrides, stop_time=steps * H).vector("plant.p")
    fmi2_gap, python_gap = np.abs(tips - native).max(), np.abs(tips - python).max()
    print(f"{task}: tip against FMI 2.0 Python-free {fmi2_gap:.3g} m, against pythonfmu {python_gap:.3g} m")
    assert fmi2_gap <= 1e-12
    assert python_gap <= 1e-9


@pytest.mark.slow
def test_fmpy_and_fmutool_find_the_fmi3_fmus_valid(fmi3_fmus):
    for component, fmu in fmi3_fmus.items():
        assert validate_fmu(str(fmu)) == [], component
        completed = subprocess.run([sys.executable, "-c", "import sys; from fmu_manipulation_toolbox.cli.fmutool "
                                    "import fmutool; sys.exit(fmutool())", "-input", str(fmu), "-check"],
                                   capture_output=True, text=True, timeout=300)
        output = completed.stdout + completed.stderr
        assert "This FMU seems to be compliant with FMI-3.0." in output, (component, output[-3000:])
        assert "No semantic error against the FMI-3 standard." in output, (component, output[-3000:])


def test_the_fmi3_interface_is_the_fmi2_one_in_arrays(fmi3_fmus, native_fmus):
    for component, fmu in fmi3_fmus.items():
        fmi3, fmi2 = (read_model_description(str(path)) for path in (fmu, native_fmus[component]))
        scalars = {v.name: v for v in fmi2.modelVariables}
        assert fmi3.modelVariables[0].name == "time" and fmi3.modelVariables[0].causality == "independent"
        counted = 0
        for variable in fmi3.modelVariables[1:]:
            # q[1] and der(qd[1]) are elements of q and der(qd)
            elements = [v for name, v in scalars.items() if re.sub(r"\[[\d,]+\]", "", name) == variable.name]
            counted += len(elements)
            shape = [int(d.start) for d in variable.dimensions]
            assert int(np.prod(shape)) == len(elements), variable.name
            assert {(v.causality, v.variability, v.unit) for v in elements} == \
                   {(variable.causality, variable.variability, variable.unit)}, variable.name
        assert counted == len(scalars)
        waypoints = next((v for v in fmi3.modelVariables if v.name == "waypoints"), None)
        if waypoints is not None:
            assert [int(d.start) for d in waypoints.dimensions] == [16, 3]


def test_a_restored_or_deserialized_fmi3_state_continues_bit_for_bit(fmi3_fmus):
    plant = Block3(fmi3_fmus["plant"], "saved")
    plant.start()

    def drive(block, start, steps):
        tips = []
        for k in range(start, start + steps):
            block.set("tau", [0.02 * np.sin(10 * k * H), -0.01, 0.005])
            block.fmu.doStep(k * H, H)
            tips.append(np.concatenate([block.get("q"), block.get("qd"), block.get("p")]))
        return np.array(tips)

    drive(plant, 0, 100)
    state = plant.fmu.getFMUState()
    serialized = plant.fmu.serializeFMUState(state)
    first = drive(plant, 100, 100)
    plant.fmu.setFMUState(state)
    assert np.array_equal(drive(plant, 100, 100), first)
    fresh = Block3(fmi3_fmus["plant"], "fresh")
    fresh.fmu.setFMUState(fresh.fmu.deserializeFMUState(serialized))
    assert np.array_equal(drive(fresh, 100, 100), first)
    damaged = bytes(serialized[:-1]) + bytes([serialized[-1] ^ 1])
    fresh.refused(lambda: fresh.fmu.deserializeFMUState(damaged), r"it is damaged \(checksum mismatch\)")
    for block in (plant, fresh):
        block.close()


def test_values_of_the_wrong_size_type_or_moment_are_refused_naming_them(fmi3_fmus):
    controller = Block3(fmi3_fmus["controller"], "probe")
    vr = {name: v.valueReference for name, v in controller.variables.items()}
    controller.refused(lambda: controller.fmu.setFloat64([vr["p_ref"]], [0.1, 0.2]),
                       r"probe: fmi3SetFloat64: the 1 value reference\(s\) hold 3 values, but nValues is 2")
    controller = Block3(fmi3_fmus["controller"], "probe")
    controller.start()
    controller.refused(lambda: controller.fmu.getInt32([vr["Kp"]], 3), "no Int32 variable has value reference")
    controller = Block3(fmi3_fmus["controller"], "probe")
    controller.start()
    controller.refused(lambda: controller.fmu.setFloat64([vr["F"]], [1.0, 2.0, 3.0]),
                       r"F\[1\] is an output: only the FMU sets it")
    controller = Block3(fmi3_fmus["controller"], "probe")
    controller.start()
    controller.refused(lambda: controller.fmu.setFloat64([vr["l1"]], [0.3]),
                       "l1 is a fixed parameter: it may be set only before fmi3ExitInitializationMode")
    controller = Block3(fmi3_fmus["controller"], "probe")
    controller.start()
    controller.set("Kp", [50.0, 60.0, 70.0])  # tunable
    assert controller.get("Kp").tolist() == [50.0, 60.0, 70.0]
    controller.refused(lambda: controller.fmu.setFloat64([vr["Kd"]], [1.0, float("nan"), 1.0]),
                       r"parameter Kd\[2\] = nan is not a finite number")
    planner = Block3(fmi3_fmus["planner"], "probe")
    planner.refused(lambda: planner.fmu.setInt32([planner.variables["n_waypoints"].valueReference], [17]),
                    r"parameter n_waypoints = 17 is outside its range \[1, 16\]")
    unopened = Block3(fmi3_fmus["planner"], "probe", instantiate=False)
    with pytest.raises(Exception):
        unopened.fmu.instantiate(loggingOn=True, eventModeUsed=True, logMessage=unopened._logger)
    assert any("has no event mode" in line for line in unopened.log), unopened.log


def test_outputs_are_readable_in_initialization_mode_and_time_is_variable_zero(fmi3_fmus):
    plant = Block3(fmi3_fmus["plant"], "plant")
    plant.fmu.enterInitializationMode(startTime=0.5)
    q_start = plant.get("q_start")
    assert plant.get("q").tolist() == q_start.tolist()
    assert plant.fmu.getFloat64([0]) == [0.5]
    plant.fmu.exitInitializationMode()
    plant.fmu.doStep(0.5, H)
    assert plant.fmu.getFloat64([0]) == [0.5 + H]
    plant.close()


# -- the project's master on FMI 3.0 components ---------------------------------------------

@pytest.mark.parametrize("task", ["default", pytest.param("held-out", marks=pytest.mark.slow)])
def test_the_master_runs_the_fmi3_system_as_the_fmi2_ones(fmi3_ssp, native_ssp, ssp, task):
    overrides = waypoint_parameters(DEFAULT_VALIDATION, TUNING_SPEED, PhantomRobot()) if task == "held-out" else {}
    fmi3 = simulate(fmi3_ssp, parameters=overrides)
    native = simulate(native_ssp, parameters=overrides)
    python = simulate(ssp, parameters=overrides)
    assert fmi3.names == native.names == python.names
    python_gap = np.abs(fmi3.vector("plant.p") - python.vector("plant.p")).max()
    print(f"{task}: tip against pythonfmu {python_gap:.3g} m")
    assert np.array_equal(fmi3.data, native.data)  # every signal to the last bit (docs/fmi3-and-model-exchange.md)
    assert python_gap <= 1e-9


def test_a_pythonfmu_fmi2_controller_runs_between_the_fmi3_plant_and_planner(fmi3_ssp, ssp, fmus):
    mixed = simulate(fmi3_ssp, fmus={"controller": fmus["controller"]})
    python = simulate(ssp)
    gap = np.abs(mixed.vector("plant.p") - python.vector("plant.p")).max()
    print(f"FMI 2.0 pythonfmu controller in the FMI 3.0 system: tip {gap:.3g} m from the pythonfmu system")
    assert gap <= 1e-9


@pytest.mark.parametrize("system_name", ["fmi3_ssp", "native_ssp"])
def test_the_execution_gets_and_sets_elements_and_whole_arrays(system_name, request):
    from phantom_cosim.master.execution import Execution
    from phantom_cosim.master.parameters import ParameterValueError

    with Execution.from_ssp(request.getfixturevalue(system_name)) as execution:
        execution.initialize()
        execution.step(20)
        q = execution.get("plant.q")
        assert q == [execution.get(f"plant.q[{i}]") for i in (1, 2, 3)]
        assert len(execution.get("planner.waypoints")) == 48
        assert execution.get("planner.waypoints")[3:6] == [execution.get(f"planner.waypoints[2,{j}]")
                                                          for j in (1, 2, 3)]
        execution.set("controller.Kp", [50.0, 60.0, 70.0])
        assert execution.get("controller.Kp") == [50.0, 60.0, 70.0]
        execution.set("controller.Kp[2]", 65.0)
        assert execution.get("controller.Kp") == [50.0, 65.0, 70.0]
        execution.set("plant.tau", [0.01, -0.02, 0.03])  # held against the controller's torque
        execution.step(3)
        assert execution.get("plant.tau") == [0.01, -0.02, 0.03]
        assert execution.get("controller.tau") != [0.01, -0.02, 0.03]
        execution.release("plant.tau")
        assert execution.get("plant.tau") == execution.get("controller.tau")
        with pytest.raises(ParameterValueError, match="controller.Kd has 3 elements, 2 values given"):
            execution.set("controller.Kd", [1.0, 2.0])


def _array_connectors(ssd: bytes, connector_edits: dict, connections: list[tuple[str, str, str, str]]) -> bytes:
    """The SSD with the element connectors ``component -> [names]`` replaced by SSP 2.0 array
    connectors (name, kind, type element, size), and the element connections between them by
    ``connections`` of whole arrays."""
    text = ssd.decode()
    for component, arrays in connector_edits.items():
        start = text.index(f'<ssd:Component name="{component}"')
        end = text.index("</ssd:Connectors>", start)
        block = text[start:end]
        for name, kind, type_element, size in arrays:
            block = re.sub(rf'\s*<ssd:Connector name="{re.escape(name)}\[\d\]"[^\n]*</ssd:Connector>', "", block)
            block += (f'  <ssd:Connector name="{name}" kind="{kind}">{type_element}'
                      f'<ssc:Dimension size="{size}"/></ssd:Connector>\n        ')
        text = text[:start] + block + text[end:]
    for start_component, start_name, end_component, end_name in connections:
        text = re.sub(rf'\s*<ssd:Connection startElement="{start_component}" '
                      rf'startConnector="{re.escape(start_name)}\[\d\]" endElement="{end_component}"[^\n]*/>', "", text)
        text = text.replace("</ssd:Connections>", f'  <ssd:Connection startElement="{start_component}" '
                            f'startConnector="{start_name}" endElement="{end_component}" endConnector="{end_name}"/>\n'
                            "    </ssd:Connections>")
    return text.encode()


def _with_ssd(ssp, target, edit):
    from helpers import edited_ssp

    return edited_ssp(ssp, target, lambda name, data: edit(data) if name == "SystemStructure.ssd" else data)


def test_array_connectors_connect_whole_arrays_as_ssp2_declares_them(fmi3_ssp, native_ssp, tmp_path):
    arrays = {"plant": [("q", "output", '<ssc:Real unit="rad"/>', 3), ("tau", "input", '<ssc:Real unit="N.m"/>', 3)],
              "controller": [("q", "input", '<ssc:Real unit="rad"/>', 3),
                             ("tau", "output", '<ssc:Real unit="N.m"/>', 3)]}
    connections = [("plant", "q", "controller", "q"), ("controller", "tau", "plant", "tau")]
    reference = simulate(fmi3_ssp, stop_time=0.5)
    for name, ssp_file in (("fmi3", fmi3_ssp), ("fmi2", native_ssp)):
        edited = _with_ssd(ssp_file, tmp_path / f"{name}.ssp", lambda ssd: _array_connectors(ssd, arrays, connections))
        result = simulate(edited, stop_time=0.5)
        assert np.array_equal(result.data, reference.data), name


def test_array_connections_of_other_sizes_shapes_or_units_are_refused_naming_them(fmi3_ssp, tmp_path):
    from phantom_cosim.master.ssp import SystemDescriptionError, load_system

    def refused(arrays, connections, message):
        edited = _with_ssd(fmi3_ssp, tmp_path / "edited.ssp", lambda ssd: _array_connectors(ssd, arrays, connections))
        with pytest.raises(SystemDescriptionError, match=message):
            load_system(edited)

    plant_q = ("q", "output", '<ssc:Real unit="rad"/>', 3)
    controller_q = ("q", "input", '<ssc:Real unit="rad"/>', 3)
    refused({"plant": [("q", "output", '<ssc:Real unit="rad"/>', 4)], "controller": [controller_q]},
            [("plant", "q", "controller", "q")],
            r"connection plant.q -> controller.q: joins an array of 4 to an array of 3")
    refused({"plant": [plant_q]}, [("plant", "q", "controller", "q")],
            r"connection plant.q -> controller.q: joins an array of 3 to a scalar")
    refused({"plant": [plant_q], "controller": [("q", "input", '<ssc:Real unit="m"/>', 3)]},
            [("plant", "q", "controller", "q")],
            r"connection plant.q\[1\] -> controller.q\[1\]: .*(rad|m)")
    refused({"plant": [("q", "output", '<ssc:Real unit="rad"/>', 0)], "controller": [controller_q]},
            [("plant", "q", "controller", "q")],
            r"component plant: array connector q: each Dimension needs a fixed size of at least 1")


def test_an_fmi3_input_array_connected_in_part_is_refused(fmi3_ssp, native_ssp, tmp_path):
    from helpers import edited_ssp
    from phantom_cosim.master.ssp import SystemDescriptionError, load_system

    def bind_tau3_instead(name: str, data: bytes) -> bytes:
        text = data.decode() if name.endswith((".ssd", "plant.ssv")) else None
        if name == "SystemStructure.ssd":
            text = re.sub(r'\s*<ssd:Connection startElement="controller" startConnector="tau\[3\]"[^\n]*/>', "", text)
            text = text.replace('<ssd:Connector name="tau[3]" kind="input"><ssc:Real unit="N.m"/></ssd:Connector>',
                                "")
        elif name.endswith("plant.ssv"):
            text = text.replace("<ssv:Parameters>", '<ssv:Parameters><ssv:Parameter name="tau[3]">'
                                '<ssv:Real value="0.0" unit="N.m"/></ssv:Parameter>')
        return data if text is None else text.encode()

    with pytest.raises(SystemDescriptionError, match=r"component plant: of the FMI 3.0 input array tau only "
                       r"tau\[1\], tau\[2\] are connected; the master sets an array whole"):
        load_system(edited_ssp(fmi3_ssp, tmp_path / "fmi3.ssp", bind_tau3_instead))
    with load_system(edited_ssp(native_ssp, tmp_path / "fmi2.ssp", bind_tau3_instead)):
        pass  # FMI 2.0 scalars are set one by one
