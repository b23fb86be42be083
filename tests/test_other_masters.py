"""The same .ssp under fmpy's simulate_ssp and libcosim, against the project master.

Both are Jacobi masters: every connection carries the previous step's value, so the loop
planner/plant -> controller -> plant runs with two extra steps of delay. At the task's tip
speed v = 0.105 m/s and h = 1 ms that shifts the tip by at most about 2 h v = 0.21 mm.
"""

import csv
import subprocess

import numpy as np
import pytest

from helpers import COMMAND, edited_ssp
from phantom_cosim.master.execution import Execution
from phantom_cosim.master.interop import run_fmpy_ssp, run_libcosim
from phantom_cosim.master.parameters import resolve_parameters
from phantom_cosim.master.run import run_system, simulate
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


def test_an_edited_ssp_starts_alike_in_every_entry_point(ssp, tmp_path):
    """The first waypoint moved 5 mm in planner.ssv and the start left as the FMU has it: simulate(),
    the Execution, the command line, fmpy and libcosim all start the tip where the .ssp puts it
    (and the command line says it is 5 mm off the path)."""
    pytest.importorskip("libcosimpy")
    moved = edited_ssp(ssp, tmp_path / "moved.ssp", lambda name, data: data.replace(
        b'name="waypoints[1,1]"><ssv:Real value="-0.04"', b'name="waypoints[1,1]"><ssv:Real value="-0.035"')
        if name == "resources/planner.ssv" else data)
    tip_names = [f"plant.p[{i}]" for i in (1, 2, 3)]
    ours = simulate(moved, stop_time=0.01, step=STEP)
    assert ours.vector("planner.p_ref")[0] == pytest.approx([-0.035, 0.0, 0.04], abs=1e-15)
    start, first_step = ours.vector("plant.p")[0], ours.vector("plant.p")[1]
    assert start == pytest.approx([-0.04, 0.0, 0.04], abs=1e-12)  # the FMU's q_start, not the moved waypoint's

    with Execution.from_ssp(moved, step=STEP) as execution:
        execution.initialize()
        assert [execution.get(name) for name in tip_names] == start.tolist()

    completed = subprocess.run(COMMAND + ["run", "--ssp", str(moved), "--out", "out", "--stop-time", "0.01"],
                               cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert completed.returncode == 0, completed.stderr
    assert "tip starts 5 mm from the planner's first waypoint" in completed.stderr
    with open(tmp_path / "out" / "results.csv", newline="") as stream:
        assert [float(v) for v in map(next(csv.DictReader(stream)).get, tip_names)] == start.tolist()

    with load_system(moved) as system:
        fmpy_rows = run_fmpy_ssp(system, resolve_parameters(system), 0.01, STEP)
        libcosim_rows = run_libcosim(system, {}, 0.01, STEP, tip_names)
    # Both record after each step: one step of 1 ms from rest moves the tip by micrometres (our
    # first step moved it 11 um), against the 5 mm a start on the moved waypoint would make.
    assert np.linalg.norm(first_step - start) < 20e-6
    for theirs in ([fmpy_rows[name][0] for name in tip_names], [libcosim_rows[name][0] for name in tip_names]):
        assert np.linalg.norm(np.array(theirs) - start) < 20e-6
