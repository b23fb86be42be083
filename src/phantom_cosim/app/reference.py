"""The closed loop without FMUs: the same pure model code in one Python loop, and a
continuous-time scipy integration of the same loop, both set up from an .ssp's parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..master.parameters import parameter_values, parameter_vector
from ..master.ssp import System
from ..model import CartesianPidLaw, LinePath, PhantomRobot, integrate_held_torque
from .roles import role_component, roles_of
from .task_parameters import robot_parameters, waypoint_table


@dataclass
class LoopSetup:
    """The blocks of the loop built from the parameter values an .ssp run would use."""

    path: LinePath
    controller_robot: PhantomRobot
    gains: tuple[np.ndarray, np.ndarray, np.ndarray]
    gravity_compensation: bool
    plant_robot: PhantomRobot
    q_start: np.ndarray
    qd_start: np.ndarray
    max_substep: float

    @classmethod
    def from_system(cls, system: System, values: dict[str, dict[str, object]]) -> "LoopSetup":
        everything = parameter_values(system, values)
        planner, controller, plant = (everything[role_component(roles_of(system), role)]
                                      for role in ("planner", "controller", "plant"))

        return cls(
            path=LinePath(waypoint_table(planner), planner["speed"]),
            controller_robot=PhantomRobot(robot_parameters(controller)),
            gains=tuple(parameter_vector(controller, gain) for gain in ("Kp", "Ki", "Kd")),
            gravity_compensation=bool(controller["gravity_compensation"]),
            plant_robot=PhantomRobot(robot_parameters(plant)),
            q_start=parameter_vector(plant, "q_start"),
            qd_start=parameter_vector(plant, "qd_start"),
            max_substep=plant["max_substep"],
        )

    def controller(self) -> CartesianPidLaw:
        return CartesianPidLaw(self.controller_robot, *self.gains, self.gravity_compensation)


def simulate_in_process(setup: LoopSetup, times: np.ndarray, on_step=None) -> dict[str, np.ndarray]:
    """The sampled-data loop of the master, step for step, in plain Python.

    ``on_step``, when given, is called after every step (the benchmark times steps with it).
    """
    law = setup.controller()
    plant = setup.plant_robot
    q, qd = setup.q_start.copy(), setup.qd_start.copy()
    start = times[0]
    rows = {name: np.empty((len(times), 3)) for name in ("p_ref", "v_ref", "p", "q", "qd", "F", "tau")}
    for k, t in enumerate(times):
        reference = setup.path.sample(t - start)
        p = plant.fkine(q)
        force, tau = law.outputs(reference.p, reference.v, p, q, qd)
        for name, value in (("p_ref", reference.p), ("v_ref", reference.v), ("p", p), ("q", q),
                            ("qd", qd), ("F", force), ("tau", tau)):
            rows[name][k] = value
        if k + 1 == len(times):
            break
        h = times[k + 1] - t
        law.advance(reference.p, p, h)
        q, qd = integrate_held_torque(plant, q, qd, tau, h, setup.max_substep)
        if on_step is not None:
            on_step()
    return rows


def simulate_continuous(setup: LoopSetup, times: np.ndarray, rtol: float = 1e-10,
                        atol: float = 1e-12) -> dict[str, np.ndarray]:
    """The same loop in continuous time (no sampling, no hold), by DOP853 at a tight tolerance.

    The integration restarts at each segment switch, where the reference velocity jumps.
    """
    from scipy.integrate import solve_ivp

    law = setup.controller()
    plant = setup.plant_robot
    start = times[0]

    def rhs(t, x):
        # The integral is part of the state here; the law reads it from its attribute.
        q, qd, law.integral = x[:3], x[3:6], x[6:]
        reference = setup.path.sample(t - start)
        p = plant.fkine(q)
        _, tau = law.outputs(reference.p, reference.v, p, q, qd)
        return np.concatenate([qd, plant.accel(q, qd, tau), reference.p - p])

    breaks = [t for t in start + setup.path.switch_times if times[0] < t < times[-1]]
    edges = [times[0]] + breaks + [times[-1]]
    x = np.concatenate([setup.q_start, setup.qd_start, np.zeros(3)])
    states = np.empty((len(times), 9))
    for a, b in zip(edges[:-1], edges[1:]):
        inside = (times >= a) & (times <= b)
        solution = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=rtol, atol=atol,
                             t_eval=times[inside])
        states[inside] = solution.y.T
        x = solution.y[:, -1]
    q = states[:, :3]
    return {
        "q": q,
        "qd": states[:, 3:6],
        "p": plant.fkine(q),
        "p_ref": np.array([setup.path.sample(t - start).p for t in times]),
    }



def held_torque_reference(robot: PhantomRobot, q_start, qd_start, torques: np.ndarray, h: float,
                          rtol: float = 1e-12, atol: float = 1e-13) -> np.ndarray:
    """States (q, qd) at each communication point under torques[k] held over step k, by DOP853.

    It solves M(q) qdd = tau - C qd - N with numpy's linear solver, not the closed-form
    forward dynamics the plant uses, so the two share only the model matrices.
    """
    from scipy.integrate import solve_ivp

    x = np.concatenate([q_start, qd_start]).astype(float)
    states = [x]
    for k, tau in enumerate(torques):
        def rhs(t, x, tau=tau):
            q, qd = x[:3], x[3:]
            qdd = np.linalg.solve(robot.inertia(q), tau - robot.coriolis(q, qd) @ qd - robot.gravload(q))
            return np.concatenate([qd, qdd])

        x = solve_ivp(rhs, (k * h, (k + 1) * h), x, method="DOP853", rtol=rtol, atol=atol).y[:, -1]
        states.append(x)
    return np.array(states)
