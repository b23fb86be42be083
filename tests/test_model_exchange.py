"""The Python-free plant as an FMI 2.0 Model Exchange FMU, checked against facts that do not come
from its C: an independent integration of the Python model's equations (scipy's DOP853 at
rtol 1e-12), central finite differences of the FMU's own derivative function, and the
standard's rules (section 3.2) on what each call does."""

import ctypes
import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model
from scipy.integrate import solve_ivp

from helpers import fmi2_callbacks
from phantom_cosim.cache import unpacked
from phantom_cosim.model.pid import pid_outputs
from phantom_cosim.model.robot import PhantomRobot

OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
TORQUE = (0.01, 0.02, -0.01)  # N.m, inside every joint's limit
Q = [f"q[{i}]" for i in (1, 2, 3)]
QD = [f"qd[{i}]" for i in (1, 2, 3)]
P = [f"p[{i}]" for i in (1, 2, 3)]
TAU = [f"tau[{i}]" for i in (1, 2, 3)]


class Plant:
    """The plant instantiated for Model Exchange through fmpy's ctypes wrapper, its log kept."""

    def __init__(self, fmu, start_values: dict | None = None):
        self.description = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.description.modelVariables}
        self.states = [d.variable.derivative.name for d in self.description.derivatives]
        self.derivatives = [d.variable.name for d in self.description.derivatives]
        self.log: list[tuple[int, str]] = []
        self.model = FMU2Model(guid=self.description.guid, unzipDirectory=str(unpacked(fmu)),
                               modelIdentifier=self.description.modelExchange.modelIdentifier, instanceName="plant")
        self.callbacks = fmi2_callbacks(self.log)
        self.model.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.model.setupExperiment(startTime=0.0)
        self.model.enterInitializationMode()
        for name, value in (start_values or {}).items():
            if isinstance(value, bool):
                self.model.setBoolean([self.vr[name]], [value])
            else:
                self.model.setReal([self.vr[name]], [value])
        self.model.exitInitializationMode()
        self.model.newDiscreteStates()
        self.model.enterContinuousTimeMode()

    def set_states(self, x) -> None:
        self.model.setContinuousStates((ctypes.c_double * len(x))(*x), len(x))

    def states_now(self) -> np.ndarray:
        x = (ctypes.c_double * len(self.states))()
        self.model.getContinuousStates(x, len(x))
        return np.array(x)

    def derivative(self) -> np.ndarray:
        dx = (ctypes.c_double * len(self.states))()
        self.model.getDerivatives(dx, len(dx))
        return np.array(dx)

    def reals(self, names) -> np.ndarray:
        return np.array(self.model.getReal([self.vr[name] for name in names]))

    def free(self) -> None:
        self.model.freeInstance()


@pytest.fixture
def plant_fmu(native_fmus):
    return native_fmus["plant"]


def start_state(description) -> list[float]:
    starts = {v.name: float(v.start) for v in description.modelVariables if v.type == "Real" and v.start is not None}
    return [starts[f"q_start[{i}]"] for i in (1, 2, 3)] + [starts[f"qd_start[{i}]"] for i in (1, 2, 3)]


def python_derivative(robot: PhantomRobot, tau):
    return lambda t, x: [*x[3:], *robot.accel(x[:3], x[3:], np.asarray(tau))]


def test_the_model_description_declares_both_interfaces_and_the_states(plant_fmu):
    description = read_model_description(str(plant_fmu))
    assert description.modelExchange is not None and description.coSimulation is not None
    assert description.modelExchange.modelIdentifier == description.coSimulation.modelIdentifier
    assert description.modelExchange.providesDirectionalDerivative
    assert [d.variable.derivative.name for d in description.derivatives] == Q + QD
    assert [d.variable.name for d in description.derivatives] == QD + [f"der({name})" for name in QD]


