/* FMI 2.0 co-simulation's state machine (section 4.2.4), shared by the project's binaries: the
 * states, one bit each, and the states each function may be called in. */
#ifndef PHANTOM_FMI_STATES_H
#define PHANTOM_FMI_STATES_H

/* doStep always completes before it returns, so stepInProgress and stepCanceled never occur. */
typedef enum {
    INSTANTIATED = 1 << 0,
    INITIALIZATION = 1 << 1,
    STEP_COMPLETE = 1 << 2,
    STEP_FAILED = 1 << 3, /* doStep returned fmi2Discard */
    TERMINATED = 1 << 4,
    IN_ERROR = 1 << 5,    /* a call returned fmi2Error: only reset, free and restoring a state */
} Phase;

const char *phase_name(Phase phase);

#define LIVE (INSTANTIATED | INITIALIZATION | STEP_COMPLETE | STEP_FAILED | TERMINATED | IN_ERROR)
#define READABLE (INITIALIZATION | STEP_COMPLETE | STEP_FAILED | TERMINATED | IN_ERROR)
#define SETTABLE (INSTANTIATED | INITIALIZATION | STEP_COMPLETE)
#define STEPPED (STEP_COMPLETE | STEP_FAILED | TERMINATED)

#define FMI_FUNCTIONS(X) \
    X(fmi2SetDebugLogging, LIVE) \
    X(fmi2SetupExperiment, INSTANTIATED) \
    X(fmi2EnterInitializationMode, INSTANTIATED) \
    X(fmi2ExitInitializationMode, INITIALIZATION) \
    X(fmi2Terminate, STEP_COMPLETE | STEP_FAILED) \
    X(fmi2Reset, LIVE) \
    X(fmi2GetReal, READABLE) \
    X(fmi2GetInteger, READABLE) \
    X(fmi2GetBoolean, READABLE) \
    X(fmi2GetString, READABLE) \
    X(fmi2SetReal, SETTABLE) \
    X(fmi2SetInteger, SETTABLE) \
    X(fmi2SetBoolean, SETTABLE) \
    X(fmi2SetString, SETTABLE) \
    X(fmi2GetFMUstate, LIVE) \
    X(fmi2SetFMUstate, LIVE) \
    X(fmi2FreeFMUstate, LIVE) \
    X(fmi2SerializedFMUstateSize, LIVE) \
    X(fmi2SerializeFMUstate, LIVE) \
    X(fmi2DeSerializeFMUstate, LIVE) \
    X(fmi2DoStep, STEP_COMPLETE) \
    X(fmi2GetStatus, STEPPED) \
    X(fmi2GetRealStatus, STEPPED) \
    X(fmi2GetIntegerStatus, STEPPED) \
    X(fmi2GetBooleanStatus, STEPPED) \
    X(fmi2GetStringStatus, STEPPED)

#define AS_INDEX(name, mask) CALL_##name,
enum { FMI_FUNCTIONS(AS_INDEX) };

/* The name of function number `function` (CALL_...), and whether it may be called in `phase`. */
const char *function_name(int function);
int allowed_in(int function, Phase phase);

/* Why the setup of an experiment cannot be used, as a new text, or NULL. */
char *experiment_refusal(int tolerance_defined, double tolerance, double start_time, int stop_time_defined,
                         double stop_time);
/* Why a doStep from `point` over `step` cannot follow the last communication point `expected`,
 * as a new text, or NULL: also a step that does not advance the time (t + h == t) and one that
 * ends past the stop time the host defined. The point may differ from `expected`, and the end
 * from the stop time, by the round-off of a host that adds t += h or computes t = k h (a few
 * units in the last place; far below any step). */
char *step_refusal(double expected, double point, double step, int stop_time_defined, double stop_time);

#endif
