"""FMU `PhantomPlant`: the PHANToM arm, torque in, joint state and tip position out."""

import math

import numpy as np

from phantom_cosim.fmi_slave import INPUT, OUTPUT, PARAMETER, BlockSlave
from phantom_cosim.model import PhantomDynamics, check_value, fkine, integrate_held_torque


class PhantomPlant(BlockSlave):
    """Integrates tau = M(q) qdd + C(q, qd) qd + N(q) over each communication step."""

    description = ("PHANToM Premium 1.5 arm dynamics (Cavusoglu et al. 2002); the input "
                   "torque is held over each communication step and integrated by RK4 sub-steps")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.tau = np.zeros(3)
        self.q = np.zeros(3)
        self.qd = np.zeros(3)
        self.p = np.zeros(3)
        self.q_start = np.zeros(3)
        self.qd_start = np.zeros(3)
        self.max_substep = 1e-3
        self.add_real_vector("tau", INPUT, "joint torque", "N.m")
        self.add_real_vector("q", OUTPUT, "joint angle", "rad")
        self.add_real_vector("qd", OUTPUT, "joint velocity", "rad/s")
        self.add_real_vector("p", OUTPUT, "tip position in the report's frame", "m")
        self.add_real_vector("q_start", PARAMETER, "joint angle at the start time", "rad")
        self.add_real_vector("qd_start", PARAMETER, "joint velocity at the start time", "rad/s")
        self.add_real("max_substep", PARAMETER, "longest RK4 sub-step inside a communication step",
                      "s", minimum=0.0)
        self.add_robot_parameters()
        self.dynamics = None

    def exit_initialization_mode(self):
        params = self.robot_parameters()
        check_value(self.instance_name, "max_substep", self.max_substep, 0.0, math.inf,
                    lower_inclusive=False, unit="s")
        for name in ("q_start", "qd_start"):
            for i, value in enumerate(getattr(self, name)):
                check_value(self.instance_name, f"{name}[{i + 1}]", value, -math.inf, math.inf)
        self.dynamics = PhantomDynamics(params)
        self.q = self.q_start.copy()
        self.qd = self.qd_start.copy()
        self.p = fkine(self.q, params.l1, params.l2)

    def do_step(self, current_time, step_size):
        self.q, self.qd = integrate_held_torque(self.dynamics, self.q, self.qd, self.tau,
                                                step_size, self.max_substep)
        self.p = fkine(self.q, self.dynamics.params.l1, self.dynamics.params.l2)
        return True
