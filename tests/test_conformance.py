"""What an importer reads in each FMU: units, ranges, flags, documentation, reference results."""

import zipfile

import numpy as np
import pytest
from fmpy import read_model_description

from phantom_cosim.app.crosscheck import compare_with_reference
from phantom_cosim.fmu.build import BLOCKS

# SI base-unit exponents, written out independently of the code.
EXPECTED_UNITS = {
    "m": {"m": 1}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1}, "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2}, "N": {"kg": 1, "m": 1, "s": -2}, "N.m": {"kg": 1, "m": 2, "s": -2},
    "kg": {"kg": 1}, "kg.m2": {"kg": 1, "m": 2}, "s": {"s": 1}, "N/m": {"kg": 1, "s": -2},
    "N/(m.s)": {"kg": 1, "s": -3}, "N.s/m": {"kg": 1, "s": -1},
}
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def description_of(path):
    return read_model_description(str(path))


@pytest.mark.parametrize("component", ["planner", "controller", "plant"])
def test_every_variable_has_a_description_and_every_real_a_declared_unit(fmus, component):
    description = description_of(fmus[component])
    declared = {}
    for unit in description.unitDefinitions:
        base = unit.baseUnit
        declared[unit.name] = {k: getattr(base, k) for k in BASE_UNITS if getattr(base, k, 0)}
    for name, exponents in declared.items():
        assert exponents == EXPECTED_UNITS[name], name
    for v in description.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit in declared, v.name
    assert [v.valueReference for v in description.modelVariables] == list(range(len(description.modelVariables)))


def test_all_listed_units_are_declared_somewhere(fmus):
    declared = {u.name for path in fmus.values() for u in description_of(path).unitDefinitions}
    assert {"m", "rad", "rad/s", "m/s", "m/s2", "N", "N.m", "kg", "kg.m2"} <= declared


def test_ranges_are_declared(fmus):
    plant = {v.name: v for v in description_of(fmus["plant"]).modelVariables}
    for name in ("l1", "l2", "l3", "ma", "mc", "mbe", "mdf", "Iaxx", "Ibaseyy", "tau_max[1]"):
        assert float(plant[name].min) == 0.0, name
    assert float(plant["max_substep"].min) == 1e-6  # bounds the work of one step
    assert plant["l5"].min is None  # a signed offset
    for name in ("q_min[1]", "q_max[3]", "q3_minus_q2_min", "q_start[2]"):
        assert (float(plant[name].min), float(plant[name].max)) == pytest.approx((-3.14159265, 3.14159265))
    planner = {v.name: v for v in description_of(fmus["planner"]).modelVariables}
    assert (planner["n_waypoints"].min, planner["n_waypoints"].max) == ("1", "16")
    assert "waypoints[16,3]" in planner
    controller = {v.name: v for v in description_of(fmus["controller"]).modelVariables}
    assert float(controller["Kp[1]"].min) == 0.0


@pytest.mark.parametrize("component", ["planner", "controller", "plant"])
def test_flags_and_default_experiment(fmus, component):
    description = description_of(fmus[component])
    assert description.coSimulation.needsExecutionTool is False
    assert description.defaultExperiment.stepSize == "0.001"
    assert float(description.defaultExperiment.stopTime) > 0


@pytest.mark.parametrize("component", ["planner", "controller", "plant"])
def test_documentation_is_shipped(fmus, component):
    with zipfile.ZipFile(fmus[component]) as archive:
        page = archive.read("documentation/index.html").decode()
        assert archive.read("documentation/reference.png")[:8] == b"\x89PNG\r\n\x1a\n"
    for v in description_of(fmus[component]).modelVariables:
        assert f"<td>{v.name}</td>" in page
    assert "Sources" in page and "reference.png" in page


@pytest.mark.parametrize("block", BLOCKS, ids=[b.model for b in BLOCKS])
def test_fresh_fmu_matches_its_reference_result(fmus, block):
    ratios = compare_with_reference(block, fmus[block.component])
    assert max(ratios.values()) <= 1.0, ratios


def test_every_fmu_declares_the_default_experiment_of_the_ssp(fmus, ssp):
    """A tool that takes the experiment from any one FMU runs what the .ssp runs."""
    from phantom_cosim.master.ssp import load_system

    with load_system(ssp) as system:
        expected = (system.start_time, system.stop_time, system.step)
    for component, path in fmus.items():
        experiment = description_of(path).defaultExperiment
        assert (float(experiment.startTime), float(experiment.stopTime), float(experiment.stepSize)) == expected, \
            component


def test_regenerating_the_references_rewrites_no_file_whose_values_are_equal_to_round_off(tmp_path):
    """The committed cross-check files, copied: regenerated, they stay byte for byte; a value
    moved in its last bits stays too; one moved by 1e-6 is written again."""
    import shutil

    from phantom_cosim.app.crosscheck import cross_check_dir, write_reference
    from phantom_cosim.fmu.build import BLOCKS

    block = next(b for b in BLOCKS if b.component == "plant")
    folder = tmp_path / "cross-check"
    shutil.copytree(cross_check_dir(block), folder)
    reference = folder / f"{block.model}_ref.csv"
    committed = reference.read_bytes()
    assert write_reference(block, folder) == []
    assert reference.read_bytes() == committed
    lines = committed.decode().splitlines()
    fields = lines[5].split(",")
    value = float(fields[1])
    for moved, rewritten in ((value * (1 + 4e-16), False), (value * (1 + 1e-6), True)):
        fields[1] = repr(moved)
        lines[5] = ",".join(fields)
        edited = ("\n".join(lines) + "\n").encode()
        reference.write_bytes(edited)
        assert (write_reference(block, folder) == [reference]) is rewritten
        assert (reference.read_bytes() == edited) is not rewritten


