"""The same .ssp under fmpy's simulate_ssp and libcosim, against the project master.

Both are Jacobi masters: every connection carries the previous step's value, so the loop
planner/plant -> controller -> plant runs with two extra steps of delay. At the task's tip
speed v = 0.105 m/s and h = 1 ms that shifts the tip by at most about 2 h v = 0.21 mm.
"""

import numpy as np
import pytest

from phantom_cosim.master.interop import run_fmpy_ssp, run_libcosim
from phantom_cosim.master.parameters import resolve_parameters
from phantom_cosim.master.run import run_system
from phantom_cosim.master.ssp import load_system
from phantom_cosim.model import CONTINUOUS_TORQUE

STEP = 1e-3
STOP = 2.5
SPEED = 0.105
JACOBI_DELAY_BOUND = 2 * STEP * SPEED


@pytest.fixture(scope="module")
def system_and_ours(flavour_ssp):
    with load_system(flavour_ssp) as system:
        values = resolve_parameters(system)
        yield system, values, run_system(system, values, stop_time=STOP, step=STEP)


def test_fmpy_simulate_ssp_with_the_ssp_parameters_tracks_the_project_master(system_and_ours):
    system, values, ours = system_and_ours
    theirs = run_fmpy_ssp(system, values, STOP, STEP)
    # fmpy stamps each row with the step's start time but holds the values after the step.
    tip = np.column_stack([theirs[f"plant.p[{i}]"] for i in (1, 2, 3)])
    n = len(ours.time) - 1
    gap = np.linalg.norm(tip[:n] - ours.vector("plant.p")[1:n + 1], axis=1)
    assert gap.max() < JACOBI_DELAY_BOUND
    # Without the .ssv values fmpy would start the plant at q = 0, 4 cm away from the task.
    assert np.linalg.norm(tip[0] - [-0.04, 0.0, 0.04]) < 1e-4


def test_libcosim_runs_the_ssp_as_it_is_and_tracks_the_project_master(system_and_ours):
    pytest.importorskip("libcosimpy")
    system, _, ours = system_and_ours
    tip_names = [f"plant.p[{i}]" for i in (1, 2, 3)]
    torque_names = [f"controller.tau[{i}]" for i in (1, 2, 3)]
    theirs = run_libcosim(system, {}, STOP, STEP, tip_names + torque_names)
    tip = np.column_stack([theirs[name] for name in tip_names])
    k = np.round(theirs["time"] / STEP).astype(int)
    gap = np.linalg.norm(tip - ours.vector("plant.p")[k], axis=1)
    # libcosim starts its connections from the outputs it reads in Initialization Mode: with
    # those right, only the Jacobi delay is left, from the first step on.
    assert gap.max() < 0.15e-3
    torque = np.column_stack([theirs[name] for name in torque_names])
    assert np.all(np.abs(torque) <= CONTINUOUS_TORQUE)


def test_libcosim_takes_overrides_as_initial_values(system_and_ours):
    pytest.importorskip("libcosimpy")
    system, _, _ = system_and_ours
    theirs = run_libcosim(system, {"controller": {"Kp[1]": 0.0, "Kd[1]": 0.0, "Ki[1]": 0.0}}, 0.05, STEP,
                          ["controller.F[1]"])
    assert np.all(theirs["controller.F[1]"] == 0.0)
