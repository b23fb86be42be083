"""The bounds of one doStep, in both FMI 2.0 flavours and in FMI 3.0: no step may end past the
stop time the host defined (up to a host's round-off) nor leave the time where it was
(t + h == t); the plant refuses, before integrating, a step of more than MAX_SUBSTEPS RK4
sub-steps, and a step whose integrated state is not finite, keeping the state from before it.
Each is an error (status 3) whose message names the values; after it only reset, free and
restoring a saved state remain.
"""

import math
import re

import pytest

from phantom_cosim.model.integrator import MAX_SUBSTEPS, TooManySubsteps, substep_count
from test_fmi3 import Block3
from test_fmi_rules import Probe

H = 1e-3
ERROR_STATE = "may not be called in the error state"
# What a doStep error leaves in each version: FMI 2.0's error state, FMI 3.0's Terminated (FMI 3.0.2
# 2.3.1: "If any function called in super state FMUStateSettable returns fmi3Error, the FMU enters
# state Terminated"; FMI 3.0 has no error state).
AFTER_ERROR_2 = " and the FMU is now in the error state"
AFTER_ERROR_3 = r" and the FMU is now in the Terminated state \(entered by fmi3Terminate or an fmi3Error"


@pytest.fixture
def fmi2_plant(flavour_fmus):
    """A plant of each FMI 2.0 flavour, instantiated: the test sets its experiment up."""
    plant = Probe(flavour_fmus["plant"], "instantiated")
    yield plant
    plant.close()


@pytest.fixture
def fmi3_plant(fmi3_fmus):
    plant = Block3(fmi3_fmus["plant"])
    yield plant
    plant.close()


def start2(plant, start=0.0, stop=None):
    plant.fmu.setupExperiment(startTime=start, stopTime=stop)
    plant.fmu.enterInitializationMode()
    plant.fmu.exitInitializationMode()


def start3(plant, start=0.0, stop=None):
    plant.fmu.enterInitializationMode(startTime=start, stopTime=stop)
    plant.fmu.exitInitializationMode()


def q2(plant) -> list[float]:
    return plant.fmu.getReal([plant.vr[f"q[{i}]"] for i in (1, 2, 3)] + [plant.vr[f"qd[{i}]"] for i in (1, 2, 3)])


def q3(plant) -> list[float]:
    return [*plant.get("q"), *plant.get("qd")]


# -- the stop time and a step that does not advance ----------------------------------------

# Ten steps of 1 ms summed as t += h end at 0.010000000000000002 s: past 0.01 s by round-off only.
STOP = 0.01
PAST_STOP = r"the step from 0.010000000000000002 s over 0.001 s ends at 0.011000000000000003 s, past the stop " \
            r"time 0.01 s of the experiment"
NOT_ADVANCING = r"the step size 0.001 s does not advance the time from 1e\+300 s \(t \+ h rounds to t\)"


def test_fmi2_steps_reach_a_defined_stop_time_with_round_off_and_none_passes_it(fmi2_plant):
    start2(fmi2_plant, stop=STOP)
    t = 0.0
    for _ in range(10):
        fmi2_plant.fmu.doStep(t, H)
        t += H
    fmi2_plant.refused(lambda: fmi2_plant.fmu.doStep(t, H), PAST_STOP)
    fmi2_plant.refused(lambda: fmi2_plant.fmu.doStep(t, H), f"fmi2DoStep {ERROR_STATE}")


def test_fmi2_without_a_stop_time_steps_go_on(fmi2_plant):
    start2(fmi2_plant)
    for k in range(20):
        fmi2_plant.fmu.doStep(k * H, H)


def test_fmi3_steps_reach_a_defined_stop_time_with_round_off_and_none_passes_it(fmi3_plant):
    start3(fmi3_plant, stop=STOP)
    t = 0.0
    for _ in range(10):
        fmi3_plant.fmu.doStep(t, H)
        t += H
    fmi3_plant.refused(lambda: fmi3_plant.fmu.doStep(t, H), PAST_STOP)


def test_fmi2_a_step_that_does_not_advance_the_time_is_refused(fmi2_plant):
    start2(fmi2_plant, start=1e300)
    fmi2_plant.refused(lambda: fmi2_plant.fmu.doStep(1e300, H), NOT_ADVANCING)


def test_fmi3_a_step_that_does_not_advance_the_time_is_refused(fmi3_plant):
    start3(fmi3_plant, start=-1e300)
    fmi3_plant.refused(lambda: fmi3_plant.fmu.doStep(-1e300, H), NOT_ADVANCING.replace("1e", "-1e"))


# -- the sub-steps of one step ------------------------------------------------------------

def test_the_sub_step_count_is_bounded_at_max_substeps():
    assert substep_count(MAX_SUBSTEPS * 1e-3, 1e-3) == MAX_SUBSTEPS
    with pytest.raises(TooManySubsteps, match=r"the step h = 10000\.1 s needs 1e\+07 RK4 sub-steps"):
        substep_count(10_000.1, 1e-3)
    with pytest.raises(TooManySubsteps, match=r"needs inf RK4 sub-steps"):
        substep_count(1e308, 1e-6)


def too_many(h: str, count: str) -> str:
    return (rf"the step h = {h} s needs {count} RK4 sub-steps of at most max_substep = 0\.001 s, more than the "
            rf"{MAX_SUBSTEPS} one step may take: take steps of at most 10000 s or a longer max_substep")


