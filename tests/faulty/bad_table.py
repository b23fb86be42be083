"""A block whose value table points past the end of its values: the FMU binary must refuse
it instead of reading and writing outside the array."""

import numpy as np

from phantom_cosim.runtime import INPUT, OUTPUT, BlockSlave


class BadTable(BlockSlave):
    description = "Copies u to y; its value table is broken on purpose"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = np.zeros(2)
        self.y = np.zeros(2)
        self.add_real_vector("u", INPUT, "input")
        self.add_real_vector("y", OUTPUT, "output")

    def do_step(self, current_time, step_size):
        self.y = self.u
        return True

    def fmi_value_table(self):
        table = super().fmi_value_table()
        reals, get_slots = table[0], table[1]
        get_slots[get_slots >= 0] += len(reals)
        return table
