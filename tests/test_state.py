"""FMU state save/restore, independent instances, reset, and reproducible runs."""

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from phantom_cosim.master.run import simulate
from phantom_cosim.master.single_fmu import SingleFmu

H = 1e-3
CONTROLLER_INPUTS = {"p_ref": [0.01, -0.02, 0.005], "v_ref": [0.1, 0.0, -0.05], "p": [0.002, 0.001, -0.001],
                     "q": [0.1, 0.2, 0.3], "qd": [0.2, -0.1, 0.3]}


def drive_controller(fmu, steps, start):
    outputs = []
    for k in range(start, start + steps):
        # Inputs change every step, so the integral depends on the whole history.
        for name, values in CONTROLLER_INPUTS.items():
            fmu.set_vector(name, np.array(values) * (1.0 + 0.01 * k))
        outputs.append(np.concatenate([fmu.get_vector("F"), fmu.get_vector("tau")]))
        fmu.step(k * H, H)
    return np.array(outputs)


def drive_plant(fmu, steps, start):
    outputs = []
    for k in range(start, start + steps):
        fmu.set_vector("tau", [0.02 * np.sin(10 * k * H), -0.01, 0.005])
        fmu.step(k * H, H)
        outputs.append(np.concatenate([fmu.get_vector("q"), fmu.get_vector("qd"), fmu.get_vector("p")]))
    return np.array(outputs)


def drive_planner(fmu, steps, start):
    outputs = []
    for k in range(start, start + steps):
        fmu.step(k * H, H)
        outputs.append(np.concatenate([fmu.get_vector("p_ref"), fmu.get_vector("v_ref"),
                                       [fmu.get("segment"), fmu.get("done")]]))
    return np.array(outputs)


def retune(name, value):
    def disturb(fmu, drive):
        fmu.set(name, value)
        drive(fmu, 10, 30)
    return disturb


def other_torque(fmu, drive):
    for k in range(30, 40):
        fmu.set_vector("tau", [0.3, 0.2, -0.1])
        fmu.step(k * H, H)


def steps_on(fmu, drive):
    drive(fmu, 900, 30)  # the planner moves on to another segment


DISTURBANCES = {f"controller-{gain}[{i}]": ("controller", drive_controller, retune(f"{gain}[{i}]", value))
                for gain, value in (("Kp", 1000.0), ("Ki", 500.0), ("Kd", 40.0)) for i in (1, 2, 3)}
DISTURBANCES.update({"plant-torque": ("plant", drive_plant, other_torque),
                     "planner-time": ("planner", drive_planner, steps_on)})


@pytest.mark.parametrize("component, drive, disturb", DISTURBANCES.values(), ids=DISTURBANCES.keys())
def test_a_restored_state_continues_as_if_nothing_had_happened(flavour_fmus, component, drive, disturb):
    """Save, change a tunable parameter or the state, step, restore: the continuation is the
    undisturbed one bit for bit, in the same instance and in a fresh one from the serialized state."""
    fmu = SingleFmu(flavour_fmus[component], instance_name="saved")
    drive(fmu, 30, 0)
    saved = fmu.fmu.getFMUstate()
    blob = fmu.fmu.serializeFMUstate(saved)
    undisturbed = drive(fmu, 20, 30)
    fmu.fmu.setFMUstate(saved)
    disturb(fmu, drive)
    fmu.fmu.setFMUstate(saved)
    assert np.array_equal(drive(fmu, 20, 30), undisturbed)
    fmu.fmu.freeFMUstate(saved)
    fmu.close()
    fresh = SingleFmu(flavour_fmus[component], instance_name="fresh")
    fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
    assert np.array_equal(drive(fresh, 20, 30), undisturbed)
    fresh.close()


@pytest.mark.parametrize("component, drive, start", [
    ("controller", drive_controller, {}),
    ("plant", drive_plant, {"q_start[2]": 0.1, "q_start[3]": 0.3}),
])
def test_rollback_restores_everything_that_matters(flavour_fmus, component, drive, start):
    fmu = SingleFmu(flavour_fmus[component], start)
    drive(fmu, 30, 0)                       # to t1
    saved = fmu.fmu.getFMUstate()
    first = drive(fmu, 40, 30)              # t1 -> t2
    fmu.fmu.setFMUstate(saved)
    again = drive(fmu, 40, 30)              # t1 -> t2 once more
    assert np.array_equal(first, again)
    fmu.fmu.freeFMUstate(saved)
    fmu.close()


@pytest.mark.parametrize("component, drive", [("controller", drive_controller), ("plant", drive_plant)])
def test_serialized_state_continues_in_a_fresh_instance(flavour_fmus, component, drive):
    original = SingleFmu(flavour_fmus[component], instance_name="original")
    drive(original, 30, 0)
    blob = original.fmu.serializeFMUstate(original.fmu.getFMUstate())
    expected = drive(original, 40, 30)
    original.close()
    fresh = SingleFmu(flavour_fmus[component], instance_name="fresh")
    fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
    assert np.array_equal(drive(fresh, 40, 30), expected)
    fresh.close()


# Per block: how it is driven, a retuning that changes the run, and values that may be set but
# cannot be initialized with (the lower bounds are exclusive where the declared minimum is not).
BEFORE_STEP_MODE = {"controller": (drive_controller, {"Kp[1]": 1000.0}, {"l1": 0.0}),
                    "plant": (drive_plant, {"q_start[2]": 0.1}, {"q_max[1]": -1.5708}),
                    "planner": (drive_planner, {"speed": 0.02}, {"speed": 0.0})}


