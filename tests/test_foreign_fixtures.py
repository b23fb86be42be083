"""The hand-written foreign fixture FMUs of tests/foreign/, checked against fmpy alone (not the project's master),
so that a master test failing on them points at the master."""

import math
import re
import zipfile

import numpy as np
import pytest
from fmpy import dump, extract, read_model_description, simulate_fmu, supported_platforms
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from foreign_fmus import NAMES, build

COMMUNICATION = dict(fmi_type="CoSimulation", step_size=0.1, stop_time=1.0, output_interval=0.1)


def fmpy_problems(fmu):
    """validate_fmu's problems less one false positive of fmpy 0.3.32: it expects the <Alias> of an FMI 3.0
    output among the InitialUnknowns, which list value references, and an alias has its variable's."""
    output_aliases = {v.name for v in read_model_description(str(fmu)).modelVariables
                      if v.alias is not None and v.causality == "output"}
    problems = []
    for problem in validate_fmu(str(fmu)):
        sets = re.fullmatch(r"ModelStructure/InitialUnknowns .* Expected \{(.*)\} but was \{(.*)\}\.", problem)
        if not (sets and set(sets[1].split(", ")) - output_aliases == set(sets[2].split(", "))):
            problems.append(problem)
    return problems


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validates(foreign, name):
    assert fmpy_problems(foreign[name]) == []


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_parses(foreign, name, capsys):
    fmu = str(foreign[name])
    description = read_model_description(fmu)
    interface = description.coSimulation if name.startswith("types") else description.modelExchange
    assert interface.modelIdentifier == name
    assert (description.coSimulation is None) == (not name.startswith("types"))  # the others: Model Exchange only
    assert description.fmiVersion == ("3.0" if name.endswith("3") else "2.0")
    assert supported_platforms(fmu) == ["linux64"]
    dump(fmu)
    assert f"Model Name         {name}" in capsys.readouterr().out


def test_fmpy_reads_the_foreign_features(foreign):
    types2 = {v.name: v for v in read_model_description(str(foreign["types2"])).modelVariables}
    assert types2["real_alias"].valueReference == types2["real_out"].valueReference == 2
    assert types2["integer_in"].valueReference == types2["boolean_in"].valueReference == 0  # numbered per type
    assert types2["real_in"].declaredType.unit == "mm"
    assert [item.name for item in types2["enum_in"].declaredType.items] == ["Off", "Slow", "Fast"]
    types3 = {v.name: v for v in read_model_description(str(foreign["types3"])).modelVariables}
    assert types3["position"].alias is types3["f64_out"] and types3["demand"].alias is types3["f64_in"]
    assert (types3["blob_in"].type, types3["blob_in"].start) == ("Binary", "0a0b")
    assert (types3["tick"].type, types3["tick"].intervalVariability) == ("Clock", "triggered")
    assert types3["vec_in"].shape == (3,) and types3["vec_in"].start == "1 2 3"
    assert types3["f64_in"].declaredType.unit == "m"


def test_types2_passes_every_type_through(foreign):
    inputs = dict(real_in=4.25, integer_in=-9, boolean_in=True, enum_in=3)
    result = simulate_fmu(str(foreign["types2"]), start_values=dict(inputs, gain=3.0, mode=2), **COMMUNICATION)
    for name, value in inputs.items():
        assert np.all(result[name.replace("_in", "_out")] == value), name
    assert np.all(result["real_alias"] == 4.25)
    assert np.all(result["scaled_out"] == 3.0 * 4.25)
    assert np.all(result["mode_out"] == 2)
    assert list(result["counter"]) == list(range(11))
    assert np.allclose(result["time_out"], result["time"]) and result["time"][-1] == pytest.approx(1.0)


