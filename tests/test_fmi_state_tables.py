"""Every FMI function in every state the FMUs can reach, against the standards' tables.

The tables below are copied from the standards, not from the FMUs' code:

- FMI 2.0 co-simulation: FMI 2.0.5 (the v2.0.x sources of modelica/fmi-standard), section 4.2.4
  "State Machine of Calling Sequence from Master to Slave", the table of the function calls allowed
  in each state (its numbers are conditions on the variable, kept here; each call passes a variable
  that meets them).
- FMI 3.0 co-simulation: FMI 3.0.2, section 2.3 (the super state FMU State Settable, the states
  Instantiated, Initialization Mode, Initialized, Configuration Mode, Reconfiguration Mode and
  Terminated, each with its "Allowed Function Calls") and section 4.2.1 (Step Mode). FMI 3.0 has no
  error state: "If any function called in super state FMU State Settable returns fmi3Error, the FMU
  enters state Terminated" (2.3.1), and a discarded call leaves the FMU "in the same state as before
  the call" (fmi3Discard, 2.2.4), so after a discarded step it is in Step Mode.

Only the states these FMUs can reach are driven: doStep is synchronous (canRunAsynchronuously is
false), so stepInProgress and stepCanceled never occur; they have no event mode, no clocks and no
structural parameters, so Event Mode, Configuration Mode and Reconfiguration Mode never occur; fatal
is never returned on purpose. The planner has no input, so no step of it can be discarded: it has no
stepFailed state. A function whose only use is a capability the FMU does not declare (the flags in
NOT_PROVIDED_2 and NOT_PROVIDED_3, checked on the model description) may be called in no state:
refused like a call out of its state, naming the function. fmi2SetRealInputDerivatives is read so
too, though canInterpolateInputs only says the call "has an effect": a host that sets derivatives
expects them used.

Each call gets valid arguments. An allowed call must not be refused (fmi2OK or fmi2Warning; a status
query may answer fmi2Discard, "If a status is required which cannot be retrieved by the slave it
returns fmi2Discard", 4.2.3, and a step may be discarded). A forbidden call must return
fmi2Error/fmi3Error and log, as an error, a message naming the function and (for a state refusal)
the state; any fmi2Error puts the instance in the error state (2.1.3; FMI 3.0: Terminated), where a
step is refused naming that state and reading an output still works.
"""

import ctypes
import re
import xml.etree.ElementTree as ElementTree
from ctypes import (
    byref,
    c_bool,
    c_char_p,
    c_double,
    c_float,
    c_int,
    c_int8,
    c_int16,
    c_int32,
    c_int64,
    c_size_t,
    c_uint8,
    c_uint16,
    c_uint32,
    c_uint64,
    c_void_p,
)
from pathlib import Path

import pytest
from fmpy import read_model_description
from fmpy.fmi2 import (
    fmi2EventInfo,
)
from fmpy.fmi3 import fmi3LogMessageCallback

from helpers import fmi2_callbacks
from phantom_cosim.cache import unpacked

H = 1e-3
OK, WARNING, DISCARD, ERROR = 0, 1, 2, 3
STATUS_NAMES = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]


def parse_table(text: str) -> dict[str, dict[str, str]]:
    """Rows of ``function cell...`` under a header of state names: each function's cells by state
    (``.`` is an empty cell of the standard's table: not allowed)."""
    header, *rows = (line.split() for line in text.strip().splitlines())
    return {row[0]: dict(zip(header[1:], row[1:], strict=True)) for row in rows}


# FMI 2.0.5, 4.2.4, without the columns start/end, stepInProgress, stepCanceled and fatal.
# 1: initial exact or approx; 2: an output (or an initial unknown); 3: initial exact or an input;
# 6: an input or a tunable parameter; 7: always (values for debugging only); 8: always.
FMI2_TABLE = parse_table("""
function                      instantiated initializationMode stepComplete stepFailed terminated error
fmi2GetTypesPlatform          x            x                  x            x          x          x
fmi2GetVersion                x            x                  x            x          x          x
fmi2SetDebugLogging           x            x                  x            x          x          x
fmi2FreeInstance              x            x                  x            x          x          x
fmi2SetupExperiment           x            .                  .            .          .          .
fmi2EnterInitializationMode   x            .                  .            .          .          .
fmi2ExitInitializationMode    .            x                  .            .          .          .
fmi2Terminate                 .            .                  x            x          .          .
fmi2Reset                     x            x                  x            x          x          x
fmi2GetReal                   .            2                  x            8          x          7
fmi2GetInteger                .            2                  x            8          x          7
fmi2GetBoolean                .            2                  x            8          x          7
fmi2GetString                 .            2                  x            8          x          7
fmi2SetReal                   1            3                  6            .          .          .
fmi2SetInteger                1            3                  6            .          .          .
fmi2SetBoolean                1            3                  6            .          .          .
fmi2SetString                 1            3                  6            .          .          .
fmi2GetFMUstate               x            x                  x            8          x          7
fmi2SetFMUstate               x            x                  x            x          x          x
fmi2FreeFMUstate              x            x                  x            x          x          x
fmi2SerializedFMUstateSize    x            x                  x            x          x          x
fmi2SerializeFMUstate         x            x                  x            x          x          x
fmi2DeSerializeFMUstate       x            x                  x            x          x          x
fmi2GetDirectionalDerivative  .            x                  x            8          x          7
fmi2SetRealInputDerivatives   x            x                  x            .          .          .
fmi2GetRealOutputDerivatives  .            .                  x            8          x          7
fmi2DoStep                    .            .                  x            .          .          .
fmi2CancelStep                .            .                  .            .          .          .
fmi2GetStatus                 .            .                  x            x          x          .
fmi2GetRealStatus             .            .                  x            x          x          .
fmi2GetIntegerStatus          .            .                  x            x          x          .
fmi2GetBooleanStatus          .            .                  x            x          x          .
fmi2GetStringStatus           .            .                  x            x          x          .
""")

