"""A controller of its own for `phantom-cosim check` and `--fmu`: the report's PID with twice the
proportional gains in x and y. Built next to a copy of fmus/controller/cartesian_pid.py (see the
README, "Replace a block")."""

from cartesian_pid import CartesianPid


class StiffPid(CartesianPid):
    description = "Cartesian PID with twice the report's proportional gains in x and y"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.Kp[:2] *= 2.0
