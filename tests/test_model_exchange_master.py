"""The master running Model Exchange FMUs: it integrates their states between communication points
(CVode) and handles their events. Checked against closed-form solutions: the exponential decay of
the hand-written fixtures me_only2 and me_only3 (FMI 2.0 and 3.0), and the bouncing, kicked ball
of ball2 and ball3 (FMI 2.0 and 3.0), whose bounce and kick times and states between them follow
from the parabolas of free fall (a quadratic's root per bounce)."""

import json
import math
import subprocess

import numpy as np
import pytest

from helpers import COMMAND
from phantom_cosim.master.execution import Execution
from phantom_cosim.master.model_exchange import new_instance
from phantom_cosim.master.run import simulate
from phantom_cosim.master.ssp import SystemDescriptionError, load_system
from test_foreign_fmus import parameter, write_ssp

G, RESTITUTION, KICK_TIME, KICK = 9.81, 0.7, 0.8125, 2.0  # the balls' start values


def ball_events(stop: float, h: float = 1.0, v: float = 0.0, accelerations=((0.0, 0.0),), e: float = RESTITUTION,
                kick_time: float = KICK_TIME):
    """The balls' motion in closed form: the pieces [(start time, h, v, acceleration)] of its
    trajectory up to ``stop`` and its events [(time, "bounce" or "kick")]. ``accelerations`` lists
    (from time, input a) on the communication grid; gravity pulls with G - a."""
    pieces, events, t, kicked = [], [], 0.0, False
    changes = sorted(accelerations)
    while t < stop:
        a = [value for since, value in changes if since <= t][-1]
        acceleration = a - G
        pieces.append((t, h, v, acceleration))
        # The floor: h + v s + acceleration s^2 / 2 = 0 at the root s > 0 (from the floor moving up: the non-zero one).
        s_floor = (-v - math.sqrt(v * v - 2 * acceleration * h)) / acceleration
        candidates = [(t + s_floor, "bounce")]
        if not kicked:
            candidates.append((kick_time, "kick"))
        candidates += [(since, "input") for since, _ in changes if since > t]
        when, kind = min(candidates)
        when = min(when, stop)
        s = when - t
        h, v, t = h + v * s + acceleration * s * s / 2, v + acceleration * s, when
        if t >= stop:
            break
        if kind == "bounce":
            h, v = 0.0, -e * v
        elif kind == "kick":
            v, kicked = v + KICK, True
        if kind != "input":
            events.append((t, kind))
    return pieces, events


def ball_state(pieces, t: float) -> tuple[float, float]:
    """h and v at t (after any event at t) from the pieces of ball_events."""
    start, h, v, acceleration = [piece for piece in pieces if piece[0] <= t][-1]
    s = t - start
    return h + v * s + acceleration * s * s / 2, v + acceleration * s


@pytest.fixture(scope="module", params=["ball2", "ball3"])
def ball(request):
    """The name of the ball fixture: ball2 (FMI 2.0), ball3 (FMI 3.0)."""
    return request.param


@pytest.fixture(scope="module")
def ball_ssp(foreign, ball, tmp_path_factory):
    return write_ssp(tmp_path_factory.mktemp(ball) / "ball.ssp", {"ball": foreign[ball]}, stop_time=2.0, step=0.01)


# -- the exponential decay of me_only2 and me_only3 -------------------------------------------

@pytest.mark.parametrize("name", ["me_only2", "me_only3"])
@pytest.mark.parametrize("tolerance", [1e-5, 1e-9])
def test_a_model_exchange_only_fmu_follows_its_exponential_decay(foreign, tmp_path, name, tolerance):
    """x' = -k x, x(0) = 1: x(t) = exp(-k t) at every communication point, within a small multiple
    of the relative tolerance the SSD's annotation gives (CVode's global error is of its order)."""
    k = 2.5
    ssp = write_ssp(tmp_path / "decay.ssp", {"x": foreign[name]}, step=0.01, model_exchange={"x": tolerance},
                    bindings={"x": parameter("k", '<ssv:Real value="2.5"/>')})
    result = simulate(ssp)
    t = result["time"]
    assert len(t) == 101 and t[-1] == pytest.approx(1.0)
    error = np.max(np.abs(result["x.x"] - np.exp(-k * t)))
    assert error < 20 * tolerance, f"max |x - exp(-k t)| = {error:.3g} at tolerance {tolerance:g}"
    assert error > 0.0  # an integration, not the closed form


