"""The master on FMUs it did not build: the fixtures of tests/foreign/ (FMI 2.0 and 3.0 types,
aliases, declared units, inputs left unconnected, event mode and early return offered, Model
Exchange only) in .ssp files written as an SSP user writes them, checked against fmpy and
against what each fixture passes through."""

import csv
import json
import subprocess
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu

from helpers import COMMAND, edited_ssp
from phantom_cosim.master.execution import Execution
from phantom_cosim.master.instances import FmuInstance
from phantom_cosim.master.parameters import ParameterValueError
from phantom_cosim.master.results import SimulationError
from phantom_cosim.master.run import simulate
from phantom_cosim.master.ssp import SystemDescriptionError, load_system
from phantom_cosim.master.ssp.components import read_component

HEAD = ('<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription version="1.0" name="foreign" '
        'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
        'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
        'xmlns:pc="https://github.com/phantom-cosim/ssp">\n')
ANNOTATION = '<ssd:Annotations><ssc:Annotation type="https://github.com/phantom-cosim/ssp">{}</ssc:Annotation></ssd:Annotations>'


def write_ssp(target, fmus: dict, connectors: dict | None = None, connections=(), bindings: dict | None = None,
              stop_time: float = 1.0, step: float | None = None, model_exchange: dict | None = None):
    """An .ssp of ``fmus`` (component -> FMU file) with ``connectors`` (component -> (name, kind,
    type element or "")), ``connections`` (start, connector, end, connector) and inline
    parameter ``bindings`` (component -> ssv:Parameter elements); without a ``step`` the FMUs'
    DefaultExperiment gives it, as in an SSD that knows nothing of this project. The components
    in ``model_exchange`` carry the project's ModelExchange annotation, with the tolerance it
    maps them to (None: without one)."""
    parts = [HEAD, '<ssd:System name="foreign"><ssd:Elements>']
    for name, fmu in fmus.items():
        parts.append(f'<ssd:Component name="{name}" source="resources/{name}.fmu">')
        if (connectors or {}).get(name):
            parts.append("<ssd:Connectors>" + "".join(
                f'<ssd:Connector name="{c}" kind="{kind}">{type_element}</ssd:Connector>'
                for c, kind, type_element in connectors[name]) + "</ssd:Connectors>")
        if (bindings or {}).get(name):
            parts.append('<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
                         f'<ssv:ParameterSet version="1.0" name="{name}"><ssv:Parameters>{bindings[name]}'
                         '</ssv:Parameters><ssv:Units><ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit></ssv:Units>'
                         '</ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>')
        if name in (model_exchange or {}):
            tolerance = model_exchange[name]
            given = "" if tolerance is None else f' tolerance="{tolerance!r}"'
            parts.append(ANNOTATION.format(f"<pc:ModelExchange{given}/>"))
        parts.append("</ssd:Component>")
    parts.append("</ssd:Elements>")
    if connections:
        parts.append("<ssd:Connections>" + "".join(
            f'<ssd:Connection startElement="{a}" startConnector="{x}" endElement="{b}" endConnector="{y}"/>'
            for a, x, b, y in connections) + "</ssd:Connections>")
    master = "" if step is None else ANNOTATION.format(f'<pc:FixedStepMaster stepSize="{step!r}"/>')
    parts.append(f'</ssd:System><ssd:DefaultExperiment startTime="0" stopTime="{stop_time}">{master}'
                 "</ssd:DefaultExperiment></ssd:SystemStructureDescription>\n")
    with zipfile.ZipFile(target, "w") as archive:
        archive.writestr("SystemStructure.ssd", "".join(parts))
        for name, fmu in fmus.items():
            archive.write(fmu, f"resources/{name}.fmu")
    return target


def parameter(name: str, element: str) -> str:
    return f'<ssv:Parameter name="{name}">{element}</ssv:Parameter>'


# types2 into a second types2: every FMI 2.0 type, the Real from an alias, connectors without a
# unit or without a type, and the source's inputs bound through a parameter set.
PAIR2_CONNECTORS = {
    "src": [("real_alias", "output", "<ssc:Real/>"), ("string_out", "output", "<ssc:String/>"),
            ("enum_out", "output", ""), ("integer_out", "output", "<ssc:Integer/>"), ("boolean_out", "output", "")],
    "ft": [("real_in", "input", "<ssc:Real/>"), ("string_in", "input", ""), ("enum_in", "input", ""),
           ("integer_in", "input", "<ssc:Integer/>"), ("boolean_in", "input", "<ssc:Boolean/>")]}
