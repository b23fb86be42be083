"""FMU `PhantomPlant`: the PHANToM arm, torque in, joint state and tip position out."""

import math

import numpy as np
from pythonfmu import DefaultExperiment

from phantom_cosim.model import (
    CONTINUOUS_TORQUE,
    DEFAULT_START_TIME,
    DEFAULT_STEP,
    DEFAULT_STOP_TIME,
    DEFAULT_WAYPOINTS,
    MIN_SUBSTEP,
    ROBOT_PARAMETERS,
    JointLimits,
    PhantomRobot,
    RobotParameters,
    TooManySubsteps,
    allowed_range,
    check_value,
    integrate_held_torque,
)
from phantom_cosim.runtime import INPUT, OUTPUT, PARAMETER, BlockSlave, Refusal


class PhantomPlant(BlockSlave):
    """Integrates tau = M(q) qdd + C(q, qd) qd + N(q) over each communication step.

    Leaving the joint limits or the actuator torque limits is logged as a warning (once per
    excursion); with saturate_torque the applied torque is clipped to +-tau_max.
    """

    description = ("PHANToM Premium 1.5 arm dynamics (Cavusoglu et al. 2002); the input "
                   "torque is held over each communication step and integrated by RK4 sub-steps")
    # The .ssp's experiment: a tool that takes any of the three FMUs' gets the same run.
    default_experiment = DefaultExperiment(start_time=DEFAULT_START_TIME, stop_time=DEFAULT_STOP_TIME,
                                           step_size=DEFAULT_STEP)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        limits = JointLimits()
        self.tau = np.zeros(3)
        self.q = np.zeros(3)
        self.qd = np.zeros(3)
        self.p = np.zeros(3)
        # At rest on the default task's first waypoint: the three FMUs with their defaults
        # form the default loop.
        self.q_start = PhantomRobot().ikine(DEFAULT_WAYPOINTS[0])
        self.qd_start = np.zeros(3)
        self.max_substep = 1e-3
        self.q_min = np.array(limits.q_min)
        self.q_max = np.array(limits.q_max)
        self.q3_minus_q2_min = limits.q3_minus_q2_min
        self.q3_minus_q2_max = limits.q3_minus_q2_max
        self.tau_max = np.array(CONTINUOUS_TORQUE)
        self.saturate_torque = False
        self.add_real_vector("tau", INPUT, "joint torque command", "N.m")
        self.add_real_vector("q", OUTPUT, "joint angle", "rad")
        self.add_real_vector("qd", OUTPUT, "joint velocity", "rad/s")
        self.add_real_vector("p", OUTPUT, "tip position in the report's frame", "m")
        self.add_real_vector("q_start", PARAMETER, "joint angle at the start time", "rad",
                             minimum=-math.pi, maximum=math.pi)
        self.add_real_vector("qd_start", PARAMETER, "joint velocity at the start time", "rad/s")
        self.add_real("max_substep", PARAMETER, "longest RK4 sub-step inside a communication step",
                      "s", minimum=MIN_SUBSTEP)
        self.add_real_vector("q_min", PARAMETER, "lower joint limit", "rad", minimum=-math.pi, maximum=math.pi)
        self.add_real_vector("q_max", PARAMETER, "upper joint limit", "rad", minimum=-math.pi, maximum=math.pi)
        self.add_real("q3_minus_q2_min", PARAMETER, "lower limit of the parallelogram angle q3 - q2",
                      "rad", minimum=-math.pi, maximum=math.pi)
        self.add_real("q3_minus_q2_max", PARAMETER, "upper limit of the parallelogram angle q3 - q2",
                      "rad", minimum=-math.pi, maximum=math.pi)
        self.add_real_vector("tau_max", PARAMETER, "actuator torque limit (continuous)", "N.m", minimum=0.0)
        self.add_boolean("saturate_torque", PARAMETER, "clip the applied torque to +-tau_max")
        for name, (default, unit, description) in ROBOT_PARAMETERS.items():
            setattr(self, name, default)
            self.add_real(name, PARAMETER, description, unit, *allowed_range(name)[:2])
        self.robot = None
        self.limits = None
        self._torque_limits = []
        self.outside_joint_limits = False
        self.over_torque = [False, False, False]

    def initial_outputs(self):
        self.q = np.array(self.q_start, dtype=float)
        self.qd = np.array(self.qd_start, dtype=float)
        self.p = PhantomRobot(RobotParameters(l1=self.l1, l2=self.l2)).fkine(self.q)

    def start(self):
        params = RobotParameters(**{name: getattr(self, name) for name in ROBOT_PARAMETERS}).validated(
            self.instance_name)
        check_value(self.instance_name, "max_substep", self.max_substep, MIN_SUBSTEP, math.inf, unit="s")
        for name in ("q_start", "qd_start", "q_min", "q_max"):
            for i, value in enumerate(getattr(self, name)):
                check_value(self.instance_name, f"{name}[{i + 1}]", value, -math.inf, math.inf)
        for i in range(3):
            check_value(self.instance_name, f"tau_max[{i + 1}]", self.tau_max[i], 0.0, math.inf,
                        lower_inclusive=False, unit="N.m")
            check_value(self.instance_name, f"q_max[{i + 1}]", self.q_max[i], self.q_min[i], math.inf,
                        lower_inclusive=False, unit="rad")
        check_value(self.instance_name, "q3_minus_q2_max", self.q3_minus_q2_max, self.q3_minus_q2_min,
                    math.inf, lower_inclusive=False, unit="rad")
        self._torque_limits = self.tau_max.tolist()
        self.robot = PhantomRobot(params)
        self.robot.check_positive_definite(self.instance_name)
        self.limits = JointLimits(tuple(self.q_min), tuple(self.q_max), self.q3_minus_q2_min,
                                  self.q3_minus_q2_max)
        self.initial_outputs()
        self._check_joint_limits(0.0)

    def do_step(self, current_time, step_size):
        bad = self.non_finite_input()
        if bad is not None:
            return self.discard(f"input {bad} at t = {current_time:.6g} s is not finite")
        tau = self.tau
        for i, (value, limit) in enumerate(zip(tau.tolist(), self._torque_limits)):
            over = abs(value) > limit
            if over and not self.over_torque[i]:
                self.warn(f"torque tau[{i + 1}] = {value:.4g} N.m at t = {current_time:.6g} s exceeds the "
                          f"actuator limit {limit:.4g} N.m" + (" (clipped)" if self.saturate_torque else ""))
            self.over_torque[i] = over
        if self.saturate_torque:
            tau = np.clip(tau, -self.tau_max, self.tau_max)
        try:
            q, qd = integrate_held_torque(self.robot, self.q, self.qd, tau, step_size, self.max_substep)
        except TooManySubsteps as error:
            raise Refusal(str(error)) from None
        self.refuse_non_finite_state(current_time, step_size, "q and qd keep their values", q=q, qd=qd)
        self.q[:], self.qd[:] = q, qd
        self.p[:] = self.robot.fkine(self.q)
        self._check_joint_limits(current_time + step_size)
        return True

    def _check_joint_limits(self, time):
        violation = self.limits.violation(self.q.tolist())
        if violation is not None and not self.outside_joint_limits:
            self.warn(f"at t = {time:.6g} s the arm leaves its joint limits: {violation}")
        self.outside_joint_limits = violation is not None

    def internal_state(self):
        return {"outside_joint_limits": self.outside_joint_limits, "over_torque": list(self.over_torque)}

    def restore_internal_state(self, state):
        self.outside_joint_limits = bool(state.get("outside_joint_limits", False))
        self.over_torque = [bool(v) for v in state.get("over_torque", [False] * 3)]