def test_the_tolerance_of_the_command_line_goes_over_the_annotations(foreign, tmp_path):
    ssp = write_ssp(tmp_path / "decay.ssp", {"x": foreign["me_only2"]}, step=0.01, model_exchange={"x": 1e-4})
    errors = {}
    for tolerance in (None, 1e-10):
        with load_system(ssp, tolerance=tolerance) as system:
            assert system.components["x"].tolerance == (1e-4 if tolerance is None else tolerance)
            result = simulate(ssp) if tolerance is None else _run(system, 1.0)
        errors[tolerance] = np.max(np.abs(result["x.x"] - np.exp(-result["time"])))
    assert errors[1e-10] < 1e-4 * errors[None]


def _run(system, stop):
    from phantom_cosim.master.parameters import resolve_parameters
    from phantom_cosim.master.run import run_system

    return run_system(system, resolve_parameters(system, None), stop_time=stop)


# -- the bouncing, kicked ball (ball2, ball3): a state event and a time event -----------------

def test_the_ball_bounces_and_is_kicked_at_the_times_of_its_parabolas(ball_ssp):
    """At every communication point h, v and the bounce count are the closed-form ones; the kick
    (0.8125 s) falls between points (0.81, 0.82) and the bounces wherever the parabolas meet the
    floor. At rtol 1e-8 (the ball's DefaultExperiment) h and v agree within 1e-6."""
    result = simulate(ball_ssp)
    pieces, events = ball_events(2.0)
    kinds = [kind for _, kind in events]
    assert kinds == ["bounce", "kick", "bounce", "bounce"]
    t = result["time"]
    expected = np.array([ball_state(pieces, time) for time in t])
    assert np.max(np.abs(result["ball.h"] - expected[:, 0])) < 1e-6
    assert np.max(np.abs(result["ball.v"] - expected[:, 1])) < 1e-6
    bounces = np.array([sum(1 for when, kind in events if kind == "bounce" and when <= time) for time in t])
    assert list(result["ball.bounces"]) == list(bounces)


def test_each_event_happens_at_its_time_to_a_microsecond(ball_ssp):
    """Stepping to just before and just after each event (shorter steps than the grid's): the
    bounce count changes, and v jumps, between the two."""
    _, events = ball_events(2.0)
    with Execution.from_ssp(ball_ssp) as execution:
        execution.initialize()
        for when, kind in events:
            execution.simulate_until(when - 1e-6)
            before = execution.get("ball.bounces"), execution.get("ball.v")
            execution.simulate_until(when + 1e-6)
            after = execution.get("ball.bounces"), execution.get("ball.v")
            if kind == "bounce":
                assert after[0] == before[0] + 1 and before[1] < 0 < after[1], (when, before, after)
            else:
                assert after[0] == before[0] and after[1] - before[1] == pytest.approx(KICK, abs=1e-4)


def test_a_step_event_is_handled_where_the_integration_stops(foreign, ball, tmp_path):
    """With announced = 0 the ball does not announce its kick as a time event: the first completed
    integrator step at or after 0.8125 s asks for an event. The master's integration stops at the
    communication points (and at events), so the kick lands at 0.82 s, and the trajectory is the
    closed-form one with the kick there."""
    ssp = write_ssp(tmp_path / "step_event.ssp", {"ball": foreign[ball]}, stop_time=2.0, step=0.01,
                    bindings={"ball": parameter("announced", '<ssv:Integer value="0"/>')})
    result = simulate(ssp)
    pieces, events = ball_events(2.0, kick_time=0.82)
    assert [kind for _, kind in events] == ["bounce", "kick", "bounce", "bounce"]
    expected = np.array([ball_state(pieces, time) for time in result["time"]])
    assert np.max(np.abs(result["ball.h"] - expected[:, 0])) < 1e-6
    assert np.max(np.abs(result["ball.v"] - expected[:, 1])) < 1e-6


def test_an_input_held_between_steps_and_a_tunable_parameter_take_effect_from_their_point(ball_ssp):
    """The input a set to 4 m/s^2 at t = 0.5 s (held over the following steps) lessens gravity
    from there; the restitution e set to 0.5 at t = 1.2 s governs the bounces after it."""
    with Execution.from_ssp(ball_ssp) as execution:
        execution.initialize()
        execution.simulate_until(0.5)
        execution.set("ball.a", 4.0)
        execution.simulate_until(1.2)
        pieces, _ = ball_events(1.2, accelerations=((0.0, 0.0), (0.5, 4.0)))
        h, v = ball_state(pieces, 1.2)
        assert execution.get("ball.h") == pytest.approx(h, abs=1e-6)
        assert execution.get("ball.v") == pytest.approx(v, abs=1e-6)
        execution.set("ball.e", 0.5)
        execution.simulate_until(2.0)
        rest, events = ball_events(0.8, h=h, v=v, accelerations=((0.0, 4.0),), e=0.5)
        assert [kind for _, kind in events] == ["bounce"]
        h_end, v_end = ball_state(rest, 0.8)
        assert execution.get("ball.h") == pytest.approx(h_end, abs=1e-6)
        assert execution.get("ball.v") == pytest.approx(v_end, abs=1e-6)