# FMI 2.0.5, 3.2.3 (Model Exchange), without the columns start/end and fatal. 1, 2, 3 and 7 as
# above; 4: an input or a tunable parameter; 5: a continuous input or a continuous-time state;
# 8: only for a pure discrete-time FMU (none of these FMUs with states: refused).
FMI2_ME_TABLE = parse_table("""
function                           instantiated initializationMode eventMode continuousTimeMode terminated error
fmi2GetTypesPlatform               x            x                  x         x                  x          x
fmi2GetVersion                     x            x                  x         x                  x          x
fmi2SetDebugLogging                x            x                  x         x                  x          x
fmi2FreeInstance                   x            x                  x         x                  x          x
fmi2SetupExperiment                x            .                  .         .                  .          .
fmi2EnterInitializationMode        x            .                  .         .                  .          .
fmi2ExitInitializationMode         .            x                  .         .                  .          .
fmi2Terminate                      .            .                  x         x                  .          .
fmi2Reset                          x            x                  x         x                  x          x
fmi2GetReal                        .            2                  x         x                  x          7
fmi2GetInteger                     .            2                  x         x                  x          7
fmi2GetBoolean                     .            2                  x         x                  x          7
fmi2GetString                      .            2                  x         x                  x          7
fmi2SetReal                        1            3                  4         5                  .          .
fmi2SetInteger                     1            3                  4         .                  .          .
fmi2SetBoolean                     1            3                  4         .                  .          .
fmi2SetString                      1            3                  4         .                  .          .
fmi2GetFMUstate                    x            x                  x         x                  x          7
fmi2SetFMUstate                    x            x                  x         x                  x          x
fmi2FreeFMUstate                   x            x                  x         x                  x          x
fmi2SerializedFMUstateSize         x            x                  x         x                  x          x
fmi2SerializeFMUstate              x            x                  x         x                  x          x
fmi2DeSerializeFMUstate            x            x                  x         x                  x          x
fmi2GetDirectionalDerivative       .            x                  x         x                  x          7
fmi2EnterEventMode                 .            .                  x         x                  .          .
fmi2NewDiscreteStates              .            .                  x         .                  .          .
fmi2EnterContinuousTimeMode        .            .                  x         .                  .          .
fmi2CompletedIntegratorStep        .            .                  .         x                  .          .
fmi2SetTime                        .            .                  8         x                  .          .
fmi2SetContinuousStates            .            .                  .         x                  .          .
fmi2GetEventIndicators             .            x                  x         x                  x          7
fmi2GetContinuousStates            .            x                  x         x                  x          7
fmi2GetDerivatives                 .            x                  x         x                  x          7
fmi2GetNominalsOfContinuousStates  x            x                  x         x                  x          7
""")
# The co-simulation functions, none of Model Exchange's: refused to a Model Exchange instance in every state.
FMI2_COSIMULATION_ONLY = ["fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives", "fmi2DoStep",
                          "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
                          "fmi2GetBooleanStatus", "fmi2GetStringStatus"]

# FMI 3.0.2, 2.3 and 4.2.1, the reachable states of co-simulation without event mode.
# fmi3Get/Set{VariableType} stand for all thirteen types.
FMI3_TABLE = parse_table("""
function                      Instantiated InitializationMode StepMode Terminated
fmi3GetVersion                x            x                  x        x
fmi3SetDebugLogging           x            x                  x        x
fmi3FreeInstance              x            x                  x        x
fmi3Reset                     x            x                  x        x
fmi3GetFMUState               x            x                  x        x
fmi3SetFMUState               x            x                  x        x
fmi3FreeFMUState              x            x                  x        x
fmi3SerializedFMUStateSize    x            x                  x        x
fmi3SerializeFMUState         x            x                  x        x
fmi3DeserializeFMUState       x            x                  x        x
fmi3EnterInitializationMode   x            .                  .        .
fmi3ExitInitializationMode    .            x                  .        .
fmi3Terminate                 .            .                  x        .
fmi3DoStep                    .            .                  x        .
fmi3Get{VariableType}         x            x                  x        x
fmi3Set{VariableType}         x            x                  x        .
""")
# FMI 3.0.2, 2.3 (Instantiated, Initialization Mode, the super state Initialized, Event Mode,
# Terminated) and 3.2 (Continuous-Time Mode): the functions each state's "Allowed Function Calls"
# names, for Model Exchange. In Continuous-Time Mode only continuous inputs and states are set
# (fmi3SetFloat64 here; the blocks have no continuous variable of another type).
FMI3_ME_TABLE = parse_table("""
function                           Instantiated InitializationMode EventMode ContinuousTimeMode Terminated
fmi3GetVersion                     x            x                  x         x                  x
fmi3SetDebugLogging                x            x                  x         x                  x
fmi3FreeInstance                   x            x                  x         x                  x
fmi3Reset                          x            x                  x         x                  x
fmi3GetFMUState                    x            x                  x         x                  x
fmi3SetFMUState                    x            x                  x         x                  x
fmi3FreeFMUState                   x            x                  x         x                  x
fmi3SerializedFMUStateSize         x            x                  x         x                  x
fmi3SerializeFMUState              x            x                  x         x                  x
fmi3DeserializeFMUState            x            x                  x         x                  x
fmi3EnterInitializationMode        x            .                  .         .                  .
fmi3ExitInitializationMode         .            x                  .         .                  .
fmi3Terminate                      .            .                  x         x                  .
fmi3Get{VariableType}              x            x                  x         x                  x
fmi3Set{VariableType}              x            x                  x         .                  .
fmi3SetFloat64                     x            x                  x         x                  .
fmi3EnterEventMode                 .            .                  .         x                  .
fmi3UpdateDiscreteStates           .            .                  x         .                  .
fmi3EnterContinuousTimeMode        .            .                  x         .                  .
fmi3CompletedIntegratorStep        .            .                  .         x                  .
fmi3SetTime                        .            .                  .         x                  .
fmi3SetContinuousStates            .            .                  .         x                  .
fmi3GetContinuousStateDerivatives  .            x                  x         x                  x
fmi3GetEventIndicators             .            x                  x         x                  x
fmi3GetContinuousStates            .            x                  x         x                  x
fmi3GetNominalsOfContinuousStates  .            x                  x         x                  x
fmi3GetNumberOfContinuousStates    x            .                  x         .                  .
fmi3GetNumberOfEventIndicators     x            .                  x         .                  .
fmi3GetDirectionalDerivative       .            x                  x         x                  x
""")
FMI3_ME_COLUMN = {"Instantiated": "Instantiated", "InitializationMode": "InitializationMode",
                  "EventMode": "EventMode", "ContinuousTimeMode": "ContinuousTimeMode", "Terminated": "Terminated",
                  "TerminatedByError": "Terminated"}
FMI3_TYPES = {"Float32": c_float, "Float64": c_double, "Int8": c_int8, "UInt8": c_uint8, "Int16": c_int16,
              "UInt16": c_uint16, "Int32": c_int32, "UInt32": c_uint32, "Int64": c_int64, "UInt64": c_uint64,
              "Boolean": c_bool, "String": c_char_p, "Binary": c_void_p}
for _table in (FMI3_TABLE, FMI3_ME_TABLE):
    for _access in ("Get", "Set"):
        _cells = _table.pop(f"fmi3{_access}{{VariableType}}")
        _table.update({f"fmi3{_access}{name}": _cells for name in FMI3_TYPES
                       if f"fmi3{_access}{name}" not in _table})

# The driven states of FMI 3.0 and the column of the table that holds for each (see the docstring).
FMI3_COLUMN = {"Instantiated": "Instantiated", "InitializationMode": "InitializationMode", "StepMode": "StepMode",
               "StepModeAfterDiscard": "StepMode", "Terminated": "Terminated", "TerminatedByError": "Terminated"}

# How a message names each state (the standards' names).
STATE_PATTERNS = {"instantiated": r"\binstantiated\b", "initializationMode": r"initiali[sz]ation mode",
                  "stepComplete": r"step ?complete", "eventMode": r"event mode",
                  "continuousTimeMode": r"continuous-time mode", "stepFailed": r"step ?failed",
                  "EventMode": r"event mode", "ContinuousTimeMode": r"continuous-time mode",
                  "terminated": r"\bterminated\b",
                  "error": r"\berror\b", "Instantiated": r"\binstantiated\b",
                  "InitializationMode": r"initiali[sz]ation mode", "StepMode": r"\bstep mode\b",
                  "Terminated": r"\bterminated\b"}