FLAVOURS = {"pythonfmu": ("fmus", "2.0"), "native-fmi2": ("native_fmus", "2.0"), "native-fmi3": ("fmi3_fmus", "3.0")}


@pytest.mark.parametrize("flavour", FLAVOURS)
@pytest.mark.parametrize("block", BLOCKS, ids=[b.model for b in BLOCKS])
def test_each_fmu_passes_the_cross_check_checks_of_its_fmi_versions_files(request, block, flavour):
    from phantom_cosim.app.crosscheck import cross_check_dir, cross_check_problems

    fixture, version = FLAVOURS[flavour]
    fmu = request.getfixturevalue(fixture)[block.component]
    assert read_model_description(str(fmu)).fmiVersion == version
    assert cross_check_problems(block, fmu, cross_check_dir(block, version)) == []


def test_the_fmi2_files_pass_fmpys_own_cross_check_validator_in_the_repositorys_layout(native_fmus, tmp_path):
    """fmpy.cross_check's validator of a vendor's exported FMU, on the rules' folder tree."""
    import shutil

    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu

    from phantom_cosim.app.crosscheck import cross_check_dir

    for block in BLOCKS:
        folder = tmp_path / "fmus" / "2.0" / "cs" / "linux64" / "phantom-cosim" / "0" / block.model
        shutil.copytree(cross_check_dir(block), folder)
        shutil.copy(native_fmus[block.component], folder)
        assert validate_test_fmu(str(folder)) == [], block.model


def test_an_fmi3_array_in_one_column_is_not_a_cross_check_column(fmi3_fmus, tmp_path):
    """The rules name each element (q[1]); the array's own name as a column is refused."""
    import shutil

    from phantom_cosim.app.crosscheck import cross_check_dir, cross_check_problems

    block = next(b for b in BLOCKS if b.component == "plant")
    folder = tmp_path / "3.0"
    shutil.copytree(cross_check_dir(block, "3.0"), folder)
    reference = folder / f"{block.model}_ref.csv"
    lines = reference.read_text().splitlines()
    reference.write_text("\n".join([lines[0].replace('"q[1]"', '"q"')] + lines[1:]) + "\n")
    inputs = folder / f"{block.model}_in.csv"
    inputs.write_text(inputs.read_text().replace('"tau[1]"', '"qd[1]"', 1))  # an output is no input
    problems = cross_check_problems(block, fmi3_fmus["plant"], folder)
    assert len(problems) == 2, problems
    assert "Variable 'qd[1]' does not exist" in problems[0] and "_in.csv" in problems[0]
    assert "Variable 'q' does not exist" in problems[1] and "_ref.csv" in problems[1]


@pytest.mark.parametrize("block", BLOCKS, ids=[b.model for b in BLOCKS])
def test_the_fmi3_reference_is_the_fmi3_fmus_result_which_is_the_fmi2_ones_to_the_bit(
        fmi3_fmus, native_fmus, block, tmp_path):
    """The FMI 3.0 files: the FMI 2.0 files' inputs and options, as reference what the FMI 3.0
    FMU computes on them (regenerated, nothing is written), equal to the last bit to what the
    Python-free FMI 2.0 FMU computes (as the FMI 3.0 system is to the FMI 2.0 one), within the
    RelTol of the FMI 2.0 reference, and inside fmpy.cross_check's band around it."""
    import shutil

    from fmpy.cross_check import validate_result
    from fmpy.util import read_csv

    from phantom_cosim.app.crosscheck import (
        compare_with_reference,
        cross_check_dir,
        read_options,
        simulate_like_reference,
        write_reference,
    )

    fmi2_dir, fmi3_dir = cross_check_dir(block), cross_check_dir(block, "3.0")
    for name in (f"{block.model}_in.csv", f"{block.model}_ref.opt"):
        if (fmi2_dir / name).exists() or (fmi3_dir / name).exists():
            assert (fmi3_dir / name).read_bytes() == (fmi2_dir / name).read_bytes(), name
    copy = tmp_path / "3.0"
    shutil.copytree(fmi3_dir, copy)
    assert write_reference(block, copy, fmi3_fmus[block.component]) == []
    stored = read_csv(fmi3_dir / f"{block.model}_ref.csv")
    fmi2 = simulate_like_reference(block, native_fmus[block.component], fmi2_dir)
    assert np.array_equal(np.column_stack([stored[n] for n in stored.dtype.names[1:]]), fmi2)
    assert max(compare_with_reference(block, fmi3_fmus[block.component]).values()) <= 1.0
    options = read_options(block, fmi3_dir)
    assert validate_result(stored, read_csv(fmi2_dir / f"{block.model}_ref.csv"),
                           options["StartTime"], options["StopTime"]) is None
