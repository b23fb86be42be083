"""The project's loop with its plant run as Model Exchange: the master integrates the Python-free
plant's states (q, qd) with CVode under the controller's torque held over each step, where the
Co-Simulation plant integrates the same equations with its RK4 sub-steps. The two loops must
converge to each other as CVode's tolerance tightens (the Co-Simulation plant's own error is
below the tightest tolerance here), and a plant FMU that offers Model Exchange only (as a tool
that exports no co-simulation writes one) must run in place of the plant."""

import subprocess
import zipfile
from xml.etree import ElementTree

import numpy as np
import pytest

from helpers import COMMAND
from phantom_cosim.master.parameters import resolve_parameters
from phantom_cosim.master.run import run_system
from phantom_cosim.master.ssp import load_system


def tip_and_torque(ssp, **options):
    with load_system(ssp, **options) as system:
        result = run_system(system, resolve_parameters(system))
    return result.time, np.array([result[f"plant.p[{i}]"] for i in (1, 2, 3)]).T, \
        np.array([result[f"controller.tau[{i}]"] for i in (1, 2, 3)]).T


def test_the_loop_with_the_plant_as_model_exchange_converges_to_the_co_simulation_loop(native_ssp):
    time, tip, torque = tip_and_torque(native_ssp)
    gaps = {}
    for tolerance in (1e-6, 1e-8, 1e-10):
        me_time, me_tip, me_torque = tip_and_torque(native_ssp, model_exchange=["plant"], tolerance=tolerance)
        assert np.array_equal(me_time, time)
        gaps[tolerance] = float(np.abs(me_tip - tip).max())
        # within 100 times the relative tolerance, in metres, over the 3 s task (measured: 8, 22 and 37 times)
        assert gaps[tolerance] < 100 * tolerance, gaps
        assert np.abs(me_torque - torque).max() < 2e3 * tolerance
    assert gaps[1e-6] > 10 * gaps[1e-8] > 100 * gaps[1e-10]  # converging: no floor of another equation


def model_exchange_only(fmu, target):
    """``fmu`` without its <CoSimulation> interface, as a tool exporting Model Exchange only writes it."""
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(target, "w") as copy:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                root = ElementTree.fromstring(data)
                root.remove(root.find("CoSimulation"))
                assert root.find("ModelExchange") is not None
                data = ElementTree.tostring(root, xml_declaration=True, encoding="UTF-8")
            copy.writestr(item, data)
    return target


@pytest.mark.parametrize("flavour", ["native_fmus", "fmi3_fmus"])
def test_run_takes_a_model_exchange_only_plant_and_gives_the_model_exchange_loop(flavour, native_ssp, tmp_path,
                                                                                 request):
    plant = model_exchange_only(request.getfixturevalue(flavour)["plant"], tmp_path / "PhantomPlant.fmu")
    completed = subprocess.run(COMMAND + ["run", "--ssp", str(native_ssp), "--fmu", f"plant={plant}", "--out", "only",
                                          "--tolerance", "1e-8"], cwd=tmp_path, capture_output=True, text=True,
                               timeout=600)
    assert completed.returncode == 0, completed.stderr
    assert "run: complete, 3001 rows to t = 3 s" in completed.stdout
    both = subprocess.run(COMMAND + ["run", "--ssp", str(native_ssp), "--model-exchange", "plant", "--out", "both",
                                     "--tolerance", "1e-8"], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert both.returncode == 0, both.stderr
    if flavour == "native_fmus":  # the same binary as Model Exchange either way: the same bits
        assert (tmp_path / "only" / "results.csv").read_bytes() == (tmp_path / "both" / "results.csv").read_bytes()


def test_check_takes_a_model_exchange_only_plant_and_tries_its_states_by_its_own_interface(native_fmus, native_ssp,
                                                                                           tmp_path):
    from phantom_cosim.app.check import run_checks

    plant = model_exchange_only(native_fmus["plant"], tmp_path / "PhantomPlant.fmu")
    checks, _ = run_checks(plant, "plant", native_ssp)
    assert {check.name: check.status for check in checks} == {
        "fmi: fmpy validation": "pass", "fmi: instantiate, initialize, step, terminate, free": "pass",
        "fmi: state save and restore": "pass", "fmi: forbidden sets refused": "pass",
        "interface: fits the system as the plant": "pass", "reference: the PhantomPlant cross-check": "pass",
        "closed loop: default task": "pass", "closed loop: held-out task": "pass"}
