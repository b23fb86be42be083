"""The system description and its parameter sets, checked as text and through fmpy."""

import zipfile
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy.ssp.ssd import read_ssd, read_ssv

from phantom_cosim.fmu.build import SSP_SOURCE_DIR
from phantom_cosim.model import LinePath, PhantomRobot, RobotParameters

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon"}
SSD = ElementTree.parse(SSP_SOURCE_DIR / "SystemStructure.ssd").getroot()

# docs/phantom-model.md (Cavusoglu et al. 2002), written out here independently of the code.
PUBLISHED = {"l1": 0.215, "l2": 0.170, "l3": 0.0325, "l5": -0.0368, "l6": 0.0527, "ma": 0.0202,
             "mc": 0.0249, "mbe": 0.2359, "mdf": 0.1906, "Iaxx": 0.4864e-4, "Iayy": 0.001843e-4,
             "Iazz": 0.4864e-4, "Icxx": 0.959e-4, "Icyy": 0.959e-4, "Iczz": 0.0051e-4,
             "Ibexx": 11.09e-4, "Ibeyy": 10.06e-4, "Ibezz": 0.591e-4, "Idfxx": 7.11e-4,
             "Idfyy": 0.629e-4, "Idfzz": 6.246e-4, "Ibaseyy": 11.87e-4, "g": 9.81}
REPORT_GAINS = {"Kp": (100, 200, 31), "Ki": (25, 100, 14.5), "Kd": (6.85, 4, 1.85)}


def connector_units():
    units = {}
    for component in SSD.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        for connector in component.iterfind("ssd:Connectors/ssd:Connector", NS):
            real = connector.find("ssc:Real", NS)
            units[(component.get("name"), connector.get("name"))] = None if real is None else real.get("unit")
    return units


def parameter_set(name):
    return {p.name: p.value for p in read_ssv(str(SSP_SOURCE_DIR / "resources" / f"{name}.ssv")).parameters}


def test_packed_ssp_is_schema_valid_and_complete(ssp):
    description = read_ssd(str(ssp))
    assert [e.name for e in description.system.elements] == ["planner", "controller", "plant"]
    with zipfile.ZipFile(ssp) as archive:
        names = set(archive.namelist())
    for element in description.system.elements:
        assert element.source in names
        assert element.parameterBindings[0].source in names


def test_every_real_connector_has_a_declared_unit_and_connections_agree():
    declared = {u.get("name") for u in SSD.iterfind("ssd:Units/ssc:Unit", NS)}
    units = connector_units()
    real_units = {u for u in units.values() if u is not None}
    assert real_units <= declared
    connections = list(SSD.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS))
    assert len(connections) == 18
    for c in connections:
        start = units[(c.get("startElement"), c.get("startConnector"))]
        end = units[(c.get("endElement"), c.get("endConnector"))]
        assert start is not None and start == end, ElementTree.tostring(c)


def test_wiring_is_the_block_diagram():
    pairs = {(c.get("startElement"), c.get("endElement"), c.get("startConnector").split("[")[0])
             for c in SSD.iterfind("ssd:System/ssd:Connections/ssd:Connection", NS)}
    assert pairs == {("planner", "controller", "p_ref"), ("planner", "controller", "v_ref"),
                     ("plant", "controller", "p"), ("plant", "controller", "q"),
                     ("plant", "controller", "qd"), ("controller", "plant", "tau")}


def test_parameter_sets_hold_the_published_values():
    plant, controller, robot = parameter_set("plant"), parameter_set("controller"), parameter_set("robot")
    for name, value in PUBLISHED.items():
        # The constants the controller's model shares with the plant are in robot.ssv, once.
        assert float((robot if name in robot else plant)[name]) == value
        assert not (name in robot and (name in plant or name in controller))
    assert set(robot) == {"l1", "l2", "l3", "l5", "l6", "ma", "mc", "mbe", "mdf", "g"}
    for gain, values in REPORT_GAINS.items():
        assert [float(controller[f"{gain}[{i}]"]) for i in (1, 2, 3)] == list(values)
    assert controller["gravity_compensation"] == "false"


def test_one_robot_constant_set_at_system_level_reaches_plant_and_controller(ssp, tmp_path):
    from helpers import edited_ssp
    from phantom_cosim import load_system, resolve_parameters

    copy = edited_ssp(ssp, tmp_path / "l1.ssp", lambda name, data: data.replace(
        b'name="l1"><ssv:Real value="0.215"', b'name="l1"><ssv:Real value="0.22"') if name == "resources/robot.ssv"
        else data)
    with load_system(copy) as system:
        values = resolve_parameters(system)
    assert values["plant"]["l1"] == values["controller"]["l1"] == 0.22


def test_default_task_is_reachable_lasts_about_two_seconds_and_starts_at_rest_on_it(fmus):
    from fmpy import read_model_description

    planner, plant = parameter_set("planner"), parameter_set("plant")
    n = int(planner["n_waypoints"])
    waypoints = np.array([[float(planner[f"waypoints[{i},{j}]"]) for j in (1, 2, 3)] for i in range(1, n + 1)])
    assert 4 <= n <= 5  # 3-4 segments
    path = LinePath(waypoints, float(planner["speed"]))
    assert 1.8 <= path.end_time <= 2.2
    robot = PhantomRobot(RobotParameters(l1=PUBLISHED["l1"], l2=PUBLISHED["l2"]))
    for t in np.linspace(0.0, path.end_time, 200):
        robot.ikine(path.sample(t).p)  # raises if unreachable
    # The start is stated once, as the plant FMU's start value; plant.ssv does not repeat it.
    assert not [name for name in plant if name.startswith(("q_start", "qd_start"))]
    starts = {v.name: v.start for v in read_model_description(str(fmus["plant"])).modelVariables}
    q_start = [float(starts[f"q_start[{i}]"]) for i in (1, 2, 3)]
    assert q_start == pytest.approx(robot.ikine(waypoints[0]), abs=1e-12)
    assert all(float(starts[f"qd_start[{i}]"]) == 0.0 for i in (1, 2, 3))
    stop = float(SSD.find("ssd:DefaultExperiment", NS).get("stopTime"))
    assert stop >= path.end_time + 0.5  # room to settle


@pytest.mark.parametrize("name", ["planner", "controller", "plant"])
def test_parameter_set_passes_the_schema(name):
    read_ssv(str(SSP_SOURCE_DIR / "resources" / f"{name}.ssv"), validate=True)  # raises if invalid


def test_ssd_declares_the_units_with_their_base_exponents():
    units = {u.get("name"): {k: int(v) for k, v in u.find("ssc:BaseUnit", NS).attrib.items()}
             for u in SSD.iterfind("ssd:Units/ssc:Unit", NS)}
    assert units == {"m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1},
                     "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2}}