def test_the_derivatives_are_the_python_models(plant_fmu):
    """fmi2GetDerivatives at random states and torques: (qd, PhantomRobot.accel), to the last bits
    (the C computes the traced operations in the Python order; libm's sin and cos may differ
    from Python's math module in the last bit)."""
    plant = Plant(plant_fmu)
    robot = PhantomRobot()
    try:
        for x, tau in zip(np.random.default_rng(36).uniform(-2, 2, (50, 6)),
                          np.random.default_rng(37).uniform(-0.3, 0.3, (50, 3))):
            plant.set_states(x)
            plant.model.setReal([plant.vr[name] for name in TAU], list(tau))
            expected = np.array(python_derivative(robot, tau)(0.0, x))
            assert np.allclose(plant.derivative(), expected, rtol=1e-13, atol=1e-13), (x, tau)
    finally:
        plant.free()


def test_cvode_on_the_plant_follows_dop853_on_the_python_model_as_its_tolerance_says(plant_fmu):
    """fmpy integrates the FMU with CVode (BDF; fmpy asks for no Jacobian); scipy integrates
    PhantomRobot.accel, the model the C was traced from, with DOP853 at rtol 1e-12. CVode's global
    error follows its tolerance: 1000 times smaller from rtol 1e-6 to 1e-9 (a wrong derivative
    would leave a floor under it), and at 1e-9 below 1e-5 over the arm's fall and swing."""
    description = read_model_description(str(plant_fmu))
    robot = PhantomRobot()
    errors = {}
    for relative_tolerance in (1e-6, 1e-9):
        result = simulate_fmu(str(plant_fmu), fmi_type="ModelExchange", solver="CVode", stop_time=1.0,
                              output_interval=0.01, relative_tolerance=relative_tolerance,
                              start_values=dict(zip(TAU, TORQUE)), output=Q + QD + P)
        reference = solve_ivp(python_derivative(robot, TORQUE), (0.0, 1.0), start_state(description),
                              method="DOP853", rtol=1e-12, atol=1e-12, t_eval=result["time"])
        assert reference.success
        got = np.array([result[name] for name in Q + QD])
        tip = np.array([result[name] for name in P]).T
        errors[relative_tolerance] = max(np.max(np.abs(got - reference.y)),
                                         np.max(np.abs(tip - robot.fkine(reference.y[:3].T))))
        print(f"CVode rtol {relative_tolerance:g}: max |error| of (q, qd, p) vs solve_ivp "
              f"{errors[relative_tolerance]:.3g}")
    assert errors[1e-9] < 1e-5
    assert errors[1e-9] < errors[1e-6] / 100


def test_the_directional_derivatives_are_central_differences_of_the_derivatives(plant_fmu):
    """fmi2GetDirectionalDerivative (forward mode over the traced equations) against central
    differences of fmi2GetDerivatives and of the tip, per state and input, at a generic point; an
    entry outside ModelStructure's declared dependencies is exactly zero both ways."""
    plant = Plant(plant_fmu)
    try:
        x0 = np.array([0.3, -0.2, 0.5, 0.4, -0.7, 1.1])
        tau0 = np.array([0.05, -0.03, 0.02])
        plant.set_states(x0)
        plant.model.setReal([plant.vr[name] for name in TAU], list(tau0))
        unknowns = plant.derivatives + P
        declared = {d.variable.name: {v.name for v in d.dependencies} for d in
                    [*plant.description.derivatives, *plant.description.outputs]}
        worst = 0.0
        for j, known in enumerate(plant.states + TAU):
            exact = np.array(plant.model.getDirectionalDerivative([plant.vr[name] for name in unknowns],
                                                                 [plant.vr[known]], [1.0]))
            base = np.concatenate([x0, tau0])
            h = 1e-6 * max(1.0, abs(base[j]))
            sides = []
            for sign in (1, -1):
                moved = base.copy()
                moved[j] += sign * h
                plant.set_states(moved[:6])
                plant.model.setReal([plant.vr[name] for name in TAU], list(moved[6:]))
                sides.append(np.concatenate([plant.derivative(), plant.reals(P)]))
            plant.set_states(x0)
            plant.model.setReal([plant.vr[name] for name in TAU], list(tau0))
            difference = (sides[0] - sides[1]) / (2 * h)
            error = np.abs(exact - difference) / np.maximum(1.0, np.abs(difference))
            worst = max(worst, float(np.max(error)))
            assert np.all(error < 1e-7), (known, exact, difference)
            for unknown, value, fd in zip(unknowns, exact, difference):
                if known not in declared[unknown]:
                    assert value == 0.0 and fd == 0.0, (unknown, known, value, fd)
                else:
                    assert value != 0.0, (unknown, known)  # declared, and moving at this point
        print(f"max relative difference, directional derivative vs central differences: {worst:.3g}")
    finally:
        plant.free()