def test_types2_keeps_its_own_copies_of_strings(foreign, tmp_path):
    fmu = FMU2Slave(guid=read_model_description(str(foreign["types2"])).guid, modelIdentifier="types2",
                    unzipDirectory=extract(str(foreign["types2"]), tmp_path))
    fmu.instantiate()
    assert fmu.getString([0, 1, 2, 3]) == [b"hello", b"hello", b"none", b"none"]
    fmu.setString([0, 2], ["first", "a label"])  # ctypes frees these buffers once the call returns
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.5)
    assert fmu.getString([1, 3]) == [b"first", b"a label"]
    with pytest.raises(Exception, match="fmi2SetString"):
        fmu.setString([2], ["too late"])  # label is a fixed parameter
    fmu.terminate()
    fmu.freeInstance()


def test_types3_passes_every_type_through(foreign):
    inputs = dict(f64_in=-2.5, i8_in=-128, i32_in=2**31 - 1, i64_in=-(2**62), u64_in=2**64 - 2, b_in=False, e_in=1)
    start_values = dict(inputs, vec_in=[4.0, 5.0, 6.0], gain=4.0, blob_in="0c0d0e", s_in="text")
    result = simulate_fmu(str(foreign["types3"]), start_values=start_values, **COMMUNICATION)
    for name, value in inputs.items():
        assert np.all(result[name.replace("_in", "_out")] == value), name
    assert np.all(result["position"] == -2.5)
    assert result["f32_out"].dtype == np.float32 and float(result["f32_out"][-1]) == float(np.float32(0.1)) != 0.1
    assert np.all(result["vec_out"] == [4.0, 5.0, 6.0])
    assert np.all(result["scaled_out"] == -10.0)
    assert list(result["counter"]) == list(range(11))
    assert np.allclose(result["time_out"], result["time"]) and result["time"][-1] == pytest.approx(1.0)


def test_types3_runs_with_event_mode_and_early_return_allowed(foreign):
    result = simulate_fmu(str(foreign["types3"]), use_event_mode=True, early_return_allowed=True, **COMMUNICATION)
    assert list(result["counter"]) == list(range(11))
    assert np.all(result["i64_out"] == 1234567890123) and np.all(result["u64_out"] == 2**64 - 1)


def test_types3_keeps_its_own_copies_of_strings_and_binaries(foreign, tmp_path):
    fmu = FMU3Slave(guid=read_model_description(str(foreign["types3"])).guid, modelIdentifier="types3",
                    unzipDirectory=extract(str(foreign["types3"]), tmp_path))
    fmu.instantiate()
    assert fmu.getBinary([21, 22]) == [b"\x0a\x0b", b"\x0a\x0b"]
    assert fmu.getString([15, 16, 24]) == ["fmi3", "fmi3", "none"]
    fmu.setBinary([21], [b"\x00\xff\x00"])
    fmu.setString([15], ["copied"])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, 0.5)
    assert fmu.getBinary([22]) == [b"\x00\xff\x00"] and fmu.getString([16]) == ["copied"]
    with pytest.raises(Exception, match="fmi3SetFloat64"):
        fmu.setFloat64([25], [1.0])  # gain is a fixed parameter
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("name", ["me_only2", "me_only3"])
@pytest.mark.parametrize("k", [1.0, 2.5])
def test_model_exchange_only_decays(foreign, name, k):
    result = simulate_fmu(str(foreign[name]), fmi_type="ModelExchange", solver="CVode", stop_time=1.0,
                          output_interval=0.1, start_values={"k": k})
    assert result["time"][-1] == pytest.approx(1.0)
    assert result["x"][-1] == pytest.approx(math.exp(-k), abs=1e-4)
    with pytest.raises(Exception, match='FMI type "CoSimulation" is not supported'):
        simulate_fmu(str(foreign[name]), fmi_type="CoSimulation")


def test_build_is_deterministic(foreign, tmp_path):
    again = build("types3", tmp_path)
    assert again.read_bytes() == foreign["types3"].read_bytes()
    with zipfile.ZipFile(again) as archive:
        assert archive.namelist() == ["modelDescription.xml", "binaries/x86_64-linux/types3.so"]
