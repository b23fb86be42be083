"""A controller of its own for `phantom-cosim check` and `--fmu`: the report's PID with twice the
proportional gains in x and y. Built next to a copy of fmus/controller/cartesian_pid.py (see the
README, "Replace a block")."""

if __name__ == "__main__":
    raise SystemExit("examples/stiff_pid.py is an FMU script, not a program: build it into an FMU beside a copy of "
                     "fmus/controller/cartesian_pid.py, as the README's \"Replace a block\" shows, then "
                     "phantom-cosim check StiffPid.fmu")

from cartesian_pid import CartesianPid  # noqa: E402 (the FMU's other script, beside it only in the FMU)


class StiffPid(CartesianPid):
    description = "Cartesian PID with twice the report's proportional gains in x and y"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.Kp[:2] *= 2.0