def test_a_clipped_torque_moves_nothing(plant_fmu):
    plant = Plant(plant_fmu, {"saturate_torque": True})
    try:
        plant.model.setReal([plant.vr["tau[2]"]], [5.0])  # far over tau_max[2] = 0.32 N.m
        d = plant.model.getDirectionalDerivative([plant.vr[name] for name in plant.derivatives],
                                                 [plant.vr["tau[2]"]], [1.0])
        assert d == [0.0] * 6
        before = plant.derivative()
        plant.model.setReal([plant.vr["tau[2]"]], [6.0])
        assert np.array_equal(plant.derivative(), before)
    finally:
        plant.free()


def test_warnings_at_the_accepted_step_as_in_co_simulation(plant_fmu):
    plant = Plant(plant_fmu)
    try:
        plant.model.setReal([plant.vr["tau[1]"]], [1.0])  # over tau_max[1] = 0.38 N.m
        plant.model.setTime(0.25)
        plant.derivative()
        assert not [m for s, m in plant.log if s == WARNING]  # a trial evaluation warns of nothing
        plant.model.completedIntegratorStep()
        warnings = [m for s, m in plant.log if s == WARNING]
        assert len(warnings) == 1 and "tau[1] = 1 N.m at t = 0.25 s exceeds the actuator limit 0.3804" in warnings[0]
        x = plant.states_now()
        x[1], x[2] = 0.0, 1.2  # q3 - q2 = 1.2 rad > 0.95
        plant.set_states(x)
        plant.model.completedIntegratorStep()
        assert "parallelogram angle q[3] - q[2] = 1.2000 rad" in plant.log[-1][1]
    finally:
        plant.free()


def test_the_refusals_name_what_is_wrong(plant_fmu):
    plant = Plant(plant_fmu)
    try:
        x = plant.states_now()
        x[4] = math.nan
        with pytest.raises(FMICallException):
            plant.set_states(x)
        assert plant.log[-1][0] == ERROR and "qd[2] = nan is not a finite number" in plant.log[-1][1]
    finally:
        plant.free()
    plant = Plant(plant_fmu)
    try:
        with pytest.raises(FMICallException):
            plant.model.getDerivatives((ctypes.c_double * 5)(), 5)
        assert "the derivative vector has 5 elements; PhantomPlant has 6" in plant.log[-1][1]
    finally:
        plant.free()
    plant = Plant(plant_fmu)
    try:
        plant.model.setReal([plant.vr["tau[3]"]], [math.inf])
        with pytest.raises(FMICallException) as discarded:
            plant.derivative()
        assert discarded.value.status == DISCARD
        assert "input tau[3] = inf" in plant.log[-1][1]
        with pytest.raises(FMICallException):
            plant.model.setTime(-1.0)
        assert "before t = 0" in plant.log[-1][1]
    finally:
        plant.free()


def test_a_state_set_as_a_variable_is_the_state(plant_fmu):
    """FMI 2.0 section 3.2.3, condition 5: fmi2SetReal on a continuous-time state in Continuous-Time
    Mode; the same as fmi2SetContinuousStates, and a non-finite value refused naming it."""
    plant = Plant(plant_fmu)
    try:
        x = plant.states_now()
        x[1] += 0.25
        plant.model.setReal([plant.vr["q[2]"]], [x[1]])
        by_variable = plant.derivative()
        assert np.array_equal(plant.states_now(), x)
        plant.set_states(x)
        assert np.array_equal(plant.derivative(), by_variable)
        with pytest.raises(FMICallException):
            plant.model.setReal([plant.vr["qd[3]"]], [math.inf])
        assert "the continuous state qd[3] = inf is not a finite number" in plant.log[-1][1]
    finally:
        plant.free()