# 1e12 s would take 1e15 sub-steps (never returning); 1e16 s passed 2^63 and returned at once.
@pytest.mark.parametrize("h, count", [(1e12, r"1e\+15"), (1e16, r"1e\+19")])
def test_fmi2_a_step_of_too_many_sub_steps_is_refused_before_integrating(fmi2_plant, h, count):
    start2(fmi2_plant)
    before = q2(fmi2_plant)
    fmi2_plant.refused(lambda: fmi2_plant.fmu.doStep(0.0, h), f"fmi2DoStep: {too_many(re.escape(f'{h:g}'), count)}")
    assert q2(fmi2_plant) == before


@pytest.mark.parametrize("h, count", [(1e12, r"1e\+15"), (1e16, r"1e\+19")])
def test_fmi3_a_step_of_too_many_sub_steps_is_refused_before_integrating(fmi3_plant, h, count):
    start3(fmi3_plant)
    before = q3(fmi3_plant)
    fmi3_plant.refused(lambda: fmi3_plant.fmu.doStep(0.0, h), f"fmi3DoStep: {too_many(re.escape(f'{h:g}'), count)}")
    assert q3(fmi3_plant) == before


# -- a state that is no longer finite -------------------------------------------------------

NON_FINITE = (r"DoStep: the step from t = 0 s over 0.001 s makes q\[1\] = nan, not a finite number: q and qd keep "
              r"their values at t = 0 s")


def test_fmi2_a_step_to_a_non_finite_state_is_an_error_that_keeps_the_state_before(fmi2_plant):
    start2(fmi2_plant)
    before = q2(fmi2_plant)
    saved = fmi2_plant.fmu.getFMUstate()
    fmi2_plant.fmu.setReal([fmi2_plant.vr["tau[1]"]], [1e200])  # finite, but the arm's state overflows
    fmi2_plant.refused(lambda: fmi2_plant.fmu.doStep(0.0, H), NON_FINITE + AFTER_ERROR_2)
    assert q2(fmi2_plant) == before and all(math.isfinite(v) for v in before)
    fmi2_plant.refused(lambda: fmi2_plant.fmu.doStep(0.0, H), f"fmi2DoStep {ERROR_STATE}")
    # Restoring the saved state leaves the error state, as the message says.
    fmi2_plant.fmu.setFMUstate(saved)
    fmi2_plant.fmu.freeFMUstate(saved)
    fmi2_plant.fmu.doStep(0.0, H)
    assert all(math.isfinite(v) for v in q2(fmi2_plant))


def test_fmi3_a_step_to_a_non_finite_state_is_an_error_that_keeps_the_state_before(fmi3_plant):
    start3(fmi3_plant)
    before = q3(fmi3_plant)
    fmi3_plant.set("tau", [1e200, 0.0, 0.0])
    fmi3_plant.refused(lambda: fmi3_plant.fmu.doStep(0.0, H), NON_FINITE + AFTER_ERROR_3)
    assert q3(fmi3_plant) == before


# The controller's integral: a finite error of 1e308 m held 1 s twice sums past the largest double.
# With Kp[1] = Kd[1] = 0 and Ki[1] = 1 N/(m.s), F[1] is the integral itself.
INTEGRAL_AXIS_1 = {"Kp": [0.0, 200.0, 31.0], "Ki": [1.0, 100.0, 14.5], "Kd": [0.0, 4.0, 1.85]}
INTEGRAL_OVERFLOW = (r"DoStep: the step from t = 1 s over 1 s makes integral\[1\] = inf, not a finite number: the "
                     r"integral keeps its value at t = 1 s")


@pytest.fixture
def fmi2_controller(flavour_fmus):
    controller = Probe(flavour_fmus["controller"], "instantiated")
    yield controller
    controller.close()


@pytest.fixture
def fmi3_controller(fmi3_fmus):
    controller = Block3(fmi3_fmus["controller"])
    yield controller
    controller.close()


def test_fmi2_a_step_to_a_non_finite_integral_is_an_error_that_keeps_the_integral(fmi2_controller):
    c, force = fmi2_controller, fmi2_controller.vr["F[1]"]
    for name, values in INTEGRAL_AXIS_1.items():
        c.fmu.setReal([c.vr[f"{name}[{i}]"] for i in (1, 2, 3)], values)
    start2(c)
    c.fmu.setReal([c.vr["p[1]"]], [-1e308])
    c.fmu.doStep(0.0, 1.0)
    assert c.fmu.getReal([force]) == [1e308]
    c.refused(lambda: c.fmu.doStep(1.0, 1.0), INTEGRAL_OVERFLOW + AFTER_ERROR_2)
    assert c.fmu.getReal([force]) == [1e308]
    c.refused(lambda: c.fmu.doStep(1.0, 1.0), f"fmi2DoStep {ERROR_STATE}")


def test_fmi3_a_step_to_a_non_finite_integral_is_an_error_that_keeps_the_integral(fmi3_controller):
    c = fmi3_controller
    c.start(INTEGRAL_AXIS_1)
    c.set("p", [-1e308, 0.0, 0.0])
    c.fmu.doStep(0.0, 1.0)
    assert c.get("F")[0] == 1e308
    c.refused(lambda: c.fmu.doStep(1.0, 1.0), INTEGRAL_OVERFLOW + AFTER_ERROR_3)
    assert c.get("F")[0] == 1e308
