"""A host that is not fmpy runs the Python-free plant as Model Exchange: the project's C host
for it (native_host/me_host.c), a fixed-step RK4 over fmi2GetDerivatives with the torque held.
That is the plant's own Co-Simulation step (integrator.rk4_substep with one sub-step per
communication step), so the two interfaces give the same numbers: the same traced equations
through two paths, one FMI call each."""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

from phantom_cosim.cache import unpacked

ME_HOST_SOURCE = Path(__file__).parent / "native_host" / "me_host.c"
TORQUE = (0.01, 0.02, -0.01)
H, STEPS = 1e-3, 1000


@pytest.fixture(scope="module")
def me_host(tmp_path_factory):
    from phantom_cosim.fmu.binary import fmi2_headers

    if shutil.which("gcc") is None:
        pytest.skip("no C compiler")
    binary = tmp_path_factory.mktemp("me_host") / "me_host"
    subprocess.run(["gcc", "-O1", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off", f"-I{fmi2_headers()}", "-o",
                    str(binary), str(ME_HOST_SOURCE), "-ldl"], check=True)
    return binary


def test_the_c_host_integrates_the_plant_as_model_exchange_as_co_simulation_steps_it(me_host, native_fmus):
    fmu = native_fmus["plant"]
    description = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    folder = unpacked(fmu)
    inputs = [f"{vr[f'tau[{i}]']}={value!r}" for i, value in enumerate(TORQUE, start=1)]
    completed = subprocess.run(
        [str(me_host), str(folder / "binaries" / "linux64" / "PhantomPlant.so"), (folder / "resources").as_uri(),
         description.guid, str(len(description.derivatives)), str(STEPS), repr(H), *inputs],
        capture_output=True, text=True, timeout=120, env={"PATH": "/usr/bin:/bin"})
    assert completed.returncode == 0, completed.stderr
    rows = np.array([[float(x) for x in line.split()] for line in completed.stdout.splitlines()])
    assert rows.shape == (STEPS, 7)
    # The joint-limit warning comes at the same step as in Co-Simulation.
    assert "at t = 0.393 s the arm leaves its joint limits" in completed.stderr
    assert np.array_equal(rows[:, 0], np.arange(1, STEPS + 1) * H)
    # Co-Simulation steps of exactly H (fmpy's simulate_fmu steps from an accumulated time).
    stepped = FMU2Slave(guid=description.guid, unzipDirectory=str(folder),
                        modelIdentifier=description.coSimulation.modelIdentifier, instanceName="stepped")
    stepped.instantiate()
    try:
        stepped.setupExperiment(startTime=0.0)
        stepped.setReal([vr[f"tau[{i}]"] for i in (1, 2, 3)], list(TORQUE))
        stepped.enterInitializationMode()
        stepped.exitInitializationMode()
        states = []
        for k in range(STEPS):
            stepped.doStep(k * H, H)
            states.append(stepped.getReal([vr[f"{name}[{i}]"] for name in ("q", "qd") for i in (1, 2, 3)]))
    finally:
        stepped.freeInstance()
    states = np.array(states)
    difference = np.max(np.abs(states - rows[:, 1:]))
    print(f"C host, Model Exchange with RK4 at h = {H:g} s vs Co-Simulation RK4: max |difference| {difference:.3g}")
    assert np.array_equal(states, rows[:, 1:])
