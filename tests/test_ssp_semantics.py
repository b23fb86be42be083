"""What an .ssp says is honoured or refused by name: each case on an edited copy of the built one."""

import io
import json
import re
import zipfile

import numpy as np
import pytest

from helpers import COMMAND, edited_ssp
from phantom_cosim import SystemDescriptionError, load_system, resolve_parameters, simulate
from phantom_cosim.master.units import Unit, UnitError, conversion

MM = b'<ssc:Unit name="mm"><ssc:BaseUnit m="1" factor="0.001"/></ssc:Unit>'
KG = b'<ssc:Unit name="kg"><ssc:BaseUnit kg="1"/></ssc:Unit>'
PLANT_L1 = b'<ssv:Parameter name="l1"><ssv:Real value="0.215" unit="m"/></ssv:Parameter>'  # in robot.ssv


def edit(ssp, tmp_path, member, old, new, name="edited.ssp", units=b""):
    """A copy of ``ssp`` with ``old`` replaced by ``new`` in ``member``; ``units`` are added to
    the SSD's unit definitions."""
    def change(path, data):
        if path == member:
            assert old in data, f"{old!r} not in {member}"
            data = data.replace(old, new)
        if units and path == "SystemStructure.ssd":
            data = data.replace(b"<ssd:Units>", b"<ssd:Units>" + units)
        return data
    return edited_ssp(ssp, tmp_path / name, change)


def refused(ssp_path, message):
    with pytest.raises(SystemDescriptionError, match=message):
        load_system(ssp_path).close()


def tip(result):
    return result.vector("plant.p")


def test_a_parameter_set_against_its_schema_is_refused_with_its_own_name(ssp, tmp_path):
    copy = edit(ssp, tmp_path, "resources/plant.ssv", b'<ssv:Real value="0.001" unit="s"/>',
                b'<ssv:Real value="fast" unit="s"/>')
    refused(copy, r"^component plant: Failed to validate resources/plant.ssv: ERROR \(line \d+, column \d+\): "
                  r"[^\n]*'fast' is not a valid value[^\n]*$")


XXE = b'<?xml version="1.0" encoding="UTF-8"?>\n<!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd">]>'


@pytest.mark.parametrize("member, old, new, message", [
    ("SystemStructure.ssd", b'<ssc:Annotation type="com.github.phantom-cosim.master">',
     b'<ssc:Annotation type="com.github.phantom-cosim.master"><pc:Note>&e;</pc:Note>',
     r"^xxe.ssp: SystemStructure.ssd line \d+: the entity &e; is not expanded"),
    ("resources/plant.ssv", b'<ssv:Real value="0.001" unit="s"/>', b'<ssv:Real value="0.001" unit="s"/>&e;',
     r"^component plant: resources/plant.ssv line \d+: the entity &e; is not expanded"),
])
def test_an_external_entity_is_refused_unread(ssp, tmp_path, member, old, new, message):
    """An SSP file's DTD may declare an entity that reads a file of the host (XXE)."""
    copy = edit(ssp, tmp_path, member, old, new)
    copy = edit(copy, tmp_path, member, b'<?xml version="1.0" encoding="UTF-8"?>', XXE, name="xxe.ssp")
    refused(copy, message + r"[^\n]*write its text in its place$")


def test_comments_in_the_system_description_are_not_read_as_elements(ssp, tmp_path):
    copy = edit(ssp, tmp_path, "SystemStructure.ssd", b"<ssd:Connections>",
                b"<ssd:Connections><!-- the loop --><?note a processing instruction?>")
    with load_system(copy) as system, load_system(ssp) as original:
        assert system.connections == original.connections


# -- units ----------------------------------------------------------------------------------