PAIR2_CONNECTIONS = [("src", "real_alias", "ft", "real_in"), ("src", "string_out", "ft", "string_in"),
                     ("src", "enum_out", "ft", "enum_in"), ("src", "integer_out", "ft", "integer_in"),
                     ("src", "boolean_out", "ft", "boolean_in")]
PAIR2_BINDINGS = {"src": parameter("real_in", '<ssv:Real value="0.004" unit="m"/>')
                  + parameter("string_in", '<ssv:String value="bound, &quot;quoted&quot; text"/>')
                  + parameter("label", '<ssv:String value="acme"/>')
                  + parameter("mode", '<ssv:Enumeration value="Fast"/>')
                  + parameter("enum_in", '<ssv:Enumeration value="Slow"/>')
                  + parameter("boolean_in", '<ssv:Boolean value="true"/>')}


@pytest.fixture(scope="module")
def pair2(foreign, tmp_path_factory):
    return write_ssp(tmp_path_factory.mktemp("pair2") / "pair2.ssp",
                     {"src": foreign["types2"], "ft": foreign["types2"]}, PAIR2_CONNECTORS, PAIR2_CONNECTIONS,
                     PAIR2_BINDINGS)


def test_every_fmi2_type_passes_through_bound_converted_and_aliased(pair2, tmp_path):
    result = simulate(pair2)
    assert result.complete and result.step == 0.1 and len(result.time) == 11
    # 0.004 m bound to a variable whose declared type is in mm; the alias carries it on.
    assert set(result["src.real_out"]) == {4.0} and np.array_equal(result["ft.real_out"], result["src.real_out"])
    assert set(result["ft.string_out"]) == {'bound, "quoted" text'}
    assert set(result["src.label_out"]) == {"acme"} and set(result["ft.label_out"]) == {"none"}
    assert set(result["src.mode_out"]) == {3} and set(result["ft.mode_out"]) == {1}  # Fast; the start, Off
    assert set(result["ft.enum_out"]) == {2} and set(result["ft.boolean_out"]) == {1}
    assert set(result["ft.integer_out"]) == {3}  # src.integer_in at its start value, passed on
    assert list(result["src.counter"]) == list(range(11))
    assert sorted(result.system.inputs_at_start) == ["ft.spare_in", "src.integer_in", "src.spare_in"]
    result.write_csv(tmp_path / "results.csv")
    with open(tmp_path / "results.csv", newline="") as stream:
        rows = list(csv.DictReader(stream))
    assert {row["ft.string_out"] for row in rows} == {'bound, "quoted" text'} and rows[-1]["src.counter"] == "10"


def test_each_fmu_alone_gives_fmpy_s_numbers_to_the_bit(foreign, tmp_path):
    for name in ("types2", "types3"):
        ours = simulate(write_ssp(tmp_path / f"{name}.ssp", {"alone": foreign[name]}))
        theirs = simulate_fmu(foreign[name], fmi_type="CoSimulation", step_size=0.1, stop_time=1.0,
                              output_interval=0.1)
        assert np.array_equal(ours.time, theirs["time"])
        compared = [column for column in theirs.dtype.names[1:] if f"alone.{column}" in ours.names]
        assert len(compared) >= (5 if name == "types2" else 10)
        for column in compared:
            assert np.array_equal(ours[f"alone.{column}"], theirs[column].astype(ours[f"alone.{column}"].dtype)), column


PAIR3_TYPES = ["f32", "i8", "i32", "i64", "u64", "b", "s", "e"]


def pair3_ssp(foreign, target, extra_connections=()):
    vector = '<ssc:Real/><ssc:Dimension size="3"/>'  # an SSP 2.0 array connector
    connectors = {"src": [("position", "output", "<ssc:Real/>"), ("vec_out", "output", vector)]
                  + [(f"{t}_out", "output", "") for t in PAIR3_TYPES],
                  "ft": [("demand", "input", '<ssc:Real unit="m"/>'), ("vec_in", "input", vector)]
                  + [(f"{t}_in", "input", "") for t in PAIR3_TYPES]}
    connections = ([("src", "position", "ft", "demand"), ("src", "vec_out", "ft", "vec_in")]
                   + [("src", f"{t}_out", "ft", f"{t}_in") for t in PAIR3_TYPES] + list(extra_connections))
    for component, connector, *_ in [c[:2] for c in extra_connections] + [c[2:] for c in extra_connections]:
        connectors[component].append((connector, "output" if component == "src" else "input", ""))
    return write_ssp(target, {"src": foreign["types3"], "ft": foreign["types3"]}, connectors, connections)