# Functions whose only use is a capability the FMU does not declare: the attribute of
# <CoSimulation> (absent means false or 0) or what the FMU lacks, checked on its model description.
NOT_PROVIDED_2 = {"fmi2GetDirectionalDerivative": "providesDirectionalDerivative",
                  "fmi2SetRealInputDerivatives": "canInterpolateInputs",
                  "fmi2GetRealOutputDerivatives": "maxOutputDerivativeOrder",
                  "fmi2CancelStep": "canRunAsynchronuously"}
_CLOCKS = "a Clock variable"
# Model Exchange's own functions: refused to a co-simulation instance of an FMU that offers both.
FMI3_MODEL_EXCHANGE_ONLY = [f"fmi3{name}" for name in (
    "EnterContinuousTimeMode", "CompletedIntegratorStep", "SetTime", "SetContinuousStates",
    "GetContinuousStateDerivatives", "GetEventIndicators", "GetContinuousStates", "GetNominalsOfContinuousStates",
    "GetNumberOfEventIndicators", "GetNumberOfContinuousStates")]
_MODEL_EXCHANGE = "<ModelExchange>"
NOT_PROVIDED_3 = {
    "fmi3EnterEventMode": "hasEventMode", "fmi3EnterStepMode": "hasEventMode",
    "fmi3UpdateDiscreteStates": "hasEventMode", "fmi3EvaluateDiscreteStates": "providesEvaluateDiscreteStates",
    "fmi3EnterConfigurationMode": "a structural parameter", "fmi3ExitConfigurationMode": "a structural parameter",
    "fmi3GetDirectionalDerivative": "providesDirectionalDerivatives",
    "fmi3GetAdjointDerivative": "providesAdjointDerivatives",
    "fmi3GetOutputDerivatives": "maxOutputDerivativeOrder",
    "fmi3GetNumberOfVariableDependencies": "providesPerElementDependencies",
    "fmi3GetVariableDependencies": "providesPerElementDependencies",
    **{f"fmi3{name}": _CLOCKS for name in (
        "GetClock", "SetClock", "GetIntervalDecimal", "GetIntervalFraction", "GetShiftDecimal", "GetShiftFraction",
        "SetIntervalDecimal", "SetIntervalFraction", "SetShiftDecimal", "SetShiftFraction")},
    **{name: _MODEL_EXCHANGE for name in FMI3_MODEL_EXCHANGE_ONLY},
    "fmi3ActivateModelPartition": "<ScheduledExecution>",
}
# Their arguments: p a zeroed buffer, vr an array of one value reference, v one value reference,
# n a count of 1, b false, f 0.0.
NOT_PROVIDED_3_ARGUMENTS = {
    "fmi3EnterEventMode": "", "fmi3EnterStepMode": "", "fmi3UpdateDiscreteStates": "p p p p p p",
    "fmi3EvaluateDiscreteStates": "", "fmi3EnterConfigurationMode": "", "fmi3ExitConfigurationMode": "",
    "fmi3GetDirectionalDerivative": "vr n vr n p n p n", "fmi3GetAdjointDerivative": "vr n vr n p n p n",
    "fmi3GetOutputDerivatives": "vr n p p n", "fmi3GetNumberOfVariableDependencies": "v p",
    "fmi3GetVariableDependencies": "v p p p p n", "fmi3GetClock": "vr n p", "fmi3SetClock": "vr n p",
    "fmi3GetIntervalDecimal": "vr n p p", "fmi3GetIntervalFraction": "vr n p p p", "fmi3GetShiftDecimal": "vr n p",
    "fmi3GetShiftFraction": "vr n p p", "fmi3SetIntervalDecimal": "vr n p", "fmi3SetIntervalFraction": "vr n p p",
    "fmi3SetShiftDecimal": "vr n p", "fmi3SetShiftFraction": "vr n p p", "fmi3EnterContinuousTimeMode": "",
    "fmi3CompletedIntegratorStep": "b p p", "fmi3SetTime": "f", "fmi3SetContinuousStates": "p n",
    "fmi3GetContinuousStateDerivatives": "p n", "fmi3GetEventIndicators": "p n", "fmi3GetContinuousStates": "p n",
    "fmi3GetNominalsOfContinuousStates": "p n", "fmi3GetNumberOfEventIndicators": "p",
    "fmi3GetNumberOfContinuousStates": "p", "fmi3ActivateModelPartition": "v f",
}


def capability_declared(fmu: Path, capability: str, interface: str = "CoSimulation") -> bool:
    """Whether the FMU's model description declares ``capability`` (an attribute of the
    ``interface`` element, an interface element, clocks or structural parameters)."""
    root = ElementTree.fromstring((unpacked(fmu) / "modelDescription.xml").read_text())
    if capability.startswith("<"):
        return root.find(capability.strip("<>")) is not None
    if capability == _CLOCKS:
        return root.find("ModelVariables/Clock") is not None
    if capability == "a structural parameter":
        return any(v.get("causality") == "structuralParameter" for v in root.iter() if v.get("causality"))
    return root.find(interface).get(capability, "false") not in ("false", "0")


# -- the variables each call passes ---------------------------------------------------------

class Variables:
    """The FMU's variables by type, and the one a get or set passes in each state so that the
    standard's condition on it holds (None: no variable of that type qualifies; the call passes none)."""

    def __init__(self, fmu: Path):
        self.description = read_model_description(str(fmu))
        self.all = self.description.modelVariables

    def of(self, type_name: str, test) -> list:
        return [v for v in self.all if v.type == type_name and test(v)]

    def to_get(self, type_name: str, state: str):
        """An output (FMI 2.0's condition 2 in Initialization Mode), else a variable with a start
        value (FMI 3.0's Instantiated reads start values only)."""
        outputs = self.of(type_name, lambda v: v.causality == "output")
        with_start = self.of(type_name, lambda v: v.start is not None and v.causality != "independent")
        if state == "Instantiated":
            return next(iter(with_start), None)
        if state == "initializationMode":
            return next(iter(outputs), None)
        return next(iter(outputs + with_start), None)

    def to_set(self, type_name: str, state: str):
        """A parameter before step mode (initial exact: conditions 1 and 3); an input or a tunable
        parameter in step mode (condition 6) and in the states where setting is refused."""
        if state in ("instantiated", "initializationMode", "Instantiated", "InitializationMode"):
            return next(iter(self.of(type_name, lambda v: v.causality == "parameter")), None)
        return next(iter(self.of(type_name, lambda v: v.causality == "input" or
                                 v.causality == "parameter" and v.variability == "tunable")), None)

    def output(self):
        return next(v for v in self.all if v.causality == "output" and v.type in ("Real", "Float64"))

    def input(self):
        return next(iter(v for v in self.all if v.causality == "input"), None)


