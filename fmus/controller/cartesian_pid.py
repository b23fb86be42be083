"""FMU `CartesianPid`: per-axis Cartesian PID on the tip error, force mapped by J^T."""

import numpy as np
from pythonfmu import DefaultExperiment

from phantom_cosim.model import (
    DEFAULT_START_TIME,
    DEFAULT_STEP,
    DEFAULT_STOP_TIME,
    REPORT_KD,
    REPORT_KI,
    REPORT_KP,
    ROBOT_PARAMETERS,
    PhantomRobot,
    RobotParameters,
    allowed_range,
    pid,
)
from phantom_cosim.runtime import INPUT, OUTPUT, PARAMETER, BlockSlave

# The constants that J(q) and N(q) depend on.
CONTROLLER_ROBOT_PARAMETERS = ("l1", "l2", "l3", "l5", "l6", "ma", "mc", "mbe", "mdf", "g")


class CartesianPid(BlockSlave):
    """F = Kp e + Ki int(e) + Kd de/dt, e = p_ref - p; tau = J(q)^T F [+ N(q)].

    Outputs follow the inputs within the same instant (direct feedthrough); the integral
    advances in do_step by the error held over the step.
    """

    description = ("Cartesian PID trajectory-tracking controller of the PHANToM, with the "
                   "report's gains as defaults and optional gravity feed-forward")
    direct_feedthrough = True
    default_experiment = DefaultExperiment(start_time=DEFAULT_START_TIME, stop_time=DEFAULT_STOP_TIME,
                                           step_size=DEFAULT_STEP)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.p_ref = np.zeros(3)
        self.v_ref = np.zeros(3)
        self.p = np.zeros(3)
        self.q = np.zeros(3)
        self.qd = np.zeros(3)
        self.F = np.zeros(3)
        self.tau = np.zeros(3)
        self.Kp = np.array(REPORT_KP)
        self.Ki = np.array(REPORT_KI)
        self.Kd = np.array(REPORT_KD)
        self.gravity_compensation = False
        self.law = None
        self.add_real_vector("p_ref", INPUT, "desired tip position", "m")
        self.add_real_vector("v_ref", INPUT, "desired tip velocity", "m/s")
        self.add_real_vector("p", INPUT, "measured tip position", "m")
        self.add_real_vector("q", INPUT, "measured joint angle", "rad")
        self.add_real_vector("qd", INPUT, "measured joint velocity", "rad/s")
        self.add_real_vector("F", OUTPUT, "PID force on the tip", "N")
        self.add_real_vector("tau", OUTPUT, "joint torque command", "N.m")
        # Tunable: a master may retune between steps (the integral keeps its value).
        self.add_real_vector("Kp", PARAMETER, "proportional gain per axis", "N/m", minimum=0.0, tunable=True)
        self.add_real_vector("Ki", PARAMETER, "integral gain per axis", "N/(m.s)", minimum=0.0, tunable=True)
        self.add_real_vector("Kd", PARAMETER, "derivative gain per axis", "N.s/m", minimum=0.0, tunable=True)
        self.add_boolean("gravity_compensation", PARAMETER, "add the gravity feed-forward N(q) to tau")
        for name in CONTROLLER_ROBOT_PARAMETERS:
            default, unit, description = ROBOT_PARAMETERS[name]
            setattr(self, name, default)
            self.add_real(name, PARAMETER, description, unit, *allowed_range(name)[:2])

    def refresh_outputs(self):
        self.F[:], self.tau[:] = self.law.outputs(self.p_ref, self.v_ref, self.p, self.q, self.qd)
        self.outputs_stale[0] = 0

    def initial_outputs(self):
        robot = PhantomRobot(RobotParameters(**{name: getattr(self, name) for name in CONTROLLER_ROBOT_PARAMETERS})
                             .validated(self.instance_name))
        # The law holds the gain arrays themselves: a gain set between steps, or restored with
        # an FMU state, is the one the next output uses.
        self.law = pid.CartesianPidLaw(robot, self.Kp, self.Ki, self.Kd, self.gravity_compensation)
        self.outputs_stale[0] = 1

    def do_step(self, current_time, step_size):
        bad = self.non_finite_input()
        if bad is not None:
            return self.discard(f"input {bad} at t = {current_time:.6g} s is not finite")
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below, named
            integral = pid.advanced_integral(self.law.integral, self.p_ref, self.p, step_size)
        self.refuse_non_finite_state(current_time, step_size, "the integral keeps its value", integral=integral)
        self.law.integral = integral
        self.outputs_stale[0] = 1
        return True

    # Before step mode there is no integral: the law is made anew from the parameters at each
    # read and at the start, so a state saved then has none and restoring one drops the law.
    def internal_state(self):
        return {"integral": self.law.integral.tolist() if self.step_mode else None}

    def restore_internal_state(self, state):
        if self.step_mode:
            self.law.integral = np.array(state["integral"], dtype=float)
        else:
            self.law = None
        self.outputs_stale[0] = 1
