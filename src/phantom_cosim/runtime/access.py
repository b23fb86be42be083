"""Value access under FMI 2.0's rules on what may be set and when.

When a function may be called at all is the binary's table of states; what is checked here
is each variable: an output is never set, a fixed parameter only before the FMU leaves
Initialization Mode, and a parameter only to a finite value within its declared min/max
(FMI 2.0, section 2.2.7, the causality and variability tables). Inputs take any value: a
non-finite input is refused by the step that would use it, naming the input.
"""

from __future__ import annotations

import math

from pythonfmu import Boolean, Fmi2Variability, Integer, Real

from .declarations import OUTPUT, PARAMETER


class Refusal(ValueError):
    """A call the FMI rules forbid; the binary logs the message after the instance and the
    function, with fmi2Error."""

    fmi_refusal = True


class ValueAccess:
    """get_/set_<type> of a BlockSlave (a mixin over Declarations and Fmi2Slave)."""

    # pythonfmu's own get_real/set_real check every variable's type on every call; these
    # look the accessor up in a table built once.
    def _accessors(self, kind: type, attribute: str) -> dict:
        table = self.__dict__.get(f"_{attribute}_{kind.__name__}")
        if table is None:
            table = {vr: getattr(v, attribute) for vr, v in self.vars.items() if isinstance(v, kind)}
            self.__dict__[f"_{attribute}_{kind.__name__}"] = table
        return table

    def _outputs_current(self) -> None:
        """Before a read: outputs from the parameters and inputs before step mode, and those of
        a direct-feedthrough block computed again after an input changed."""
        if not self.step_mode:
            self.initial_outputs()
        if self.direct_feedthrough and self.outputs_stale[0]:
            self.refresh_outputs()

    def _get(self, kind: type, vrs):
        getters = self._accessors(kind, "getter")
        unknown = [vr for vr in vrs if vr not in getters]
        if unknown:
            raise Refusal(f"no {kind.__name__} variable has value reference {unknown[0]}")
        self._outputs_current()
        return [getters[vr]() for vr in vrs]

    def get_real(self, vrs):
        return self._get(Real, vrs)

    def get_integer(self, vrs):
        return self._get(Integer, vrs)

    def get_boolean(self, vrs):
        return self._get(Boolean, vrs)

    def settable(self, vr: int, kind: type, value) -> str | None:
        """Why ``value`` may not be set into ``vr`` now, or None."""
        if vr not in self._accessors(kind, "setter"):
            return f"no {kind.__name__} variable has value reference {vr}"
        declared = self.declared[vr]
        if declared.causality == OUTPUT:
            return f"{declared.name} is an output: only the FMU sets it"
        if declared.causality != PARAMETER:
            return None
        if declared.variability == Fmi2Variability.fixed and self.step_mode:
            return (f"{declared.name} is a fixed parameter: it may be set only before "
                    "fmi2ExitInitializationMode")
        if kind is Real and not math.isfinite(value):
            return f"parameter {declared.name} = {value!r} is not a finite number"
        if not declared.minimum <= value <= declared.maximum:
            return (f"parameter {declared.name} = {value!r} is outside its range "
                    f"[{declared.minimum:g}, {declared.maximum:g}]")
        return None

    def _set(self, kind: type, vrs, values) -> None:
        # Every value is checked before any is set: a refused call changes nothing.
        for vr, value in zip(vrs, values):
            why = self.settable(vr, kind, value)
            if why is not None:
                raise Refusal(why)
        setters = self._accessors(kind, "setter")
        for vr, value in zip(vrs, values):
            setters[vr](value)
        self.outputs_stale[0] = 1

    def set_real(self, vrs, values):
        self._set(Real, vrs, values)

    def set_integer(self, vrs, values):
        self._set(Integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._set(Boolean, vrs, values)