@pytest.mark.parametrize("phase", ["instantiated", "initialization", "error"])
@pytest.mark.parametrize("component", BEFORE_STEP_MODE)
def test_a_state_saved_before_step_mode_brings_the_instance_back_there(flavour_fmus, component, phase):
    """FMI 2.0 lets fmi2GetFMUstate be called in every state from Instantiated on. A state saved
    in Instantiated (fmi2Reset puts an instance there as fmi2Instantiate does) or in Initialization
    Mode and set after another run, or after an initialization that failed, undoes what came
    after it: initialized from there the instance runs as one that never left it."""
    drive, retuned, unusable = BEFORE_STEP_MODE[component]
    fmu = SingleFmu(flavour_fmus[component], instance_name="saved")
    expected = drive(fmu, 20, 0)
    assert fmu.instance.reset()
    if phase == "instantiated":
        saved = fmu.fmu.getFMUstate()
    fmu.fmu.setupExperiment(startTime=0.0)
    fmu.fmu.enterInitializationMode()
    if phase != "instantiated":
        saved = fmu.fmu.getFMUstate()
    for name, value in (unusable if phase == "error" else retuned).items():
        fmu.set(name, value)
    if phase == "error":
        with pytest.raises(FMICallException):
            fmu.fmu.exitInitializationMode()
        fmu.fmu.freeFMUstate(fmu.fmu.getFMUstate())  # the error state has one too
    else:
        fmu.fmu.exitInitializationMode()
        assert not np.array_equal(drive(fmu, 20, 0), expected)
    for restored in (saved, fmu.fmu.deSerializeFMUstate(fmu.fmu.serializeFMUstate(saved))):
        fmu.fmu.setFMUstate(restored)
        if phase == "instantiated":
            fmu.fmu.setupExperiment(startTime=0.0)
            fmu.fmu.enterInitializationMode()
        fmu.fmu.exitInitializationMode()
        assert np.array_equal(drive(fmu, 20, 0), expected)
        fmu.fmu.terminate()
        fmu.fmu.freeFMUstate(restored)
    fmu.close()


def test_rollback_would_fail_without_the_integral(flavour_fmus):
    # The controller's integral is not a variable: a controller whose variables are the same at
    # t1 but whose history differs (zero error until then) continues differently.
    fmu = SingleFmu(flavour_fmus["controller"])
    drive_controller(fmu, 30, 0)
    saved = fmu.fmu.getFMUstate()
    first = drive_controller(fmu, 10, 30)
    drive_controller(fmu, 10, 40)           # the integral moves on
    fmu.fmu.setFMUstate(saved)
    assert np.array_equal(drive_controller(fmu, 10, 30), first)
    fmu.close()
    other = SingleFmu(flavour_fmus["controller"], instance_name="other")
    for k in range(30):
        other.set_vector("p_ref", CONTROLLER_INPUTS["p"])
        other.set_vector("p", CONTROLLER_INPUTS["p"])
        other.step(k * H, H)
    assert not np.array_equal(drive_controller(other, 10, 30), first)
    other.close()


def test_capability_flags_are_declared(flavour_fmus):
    for path in flavour_fmus.values():
        cs = read_model_description(str(path)).coSimulation
        assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and not cs.needsExecutionTool


def test_two_instances_in_one_process_stay_independent(flavour_fmus):
    solo = SingleFmu(flavour_fmus["controller"], {"Kp[1]": 50.0})
    alone = drive_controller(solo, 20, 0)
    solo.close()
    a = SingleFmu(flavour_fmus["controller"], {"Kp[1]": 50.0}, instance_name="a")
    b = SingleFmu(flavour_fmus["controller"], {"Kp[1]": 500.0, "gravity_compensation": True}, instance_name="b")
    outputs_a, outputs_b = [], []
    for k in range(20):
        outputs_a.append(drive_controller(a, 1, k)[0])
        outputs_b.append(drive_controller(b, 1, k)[0])
    assert np.array_equal(np.array(outputs_a), alone)
    assert not np.allclose(np.array(outputs_b), alone)
    a.close()
    b.close()


def test_reset_returns_to_the_initial_state(flavour_fmus):
    fmu = SingleFmu(flavour_fmus["controller"])
    fresh = drive_controller(fmu, 20, 0)
    fmu.fmu.reset()
    fmu.fmu.setupExperiment(startTime=0.0)
    fmu.fmu.enterInitializationMode()
    fmu.fmu.exitInitializationMode()
    assert np.array_equal(drive_controller(fmu, 20, 0), fresh)
    fmu.close()


def test_reinstantiation_in_the_same_process_works(flavour_fmus):
    runs = []
    for _ in range(3):
        fmu = SingleFmu(flavour_fmus["plant"])
        runs.append(drive_plant(fmu, 20, 0))
        fmu.close()
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[1], runs[2])


def test_two_runs_give_bit_identical_results(ssp, tmp_path):
    for name in ("one.csv", "two.csv"):
        simulate(ssp, stop_time=1.0).write_csv(tmp_path / name)
    assert (tmp_path / "one.csv").read_bytes() == (tmp_path / "two.csv").read_bytes()