def test_a_saved_state_restores_the_integration(plant_fmu):
    """Saved, the states moved on, restored: the same states and derivatives; serialized into
    another Model Exchange instance likewise; a Co-Simulation instance refuses it."""
    plant = Plant(plant_fmu, dict(zip(TAU, TORQUE)))
    other = Plant(plant_fmu)
    try:
        plant.model.setTime(0.1)
        plant.set_states([0.1, 0.2, 0.3, -0.4, 0.5, -0.6])
        plant.model.completedIntegratorStep()
        saved_x, saved_dx = plant.states_now(), plant.derivative()
        state = plant.model.getFMUstate()
        plant.model.setTime(0.2)
        plant.set_states([0.0] * 6)
        plant.model.setFMUstate(state)
        assert np.array_equal(plant.states_now(), saved_x) and np.array_equal(plant.derivative(), saved_dx)
        serialized = plant.model.serializeFMUstate(state)
        other.model.setFMUstate(other.model.deSerializeFMUstate(serialized))
        assert np.array_equal(other.states_now(), saved_x) and np.array_equal(other.derivative(), saved_dx)
        assert other.reals(TAU).tolist() == list(TORQUE)
    finally:
        plant.free()
        other.free()
    description = read_model_description(str(plant_fmu))
    stepped = FMU2Slave(guid=description.guid, unzipDirectory=str(unpacked(plant_fmu)),
                        modelIdentifier=description.coSimulation.modelIdentifier, instanceName="stepped")
    stepped.instantiate()
    try:
        with pytest.raises(FMICallException):
            stepped.setFMUstate(stepped.deSerializeFMUstate(serialized))
    finally:
        stepped.freeInstance()


# -- the controller and the planner ---------------------------------------------------------

def test_the_controller_integrates_the_error_as_a_continuous_state(native_fmus):
    """Inputs held: the integral is (p_ref - p) t, and F, tau the law of pid.pid_outputs with it
    (the Python model's) at every output point."""
    fmu = native_fmus["controller"]
    description = read_model_description(str(fmu))
    assert [d.variable.name for d in description.derivatives] == [f"der(integral[{i}])" for i in (1, 2, 3)]
    inputs = {"p_ref[1]": 0.02, "p_ref[2]": -0.01, "p_ref[3]": 0.03, "p[1]": 0.005, "p[2]": 0.0, "p[3]": 0.01,
              "v_ref[1]": 0.1, "q[1]": 0.2, "q[2]": 0.1, "q[3]": 0.4, "qd[1]": 0.3, "qd[2]": -0.2, "qd[3]": 0.1}
    outputs = [f"{name}[{i}]" for name in ("F", "tau", "integral") for i in (1, 2, 3)]
    result = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", stop_time=1.0, output_interval=0.1,
                          relative_tolerance=1e-9, start_values=inputs, output=outputs)
    value = {v.name: float(v.start) for v in description.modelVariables if v.type == "Real" and v.start is not None}
    value.update(inputs)

    def vector(name):
        return np.array([value.get(f"{name}[{i}]", 0.0) for i in (1, 2, 3)])

    robot = PhantomRobot()
    jacobian = robot.jacob0(vector("q"))
    compensated = next(v.start for v in description.modelVariables if v.name == "gravity_compensation") == "true"
    gravity = robot.gravload(vector("q")) if compensated else None
    for row in result:
        integral = (vector("p_ref") - vector("p")) * row["time"]
        assert np.allclose([row[f"integral[{i}]"] for i in (1, 2, 3)], integral, rtol=1e-9, atol=1e-12)
        force, tau = pid_outputs(jacobian, gravity, vector("Kp"), vector("Ki"), vector("Kd"), integral,
                                 vector("p_ref"), vector("v_ref"), vector("p"), vector("qd"))
        assert np.allclose([row[f"F[{i}]"] for i in (1, 2, 3)], force, rtol=1e-9, atol=1e-12)
        assert np.allclose([row[f"tau[{i}]"] for i in (1, 2, 3)], tau, rtol=1e-9, atol=1e-12)


