"""The Gauss-Seidel master: references, the report's figures, stepping, and refusals."""

import numpy as np
import pytest

from helpers import edited_ssp
from phantom_cosim.app.metrics import compute_metrics
from phantom_cosim.app.reference import LoopSetup, simulate_continuous, simulate_in_process
from phantom_cosim.master.parameters import ParameterValueError, resolve_parameters
from phantom_cosim.master.results import SimulationError
from phantom_cosim.master.run import run_system, simulate
from phantom_cosim.master.ssp import SystemDescriptionError, load_system
from phantom_cosim.model import PhantomRobot

ROBOT = PhantomRobot()

# The report (MECH 544 Project III, section 3): mean of p_des - p, and completion time.
REPORT_MEAN_ERROR = np.array([-3.3548e-4, -2.8519e-4, -0.0020])
REPORT_COMPLETION = 2.1


def test_cosimulation_equals_the_in_process_loop(ssp, default_run):
    with load_system(ssp) as system:
        setup = LoopSetup.from_system(system, resolve_parameters(system))
    rows = simulate_in_process(setup, default_run.time)
    for component, name in [("planner", "p_ref"), ("planner", "v_ref"), ("plant", "p"), ("plant", "q"),
                            ("plant", "qd"), ("controller", "F"), ("controller", "tau")]:
        assert np.max(np.abs(default_run.vector(f"{component}.{name}") - rows[name])) <= 1e-15


def continuous_distance(ssp, step):
    with load_system(ssp) as system:
        values = resolve_parameters(system)
        result = run_system(system, values, stop_time=2.5, step=step)
        setup = LoopSetup.from_system(system, values)
    continuous = simulate_continuous(setup, result.time)
    return np.max(np.linalg.norm(result.vector("plant.p") - continuous["p"], axis=1))


def test_sampled_loop_converges_to_the_continuous_loop(ssp):
    # 1 kHz sampling with zero-order hold: measured about 0.1 mm from the continuous loop;
    # the gap is first order in the step, so halving the step must about halve it.
    at_1ms = continuous_distance(ssp, 1e-3)
    at_half_ms = continuous_distance(ssp, 5e-4)
    assert at_1ms < 0.15e-3
    assert 0.4 < at_half_ms / at_1ms < 0.6


def test_report_signature_without_gravity_compensation(default_run):
    metrics = compute_metrics(default_run)
    mean = np.array(metrics["error_mean_m"])
    assert np.all(np.abs(mean[:2]) < 1e-3)                    # sub-millimetre in x and y
    assert mean[2] == pytest.approx(REPORT_MEAN_ERROR[2], abs=0.5e-3)  # about -2 mm in z
    assert mean[1] == pytest.approx(REPORT_MEAN_ERROR[1], abs=0.1e-3)
    assert abs(metrics["completion_time_s"] - metrics["trajectory_end_time_s"]) <= 0.1
    assert abs(metrics["completion_time_s"] - REPORT_COMPLETION) <= 0.15


def test_gravity_compensation_removes_most_of_the_error(ssp):
    metrics = compute_metrics(simulate(ssp, parameters={"controller.gravity_compensation": True}))
    mean = np.abs(metrics["error_mean_m"])
    assert np.all(mean < 0.1e-3)
    assert np.all(mean < 0.1 * np.abs(REPORT_MEAN_ERROR[2]))


def test_controller_acts_on_the_state_at_t_without_extra_delay(default_run):
    # Row 0: the plant is at rest on p_ref(0), so F = Kd * v_ref(0) exactly.
    kd = np.array([6.85, 4.0, 1.85])
    assert default_run.vector("controller.F")[0] == pytest.approx(kd * default_run.vector("planner.v_ref")[0],
                                                                  abs=1e-12)
    # Every row's F is the PID of that same row's signals: no one-step lag in between.
    q, qd = default_run.vector("plant.q"), default_run.vector("plant.qd")
    e = default_run.vector("planner.p_ref") - default_run.vector("plant.p")
    rate = default_run.vector("planner.v_ref") - np.einsum("kij,kj->ki", ROBOT.jacob0(q), qd)
    integral = np.vstack([np.zeros(3), np.cumsum(e[:-1] * 1e-3, axis=0)])
    expected = np.array([100.0, 200.0, 31.0]) * e + np.array([25.0, 100.0, 14.5]) * integral + kd * rate
    assert np.max(np.abs(default_run.vector("controller.F") - expected)) < 1e-12


def test_time_is_counted_in_integer_steps_and_the_last_step_lands_on_stop(ssp):
    result = simulate(ssp, stop_time=0.1, step=0.03)
    assert result.time.tolist() == [0.0, 0.03, 0.06, 0.09, 0.1]
    long = simulate(ssp, stop_time=3.0, step=1e-3)
    assert np.array_equal(long.time, np.arange(3001) * 1e-3)


def test_bindings_then_overrides_are_applied(ssp):
    with load_system(ssp) as system:
        values = resolve_parameters(system, {"controller.Kp[3]": "62"})
    assert values["controller"]["Kp[3]"] == 62.0
    assert values["controller"]["Kp[1]"] == 100.0            # from controller.ssv
    assert values["plant"]["max_substep"] == 0.001             # from plant.ssv
    assert "q_start[3]" not in values["plant"]                  # the FMU's own start value applies
    stiffer = compute_metrics(simulate(ssp, parameters={"controller.Kp[3]": 62}))
    assert abs(stiffer["error_mean_m"][2]) < 0.7 * abs(REPORT_MEAN_ERROR[2])