def test_every_fmi3_type_passes_through_exactly_with_event_mode_and_early_return_declined(foreign, tmp_path):
    # src's outputs hold its inputs' starts: 0.1 as a Float32, 2^64 - 1 as a UInt64 (no double holds it).
    result = simulate(pair3_ssp(foreign, tmp_path / "pair3.ssp"))
    assert result.complete and len(result.time) == 11
    assert set(result["ft.f32_out"]) == {float(np.float32(0.1))}
    assert [int(v) for v in result["ft.u64_out"]] == [2**64 - 1] * 11
    assert [int(v) for v in result["ft.i64_out"]] == [1234567890123] * 11
    assert set(result["ft.i8_out"]) == {-5} and set(result["ft.i32_out"]) == {-100000}
    assert set(result["ft.s_out"]) == {"fmi3"} and set(result["ft.e_out"]) == {3} and set(result["ft.b_out"]) == {1}
    assert np.array_equal(result["ft.f64_out"], result["src.f64_out"])  # through the aliases position and demand
    assert [list(row) for row in result.vector("ft.vec_out")] == [[1.0, 2.0, 3.0]] * 11
    assert "ft.blob_out" not in result.names  # Binary: not exchanged, not recorded
    assert "src.tick" in result.system.inputs_at_start and "src.blob_in" in result.system.inputs_at_start


def test_what_the_master_cannot_carry_is_refused_naming_both_ends(foreign, tmp_path):
    with pytest.raises(SystemDescriptionError, match=r"src.blob_out -> ft.blob_in: src.blob_out is a Binary variable"):
        load_system(pair3_ssp(foreign, tmp_path / "binary.ssp", [("src", "blob_out", "ft", "blob_in")]))
    with pytest.raises(SystemDescriptionError, match=r"src.s_out -> ft.f32_in: type mismatch, String -> Real"):
        load_system(edited_ssp(pair3_ssp(foreign, tmp_path / "a.ssp"), tmp_path / "mismatch.ssp",
                               lambda name, data: data.replace(b'startConnector="f32_out"', b'startConnector="s_out"')
                               .replace(b'<ssd:Connection startElement="src" startConnector="s_out" endElement="ft" '
                                        b'endConnector="s_in"/>', b'')))
    # A unit that is given and does not convert is still refused (demand is an alias of f64_in).
    with pytest.raises(SystemDescriptionError, match=r"src.f64_out -> ft.f64_in: unit 'm' \(m\) cannot be converted "
                                                     r"to 's' \(s\)"):
        load_system(edited_ssp(pair3_ssp(foreign, tmp_path / "b.ssp"), tmp_path / "unit.ssp",
                               lambda name, data: data.replace(b'<ssc:Real unit="m"/>', b'<ssc:Real unit="s"/>')))
    # An Int32 value that an Int8 input cannot hold stops the run, naming the signal and the range.
    i32_into_i8 = edited_ssp(pair3_ssp(foreign, tmp_path / "c.ssp"), tmp_path / "narrow.ssp",
                             lambda name, data: data.replace(b'startConnector="i8_out"', b'startConnector="i32_out"'))
    with pytest.raises(SimulationError, match=r"signal src.i32_out -> ft.i8_in = -100000 does not fit the input's "
                                              r"type Int8 \[-128, 127\]"):
        simulate(i32_into_i8)


def test_string_and_enumeration_values_by_parameter_and_during_a_run(pair2):
    result = simulate(pair2, parameters={"src.label": "given", "src.mode": "Slow", "ft.mode": 3})
    assert set(result["src.label_out"]) == {"given"} and set(result["src.mode_out"]) == {2}
    assert set(result["ft.mode_out"]) == {3}
    with pytest.raises(ParameterValueError, match=r"'Medium' is not a valid Enumeration value"):
        simulate(pair2, parameters={"src.mode": "Medium"})
    with pytest.raises(ParameterValueError, match=r"4 is no item of its enumeration \(Off=1, Slow=2, Fast=3\)"):
        simulate(pair2, parameters={"src.mode": 4})
    with Execution.from_ssp(pair2) as execution:
        execution.initialize()
        execution.set("ft.string_in", "held")
        execution.step()
        assert execution.get("ft.string_out") == "held"
        execution.release("ft.string_in")
        execution.step()
        assert execution.get("ft.string_out") == 'bound, "quoted" text'
        assert execution.get("src.real_alias") == execution.get("src.real_out") == 4.0


