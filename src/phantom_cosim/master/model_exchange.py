"""A Model Exchange FMU as a component of the co-simulation: the master integrates its continuous
states between communication points with CVode (:mod:`phantom_cosim.master.integrator`) and
handles its events, so that to the rest of the master it steps from t to t + h as a
Co-Simulation FMU does.

The calling sequence is FMI's (FMI 2.0 section 3.2.3, FMI 3.0 section 3.2):

- initialization ends in Event Mode, where the initial event iteration runs (the discrete
  states updated until the FMU needs no more updates; its ``nextEventTime`` kept);
- an input is set at each communication point and held over the step. A continuous input may
  be set in Continuous-Time Mode; when one of them changed the integration starts again there
  (CVode's history belongs to the old right-hand side), else it goes on undisturbed. A discrete
  input (any other variability or type) may be set in Event Mode only, so a component that has
  one connected is in Event Mode at every communication point, and each step begins with an
  event iteration, which takes the new values in, and a new start of the integration. A value
  set between steps (an override, a tunable parameter) is set in Event Mode likewise;
- in Continuous-Time Mode CVode integrates up to the end of the step or the next time event,
  whichever is first, and stops at the first zero crossing of an event indicator (a state
  event); after each stop ``completedIntegratorStep`` (if the FMU needs it) may ask for an event
  (a step event). At a time, state or step event the FMU enters Event Mode, the event iteration
  runs, and CVode starts again from the states the FMU gives (they may have jumped).

A time event at the end of a step is handled within that step: the outputs at the next
communication point are the values after it.
"""

from __future__ import annotations

import ctypes
import math
import struct
from dataclasses import dataclass

import numpy as np

from .instances import FmuError, FmuInstance
from .integrator import CVodeIntegrator
from .logs import fmi3_logger

# Updates of the discrete states one event may take before the FMU is taken to loop.
MAX_EVENT_ITERATIONS = 1000
_DOUBLE_POINTER = ctypes.POINTER(ctypes.c_double)
# A serialized state: the master's part (time, Event Mode, next time event defined, its
# time), then the FMU's bytes.
_SAVED = struct.Struct("<d??d")


@dataclass(frozen=True)
class ModelExchangeState:
    """An instance's state: the FMU's own (which holds its mode) and where the master's
    integration of it stands."""

    fmu_state: object
    time: float
    event_mode: bool
    next_event_time: float | None


def new_instance(component) -> FmuInstance:
    """An instance of the component's FMU through the interface it runs by: Co-Simulation, or
    Model Exchange integrated by the master."""
    return ModelExchangeInstance(component) if component.integrated else FmuInstance(component)