def size_of(variable) -> int:
    size = 1
    for dimension in variable.dimensions:
        size *= int(dimension.start)
    return size


def start_values(variable) -> list:
    texts = str(variable.start).split()
    if variable.type == "Boolean":
        return [text in ("true", "1") for text in texts]
    if variable.type in ("Real", "Float64"):
        return [float(text) for text in texts]
    return [int(text) for text in texts]


# -- FMI 2.0 ------------------------------------------------------------------------------

class Instance2:
    """One FMI 2.0 instance through ctypes (co-simulation, or model exchange with fmu_type 0),
    with its log of (status, message)."""

    def __init__(self, library, fmu: Path, variables: Variables, name: str, fmu_type: int = 1):
        self.lib, self.variables = library, variables
        self.log: list[tuple[int, str]] = []
        self.callbacks = fmi2_callbacks(self.log)
        description = variables.description
        self.c = c_void_p(library.fmi2Instantiate(name.encode(), fmu_type, description.guid.encode(),
                                                  (unpacked(fmu) / "resources").as_uri().encode(),
                                                  byref(self.callbacks), False, True))
        assert self.c.value, self.log
        self.time = 0.0
        self.freed = False

    def call(self, function: str, *arguments) -> int:
        return getattr(self.lib, function)(self.c, *arguments)

    def free(self) -> None:
        if not self.freed:
            self.lib.fmi2FreeInstance(self.c)
            self.freed = True


def load2(binary: Path):
    library = ctypes.CDLL(str(binary))
    library.fmi2Instantiate.restype = c_void_p
    library.fmi2Instantiate.argtypes = [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]
    library.fmi2FreeInstance.argtypes = [c_void_p]
    library.fmi2FreeInstance.restype = None
    library.fmi2GetTypesPlatform.restype = library.fmi2GetVersion.restype = c_char_p
    for name in FMI2_TABLE:
        if name not in ("fmi2Instantiate", "fmi2FreeInstance", "fmi2GetTypesPlatform", "fmi2GetVersion"):
            getattr(library, name).restype = c_int
    library.fmi2SetupExperiment.argtypes = [c_void_p, c_int, c_double, c_double, c_int, c_double]
    library.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
    library.fmi2SetDebugLogging.argtypes = [c_void_p, c_int, c_size_t, c_void_p]
    for name in ("fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus",
                 "fmi2GetStringStatus"):
        getattr(library, name).argtypes = [c_void_p, c_int, c_void_p]
    library.fmi2GetDirectionalDerivative.argtypes = [c_void_p, c_void_p, c_size_t, c_void_p, c_size_t, c_void_p,
                                                     c_void_p]
    library.fmi2SerializedFMUstateSize.argtypes = [c_void_p, c_void_p, c_void_p]
    library.fmi2SerializeFMUstate.argtypes = [c_void_p, c_void_p, c_void_p, c_size_t]
    library.fmi2DeSerializeFMUstate.argtypes = [c_void_p, c_void_p, c_size_t, c_void_p]
    library.fmi2SetFMUstate.argtypes = [c_void_p, c_void_p]
    for name in ("fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
                 "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetEventIndicators",
                 "fmi2GetContinuousStates", "fmi2GetDerivatives", "fmi2GetNominalsOfContinuousStates"):
        getattr(library, name).restype = c_int
    library.fmi2SetTime.argtypes = [c_void_p, c_double]
    library.fmi2CompletedIntegratorStep.argtypes = [c_void_p, c_int, c_void_p, c_void_p]
    for name in ("fmi2SetContinuousStates", "fmi2GetEventIndicators", "fmi2GetContinuousStates",
                 "fmi2GetDerivatives", "fmi2GetNominalsOfContinuousStates"):
        getattr(library, name).argtypes = [c_void_p, c_void_p, c_size_t]
    return library


FMI2_TYPES = {"Real": c_double, "Integer": c_int, "Boolean": c_int, "String": c_char_p}


def access2(instance: Instance2, function: str, state: str) -> int:
    """fmi2Get/Set<Type> of the variable that the state's condition admits (none if no variable qualifies)."""
    type_name = function[len("fmi2Get"):]
    setting = function.startswith("fmi2Set")
    variables = instance.variables
    variable = variables.to_set(type_name, state) if setting else variables.to_get(type_name, state)
    references = (c_uint32 * 1)(variable.valueReference) if variable else (c_uint32 * 1)()
    count = 1 if variable else 0
    values = (FMI2_TYPES[type_name] * 1)()
    if setting and variable:
        value = start_values(variable)[0] if variable.type != "String" else str(variable.start).encode()
        values[0] = value
    return instance.call(function, references, c_size_t(count), values)


def fmi2_call(instance: Instance2, function: str, state: str) -> int | None:
    """Call ``function`` with valid arguments; its status (None for the functions without one)."""
    variables, c_state = instance.variables, c_void_p()
    output, input_ = variables.output(), variables.input()
    states = len(variables.description.derivatives)  # the state vector passed is zeros: finite, q = 0
    indicators = variables.description.numberOfEventIndicators
    if function in ("fmi2GetTypesPlatform", "fmi2GetVersion"):
        answer = getattr(instance.lib, function)()
        return OK if answer in (b"default", b"2.0") else ERROR
    if function == "fmi2FreeInstance":
        instance.free()
        return None
    if re.fullmatch(r"fmi2(Get|Set)(Real|Integer|Boolean|String)", function):
        return access2(instance, function, state)
    one = c_size_t(1)
    simple = {
        "fmi2SetDebugLogging": lambda: instance.call(function, 1, c_size_t(0), None),
        "fmi2SetupExperiment": lambda: instance.call(function, 0, 0.0, 0.0, 0, 0.0),
        "fmi2DoStep": lambda: instance.call(function, instance.time, H, 1),
        "fmi2GetFMUstate": lambda: instance.call(function, byref(c_state)),
        "fmi2SetFMUstate": lambda: instance.call(function, state_to_pass(instance, "fmi2DeSerializeFMUstate")),
        "fmi2FreeFMUstate": lambda: instance.call(
            function, byref(state_to_pass(instance, "fmi2DeSerializeFMUstate"))),
        "fmi2SerializedFMUstateSize": lambda: instance.call(
            function, state_to_pass(instance, "fmi2DeSerializeFMUstate"), byref(c_size_t())),
        "fmi2SerializeFMUstate": lambda: instance.call(
            function, state_to_pass(instance, "fmi2DeSerializeFMUstate"),
            ctypes.create_string_buffer(len(instance.serialized)), c_size_t(len(instance.serialized))),
        "fmi2DeSerializeFMUstate": lambda: instance.call(function, instance.serialized,
                                                         c_size_t(len(instance.serialized)), byref(c_state)),
        "fmi2GetDirectionalDerivative": lambda: instance.call(
            function, (c_uint32 * 1)(output.valueReference), one,
            (c_uint32 * 1)(input_.valueReference if input_ else output.valueReference), one,
            (c_double * 1)(1.0), (c_double * 1)()),
        "fmi2SetRealInputDerivatives": lambda: instance.call(
            function, (c_uint32 * 1)(input_.valueReference if input_ else output.valueReference), one,
            (c_int * 1)(1), (c_double * 1)(0.0)),
        "fmi2GetRealOutputDerivatives": lambda: instance.call(
            function, (c_uint32 * 1)(output.valueReference), one, (c_int * 1)(1), (c_double * 1)()),
        "fmi2GetStatus": lambda: instance.call(function, 0, byref(c_int())),  # fmi2DoStepStatus
        "fmi2GetRealStatus": lambda: instance.call(function, 2, byref(c_double())),  # fmi2LastSuccessfulTime
        "fmi2GetIntegerStatus": lambda: instance.call(function, 0, byref(c_int())),  # no kind has this type
        "fmi2GetBooleanStatus": lambda: instance.call(function, 3, byref(c_int())),  # fmi2Terminated
        "fmi2GetStringStatus": lambda: instance.call(function, 1, byref(c_char_p())),  # fmi2PendingStatus
        "fmi2NewDiscreteStates": lambda: instance.call(function, byref(fmi2EventInfo())),
        "fmi2CompletedIntegratorStep": lambda: instance.call(function, 1, byref(c_int()), byref(c_int())),
        "fmi2SetTime": lambda: instance.call(function, instance.time),
        **{name: lambda name=name, count=count: instance.call(name, (c_double * max(count, 1))(), c_size_t(count))
           for name, count in (("fmi2SetContinuousStates", states), ("fmi2GetContinuousStates", states),
                               ("fmi2GetDerivatives", states), ("fmi2GetNominalsOfContinuousStates", states),
                               ("fmi2GetEventIndicators", indicators))},
    }
    return simple[function]() if function in simple else instance.call(function)