def test_start_values_are_set_where_fmi_lets_each_be_set(foreign, monkeypatch):
    """Values go in two sets, one before Initialization Mode and one in it: a parameter (initial
    exact) before; an input in it for FMI 2.0 (4.2.4), before it for FMI 3.0, which lets inputs
    be set when instantiated."""
    sets = []
    monkeypatch.setattr(FmuInstance, "_set_values", lambda self, values: sets.append(sorted(values)))
    for name, values, before, during in (("types2", {"gain": 3.0, "real_in": 1.0}, ["gain"], ["real_in"]),
                                         ("types3", {"gain": 3.0, "i8_in": 1}, ["gain", "i8_in"], [])):
        sets.clear()
        instance = FmuInstance(read_component(name, foreign[name], name))
        try:
            instance.initialize(0.0, values)
        finally:
            instance.close()
        assert sets == [before, during], name


def test_a_model_exchange_only_fmu_is_integrated_and_judged_by_its_connectors(foreign, ssp, tmp_path):
    """An FMU that offers only Model Exchange is no longer refused for it: the master integrates it
    (tests/test_model_exchange_master.py checks how well); standing in for the project's
    controller, it is refused for what it lacks of the controller's connectors."""
    for name in ("me_only2", "me_only3"):
        with load_system(write_ssp(tmp_path / f"{name}.ssp", {"x": foreign[name]}, step=0.01)) as system:
            component = system.components["x"]
            assert component.integrated and component.tolerance == 1e-6  # its DefaultExperiment's
    completed = subprocess.run(COMMAND + ["run", "--ssp", str(ssp), "--fmu", f"controller={foreign['me_only2']}",
                                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert completed.returncode == 2 and "cannot stand in for component controller" in completed.stderr
    assert "Model Exchange" not in completed.stderr


def controller_with_more(fmus, target):
    """The project's controller as another tool might write it: an extra input and an extra String
    parameter (value references the binary never sees: the master sets neither) and its torque in
    "Nm", a unit of the same dimension as the system's "N.m"."""
    def edit(name, data):
        if name != "modelDescription.xml":
            return data
        text = data.decode()
        text = text.replace('unit="N.m"', 'unit="Nm"')
        text = text.replace("<UnitDefinitions>", '<UnitDefinitions><Unit name="Nm"><BaseUnit kg="1" m="2" s="-2"/>'
                            "</Unit>", 1)
        extra = ('<ScalarVariable name="feedforward" valueReference="90001" causality="input" variability="continuous">'
                 '<Real start="0"/></ScalarVariable><ScalarVariable name="vendor" valueReference="90002" '
                 'causality="parameter" variability="fixed" initial="exact"><String start="acme"/></ScalarVariable>')
        return text.replace("</ModelVariables>", extra + "</ModelVariables>", 1).encode()
    return edited_ssp(fmus["controller"], target, edit)


def test_a_replacement_with_more_inputs_parameters_and_other_unit_spellings_runs_and_says_so(
        ssp, fmus, default_run, tmp_path):
    replacement = controller_with_more(fmus, tmp_path / "OtherToolPid.fmu")
    swapped = simulate(ssp, fmus={"controller": replacement})
    assert swapped.names == default_run.names and np.array_equal(swapped.data, default_run.data)
    assert "controller.feedforward" in swapped.system.inputs_at_start
    completed = subprocess.run(COMMAND + ["run", "--ssp", str(ssp), "--fmu", f"controller={replacement}",
                                          "--out", str(tmp_path / "out")], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    assert "inputs left at their start values (not connected, bound or given): controller.feedforward = 0.0" \
        in completed.stderr
    assert "converted: controller.tau[1] is in Nm, its connector in N.m" in completed.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["inputs_at_start"] == {"controller.feedforward": 0.0}
    assert len(metrics["unit_conversions"]) == 3


@pytest.mark.slow
def test_check_says_what_a_replacement_leaves_at_its_start_and_converts(ssp, fmus, tmp_path):
    from phantom_cosim.app.check import run_checks

    checks, _ = run_checks(controller_with_more(fmus, tmp_path / "OtherToolPid.fmu"), "controller", ssp)
    interface = next(c for c in checks if c.name.startswith("interface:"))
    assert interface.status == "pass", interface.detail
    assert "inputs left at their start values: controller.feedforward" in interface.detail
    assert "converted: controller.tau[1] is in Nm, its connector in N.m" in interface.detail
    loops = [c for c in checks if c.name.startswith("closed loop:")]
    assert len(loops) == 2 and all(c.status == "pass" for c in loops), [c.detail for c in loops]
