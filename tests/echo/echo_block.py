"""A test block with an Integer, a Boolean and a millimetre input, copied to outputs at each
step: the project's FMUs have no such inputs, and the master's mapping transformations and unit
conversions need them."""

from phantom_cosim.runtime import INPUT, OUTPUT, BlockSlave


class EchoBlock(BlockSlave):
    description = "Copies its Integer and Boolean inputs to its outputs at each step"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.n, self.flag, self.n_out, self.flag_out = 0, False, 0, False
        self.x_mm, self.x_mm_out = 0.0, 0.0
        self.add_integer("n", INPUT, "an integer")
        self.add_boolean("flag", INPUT, "a flag")
        self.add_real("x_mm", INPUT, "a length in millimetres", "mm")
        self.add_real("x_mm_out", OUTPUT, "x_mm at the start of the last step", "mm")
        self.add_integer("n_out", OUTPUT, "n at the start of the last step")
        self.add_boolean("flag_out", OUTPUT, "flag at the start of the last step")

    def do_step(self, current_time, step_size):
        self.n_out, self.flag_out, self.x_mm_out = self.n, self.flag, self.x_mm
        return True
