"""BlockSlave: the base class of the project's FMUs, and the modes it goes through."""

from __future__ import annotations

import math

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

from ..naming import element_name
from .access import Refusal, ValueAccess
from .declarations import INPUT, OUTPUT, PARAMETER, Declarations
from .integrity import edited_after_build
from .state import BlockState

__all__ = ["BlockSlave", "INPUT", "OUTPUT", "PARAMETER", "Refusal"]


class BlockSlave(BlockState, ValueAccess, Declarations, Fmi2Slave):
    """Fmi2Slave with indexed variables, a complete model description, FMI 2.0's rules on
    setting values and a complete state.

    A block overrides :meth:`initial_outputs`, :meth:`start`, ``do_step``, and for a direct-
    feedthrough block :meth:`refresh_outputs`.
    """

    def __init__(self, **kwargs):
        edited = edited_after_build(__name__.split(".")[0], kwargs.get("resources"))
        if edited is not None:
            raise RuntimeError(f"{kwargs['instance_name']}: {edited}")
        super().__init__(**kwargs)
        self.author = "phantom-cosim"
        self.step_mode = False
        self._init_declarations()

    # A master may read outputs in Initialization Mode (libcosim does, to start its
    # connections): until step mode they are computed from the parameters and inputs as
    # they are at that read.
    def initial_outputs(self) -> None:
        """Set the outputs from the current parameters and inputs, before step mode."""

    def start(self) -> None:
        """Check the parameters and set the model up for step mode; a ValueError says which
        values cannot be used."""
        self.initial_outputs()

    def refresh_outputs(self) -> None:
        """Compute the outputs that follow the inputs within the instant (direct-feedthrough
        blocks); clears ``outputs_stale``."""
        self.outputs_stale[0] = 0

    def exit_initialization_mode(self):
        try:
            self.start()
        except ValueError as error:
            # Parameter values the model cannot run with: the message names them; where in
            # the bundled code that was found would only add a path.
            raise Refusal(str(error)) from None
        self.step_mode = True

    # -- run-time checks ----------------------------------------------------------------
    def non_finite_input(self) -> str | None:
        """'name[i] = value' of the first non-finite element of the vector inputs, or None."""
        if math.isfinite(sum(self.inputs.tolist())):  # the common case, in one call
            return None
        for name, (causality, _) in self._table_vectors.items():
            values = getattr(self, name)
            bad = np.flatnonzero(~np.isfinite(values))
            if causality == INPUT and len(bad):
                return f"{element_name(name, int(bad[0]) + 1)} = {float(values[bad[0]])!r}"
        return None  # finite values whose sum overflows

    @staticmethod
    def refuse_non_finite_state(current_time: float, step_size: float, kept: str, **state) -> None:
        """Refuse the step (fmi2Error) when an element of the state it computed (name=vector) is
        not finite, naming the first ("q[1] = nan"); ``kept`` says what keeps its value."""
        for name, values in state.items():
            for i, value in enumerate(values.tolist()):
                if not math.isfinite(value):
                    raise Refusal(f"the step from t = {current_time:.6g} s over {step_size:g} s makes "
                                  f"{element_name(name, i + 1)} = {value!r}, not a finite number: {kept} at "
                                  f"t = {current_time:.6g} s and the FMU is now in the error state (only reset, "
                                  "free and restoring a saved state remain)")

    def discard(self, message: str) -> bool:
        """Log why the step cannot be computed and refuse it (fmi2Discard)."""
        self.log(f"{self.instance_name}: {message}", Fmi2Status.discard)
        return False

    def warn(self, message: str) -> None:
        self.log(f"{self.instance_name}: {message}", Fmi2Status.warning)