def test_the_run_command_takes_a_model_exchange_only_fmu_for_a_component(foreign, ball, ball_ssp, tmp_path):
    """`run --fmu` (its FMUs in a child process) with the ball standing in for itself: the results
    are those of the run in this process, and metrics.json says how it was integrated."""
    out = tmp_path / "out"
    completed = subprocess.run(COMMAND + ["run", "--ssp", str(ball_ssp), "--fmu", f"ball={foreign[ball]}",
                                          "--tolerance", "1e-9", "--out", str(out)], capture_output=True, text=True)
    assert completed.returncode == 0, completed.stderr
    assert json.loads((out / "metrics.json").read_text())["model_exchange"] == {"ball": 1e-9}
    rows = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
    with load_system(ball_ssp, tolerance=1e-9) as system:
        here = _run(system, 2.0)
    assert np.array_equal(rows["ballh"], here["ball.h"]) and np.array_equal(rows["ballbounces"], here["ball.bounces"])


# -- the state ----------------------------------------------------------------------------------

def test_a_saved_state_continues_as_the_run_did_and_so_does_a_serialized_one(ball_ssp):
    """Saved at 0.8 s (a bounce behind, the kick ahead), stepped on to 1.6 s, restored: the same
    values bit for bit, in the same instance and in a fresh one from the serialized state."""
    with load_system(ball_ssp) as system:
        component = system.components["ball"]

        def onwards(instance) -> list:
            for k in range(80, 160):
                instance.step(k * 0.01, 0.01)
            return [instance.get(component.variables[name]) for name in ("h", "v", "bounces")]
        instance, fresh = new_instance(component), new_instance(component)
        try:
            instance.initialize(0.0, {})
            fresh.initialize(0.0, {})
            for k in range(80):
                instance.step(k * 0.01, 0.01)
            saved = instance.get_state()
            data = instance.serialize_state(saved)
            first = onwards(instance)
            instance.set_state(saved)
            again = onwards(instance)
            fresh.set_state(fresh.deserialize_state(data))
            elsewhere = onwards(fresh)
            instance.free_state(saved)
        finally:
            instance.close()
            fresh.close()
    assert first == again == elsewhere
    assert first[2] == 2  # one bounce before the kick (0.8125 s), one after


def test_a_state_the_fmu_cannot_save_is_refused_naming_the_component(foreign, tmp_path):
    with load_system(write_ssp(tmp_path / "x.ssp", {"x": foreign["me_only2"]}, step=0.01)) as system:
        instance = new_instance(system.components["x"])
        try:
            instance.initialize(0.0, {})
            with pytest.raises(Exception, match="x: its FMU's <ModelExchange> does not declare canGetAndSetFMUstate"):
                instance.get_state()
        finally:
            instance.close()


# -- how a system asks for Model Exchange, and the refusals -------------------------------------

def test_asking_for_model_exchange_from_a_co_simulation_only_fmu_names_the_component(foreign, tmp_path):
    ssp = write_ssp(tmp_path / "cs.ssp", {"src": foreign["types2"]})
    with pytest.raises(SystemDescriptionError, match=r"component src: --model-exchange asks to run it as Model "
                                                     r"Exchange, and its FMU src.fmu offers only Co-Simulation"):
        load_system(ssp, model_exchange=["src"])
    annotated = write_ssp(tmp_path / "annotated.ssp", {"src": foreign["types2"]}, model_exchange={"src": None})
    with pytest.raises(SystemDescriptionError, match=r"component src: the SSD's ModelExchange annotation asks"):
        load_system(annotated)
    with pytest.raises(SystemDescriptionError, match=r"no component plant to run as Model Exchange \(components: "
                                                     r"src\)"):
        load_system(ssp, model_exchange=["plant"])
    bad = write_ssp(tmp_path / "bad.ssp", {"x": foreign["me_only2"]}, model_exchange={"x": 2.0})
    with pytest.raises(SystemDescriptionError, match=r"component x: Model Exchange tolerance 2.0 must be a "
                                                     r"relative tolerance in \(0, 1\)"):
        load_system(bad)
    plain = write_ssp(tmp_path / "x.ssp", {"x": foreign["me_only2"]}, step=0.01)
    with pytest.raises(SystemDescriptionError, match=r"component x: Model Exchange tolerance 0.0 must be"):
        load_system(plain, tolerance=0.0)


