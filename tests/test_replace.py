"""One block replaced by another FMU: checked against what the system needs of it, then run."""

import json
import subprocess

import numpy as np
import pytest

from helpers import COMMAND
from phantom_cosim.master.execution import Execution
from phantom_cosim.master.run import simulate
from phantom_cosim.master.ssp import ReplacementError, load_system


def test_a_controller_of_the_other_flavour_runs_in_the_system_and_computes_the_same(ssp, native_fmus, default_run):
    swapped = simulate(ssp, fmus={"controller": native_fmus["controller"]})
    assert np.abs(swapped.vector("plant.p") - default_run.vector("plant.p")).max() <= 1e-12
    with load_system(ssp, {"controller": native_fmus["controller"]}) as system:
        assert system.components["controller"].fmu_path == native_fmus["controller"]
        assert system.components["plant"].fmu_path != native_fmus["plant"]


def test_the_execution_takes_a_replacement_too(ssp, native_fmus, default_run):
    with Execution.from_ssp(ssp, fmus={"plant": native_fmus["plant"]}) as execution:
        execution.initialize()
        execution.step(100)
        tip = [execution.get("plant.p[1]"), execution.get("plant.p[2]"), execution.get("plant.p[3]")]
    assert np.abs(np.array(tip) - default_run.vector("plant.p")[100]).max() <= 1e-12


def test_an_fmu_that_does_not_fit_is_refused_with_all_it_lacks(ssp, native_fmus):
    with pytest.raises(ReplacementError) as caught:
        load_system(ssp, {"controller": native_fmus["plant"]})
    text = str(caught.value)
    assert text.startswith(f"{native_fmus['plant']} cannot stand in for component controller:")
    assert ("no variable p_ref[1] (an input the system connects: connection planner.p_ref[1] -> "
            "controller.p_ref[1])") in text
    assert "tau[1] is an input, the system needs an output" in text
    assert "controller has no parameter 'Kp[1]'" in text  # a binding of controller.ssv it cannot take


@pytest.mark.parametrize("given, message", [
    ({"regulator": "x.fmu"}, r"the FMU given for component regulator, x.fmu, is not a file"),
    ({"regulator": "native"}, r"no component regulator to replace \(components: planner, controller, plant\)"),
    ({"controller": "text"}, r"is not an FMU \(not a zip archive"),
])
def test_a_replacement_naming_nothing_usable_is_refused(ssp, native_fmus, tmp_path, given, message):
    (tmp_path / "text").write_text("not an FMU")
    paths = {name: native_fmus["controller"] if value == "native" else value if value == "x.fmu" else tmp_path / value
             for name, value in given.items()}
    with pytest.raises(ReplacementError, match=message):
        load_system(ssp, paths)


@pytest.mark.slow
def test_cli_runs_with_a_replacement_and_refuses_a_misfit_with_exit_2(ssp, native_fmus, tmp_path):
    completed = subprocess.run(COMMAND + ["run", "--ssp", str(ssp), "--fmu", f"controller={native_fmus['controller']}",
                                          "--out", "out", "--stop-time", "0.5"], cwd=tmp_path, capture_output=True,
                               text=True, timeout=600)
    assert completed.returncode == 0, completed.stderr[-2000:]
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["fmus"] == {"controller": str(native_fmus["controller"])} and metrics["complete"]
    completed = subprocess.run(COMMAND + ["run", "--ssp", str(ssp), "--fmu", f"controller={native_fmus['plant']}",
                                          "--out", "bad"], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert completed.returncode == 2
    assert "cannot stand in for component controller:\n  - no variable p_ref[1]" in completed.stderr
    assert not (tmp_path / "bad").exists()


@pytest.mark.slow
def test_a_sweep_runs_with_a_replacement_packed_into_one_ssp_and_resumes(ssp, native_fmus, tmp_path):
    from phantom_cosim.app.sweep import read_table
    from phantom_cosim.master.ssp import write_with_replacements

    arguments = ["sweep", "--ssp", str(ssp), "--vary", "controller.Kp[1]=50,100", "--workers", "0",
                 "--stop-time", "0.5"]
    replacing = ["--fmu", f"controller={native_fmus['controller']}"]
    for out, extra in (("swapped", replacing), ("plain", [])):
        completed = subprocess.run(COMMAND + arguments + extra + ["--out", out], cwd=tmp_path, capture_output=True,
                                   text=True, timeout=600)
        assert completed.returncode == 0, completed.stderr[-2000:]
    swapped, plain = (read_table(tmp_path / out / "sweep.csv") for out in ("swapped", "plain"))
    for a, b in zip(swapped, plain):
        assert np.isclose(float(a["error_mean_z_m"]), float(b["error_mean_z_m"]), rtol=1e-9, atol=0)
    completed = subprocess.run(COMMAND + arguments + replacing + ["--out", "swapped", "--resume"], cwd=tmp_path,
                               capture_output=True, text=True, timeout=600)
    assert completed.returncode == 0, completed.stderr[-2000:]  # the same .ssp again: its table resumes
    first = write_with_replacements(ssp, {"controller": native_fmus["controller"]}, tmp_path / "a.ssp")
    second = write_with_replacements(ssp, {"controller": native_fmus["controller"]}, tmp_path / "b.ssp")
    assert first.read_bytes() == second.read_bytes()


def test_a_copy_of_the_systems_own_controller_gives_the_default_results_bit_for_bit(ssp, fmus, default_run, tmp_path):
    import shutil

    copy = shutil.copy(fmus["controller"], tmp_path / "MyCopy.fmu")
    swapped = simulate(ssp, fmus={"controller": copy})
    assert swapped.names == default_run.names and np.array_equal(swapped.data, default_run.data)


def controller_measuring_in(unit: str, definition: str, fmus, target):
    """The controller with its measured tip position p declared in ``unit`` (defined by
    ``definition``), everything else as it is."""
    from helpers import edited_ssp

    def edit(name, data):
        if name != "modelDescription.xml":
            return data
        text = data.decode()
        for i in (1, 2, 3):
            start = text.index(f'name="p[{i}]"')
            end = text.index("/>", start)
            text = text[:start] + text[start:end].replace('unit="m"', f'unit="{unit}"') + text[end:]
        return text.replace("<UnitDefinitions>", f"<UnitDefinitions>{definition}", 1).encode()
    return edited_ssp(fmus["controller"], target, edit)


def test_a_controller_measuring_in_millimetres_gets_millimetres_and_one_in_radians_is_refused(ssp, fmus, tmp_path):
    in_mm = controller_measuring_in("mm", '<Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit>', fmus,
                                    tmp_path / "MillimetrePid.fmu")
    with Execution.from_ssp(ssp, fmus={"controller": in_mm}) as execution:
        execution.initialize()
        execution.step(5)
        for i in (1, 2, 3):
            metres = execution.get(f"plant.p[{i}]")
            assert execution.get(f"controller.p[{i}]") == pytest.approx(1000.0 * metres, rel=1e-15, abs=1e-15)
    in_rad = controller_measuring_in("rad", "", fmus, tmp_path / "RadianPid.fmu")
    with pytest.raises(ReplacementError, match=r"p\[1\] is in rad, which does not convert to its connector's m"):
        load_system(ssp, {"controller": in_rad})