def test_a_value_for_a_connected_input_is_refused_with_the_connection_that_drives_it(ssp):
    with load_system(ssp) as system:
        with pytest.raises(ParameterValueError, match=r"plant.tau\[1\] is an input driven by controller.tau\[1\]"):
            resolve_parameters(system, {"plant.tau[1]": 0.3})


def test_unknown_parameter_names_suggest_the_closest(ssp):
    with load_system(ssp) as system:
        with pytest.raises(ParameterValueError, match=r"controller has no parameter 'kp\[1\]'; did you mean Kp\[1\]"):
            resolve_parameters(system, {"controller.kp[1]": 1})
        with pytest.raises(ParameterValueError, match=r"did you mean plant\.(ma|mc)\?"):
            resolve_parameters(system, {"plänt.mä": 1})  # a name that exists, not plant.mä
        with pytest.raises(ParameterValueError, match="did you mean plant.l1"):
            resolve_parameters(system, {"plnt.l1": 0.2})
        with pytest.raises(ParameterValueError, match=r"plant.l1 = -0.2 m is outside its range \[0, inf\] m"):
            resolve_parameters(system, {"plant.l1": -0.2})


def test_fmu_log_reaches_the_error_and_rows_are_kept(ssp):
    # l1 = 0 passes the model description's min (0) but not the FMU's own check (> 0).
    with pytest.raises(SimulationError, match=r"plant at t = 0 s: .*parameter l1 = 0.0 m is outside the allowed "
                                              r"range \(0, inf\]") as caught:
        simulate(ssp, parameters={"plant.l1": 0.0})
    assert len(caught.value.result.time) == 0


def broken_copy(ssp, tmp_path, old, new):
    """The .ssp with one text replacement in its SSD."""
    def edit(name, data):
        if name != "SystemStructure.ssd":
            return data
        assert old.encode() in data
        return data.replace(old.encode(), new.encode(), 1)

    return edited_ssp(ssp, tmp_path / "broken.ssp", edit)


@pytest.mark.parametrize("old, new, message", [
    ('startElement="planner" startConnector="p_ref[1]"', 'startElement="planer" startConnector="p_ref[1]"',
     r"connection planer.p_ref\[1\] -> controller.p_ref\[1\]: unknown component 'planer'"),
    ('startConnector="p_ref[1]" endElement="controller"', 'startConnector="p_ref[9]" endElement="controller"',
     r"component planner declares no connector 'p_ref\[9\]'"),
    ('startElement="planner" startConnector="p_ref[2]" endElement="controller" endConnector="p_ref[2]"',
     'startElement="planner" startConnector="p_ref[2]" endElement="controller" endConnector="p_ref[1]"',
     r"input controller.p_ref\[1\] is driven 2 times \(planner.p_ref\[1\], planner.p_ref\[2\]\)"),
    ('<ssd:Connector name="tau[1]" kind="input"><ssc:Real unit="N.m"/>',
     '<ssd:Connector name="tau[1]" kind="input"><ssc:Real unit="N"/>',
     r"controller.tau\[1\] -> plant.tau\[1\]: unit 'N.m' \(kg m\^2 s\^-2\) cannot be converted to 'N' \(kg m s\^-2\)"),
    ('<ssd:Connector name="tau[1]" kind="input">', '<ssd:Connector name="tau[1]" kind="inptu">',
     r"Failed to validate SystemStructure.ssd: ERROR \(line \d+.*attribute 'kind'.*'inptu'"),
])
def test_broken_system_descriptions_are_refused_before_instantiation(ssp, tmp_path, old, new, message):
    # load_system reads and checks only; no FMU is instantiated before it returns.
    with pytest.raises(SystemDescriptionError, match=message):
        load_system(broken_copy(ssp, tmp_path, old, new))


def test_missing_fmu_file_is_refused(ssp, tmp_path):
    target = edited_ssp(ssp, tmp_path / "missing.ssp",
                        lambda name, data: None if name.endswith("PhantomPlant.fmu") else data)
    with pytest.raises(SystemDescriptionError, match="component plant: FMU file 'resources/PhantomPlant.fmu' is not "
                                                     "in"):
        load_system(target)


def test_results_csv_columns_are_named_as_in_the_fmus(default_run, tmp_path):
    path = tmp_path / "results.csv"
    default_run.write_csv(path)
    header = path.read_text().splitlines()[0].split(",")
    assert header[0] == "time"
    for name in ("plant.p[1]", "planner.p_ref[1]", "controller.F[1]", "plant.q[2]", "planner.done"):
        assert name in header
    loaded = np.loadtxt(path, delimiter=",", skiprows=1)
    assert np.array_equal(loaded, default_run.data)


def test_a_parameter_set_naming_an_unknown_parameter_is_refused(ssp, tmp_path):
    target = edited_ssp(ssp, tmp_path / "badssv.ssp", lambda name, data: data.replace(
        b'name="Kp[1]"', b'name="Kp1"') if name == "resources/controller.ssv" else data)
    with pytest.raises(SystemDescriptionError,
                       match=r"component controller, parameter set resources/controller.ssv: controller has no "
                             r"parameter 'Kp1'; did you mean Kp\[1\]"):
        load_system(target)