def test_the_controller_declares_what_moves_its_derivatives_and_outputs(native_fmus):
    """Every (unknown, known) pair that moves under a central difference of fmi2GetDerivatives
    and fmi2GetReal is declared in ModelStructure."""
    plant = Plant(native_fmus["controller"])
    try:
        declared = {d.variable.name: {v.name for v in d.dependencies} for d in
                    [*plant.description.derivatives, *plant.description.outputs]}
        knowns = plant.states + [v.name for v in plant.description.modelVariables if v.causality == "input"]
        unknowns = [name for name in declared if name not in plant.derivatives]
        rng = np.random.default_rng(5)
        x0, u0 = rng.uniform(-0.1, 0.1, len(plant.states)), rng.uniform(-0.3, 0.3, len(knowns) - len(plant.states))
        inputs = knowns[len(plant.states):]

        def evaluate(values):
            plant.set_states(values[:len(plant.states)])
            plant.model.setReal([plant.vr[name] for name in inputs], list(values[len(plant.states):]))
            return np.concatenate([plant.derivative(), plant.reals(unknowns)])

        base = np.concatenate([x0, u0])
        for j, known in enumerate(knowns):
            moved = base.copy()
            moved[j] += 1e-4
            changed = evaluate(moved) != evaluate(base)
            for unknown, moves in zip(plant.derivatives + unknowns, changed):
                assert not moves or known in declared[unknown], (unknown, known)
    finally:
        plant.free()


def test_the_planner_switches_segments_at_time_events(native_fmus):
    """The switch times are the cumulated segment lengths over the speed (numpy's norm here);
    fmpy stops at each as a time event, where segment moves on, and p_ref is the straight-line
    interpolation between the waypoints at every point."""
    fmu = native_fmus["planner"]
    description = read_model_description(str(fmu))
    assert description.numberOfContinuousStates == 0
    starts = {v.name: v.start for v in description.modelVariables}
    n = int(starts["n_waypoints"])
    waypoints = np.array([[float(starts[f"waypoints[{i},{j}]"]) for j in (1, 2, 3)] for i in range(1, n + 1)])
    speed = float(starts["speed"])
    durations = np.linalg.norm(np.diff(waypoints, axis=0), axis=1) / speed
    switches = np.concatenate([[0.0], np.cumsum(durations)])
    stop = switches[-1] + 0.5
    result = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", stop_time=stop, output_interval=0.05,
                          record_events=True, output=["p_ref[1]", "p_ref[2]", "p_ref[3]", "segment", "done"])
    for switch in switches[1:]:
        at = np.flatnonzero(np.abs(result["time"] - switch) < 1e-12)
        assert len(at) >= 2, switch  # recorded before and after the event
    for row in result:
        t, segment, done = row["time"], int(row["segment"]), bool(row["done"])
        at_switch = np.flatnonzero(np.abs(switches[1:] - t) < 1e-12)
        if at_switch.size:  # before the event the segment ending here, after it the next (or done)
            k = int(at_switch[0]) + 1
            assert (segment, done) in ((k, False), (min(k + 1, n - 1), k == n - 1)), (t, segment, done)
        else:
            assert (segment, done) == (min(int(np.searchsorted(switches, t, side="right")), n - 1),
                                       t > switches[-1]), t
        i = segment - 1
        along = (t - switches[i]) / durations[i]
        p = waypoints[-1] if done else waypoints[i] + along * (waypoints[i + 1] - waypoints[i])
        assert np.allclose([row[f"p_ref[{k}]"] for k in (1, 2, 3)], p, rtol=0, atol=1e-12), t


# -- FMI 3.0: the same C behind fmi3_shell.c ------------------------------------------------

