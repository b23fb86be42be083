"""A PhantomPlant that fails on purpose from fault_time on, for the master's fault tests.

fault_mode: 0 none, 1 raise inside doStep, 2 output NaN, 3 refuse the step (discard).
"""

from phantom_plant import PhantomPlant

from phantom_cosim.runtime import PARAMETER


class FaultyPlant(PhantomPlant):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fault_mode = 0
        self.fault_time = 0.05
        self.add_integer("fault_mode", PARAMETER, "0 none, 1 raise, 2 NaN output, 3 discard",
                         minimum=0, maximum=3)
        self.add_real("fault_time", PARAMETER, "time from which the fault acts", "s")

    def do_step(self, current_time, step_size):
        if current_time + 1e-12 >= self.fault_time:
            if self.fault_mode == 1:
                raise RuntimeError(f"deliberate failure at t = {current_time:.6g} s")
            if self.fault_mode == 3:
                return self.discard(f"deliberate discard at t = {current_time:.6g} s")
        ok = super().do_step(current_time, step_size)
        if self.fault_mode == 2 and current_time + step_size + 1e-12 >= self.fault_time:
            self.p[0] = float("nan")
        return ok