def test_a_parameter_value_in_millimetres_runs_as_the_metres_it_means(ssp, tmp_path, default_run):
    copy = edit(ssp, tmp_path, "resources/robot.ssv", PLANT_L1,
                b'<ssv:Parameter name="l1"><ssv:Real value="215" unit="mm"/></ssv:Parameter>', units=MM)
    with load_system(copy) as system:
        assert resolve_parameters(system)["plant"]["l1"] == pytest.approx(0.215, rel=1e-15)
    assert np.allclose(tip(simulate(copy)), tip(default_run), rtol=0, atol=1e-12)


def test_a_unit_defined_only_in_the_parameter_set_is_used(ssp, tmp_path):
    copy = edit(ssp, tmp_path, "resources/robot.ssv", b"<ssv:Units>",
                b'<ssv:Units><ssc:Unit name="cm"><ssc:BaseUnit m="1" factor="0.01"/></ssc:Unit>')
    copy = edit(copy, tmp_path, "resources/robot.ssv", PLANT_L1,
                b'<ssv:Parameter name="l1"><ssv:Real value="21.5" unit="cm"/></ssv:Parameter>', name="cm.ssp")
    with load_system(copy) as system:
        assert resolve_parameters(system)["plant"]["l1"] == pytest.approx(0.215, rel=1e-15)


@pytest.mark.parametrize("value, units, message", [
    (b'value="0.215" unit="kg"', KG, r"l1: unit 'kg' \(kg\) cannot be converted to 'm' \(m\)"),
    (b'value="215" unit="mm"', b"", r"l1: unit 'mm' is defined neither in the parameter set, the SSD nor"),
])
def test_a_value_in_a_unit_of_another_dimension_or_none_is_refused(ssp, tmp_path, value, units, message):
    refused(edit(ssp, tmp_path, "resources/robot.ssv", PLANT_L1,
                 b'<ssv:Parameter name="l1"><ssv:Real ' + value + b"/></ssv:Parameter>", units=units), message)


def test_unit_conversion_goes_through_the_base_unit():
    celsius = Unit("degC", (0, 0, 0, 0, 1, 0, 0, 0), 1.0, 273.15)
    fahrenheit = Unit("degF", (0, 0, 0, 0, 1, 0, 0, 0), 5 / 9, 273.15 - 32 * 5 / 9)
    scale, shift = conversion(celsius, fahrenheit)
    assert scale * 100.0 + shift == pytest.approx(212.0)
    with pytest.raises(UnitError, match=r"'degC' \(K\) cannot be converted to 'm' \(m\)"):
        conversion(celsius, Unit("m", (0, 1, 0, 0, 0, 0, 0, 0)))


# -- parameter bindings -----------------------------------------------------------------------

def test_an_integer_value_for_a_real_parameter_is_converted(ssp, tmp_path, default_run):
    copy = edit(ssp, tmp_path, "resources/controller.ssv", b'<ssv:Real value="100.0" unit="N/m"/>',
                b'<ssv:Integer value="100"/>')
    assert np.array_equal(simulate(copy).data, default_run.data)


@pytest.mark.parametrize("member, old, new, message", [
    ("resources/planner.ssv", b'<ssv:Integer value="4"/>', b'<ssv:Real value="4.0"/>',
     r"n_waypoints: an ssv:Real value for a Integer parameter"),
    ("resources/controller.ssv", b'<ssv:Real value="100.0" unit="N/m"/>', b'<ssv:Boolean value="true"/>',
     r"Kp\[1\]: an ssv:Boolean value for a Real parameter"),
    ("resources/controller.ssv", b'<ssv:Real value="100.0" unit="N/m"/>', b'<ssv:String value="100"/>',
     r"Kp\[1\]: an ssv:String value for a Real parameter"),
    ("resources/robot.ssv", PLANT_L1, PLANT_L1 + PLANT_L1,
     r"system PhantomLoop, parameter set resources/robot.ssv: plant.l1 is listed twice"),
])
def test_a_binding_of_the_wrong_type_or_bound_twice_is_refused(ssp, tmp_path, member, old, new, message):
    refused(edit(ssp, tmp_path, member, old, new), message)


