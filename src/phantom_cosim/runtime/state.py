"""The complete FMU state: every variable, the block's internal state and the mode.

A state saved, then restored into the same instance or (serialized) into a fresh one, gives
the continuation bit for bit: a block keeps nothing a step depends on outside its variables
and :meth:`BlockState.internal_state`. The binary adds the time and which FMU saved it.
"""

from __future__ import annotations

import json

from .access import Refusal
from .declarations import PARAMETER


class BlockState:
    """The FMU state of a BlockSlave (a mixin over Fmi2Slave): the ``fmi_*`` methods the
    project's binary calls (pythonfmu's own binary, which calls its private names, is not in
    the FMUs)."""

    def internal_state(self) -> dict:
        """State that is not a variable (JSON-serialisable); saved with the FMU state."""
        return {}

    def restore_internal_state(self, state: dict) -> None:
        """Take back what :meth:`internal_state` gave."""

    def fmi_get_state(self) -> dict:
        return {"step_mode": self.step_mode,
                "variables": {v.name: v.getter() for v in self.vars.values()},
                "internal": self.internal_state()}

    def fmi_set_state(self, state: dict) -> None:
        saved = state.get("variables") if isinstance(state, dict) else None
        names, given = {v.name for v in self.vars.values()}, set(saved) if isinstance(saved, dict) else set()
        if given != names:
            missing, unknown = (", ".join(sorted(extra)[:3]) or "nothing" for extra in (names - given, given - names))
            raise Refusal(f"the FMU state is not one of this FMU's (missing {missing}; unknown {unknown})")
        parameters = [v for v in self.vars.values() if v.causality == PARAMETER]
        others = [v for v in self.vars.values() if v.causality != PARAMETER]
        for variable in parameters:
            variable.setter(saved[variable.name])
        if state["step_mode"]:
            # What step mode derives from the parameters, built again from the restored ones.
            self.start()
        self.step_mode = bool(state["step_mode"])
        for variable in others:
            variable.setter(saved[variable.name])
        self.restore_internal_state(state["internal"])
        self.outputs_stale[0] = 1

    @staticmethod
    def fmi_state_to_bytes(state: dict) -> bytes:
        return json.dumps(state).encode("utf-8")

    @staticmethod
    def fmi_state_from_bytes(data: bytes) -> dict:
        try:
            return json.loads(data.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError) as error:
            raise Refusal(f"the serialized FMU state is damaged: {error}") from None