def test_the_cli_refuses_model_exchange_of_a_co_simulation_only_fmu(foreign, tmp_path):
    ssp = write_ssp(tmp_path / "cs.ssp", {"src": foreign["types2"]})
    completed = subprocess.run(COMMAND + ["run", "--ssp", str(ssp), "--model-exchange", "src", "--out",
                                          str(tmp_path / "out")], capture_output=True, text=True)
    assert completed.returncode == 1
    assert "component src: --model-exchange asks to run it as Model Exchange" in completed.stderr


def test_a_non_finite_input_is_refused_before_it_reaches_the_integration(ball_ssp):
    with Execution.from_ssp(ball_ssp) as execution:
        execution.initialize()
        execution.simulate_until(0.1)
        with pytest.raises(Exception, match=r"ball.a = nan is not finite"):
            execution.set("ball.a", math.nan)


@pytest.mark.parametrize("decay, ball", [("me_only2", "ball2"), ("me_only3", "ball3")])
def test_a_connected_input_is_held_over_each_step(foreign, tmp_path, decay, ball):
    """The decay's x = exp(-t) drives the ball's input a: both integrated by the master, a set at
    each point and held over the step. The ball then falls with the piecewise constant
    acceleration exp(-t_k) - G over [t_k, t_k + h], in closed form parabola by parabola."""
    connectors = {"x": [("x", "output", "<ssc:Real/>")], "ball": [("a", "input", "<ssc:Real/>")]}
    ssp = write_ssp(tmp_path / "driven.ssp", {"x": foreign[decay], "ball": foreign[ball]}, connectors,
                    [("x", "x", "ball", "a")], stop_time=1.0, step=0.01, model_exchange={"x": 1e-10, "ball": 1e-10})
    result = simulate(ssp)
    t = result["time"]
    drive = [(k * 0.01, math.exp(-k * 0.01)) for k in range(100)]
    pieces, events = ball_events(1.0, accelerations=drive)
    assert [kind for _, kind in events] == ["bounce", "kick"]
    expected = np.array([ball_state(pieces, time) for time in t])
    assert np.max(np.abs(result["ball.h"] - expected[:, 0])) < 1e-6
    assert np.max(np.abs(result["ball.v"] - expected[:, 1])) < 1e-6
    # Held, not followed: the same run with a constant exp(-t_0) = 1 would be off by about 1e-3 m.
    constant, _ = ball_events(1.0, accelerations=((0.0, 1.0),))
    assert abs(result["ball.h"][-1] - ball_state(constant, 1.0)[0]) > 1e-3


def test_a_discrete_input_is_set_in_event_mode_at_the_point_after_its_source_changed(foreign, ball, tmp_path):
    """Ball a's bounce count drives ball b's discrete input frozen: a bounces at 0.4515 s, the
    master sees it at the point 0.46 s and sets b.frozen there, in Event Mode (the fixture refuses
    it in Continuous-Time Mode, as FMI says). From 0.46 s b stands still where it was, its own
    bounce behind it; the kick at 0.8125 s still changes its velocity. (A discrete input makes b's
    integration start again at every point, so it runs at rtol 1e-10 for the 1e-6 bound.)"""
    connectors = {"a": [("bounces", "output", "<ssc:Integer/>")], "b": [("frozen", "input", "<ssc:Integer/>")]}
    ssp = write_ssp(tmp_path / "frozen.ssp", {"a": foreign[ball], "b": foreign[ball]}, connectors,
                    [("a", "bounces", "b", "frozen")], stop_time=1.0, step=0.01, model_exchange={"b": 1e-10})
    result = simulate(ssp)
    t = result["time"]
    pieces, _ = ball_events(1.0)
    frozen_at = int(np.flatnonzero(np.isclose(t, 0.46))[0])
    h, v = ball_state(pieces, 0.46)
    assert result["b.h"][frozen_at] == pytest.approx(h, abs=1e-6)
    assert np.all(result["b.h"][frozen_at:] == result["b.h"][frozen_at])
    kicked = t > KICK_TIME
    assert np.all(result["b.v"][frozen_at:][~kicked[frozen_at:]] == result["b.v"][frozen_at])
    assert np.allclose(result["b.v"][kicked], v + KICK, atol=1e-6)
    assert list(result["b.bounces"][t > 0.46]) == [1] * int(np.sum(t > 0.46))
    before = t < 0.46
    expected = np.array([ball_state(pieces, time) for time in t[before]])
    assert np.max(np.abs(result["b.h"][before] - expected[:, 0])) < 1e-6