def test_a_binding_prefix_is_prepended_to_every_name(ssp, tmp_path):
    inline = (b'<ssd:ParameterBinding prefix="K"><ssd:ParameterValues><ssv:ParameterSet '
              b'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="gains">'
              b'<ssv:Parameters><ssv:Parameter name="p[3]"><ssv:Real value="40"/></ssv:Parameter></ssv:Parameters>'
              b'</ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>')
    binding = b'<ssd:ParameterBinding type="application/x-ssp-parameter-set" source="resources/controller.ssv"/>'
    copy = edit(ssp, tmp_path, "SystemStructure.ssd", binding, inline)
    with load_system(copy) as system:
        controller = resolve_parameters(system)["controller"]
    assert controller["Kp[3]"] == 40.0 and "Kp[1]" not in controller


@pytest.mark.parametrize("old, new, message", [
    (b"</ssd:Elements>", b'<ssd:System name="inner"><ssd:Elements/></ssd:System></ssd:Elements>',
     r"a nested system \(inner\) is not supported"),
])
def test_what_the_master_does_not_run_is_refused_by_name(ssp, tmp_path, old, new, message):
    refused(edit(ssp, tmp_path, "SystemStructure.ssd", old, new), message)


# -- connection transformations ---------------------------------------------------------------

P_REF_1 = (b'<ssd:Connection startElement="planner" startConnector="p_ref[1]" endElement="controller" '
           b'endConnector="p_ref[1]"/>')


def transformed(transformation):
    return P_REF_1[:-2] + b">" + transformation + b"</ssd:Connection>"


def test_a_linear_transformation_offset_moves_the_settled_tip(ssp, tmp_path, default_run):
    copy = edit(ssp, tmp_path, "SystemStructure.ssd", P_REF_1,
                transformed(b'<ssc:LinearTransformation factor="1" offset="0.005"/>'))
    moved = simulate(copy)
    shift = tip(moved)[-1] - tip(default_run)[-1]
    assert shift[0] == pytest.approx(0.005, abs=0.1e-3) and np.all(np.abs(shift[1:]) < 0.1e-3)
    assert np.array_equal(moved["planner.p_ref[1]"], default_run["planner.p_ref[1]"])  # the source is unchanged


def test_a_linear_transformation_gives_the_end_factor_times_the_start_plus_offset(ssp, tmp_path):
    from phantom_cosim import Execution

    copy = edit(ssp, tmp_path, "SystemStructure.ssd", P_REF_1,
                transformed(b'<ssc:LinearTransformation factor="2" offset="0.001"/>'))
    with Execution.from_ssp(copy) as execution:
        execution.initialize()
        for _ in range(3):
            assert execution.get("controller.p_ref[1]") == 2 * execution.get("planner.p_ref[1]") + 0.001
            execution.step(200)


@pytest.mark.parametrize("transformation, message", [
    (b'<ssc:BooleanMappingTransformation><ssc:MapEntry source="true" '
     b'target="false"/></ssc:BooleanMappingTransformation>',
     r"planner.p_ref\[1\] -> controller.p_ref\[1\]: a mapping transformation needs Integer or Boolean connectors, "
     r"not Real"),
    (b'<ssc:EnumerationMappingTransformation><ssc:MapEntry source="a" '
     b'target="b"/></ssc:EnumerationMappingTransformation>',
     r"planner.p_ref\[1\] -> controller.p_ref\[1\]: EnumerationMappingTransformation is not supported"),
])
def test_a_transformation_the_types_do_not_allow_is_refused_by_name(ssp, tmp_path, transformation, message):
    refused(edit(ssp, tmp_path, "SystemStructure.ssd", P_REF_1, transformed(transformation)), message)


# -- components and the archive ---------------------------------------------------------------