def test_the_fmi3_plant_in_cvode_follows_dop853(fmi3_fmus):
    """As the FMI 2.0 test at rtol 1e-9: fmpy's FMI 3.0 Model Exchange loop over the plant."""
    fmu = fmi3_fmus["plant"]
    assert read_model_description(str(fmu)).modelExchange is not None
    result = simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", stop_time=1.0, output_interval=0.01,
                          relative_tolerance=1e-9, start_values={"tau": list(TORQUE)}, output=["q", "qd"])
    description = read_model_description(str(fmu))
    starts = {v.name: [float(x) for x in v.start.split()] for v in description.modelVariables
              if v.type == "Float64" and v.start is not None}
    reference = solve_ivp(python_derivative(PhantomRobot(), TORQUE), (0.0, 1.0), starts["q_start"] + starts["qd_start"],
                          method="DOP853", rtol=1e-12, atol=1e-12, t_eval=result["time"])
    got = np.hstack([np.vstack(result["q"]), np.vstack(result["qd"])]).T
    error = np.max(np.abs(got - reference.y))
    print(f"FMI 3.0, CVode rtol 1e-9: max |error| of (q, qd) vs solve_ivp {error:.3g}")
    assert error < 1e-5


def test_the_fmi3_directional_derivatives_are_central_differences(fmi3_fmus):
    fmu = fmi3_fmus["plant"]
    description = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in description.modelVariables}
    model = FMU3Model(guid=description.guid, unzipDirectory=str(unpacked(fmu)),
                      modelIdentifier=description.modelExchange.modelIdentifier, instanceName="plant")
    model.instantiate()
    try:
        model.enterInitializationMode()
        model.exitInitializationMode()
        model.updateDiscreteStates()
        model.enterContinuousTimeMode()
        x0 = np.array([0.3, -0.2, 0.5, 0.4, -0.7, 1.1])

        def derivative(x):
            model.setContinuousStates((ctypes.c_double * 6)(*x), 6)
            dx = (ctypes.c_double * 6)()
            model.getContinuousStateDerivatives(dx, 6)
            return np.array(list(dx) + model.getFloat64([vr["p"]], 3))

        worst = 0.0
        for j, known in enumerate(["q"] * 3 + ["qd"] * 3):
            seed = [1.0 if k == j % 3 else 0.0 for k in range(3)]
            derivative(x0)
            exact = np.array(model.getDirectionalDerivative([vr["qd"], vr["der(qd)"], vr["p"]], [vr[known]], seed, 9))
            h = 1e-6
            moved_up, moved_down = x0.copy(), x0.copy()
            moved_up[j] += h
            moved_down[j] -= h
            difference = (derivative(moved_up) - derivative(moved_down)) / (2 * h)
            error = np.abs(exact - difference) / np.maximum(1.0, np.abs(difference))
            worst = max(worst, float(np.max(error)))
            assert np.all(error < 1e-7), (known, j, exact, difference)
        print(f"FMI 3.0: max relative difference, directional derivative vs central differences: {worst:.3g}")
    finally:
        model.freeInstance()


def test_the_fmi3_planner_and_controller_as_in_fmi2(fmi3_fmus, native_fmus):
    """The same C: FMI 3.0 Model Exchange gives the FMI 2.0 results (events included)."""
    for block, outputs, fmi3_outputs in (("planner", ["p_ref[1]", "p_ref[2]", "segment"], ["p_ref", "segment"]),
                                         ("controller", ["F[1]", "integral[1]"], ["F", "integral"])):
        inputs = {} if block == "planner" else {"p_ref[1]": 0.02}
        two = simulate_fmu(str(native_fmus[block]), fmi_type="ModelExchange", stop_time=2.0, output_interval=0.05,
                           start_values=inputs, output=outputs)
        three = simulate_fmu(str(fmi3_fmus[block]), fmi_type="ModelExchange", stop_time=2.0, output_interval=0.05,
                             start_values={"p_ref": [0.02, 0.0, 0.0]} if inputs else {}, output=fmi3_outputs)
        assert np.array_equal(two["time"], three["time"]), block
        first = np.vstack(three[fmi3_outputs[0]])
        assert np.array_equal(two[outputs[0]], first[:, 0]) and np.array_equal(two[outputs[1]], (
            first[:, 1] if block == "planner" else np.vstack(three["integral"])[:, 0])), block