class ModelExchangeInstance(FmuInstance):
    """One FMU instantiated for Model Exchange and integrated by the master (see the module)."""

    INSTANTIATE3 = "fmi3InstantiateModelExchange"

    def __init__(self, component):
        interface = component.model_exchange
        self._interface = interface
        self._states = np.zeros(interface.continuous_states)
        self._nominals = np.ones(interface.continuous_states)
        self._states_pointer = self._states.ctypes.data_as(_DOUBLE_POINTER)
        self._nominals_pointer = self._nominals.ctypes.data_as(_DOUBLE_POINTER)
        self._integrator: CVodeIntegrator | None = None
        self._time = 0.0
        self._event_mode = False
        self._next_event_time: float | None = None
        self._restart = True  # the integration starts again from the FMU's states at the next step
        # The connected inputs, as the exchange tells (see watch_inputs).
        self._discrete_inputs = False
        self._connected_inputs = None  # what gives their values now, comparable
        self._integrated_inputs = None  # those values where the integration last started
        super().__init__(component)
        self._derivatives_function = (self.fmu.getContinuousStateDerivatives if self.fmi3
                                      else self.fmu.getDerivatives)

    def _fmpy_class(self):
        if self.fmi3:
            from fmpy.fmi3 import FMU3Model
            return FMU3Model
        from fmpy.fmi2 import FMU2Model
        return FMU2Model

    def _instantiate3(self) -> None:
        """fmi3InstantiateModelExchange, with the log key as the environment (as for Co-Simulation)."""
        self.fmu.logMessage = fmi3_logger()
        self._instantiated3(self.fmu.fmi3InstantiateModelExchange(
            self.component.name.encode("utf-8"), self.component.guid.encode("utf-8"), self._resources(),
            False, True, self._log_key, self.fmu.logMessage))

    def initialize(self, start_time: float, values: dict[str, object]) -> None:
        """Initialize as a Co-Simulation FMU is; then, in the Event Mode that Model Exchange
        initialization ends in, the initial event iteration."""
        super().initialize(start_time, values)
        self._time, self._event_mode, self._restart = start_time, True, True
        self._update_discrete_states()

    def watch_inputs(self, connected_inputs, discrete: bool) -> None:
        """``connected_inputs()`` gives the values the exchange sets the connected inputs to at a
        point (comparable with ==); ``discrete``: some of them may be set in Event Mode only."""
        self._connected_inputs, self._integrated_inputs = connected_inputs, None
        self._discrete_inputs = discrete

    def _inputs_changed(self) -> bool:
        """Whether the connected inputs have other values than where the integration last
        started (and remember these)."""
        if self._connected_inputs is None:
            return False
        values = self._connected_inputs()
        if values == self._integrated_inputs:
            return False
        self._integrated_inputs = values
        return True

    # -- stepping ---------------------------------------------------------------------------
    def step(self, t: float, h: float) -> None:
        """Integrate from the communication point t to t + h, handling the events on the way."""
        end = t + h
        if self._inputs_changed():
            self._restart = True
        if self._event_mode:
            self._continuous_time_mode()
        while True:
            if self._restart:
                self._restart_integration()
            target = end if self._next_event_time is None else min(end, self._next_event_time)
            reached, roots = self._integrator.advance(target)
            self._time = reached
            # The FMU holds the values of CVode's last evaluation, not necessarily those at the
            # time reached.
            self.fmu.setTime(reached)
            if self._interface.continuous_states:
                self._states[:] = self._integrator.x
                self.fmu.setContinuousStates(self._states_pointer, len(self._states))
            step_event = False
            if self._interface.needs_completed_integrator_step:
                step_event, terminate = self.fmu.completedIntegratorStep(True)
                if terminate:
                    raise self._terminated("completedIntegratorStep")
            time_event = self._next_event_time is not None and reached >= self._next_event_time
            if roots or time_event or step_event:
                self._enter_event_mode()
                if reached < end or not self._discrete_inputs:
                    self._continuous_time_mode()
                else:  # stays in Event Mode for the inputs of the point
                    self._update_discrete_states()
            if reached >= end:
                break
        if self._discrete_inputs and not self._event_mode:
            self._enter_event_mode()

    def _enter_event_mode(self) -> None:
        self.fmu.enterEventMode()
        self._event_mode = True

    def _continuous_time_mode(self) -> None:
        """From Event Mode: the event iteration (for what was set since), then Continuous-Time
        Mode, and the integration to start again."""
        self._update_discrete_states()
        self.fmu.enterContinuousTimeMode()
        self._event_mode, self._restart = False, True

    def _update_discrete_states(self) -> None:
        """The event iteration: the discrete states updated until the FMU needs no more updates;
        its next time event kept."""
        update = self.fmu.updateDiscreteStates if self.fmi3 else self.fmu.newDiscreteStates
        function = "fmi3UpdateDiscreteStates" if self.fmi3 else "fmi2NewDiscreteStates"
        for _ in range(MAX_EVENT_ITERATIONS):
            needed, terminate, _, _, next_defined, next_time = update()
            if terminate:
                raise self._terminated(function)
            if not needed:
                break
        else:
            raise FmuError(f"its event iteration at t = {self._time:.9g} s did not end: {function} asked for "
                           f"another update {MAX_EVENT_ITERATIONS} times")
        if next_defined and not (math.isfinite(next_time) and next_time > self._time):
            raise FmuError(f"{function} gave the next time event at t = {next_time!r} s, which is not after the "
                           f"current time {self._time:.9g} s")
        self._next_event_time = next_time if next_defined else None

    def _terminated(self, function: str) -> FmuError:
        return FmuError(f"{self.component.name} asked to terminate the simulation at t = {self._time:.9g} s "
                        f"({function})")

    def _restart_integration(self) -> None:
        n = len(self._states)
        if n:
            self.fmu.getContinuousStates(self._states_pointer, n)
            self.fmu.getNominalsOfContinuousStates(self._nominals_pointer, n)
        bad = np.flatnonzero(~np.isfinite(self._states) | ~(np.isfinite(self._nominals) & (self._nominals != 0)))
        if len(bad):
            i = int(bad[0])
            raise FmuError(f"continuous state {i + 1} of {n} is {self._states[i]!r} with nominal "
                           f"{self._nominals[i]!r} at t = {self._time:.9g} s: the integration needs finite "
                           "states and finite, non-zero nominals")
        if self._integrator is None:
            self._integrator = CVodeIntegrator(self._states, self._nominals, self._interface.event_indicators,
                                               self._derivatives, self._indicators, self._time,
                                               self.component.tolerance)
        else:
            self._integrator.restart(self._time, self._states, self._nominals)
        self._restart = False

    def _derivatives(self, t: float, x, dx) -> None:
        self.fmu.setTime(t)
        self.fmu.setContinuousStates(x, len(self._states))
        self._derivatives_function(dx, len(self._states))

    def _indicators(self, t: float, x, z) -> None:
        self.fmu.setTime(t)
        if x is not None:
            self.fmu.setContinuousStates(x, len(self._states))
        self.fmu.getEventIndicators(z, self._interface.event_indicators)

    # -- values set between steps -----------------------------------------------------------
    def set(self, variable, value) -> None:
        """Set a value between steps, in Event Mode (where FMI lets an importer set any input
        and a tunable parameter): the integration takes it in from the next step on."""
        if not self._event_mode:
            self._enter_event_mode()
        super().set(variable, value)

    # -- the state --------------------------------------------------------------------------
    def _require_state_support(self, serialize: bool = False) -> None:
        supported = self._interface.can_serialize_state if serialize else self._interface.can_get_and_set_state
        if not supported:
            attribute = "canSerializeFMUstate" if serialize else "canGetAndSetFMUstate"
            raise FmuError(f"{self.component.name}: its FMU's <ModelExchange> does not declare {attribute}, so its "
                           "state cannot be " + ("serialized" if serialize else "saved and restored"))

    def get_state(self) -> ModelExchangeState:
        """The FMU's state and the integration's; the integration starts again from this point
        (as it does from a restored state), so that the run on and a run restored from it are
        the same bit for bit."""
        self._require_state_support()
        self._restart = True
        return ModelExchangeState(super().get_state(), self._time, self._event_mode, self._next_event_time)

    def set_state(self, state: ModelExchangeState) -> None:
        """Back to a saved state; the integration starts again from its states (CVode's history
        belongs to the path that was left)."""
        self._require_state_support()
        super().set_state(state.fmu_state)
        self._time, self._event_mode, self._next_event_time = state.time, state.event_mode, state.next_event_time
        self._restart = True

    def free_state(self, state: ModelExchangeState) -> None:
        super().free_state(state.fmu_state)

    def serialize_state(self, state: ModelExchangeState) -> bytes:
        self._require_state_support(serialize=True)
        defined = state.next_event_time is not None
        return (_SAVED.pack(state.time, state.event_mode, defined, state.next_event_time if defined else 0.0)
                + super().serialize_state(state.fmu_state))

    def deserialize_state(self, data: bytes) -> ModelExchangeState:
        self._require_state_support(serialize=True)
        if len(data) < _SAVED.size:
            raise FmuError(f"{self.component.name}: a serialized state of {len(data)} bytes is too short for a "
                           f"Model Exchange state (at least {_SAVED.size})")
        time, event_mode, defined, next_event_time = _SAVED.unpack_from(data)
        return ModelExchangeState(super().deserialize_state(data[_SAVED.size:]), time, event_mode,
                                  next_event_time if defined else None)

    # -- reuse and release ------------------------------------------------------------------
    def reset(self) -> bool:
        if not super().reset():
            return False
        self._event_mode, self._next_event_time, self._restart = False, None, True
        return True

    def close(self) -> None:
        super().close()
        if self._integrator is not None:
            self._integrator.close()
            self._integrator = None