@pytest.mark.parametrize("source, message", [
    (b"/tmp/PhantomPlant.fmu", r"component plant: source '/tmp/PhantomPlant.fmu' must be a relative path inside"),
    (b"../../PhantomPlant.fmu", r"component plant: source '../../PhantomPlant.fmu' points outside the .ssp"),
])
def test_a_component_source_outside_the_ssp_is_refused(ssp, tmp_path, source, message):
    refused(edit(ssp, tmp_path, "SystemStructure.ssd", b'source="resources/PhantomPlant.fmu"',
                 b'source="' + source + b'"'), message)


def test_a_component_name_used_twice_is_refused(ssp, tmp_path):
    refused(edit(ssp, tmp_path, "SystemStructure.ssd", b'<ssd:Component name="controller"',
                 b'<ssd:Component name="planner"'), r"component name 'planner' is used twice")


def fmu_edited(ssp, tmp_path, change):
    """The .ssp with its plant FMU replaced by change(original bytes)."""
    return edited_ssp(ssp, tmp_path / "broken.ssp",
                      lambda name, data: change(data) if name == "resources/PhantomPlant.fmu" else data)


def without_member(data, drop, replace=None):
    """The FMU ``data`` without the members whose names match the pattern ``drop`` (from their
    start), or with ``replace`` as their content."""
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(data)) as source, zipfile.ZipFile(out, "w") as target:
        for item in source.infolist():
            if re.match(drop, item.filename):
                if replace is not None:
                    target.writestr(item, replace)
                continue
            target.writestr(item, source.read(item.filename))
    return out.getvalue()


def member_edited(data, name, old, new):
    """The FMU ``data`` with ``old`` replaced by ``new`` in its member ``name``."""
    with zipfile.ZipFile(io.BytesIO(data)) as source:
        content = source.read(name)
    assert old in content
    return without_member(data, name, content.replace(old, new, 1))