FMI2_STATES = ["instantiated", "initializationMode", "stepComplete", "stepFailed", "terminated", "error"]


def drive2(instance: Instance2, state: str) -> list[str]:
    """Bring a fresh instance into ``state``; what went wrong on the way."""
    problems = run_steps(instance, [("fmi2SetupExperiment",
                                     lambda: instance.call("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0), OK)])
    path = {"instantiated": [], "initializationMode": ["enter"], "stepComplete": ["enter", "exit", "step"],
            "stepFailed": ["enter", "exit", "step", "nan", "discard"],
            "terminated": ["enter", "exit", "step", "terminate"], "error": ["enter", "exit", "step", "bad step"]}
    input_ = instance.variables.input()
    actions = {
        "enter": ("fmi2EnterInitializationMode", lambda: instance.call("fmi2EnterInitializationMode"), OK),
        "exit": ("fmi2ExitInitializationMode", lambda: instance.call("fmi2ExitInitializationMode"), OK),
        "step": ("fmi2DoStep", lambda: instance.call("fmi2DoStep", 0.0, H, 1), OK),
        "nan": ("fmi2SetReal", lambda: instance.call("fmi2SetReal", (c_uint32 * 1)(input_.valueReference),
                                                     c_size_t(1), (c_double * 1)(float("nan"))), OK),
        "discard": ("fmi2DoStep", lambda: instance.call("fmi2DoStep", H, H, 1), DISCARD),
        "terminate": ("fmi2Terminate", lambda: instance.call("fmi2Terminate"), OK),
        "bad step": ("fmi2DoStep", lambda: instance.call("fmi2DoStep", H, -H, 1), ERROR),
    }
    problems += run_steps(instance, [actions[action] for action in path[state]])
    instance.time = H if state != "instantiated" and state != "initializationMode" else 0.0
    return problems


FMI2_ME_STATES = ["instantiated", "initializationMode", "eventMode", "continuousTimeMode", "terminated", "error"]


def drive2_me(instance: Instance2, state: str) -> list[str]:
    """Bring a fresh Model Exchange instance into ``state``; what went wrong on the way."""
    path = {"instantiated": [], "initializationMode": ["setup", "enter"], "eventMode": ["setup", "enter", "exit"],
            "continuousTimeMode": ["setup", "enter", "exit", "new discrete states", "continuous"],
            "terminated": ["setup", "enter", "exit", "terminate"],
            "error": ["setup", "enter", "exit", "new discrete states", "continuous", "back in time"]}
    actions = {
        "setup": ("fmi2SetupExperiment", lambda: instance.call("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0), OK),
        "enter": ("fmi2EnterInitializationMode", lambda: instance.call("fmi2EnterInitializationMode"), OK),
        "exit": ("fmi2ExitInitializationMode", lambda: instance.call("fmi2ExitInitializationMode"), OK),
        "new discrete states": ("fmi2NewDiscreteStates",
                                lambda: instance.call("fmi2NewDiscreteStates", byref(fmi2EventInfo())), OK),
        "continuous": ("fmi2EnterContinuousTimeMode", lambda: instance.call("fmi2EnterContinuousTimeMode"), OK),
        "terminate": ("fmi2Terminate", lambda: instance.call("fmi2Terminate"), OK),
        "back in time": ("fmi2SetTime", lambda: instance.call("fmi2SetTime", -1.0), ERROR),
    }
    instance.time = 0.0
    return run_steps(instance, [actions[action] for action in path[state]])


def run_steps(instance, steps) -> list[str]:
    problems = []
    for name, step, expected in steps:
        status = step()
        if status != expected and not (expected == OK and status == WARNING):
            problems.append(f"driving: {name} returned {STATUS_NAMES[status]} instead of {STATUS_NAMES[expected]} "
                            f"(log: {instance.log[-1:]})")
    return problems


# -- FMI 3.0 ------------------------------------------------------------------------------

class Instance3:
    """One FMI 3.0 co-simulation instance through ctypes, with its log of (status, message)."""

    def __init__(self, library, fmu: Path, variables: Variables, name: str, model_exchange: bool = False):
        self.lib, self.variables = library, variables
        self.log: list[tuple[int, str]] = []
        self._logger = fmi3LogMessageCallback(
            lambda env, status, category, message: self.log.append((status, message.decode())))
        token, resources = variables.description.guid.encode(), (str(unpacked(fmu) / "resources") + "/").encode()
        self.c = c_void_p(library.fmi3InstantiateModelExchange(name.encode(), token, resources, False, True, None,
                                                               self._logger) if model_exchange else
                          library.fmi3InstantiateCoSimulation(name.encode(), token, resources, False, True, False,
                                                              False, None, 0, None, self._logger, None))
        assert self.c.value, self.log
        self.time = 0.0
        self.freed = False

    def call(self, function: str, *arguments) -> int:
        return getattr(self.lib, function)(self.c, *arguments)

    def free(self) -> None:
        if not self.freed:
            self.lib.fmi3FreeInstance(self.c)
            self.freed = True


def load3(binary: Path):
    library = ctypes.CDLL(str(binary))
    library.fmi3InstantiateModelExchange.restype = c_void_p
    library.fmi3InstantiateModelExchange.argtypes = [c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_void_p,
                                                     fmi3LogMessageCallback]
    library.fmi3InstantiateCoSimulation.restype = c_void_p
    library.fmi3InstantiateCoSimulation.argtypes = [c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_bool, c_bool,
                                                    c_void_p, c_size_t, c_void_p, fmi3LogMessageCallback, c_void_p]
    library.fmi3FreeInstance.argtypes = [c_void_p]
    library.fmi3FreeInstance.restype = None
    library.fmi3GetVersion.restype = c_char_p
    library.fmi3EnterInitializationMode.argtypes = [c_void_p, c_bool, c_double, c_double, c_bool, c_double]
    library.fmi3DoStep.argtypes = [c_void_p, c_double, c_double, c_bool, c_void_p, c_void_p, c_void_p, c_void_p]
    library.fmi3SetDebugLogging.argtypes = [c_void_p, c_bool, c_size_t, c_void_p]
    library.fmi3SerializedFMUStateSize.argtypes = [c_void_p, c_void_p, c_void_p]
    library.fmi3SerializeFMUState.argtypes = [c_void_p, c_void_p, c_void_p, c_size_t]
    library.fmi3DeserializeFMUState.argtypes = [c_void_p, c_void_p, c_size_t, c_void_p]
    library.fmi3SetFMUState.argtypes = [c_void_p, c_void_p]
    for name in NOT_PROVIDED_3:
        getattr(library, name).argtypes = [c_void_p] + [ARGUMENT_TYPES[token]
                                                        for token in NOT_PROVIDED_3_ARGUMENTS[name].split()]
    for name in list(FMI3_TABLE) + list(NOT_PROVIDED_3):
        if name not in ("fmi3FreeInstance", "fmi3GetVersion"):
            getattr(library, name).restype = c_int
    return library


ARGUMENT_TYPES = {"p": c_void_p, "vr": c_void_p, "v": c_uint32, "n": c_size_t, "b": c_bool, "f": c_double}


def not_provided_arguments(instance, function: str) -> list:
    scratch = ctypes.create_string_buffer(256)
    reference = instance.variables.output().valueReference
    made = {"p": lambda: scratch, "vr": lambda: (c_uint32 * 1)(reference), "v": lambda: reference,
            "n": lambda: 1, "b": lambda: False, "f": lambda: 0.0}
    return [made[token]() for token in NOT_PROVIDED_3_ARGUMENTS[function].split()]


def access3(instance: Instance3, function: str, state: str) -> int:
    """fmi3Get/Set<Type> of the variable that the state admits (none if no variable qualifies)."""
    type_name = function[len("fmi3Get"):]
    setting = function.startswith("fmi3Set")
    variables = instance.variables
    variable = variables.to_set(type_name, state) if setting else variables.to_get(type_name, state)
    references = (c_uint32 * 1)(variable.valueReference) if variable else (c_uint32 * 1)()
    count = size_of(variable) if variable else 0
    values = (FMI3_TYPES[type_name] * max(count, 1))()
    if setting and variable:
        values[:count] = start_values(variable)
    if type_name == "Binary":
        sizes = (c_size_t * max(count, 1))()
        return instance.call(function, references, c_size_t(1 if variable else 0), sizes, values, c_size_t(count))
    return instance.call(function, references, c_size_t(1 if variable else 0), values, c_size_t(count))


def fmi3_call(instance: Instance3, function: str, state: str) -> int | None:
    """Call ``function`` with valid arguments; its status (None for the functions without one)."""
    c_state, flag, last = c_void_p(), c_bool(), c_double()
    if function == "fmi3GetVersion":
        return OK if instance.lib.fmi3GetVersion().startswith(b"3.") else ERROR
    if function == "fmi3FreeInstance":
        instance.free()
        return None
    if re.fullmatch(rf"fmi3(Get|Set)({'|'.join(FMI3_TYPES)})", function):
        return access3(instance, function, state)
    states = sum(size_of(d.variable) for d in instance.variables.description.derivatives)  # arrays' elements
    vectors = {"fmi3SetContinuousStates": states, "fmi3GetContinuousStates": states,
               "fmi3GetContinuousStateDerivatives": states, "fmi3GetNominalsOfContinuousStates": states,
               "fmi3GetEventIndicators": instance.variables.description.numberOfEventIndicators}
    if function in vectors:  # zeros: a finite state, q = 0
        return instance.call(function, (c_double * max(vectors[function], 1))(), c_size_t(vectors[function]))
    if function == "fmi3GetDirectionalDerivative" and instance.variables.description.derivatives:
        output, state = instance.variables.output(), instance.variables.description.derivatives[0].variable.derivative
        return instance.call(function, (c_uint32 * 1)(output.valueReference), c_size_t(1),
                             (c_uint32 * 1)(state.valueReference), c_size_t(1),
                             (c_double * size_of(state))(), c_size_t(size_of(state)),
                             (c_double * size_of(output))(), c_size_t(size_of(output)))
    if function in NOT_PROVIDED_3:
        return instance.call(function, *not_provided_arguments(instance, function))
    simple = {
        "fmi3SetDebugLogging": lambda: instance.call(function, True, c_size_t(0), None),
        "fmi3EnterInitializationMode": lambda: instance.call(function, False, 0.0, 0.0, False, 0.0),
        "fmi3DoStep": lambda: instance.call(function, instance.time, H, False, byref(flag), byref(flag),
                                            byref(flag), byref(last)),
        "fmi3GetFMUState": lambda: instance.call(function, byref(c_state)),
        "fmi3SetFMUState": lambda: instance.call(function, state_to_pass(instance, "fmi3DeserializeFMUState")),
        "fmi3FreeFMUState": lambda: instance.call(
            function, byref(state_to_pass(instance, "fmi3DeserializeFMUState"))),
        "fmi3SerializedFMUStateSize": lambda: instance.call(
            function, state_to_pass(instance, "fmi3DeserializeFMUState"), byref(c_size_t())),
        "fmi3SerializeFMUState": lambda: instance.call(
            function, state_to_pass(instance, "fmi3DeserializeFMUState"),
            ctypes.create_string_buffer(len(instance.serialized)), c_size_t(len(instance.serialized))),
        "fmi3DeserializeFMUState": lambda: instance.call(function, instance.serialized,
                                                         c_size_t(len(instance.serialized)), byref(c_state)),
    }
    return simple[function]() if function in simple else instance.call(function)


def drive3(instance: Instance3, state: str) -> list[str]:
    """Bring a fresh instance into ``state``; what went wrong on the way."""
    problems = []
    flag, last = c_bool(), c_double()
    input_ = instance.variables.input()

    def step(point, size_):
        return instance.call("fmi3DoStep", point, size_, False, byref(flag), byref(flag), byref(flag), byref(last))

    actions = {
        "enter": ("fmi3EnterInitializationMode",
                  lambda: instance.call("fmi3EnterInitializationMode", False, 0.0, 0.0, False, 0.0), OK),
        "exit": ("fmi3ExitInitializationMode", lambda: instance.call("fmi3ExitInitializationMode"), OK),
        "step": ("fmi3DoStep", lambda: step(0.0, H), OK),
        "nan": ("fmi3SetFloat64", lambda: instance.call(
            "fmi3SetFloat64", (c_uint32 * 1)(input_.valueReference), c_size_t(1),
            (c_double * size_of(input_))(*[float("nan")] * size_of(input_)), c_size_t(size_of(input_))), OK),
        "discard": ("fmi3DoStep", lambda: step(H, H), DISCARD),
        "terminate": ("fmi3Terminate", lambda: instance.call("fmi3Terminate"), OK),
        "bad step": ("fmi3DoStep", lambda: step(H, -H), ERROR),
    }
    path = {"Instantiated": [], "InitializationMode": ["enter"], "StepMode": ["enter", "exit", "step"],
            "StepModeAfterDiscard": ["enter", "exit", "step", "nan", "discard"],
            "Terminated": ["enter", "exit", "step", "terminate"],
            "TerminatedByError": ["enter", "exit", "step", "bad step"]}
    problems += run_steps(instance, [actions[action] for action in path[state]])
    instance.time = 0.0 if state in ("Instantiated", "InitializationMode") else H
    return problems


def drive3_me(instance: Instance3, state: str) -> list[str]:
    """Bring a fresh Model Exchange instance into ``state``; what went wrong on the way."""
    flag, when = c_bool(), c_double()
    actions = {
        "enter": ("fmi3EnterInitializationMode",
                  lambda: instance.call("fmi3EnterInitializationMode", False, 0.0, 0.0, False, 0.0), OK),
        "exit": ("fmi3ExitInitializationMode", lambda: instance.call("fmi3ExitInitializationMode"), OK),
        "update": ("fmi3UpdateDiscreteStates", lambda: instance.call(
            "fmi3UpdateDiscreteStates", byref(flag), byref(flag), byref(flag), byref(flag), byref(flag),
            byref(when)), OK),
        "continuous": ("fmi3EnterContinuousTimeMode", lambda: instance.call("fmi3EnterContinuousTimeMode"), OK),
        "terminate": ("fmi3Terminate", lambda: instance.call("fmi3Terminate"), OK),
        "back in time": ("fmi3SetTime", lambda: instance.call("fmi3SetTime", -1.0), ERROR),
    }
    path = {"Instantiated": [], "InitializationMode": ["enter"], "EventMode": ["enter", "exit"],
            "ContinuousTimeMode": ["enter", "exit", "update", "continuous"],
            "Terminated": ["enter", "exit", "terminate"],
            "TerminatedByError": ["enter", "exit", "update", "continuous", "back in time"]}
    instance.time = 0.0
    return run_steps(instance, [actions[action] for action in path[state]])


# -- the check of one cell ----------------------------------------------------------------

class Untestable(Exception):
    """A cell whose call cannot be made: what it needs could not be had."""


def state_to_pass(instance, deserializer: str) -> c_void_p:
    """A state for the call to pass: the one the donor instance serialized, deserialized here
    (allowed in every state these FMUs reach, by both tables)."""
    state = c_void_p()
    status = instance.call(deserializer, instance.serialized, c_size_t(len(instance.serialized)), byref(state))
    if status not in (OK, WARNING):
        raise Untestable(f"{deserializer} returned {STATUS_NAMES[status]} (log: {instance.log[-1:]}), so there is "
                         "no state to pass")
    return state


def serialized_state(instance, version: str) -> bytes:
    """The instance's state, serialized."""
    names = (("fmi2GetFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate")
             if version.startswith("2.0") else
             ("fmi3GetFMUState", "fmi3SerializedFMUStateSize", "fmi3SerializeFMUState"))
    state, size = c_void_p(), c_size_t()
    problems = run_steps(instance, [(names[0], lambda: instance.call(names[0], byref(state)), OK),
                                    (names[1], lambda: instance.call(names[1], state, byref(size)), OK)])
    buffer = ctypes.create_string_buffer(size.value)
    problems += run_steps(instance, [(names[2], lambda: instance.call(names[2], state, buffer, size), OK)])
    assert not problems, problems
    return buffer.raw

VERSIONS = {
    "2.0": {"table": FMI2_TABLE, "not_provided": NOT_PROVIDED_2, "instance": Instance2, "load": load2,
            "drive": drive2, "call": fmi2_call, "binaries": "linux64", "error_state": "error",
            "column": lambda state: state, "error_probe": "fmi2DoStep", "donor_state": "stepComplete"},
    "2.0 Model Exchange": {
        "table": FMI2_ME_TABLE, "not_provided": {"fmi2GetDirectionalDerivative": "providesDirectionalDerivative"},
        "interface": "ModelExchange", "foreign": FMI2_COSIMULATION_ONLY, "foreign_interface": "<CoSimulation>",
        "instance": lambda *arguments: Instance2(*arguments, fmu_type=0), "load": load2,
        "drive": drive2_me, "call": fmi2_call, "binaries": "linux64", "error_state": "error",
        "column": lambda state: state, "error_probe": "fmi2EnterEventMode", "donor_state": "continuousTimeMode",
        "discrete_only_cell": "8"},
    "3.0 Model Exchange": {
        "table": FMI3_ME_TABLE, "not_provided": {**{name: capability for name, capability in NOT_PROVIDED_3.items()
                                                    if name not in FMI3_ME_TABLE},
                                                 "fmi3GetDirectionalDerivative": "providesDirectionalDerivatives"},
        "interface": "ModelExchange", "foreign": ["fmi3DoStep"], "foreign_interface": "<CoSimulation>",
        "instance": lambda *arguments: Instance3(*arguments, model_exchange=True), "load": load3,
        "drive": drive3_me, "call": fmi3_call, "binaries": "x86_64-linux", "error_state": "Terminated",
        "column": FMI3_ME_COLUMN.get, "error_probe": "fmi3EnterEventMode", "donor_state": "ContinuousTimeMode"},
    "3.0": {"table": FMI3_TABLE, "not_provided": NOT_PROVIDED_3, "instance": Instance3, "load": load3,
            "drive": drive3, "call": fmi3_call, "binaries": "x86_64-linux", "error_state": "Terminated",
            "column": FMI3_COLUMN.get, "error_probe": "fmi3DoStep", "donor_state": "StepMode",
            "foreign": FMI3_MODEL_EXCHANGE_ONLY, "foreign_interface": "<ModelExchange>"},
}


def refusal_logged(instance, since: int, function: str, state_pattern: str | None) -> bool:
    return any(status == ERROR and function in message and
               (state_pattern is None or re.search(state_pattern, message, re.IGNORECASE))
               for status, message in instance.log[since:])


def in_error_state(instance, version: str) -> str | None:
    """Why the instance does not behave as in the error state (FMI 3.0: Terminated), or None."""
    spec = VERSIONS[version]
    prefix = "fmi2" if version.startswith("2.0") else "fmi3"
    since = len(instance.log)
    probe = spec["error_probe"]
    status = spec["call"](instance, probe, spec["error_state"])
    if status != ERROR or not refusal_logged(instance, since, probe, STATE_PATTERNS[spec["error_state"]]):
        return (f"then {probe} returned {STATUS_NAMES[status]} (log: {instance.log[since:]}), not the "
                f"refusal of the {spec['error_state']} state")
    output = instance.variables.output()
    getter = f"{prefix}GetReal" if prefix == "fmi2" else f"{prefix}GetFloat64"
    values = (c_double * size_of(output))()
    status = instance.call(getter, (c_uint32 * 1)(output.valueReference), c_size_t(1),
                           values, *([] if prefix == "fmi2" else [c_size_t(size_of(output))]))
    if status not in (OK, WARNING):
        return f"then {getter} of an output returned {STATUS_NAMES[status]} (log: {instance.log[since:]})"
    return None


def check_cell(instance, version: str, function: str, state: str, fmu: Path) -> str | None:
    """Call ``function`` in ``state``; what differs from the standard, or None."""
    spec = VERSIONS[version]
    column = spec["column"](state)
    capability = spec["not_provided"].get(function)
    if capability is not None and spec.get("interface") and capability_declared(fmu, capability, spec["interface"]):
        capability = None  # declared where this interface's instances have it: the table holds
    foreign = function in spec.get("foreign", ()) and capability_declared(fmu, spec["foreign_interface"])
    if foreign:
        allowed, state_pattern, why = False, None, "no state: a function of the other interface"
    elif capability is not None:
        assert not capability_declared(fmu, capability), f"{function}: the FMU declares {capability}: test it"
        allowed, state_pattern, why = False, None, f"no state: the FMU does not declare {capability}"
    else:
        cell = spec["table"][function][column]
        # Model Exchange's condition 8 (fmi2SetTime in Event Mode) holds for a pure discrete-time FMU only.
        discrete_only = cell == spec.get("discrete_only_cell")
        allowed = cell != "." and not (discrete_only and Variables(fmu).description.numberOfContinuousStates > 0)
        state_pattern = STATE_PATTERNS[column]
        why = f"the table's cell is '{cell}'" if allowed else f"the table does not allow it in {column}"
    since = len(instance.log)
    try:
        status = spec["call"](instance, function, state)
    except Untestable as why_not:
        return f"{function} in {state}: cannot be called: {why_not}"
    answer = "no status" if status is None else STATUS_NAMES[status]
    if allowed:
        may_discard = function.endswith("Status") or function.endswith("DoStep")
        refused = status not in (None, OK, WARNING) and not (may_discard and status == DISCARD)
        if status is None:
            refused = any(status_ == ERROR for status_, _ in instance.log[since:])
        if refused:
            return f"{function} in {state}: {answer} (log: {instance.log[since:]}); allowed ({why})"
        return None
    if status != ERROR:
        return f"{function} in {state}: {answer} (log: {instance.log[since:]}); must be refused ({why})"
    if not refusal_logged(instance, since, function, state_pattern):
        return (f"{function} in {state}: refused, but no error message names {function}"
                f"{'' if state_pattern is None else ' and ' + column} (log: {instance.log[since:]})")
    after = in_error_state(instance, version)
    return None if after is None else f"{function} in {state}: refused, {after}"


# -- the tests ----------------------------------------------------------------------------

BLOCKS = ["planner", "controller", "plant"]
FMI2_FUNCTIONS = list(FMI2_TABLE)
FMI3_FUNCTIONS = list(FMI3_TABLE) + list(NOT_PROVIDED_3)


def cells(version: str, fmu: Path, state: str) -> list[str]:
    """Every function called once in ``state``, each on a fresh instance: the mismatches."""
    spec = VERSIONS[version]
    variables = Variables(fmu)
    identifier = variables.description.coSimulation.modelIdentifier
    library = spec["load"](unpacked(fmu) / "binaries" / spec["binaries"] / f"{identifier}.so")
    functions = list(dict.fromkeys([*spec["table"], *spec["foreign"], *spec["not_provided"]])) \
        if version.endswith("Model Exchange") else FMI2_FUNCTIONS if version == "2.0" else FMI3_FUNCTIONS
    donor = spec["instance"](library, fmu, variables, "donor")
    try:
        problems = spec["drive"](donor, spec["donor_state"])
        assert not problems, problems
        serialized = serialized_state(donor, version)
    finally:
        donor.free()
    mismatches = []
    for function in functions:
        instance = spec["instance"](library, fmu, variables, "probe")
        instance.serialized = serialized
        try:
            problems = spec["drive"](instance, state)
            if problems:
                return [f"cannot reach {state}: {problem}" for problem in problems]
            mismatch = check_cell(instance, version, function, state, fmu)
            if mismatch:
                mismatches.append(mismatch)
        finally:
            instance.free()
    return mismatches


def reachable(states: list[str]) -> list[tuple[str, str]]:
    """(block, state) pairs; the planner has no input, so none of its steps can be discarded."""
    return [(block, state) for block in BLOCKS for state in states
            if block != "planner" or state not in ("stepFailed", "StepModeAfterDiscard")]


@pytest.mark.parametrize("block, state", reachable(FMI2_STATES))
def test_every_fmi2_function_in_every_state_as_the_standard_says(flavour_fmus, block, state):
    mismatches = cells("2.0", flavour_fmus[block], state)
    assert not mismatches, f"{len(mismatches)} cell(s) of FMI 2.0.5 4.2.4:\n" + "\n".join(mismatches)


@pytest.mark.parametrize("block, state", reachable(list(FMI3_COLUMN)))
def test_every_fmi3_function_in_every_state_as_the_standard_says(fmi3_fmus, block, state):
    mismatches = cells("3.0", fmi3_fmus[block], state)
    assert not mismatches, f"{len(mismatches)} cell(s) of FMI 3.0.2 2.3/4.2:\n" + "\n".join(mismatches)


def model_exchange_blocks() -> list[str]:
    """The blocks whose Python-free FMU offers Model Exchange (from their C: the model description
    writer's interfaces)."""
    from phantom_cosim.fmu.native.model_exchange import INTERFACES

    models = {"plant": "PhantomPlant", "controller": "CartesianPid", "planner": "LinePlanner"}
    return [block for block in BLOCKS if models[block] in INTERFACES]


@pytest.mark.parametrize("block, state", [(block, state) for block in model_exchange_blocks()
                                          for state in FMI2_ME_STATES])
def test_every_fmi2_function_in_every_model_exchange_state_as_the_standard_says(native_fmus, block, state):
    assert read_model_description(str(native_fmus[block])).modelExchange is not None
    mismatches = cells("2.0 Model Exchange", native_fmus[block], state)
    assert not mismatches, f"{len(mismatches)} cell(s) of FMI 2.0.5 3.2.3:\n" + "\n".join(mismatches)


@pytest.mark.parametrize("block, state", [(block, state) for block in model_exchange_blocks()
                                          for state in FMI3_ME_COLUMN])
def test_every_fmi3_function_in_every_model_exchange_state_as_the_standard_says(fmi3_fmus, block, state):
    assert read_model_description(str(fmi3_fmus[block])).modelExchange is not None
    mismatches = cells("3.0 Model Exchange", fmi3_fmus[block], state)
    assert not mismatches, f"{len(mismatches)} cell(s) of FMI 3.0.2 2.3/3.2:\n" + "\n".join(mismatches)