@pytest.mark.parametrize("change, message", [
    (lambda data: b"not a zip at all", r"component plant: resources/PhantomPlant.fmu is not an FMU \(not a zip"),
    (lambda data: b"", r"component plant: resources/PhantomPlant.fmu is not an FMU"),
    (lambda data: data[:len(data) // 2], r"component plant: resources/PhantomPlant.fmu is not an FMU"),
    (lambda data: without_member(data, "modelDescription.xml"), r"resources/PhantomPlant.fmu has no "
                                                                r"modelDescription.xml"),
    (lambda data: without_member(data, "modelDescription.xml", b"<fmiModelDescription"),
     r"resources/PhantomPlant.fmu: modelDescription.xml cannot be read"),
    (lambda data: member_edited(data, "modelDescription.xml", b"<CoSimulation ", b'<CoSimulation bogus="1" '),
     r"^component plant: resources/PhantomPlant.fmu: Failed to validate modelDescription.xml: ERROR \(line \d+, "
     r"column \d+\): Element 'CoSimulation', attribute 'bogus': The attribute 'bogus' is not allowed\.$"),
    (lambda data: without_member(data, "binaries/linux64"),
     r"resources/PhantomPlant.fmu has no binary for this platform \(binaries/linux64/PhantomPlant.so\)"),
])
def test_a_broken_fmu_is_named_with_its_file(ssp, tmp_path, change, message):
    refused(fmu_edited(ssp, tmp_path, change), message)


def cli_run(ssp_path, tmp_path):
    import subprocess

    return subprocess.run(COMMAND + ["run", "--ssp", str(ssp_path), "--out", "out", "--stop-time", "0.1"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("member, content, message", [
    ("resources/", None, r"plant at t = 0 s: .*the resource location .* cannot be used: that folder does not exist"),
    (r"resources/phantom_cosim_\w+/phantom_plant.py", b"class PhantomPlant(:\n",
     r"plant at t = 0 s: fmi2Instantiate failed: .*phantom_plant.py\", line 1 .*SyntaxError: invalid syntax"),
])
def test_an_fmu_that_cannot_start_fails_with_its_cause_and_no_crash(ssp, tmp_path, member, content, message):
    completed = cli_run(fmu_edited(ssp, tmp_path, lambda data: without_member(data, member, content)), tmp_path)
    assert completed.returncode == 1 and "Traceback" not in completed.stderr, completed.stderr
    assert re.search(message, completed.stderr), completed.stderr


@pytest.mark.parametrize("name", ["/SystemStructure.ssd.bak", "resources\\plant.ssv"])
def test_an_archive_member_with_an_absolute_or_backslash_path_is_refused(ssp, tmp_path, name):
    copy = tmp_path / "odd.ssp"
    copy.write_bytes(ssp.read_bytes())
    with zipfile.ZipFile(copy, "a") as archive:
        archive.writestr(name, b"x")
    refused(copy, r"member .* has an absolute or escaping path")


# -- the experiment ---------------------------------------------------------------------------

@pytest.mark.parametrize("old, new, message", [
    (b'stopTime="3"', b'stopTime="NaN"', r"DefaultExperiment stopTime = nan must be a finite number after startTime"),
    (b'stopTime="3"', b'stopTime="INF"', r"DefaultExperiment stopTime = inf must be a finite number"),
    (b'stopTime="3"', b'stopTime="-1"', r"DefaultExperiment stopTime = -1.0 must be a finite number after startTime "
                                        r"= 0.0"),
    (b'stepSize="0.001"', b'stepSize="0"', r"FixedStepMaster stepSize = 0.0 must be a finite number of at least "
                                           r"1e-06 s"),
    (b'stepSize="0.001"', b'stepSize="abc"', r"FixedStepMaster stepSize|stepSize = 'abc' is not a number"),
    (b'stepSize="0.001"', b'stepSize="1e-300"', r"FixedStepMaster stepSize = 1e-300 must be a finite number"),
])
def test_a_bad_experiment_is_refused_with_its_name_and_range(ssp, tmp_path, old, new, message):
    refused(edit(ssp, tmp_path, "SystemStructure.ssd", old, new), message)


def test_a_component_name_with_a_dot_is_refused(ssp, tmp_path):
    def rename(name, data):
        return data.replace(b'"planner"', b'"plan.ner"') if name == "SystemStructure.ssd" else data

    refused(edited_ssp(ssp, tmp_path / "dot.ssp", rename), r"component name 'plan.ner' holds a '.'")


def test_a_component_name_with_a_comma_keeps_the_results_header_whole(ssp, tmp_path):
    import csv

    from phantom_cosim.master.execution import Execution
    from phantom_cosim.master.observers import CsvRecorder, MemoryRecorder

    def rename(name, data):
        return data.replace(b'"planner"', b'"plan,ner"') if name == "SystemStructure.ssd" else data

    copy = edited_ssp(ssp, tmp_path / "comma.ssp", rename)
    with Execution.from_ssp(copy) as execution:
        recorder = execution.add_observer(MemoryRecorder())
        execution.add_observer(CsvRecorder(tmp_path / "streamed.csv"))
        execution.initialize()
        execution.simulate_until(0.01)
    recorder.result().write_csv(tmp_path / "whole.csv")
    for written in ("streamed.csv", "whole.csv"):
        with open(tmp_path / written, newline="") as stream:
            header, *rows = list(csv.reader(stream))
        assert "plan,ner.p_ref[1]" in header and all(len(row) == len(header) for row in rows)


# -- roles --------------------------------------------------------------------------------------

def test_metrics_find_the_parts_by_what_they_are_not_by_their_instance_names(ssp, tmp_path, default_run):
    def rename(name, data):
        if name != "SystemStructure.ssd":
            return data
        for old, new in ((b'"planner"', '"trajectoire"'.encode()), (b'"controller"', '"régulateur"'.encode()),
                         (b'prefix="controller."', 'prefix="régulateur."'.encode())):
            data = data.replace(old, new)
        return data

    copy = edited_ssp(ssp, tmp_path / "renamed.ssp", rename)
    completed = cli_run(copy, tmp_path)
    assert completed.returncode == 0, completed.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["tau_peak_abs_Nm"] == pytest.approx(np.abs(default_run.vector("controller.tau")[:101]).max(axis=0))
    assert (tmp_path / "out" / "tracking_error.png").exists()


def test_a_system_level_binding_takes_precedence_over_the_components_own(ssp, tmp_path):
    copy = edit(ssp, tmp_path, "resources/plant.ssv", b"<ssv:Parameters>",
                b'<ssv:Parameters><ssv:Parameter name="l1"><ssv:Real value="0.3"/></ssv:Parameter>')
    with load_system(copy) as system:
        assert resolve_parameters(system)["plant"]["l1"] == 0.215  # robot.ssv, bound at system level


def test_a_system_level_binding_that_names_no_component_is_refused(ssp, tmp_path):
    refused(edit(ssp, tmp_path, "SystemStructure.ssd", b'prefix="plant."', b'prefix="plnat."'),
            r"system PhantomLoop, parameter set resources/robot.ssv: 'plnat.l1' names no component's parameter")


PLANNER_BINDING = b'<ssd:ParameterBinding type="application/x-ssp-parameter-set" source="resources/planner.ssv"/>'


def mapped_planner(ssp, tmp_path, entries: bytes):
    mapping = (b'<ssd:ParameterMapping><ssm:ParameterMapping '
               b'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" version="1.0">'
               + entries + b"</ssm:ParameterMapping></ssd:ParameterMapping>")
    return edit(ssp, tmp_path, "SystemStructure.ssd", PLANNER_BINDING, PLANNER_BINDING[:-2] + b">" + mapping +
                b"</ssd:ParameterBinding>")


def test_a_parameter_mapping_renames_and_transforms_values(ssp, tmp_path):
    copy = mapped_planner(ssp, tmp_path,
                          b'<ssm:MappingEntry source="speed" target="speed"><ssc:LinearTransformation factor="0.5"/>'
                          b'</ssm:MappingEntry>'
                          b'<ssm:MappingEntry source="n_waypoints" '
                          b'target="n_waypoints"><ssc:IntegerMappingTransformation>'
                          b'<ssc:MapEntry source="4" target="3"/></ssc:IntegerMappingTransformation></ssm:MappingEntry>'
                          b'<ssm:MappingEntry source="waypoints[1,1]" target="waypoints[16,1]"/>')
    with load_system(copy) as system:
        planner = resolve_parameters(system)["planner"]
    assert planner["speed"] == 0.105 * 0.5 and planner["n_waypoints"] == 3
    assert planner["waypoints[16,1]"] == -0.04 and "waypoints[1,1]" not in planner


def test_a_mapping_can_replace_the_unit_conversion(ssp, tmp_path):
    binding = (b'<ssd:ParameterBinding type="application/x-ssp-parameter-set" source="resources/robot.ssv" '
               b'prefix="plant."/>')
    mapping = (b'<ssd:ParameterMapping><ssm:ParameterMapping '
               b'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" version="1.0">'
               b'<ssm:MappingEntry source="plant.l1" target="plant.l1" suppressUnitConversion="true">'
               b'<ssc:LinearTransformation '
               b'factor="0.002"/></ssm:MappingEntry></ssm:ParameterMapping></ssd:ParameterMapping>')
    copy = edit(ssp, tmp_path, "SystemStructure.ssd", binding,
                binding[:-2] + b">" + mapping + b"</ssd:ParameterBinding>")
    copy = edit(copy, tmp_path, "resources/robot.ssv", PLANT_L1,
                b'<ssv:Parameter name="l1"><ssv:Real value="107.5" '
                b'unit="mm"/></ssv:Parameter>', name="mm.ssp", units=MM)
    with load_system(copy) as system:
        values = resolve_parameters(system)
    # plant: 107.5 * 0.002 with the mm -> m conversion suppressed; controller: 107.5 mm converted.
    assert values["plant"]["l1"] == pytest.approx(0.215) and values["controller"]["l1"] == pytest.approx(0.1075)


@pytest.fixture(scope="module")
def with_echo(ssp, tmp_path_factory):
    """The .ssp with an EchoBlock (Integer and Boolean inputs) fed by the planner's segment and
    done through mapping transformations."""
    from pathlib import Path

    from phantom_cosim.fmu.build import build_block_fmu

    work = tmp_path_factory.mktemp("echo")
    fmu = build_block_fmu([Path(__file__).parent / "echo" / "echo_block.py"], "EchoBlock", work / "EchoBlock.fmu")
    component = (b'<ssd:Component name="echo" type="application/x-fmu-sharedlibrary" source="resources/EchoBlock.fmu">'
                 b'<ssd:Connectors><ssd:Connector name="n" kind="input"><ssc:Integer/></ssd:Connector>'
                 b'<ssd:Connector name="flag" kind="input"><ssc:Boolean/></ssd:Connector>'
                 b'<ssd:Connector name="n_out" kind="output"><ssc:Integer/></ssd:Connector>'
                 b'<ssd:Connector name="flag_out" kind="output"><ssc:Boolean/></ssd:Connector>'
                 b'<ssd:Connector name="x_mm" kind="input"><ssc:Real unit="mm"/></ssd:Connector>'
                 b'<ssd:Connector name="x_mm_out" kind="output"><ssc:Real unit="mm"/></ssd:Connector>'
                 b"</ssd:Connectors></ssd:Component></ssd:Elements>")
    connections = (b'<ssd:Connection startElement="planner" startConnector="segment" endElement="echo" '
                   b'endConnector="n">'
                   b'<ssc:IntegerMappingTransformation><ssc:MapEntry source="1" target="10"/>'
                   b'<ssc:MapEntry source="2" target="20"/></ssc:IntegerMappingTransformation></ssd:Connection>'
                   b'<ssd:Connection startElement="planner" startConnector="done" endElement="echo" '
                   b'endConnector="flag">'
                   b'<ssc:BooleanMappingTransformation><ssc:MapEntry source="false" target="true"/>'
                   b'<ssc:MapEntry source="true" target="false"/></ssc:BooleanMappingTransformation></ssd:Connection>'
                   b'<ssd:Connection startElement="planner" startConnector="p_ref[1]" endElement="echo" '
                   b'endConnector="x_mm"/></ssd:Connections>')

    def change(name, data):
        if name == "SystemStructure.ssd":
            data = data.replace(b"</ssd:Elements>", component).replace(b"</ssd:Connections>", connections)
            return data.replace(b"<ssd:Units>", b'<ssd:Units>' + MM)
        return data

    copy = edited_ssp(ssp, work / "echo.ssp", change)
    with zipfile.ZipFile(copy, "a") as archive:
        archive.write(fmu, "resources/EchoBlock.fmu")
    return copy


def test_integer_and_boolean_mapping_transformations_are_applied(with_echo):
    result = simulate(with_echo, stop_time=2.5)
    segment, done = result["planner.segment"], result["planner.done"]
    n_out, flag_out = result["echo.n_out"], result["echo.flag_out"]
    # The echo shows at row k + 1 what it was given at row k: segments 1 and 2 mapped, 3 passed through.
    expected_n = np.select([segment == 1, segment == 2], [10, 20], segment)
    assert np.array_equal(n_out[1:], expected_n[:-1]) and {10, 20, 3} <= set(n_out[1:].astype(int))
    assert np.array_equal(flag_out[1:], 1 - done[:-1])


def test_a_connection_between_units_of_one_dimension_converts(with_echo):
    result = simulate(with_echo, stop_time=0.5)
    # planner.p_ref[1] in m reaches echo.x_mm in mm: 1000 times the value, one step later.
    assert np.allclose(result["echo.x_mm_out"][1:], 1000 * result["planner.p_ref[1]"][:-1], rtol=1e-15, atol=0)
