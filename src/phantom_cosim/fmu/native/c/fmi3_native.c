/* FMI 3.0 co-simulation entry points of the Python-free FMUs, the same for every block, over
 * the core (native.c) that the FMI 2.0 layer uses too. The block's vectors and its waypoint
 * table are arrays here: one value reference each (block_arrays), its elements the core's
 * scalar variables; value reference 0 is the independent variable, time. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "native.h"
#include "text.h"

/* -- FMI 3.0's co-simulation states (section 5.3) without event mode ----------------------- */

#define FMI3_FUNCTIONS(X) \
    X(fmi3SetDebugLogging, LIVE) \
    X(fmi3EnterInitializationMode, INSTANTIATED) \
    X(fmi3ExitInitializationMode, INITIALIZATION) \
    X(fmi3Terminate, STEP_COMPLETE | STEP_FAILED) \
    X(fmi3Reset, LIVE) \
    X(fmi3GetValues, READABLE) \
    X(fmi3SetValues, SETTABLE) \
    X(fmi3FMUState, LIVE) \
    X(fmi3DoStep, STEP_COMPLETE)

#define AS_RULE(name, mask) RULE_##name = mask,
enum { FMI3_FUNCTIONS(AS_RULE) };

#define BEGIN(function, rule)                                                           \
    Instance *c = instance;                                                             \
    if (c == NULL) return fmi3Error;                                                    \
    if (out_of_state(c, (RULE_##rule & c->phase) != 0, #function)) return fmi3Error;

typedef struct {
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
} Host;

static const Host *host_of(const Instance *c) { return (const Host *)(const void *)c->host; }

static const char *category_of(Status status) {
    static const char *categories[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError"};
    return status <= STATUS_ERROR ? categories[status] : "logAll";
}

/* FMI 3.0's logger takes the message as it is (not a format) and no instance name. */
static void fmi3_sink(const Instance *c, Status status, const char *text) {
    if (!c->logging_on && status < STATUS_WARNING) return;
    const Host *host = host_of(c);
    if (host->log_message == NULL) fprintf(stderr, "%s: %s\n", c->name, text);
    else host->log_message(host->environment, (fmi3Status)status, category_of(status), text);
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    BEGIN(fmi3SetDebugLogging, fmi3SetDebugLogging)
    c->logging_on = loggingOn;
    return fmi3OK;
}

static fmi3Instance not_instantiated(const char *name, fmi3InstanceEnvironment environment,
                                     fmi3LogMessageCallback log_message, char *text) {
    const char *message = text ? text : "out of memory";
    if (log_message) log_message(environment, fmi3Error, "logStatusError", message);
    else fprintf(stderr, "%s: %s\n", name, message);
    free(text);
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)resourcePath, (void)visible, (void)earlyReturnAllowed, (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables, (void)intermediateUpdate;
    _Static_assert(sizeof(Host) <= sizeof ((Instance *)0)->host, "the host's callbacks fit");
    const char *name = instanceName && *instanceName ? instanceName : block_model;
    if (instantiationToken == NULL || strcmp(instantiationToken, fmu_guid) != 0)
        return not_instantiated(name, instanceEnvironment, logMessage,
                                text_format("%s: instantiation token '%s' is not this binary's '%s': the binary and "
                                            "modelDescription.xml come from different builds", name,
                                            instantiationToken ? instantiationToken : "(null)", fmu_guid));
    if (eventModeUsed)
        return not_instantiated(name, instanceEnvironment, logMessage,
                                text_format("%s: %s has no event mode (hasEventMode=\"false\")", name, block_model));
    Instance *c = new_instance(name, loggingOn, fmi3_sink);
    if (c == NULL) return not_instantiated(name, instanceEnvironment, logMessage, text_format("%s: out of memory", name));
    Host host = {instanceEnvironment, logMessage};
    memcpy(c->host, &host, sizeof host);
    c->exit_initialization = "fmi3ExitInitializationMode";
    return c;
}

static fmi3Instance not_co_simulation(fmi3String instanceName, fmi3InstanceEnvironment environment,
                                      fmi3LogMessageCallback log_message, const char *interface) {
    const char *name = instanceName && *instanceName ? instanceName : block_model;
    return not_instantiated(name, environment, log_message,
                            text_format("%s: %s is a co-simulation FMU; it cannot be instantiated for %s", name,
                                        block_model, interface));
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    return not_co_simulation(instanceName, instanceEnvironment, logMessage, "model exchange");
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn, (void)clockUpdate;
    (void)lockPreemption, (void)unlockPreemption;
    return not_co_simulation(instanceName, instanceEnvironment, logMessage, "scheduled execution");
}

void fmi3FreeInstance(fmi3Instance instance) { free_instance(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    BEGIN(fmi3EnterInitializationMode, fmi3EnterInitializationMode)
    char *why = experiment_refusal(toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
    if (why != NULL) return (fmi3Status)refuse(c, "fmi3EnterInitializationMode", why);
    c->start_time = c->time = startTime;
    c->stop_time_defined = stopTimeDefined != 0;
    c->stop_time = stopTime;
    c->phase = INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    BEGIN(fmi3ExitInitializationMode, fmi3ExitInitializationMode)
    return (fmi3Status)start_stepping(c, "fmi3ExitInitializationMode");
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    BEGIN(fmi3Terminate, fmi3Terminate)
    c->phase = TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    BEGIN(fmi3Reset, fmi3Reset)
    start_values(c);
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN(fmi3DoStep, fmi3DoStep)
    Status status = do_step(c, "fmi3DoStep", currentCommunicationPoint, communicationStepSize);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False; /* a discarded step can be retried from a state */
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = c->time;
    return (fmi3Status)status;
}

/* -- values: arrays of the core's scalars -------------------------------------------------- */

static const char *KIND_NAMES[] = {"Float64", "Int32", "Boolean"};

/* Why `vr` (nvr of them, to hold nValues values) are not variables of `kind`, as a new text, or NULL. */
static char *unknown_references(const fmi3ValueReference vr[], size_t nvr, Kind kind, size_t nValues) {
    size_t total = 0;
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] == 0 && kind == KIND_REAL) {
            total += 1;
            continue;
        }
        if (vr[i] == 0 || vr[i] > block_array_count || block_arrays[vr[i] - 1].kind != kind)
            return text_format("no %s variable has value reference %u", KIND_NAMES[kind], (unsigned)vr[i]);
        total += block_arrays[vr[i] - 1].count;
    }
    if (total != nValues)
        return text_format("the %zu value reference(s) hold %zu values, but nValues is %zu", nvr, total, nValues);
    return NULL;
}

static fmi3Status read_values(Instance *c, const char *function, const fmi3ValueReference vr[], size_t nvr,
                              Kind kind, size_t nValues, double out[]) {
    char *why = unknown_references(vr, nvr, kind, nValues);
    if (why == NULL && nvr > 0) why = outputs_current(c);
    if (why != NULL) return (fmi3Status)refuse(c, function, why);
    size_t k = 0;
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] == 0) {
            out[k++] = c->time;
            continue;
        }
        const ArrayVariable *array = &block_arrays[vr[i] - 1];
        for (size_t j = 0; j < array->count; ++j) out[k++] = scalar_value(c, array->first + j);
    }
    return fmi3OK;
}

/* Every value is checked before any is set: a refused call changes nothing. */
static fmi3Status write_values(Instance *c, const char *function, const fmi3ValueReference vr[], size_t nvr,
                               Kind kind, size_t nValues, const double in[]) {
    char *why = unknown_references(vr, nvr, kind, nValues);
    size_t k = 0;
    for (size_t i = 0; why == NULL && i < nvr; ++i) {
        if (vr[i] == 0) {
            why = text_format("time is the independent variable: only the FMU sets it");
            break;
        }
        const ArrayVariable *array = &block_arrays[vr[i] - 1];
        for (size_t j = 0; why == NULL && j < array->count; ++j) why = not_settable(c, array->first + j, in[k++]);
    }
    if (why != NULL) return (fmi3Status)refuse(c, function, why);
    k = 0;
    for (size_t i = 0; i < nvr; ++i) {
        const ArrayVariable *array = &block_arrays[vr[i] - 1];
        for (size_t j = 0; j < array->count; ++j) set_scalar(c, array->first + j, in[k++]);
    }
    c->outputs_stale = 1;
    return fmi3OK;
}

/* Values of the other types pass through doubles: Int32 and Boolean are exact in one. */
static double *buffer_of(size_t n) { return malloc((n ? n : 1) * sizeof(double)); }

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    BEGIN(fmi3GetFloat64, fmi3GetValues)
    return read_values(c, "fmi3GetFloat64", valueReferences, nValueReferences, KIND_REAL, nValues, values);
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    BEGIN(fmi3SetFloat64, fmi3SetValues)
    return write_values(c, "fmi3SetFloat64", valueReferences, nValueReferences, KIND_REAL, nValues, values);
}

#define DISCRETE_ACCESS(Type, ctype, kind, to_value)                                                              \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[],                  \
                             size_t nValueReferences, ctype values[], size_t nValues) {                           \
        BEGIN(fmi3Get##Type, fmi3GetValues)                                                                       \
        double *buffer = buffer_of(nValues);                                                                      \
        if (buffer == NULL) return (fmi3Status)refuse(c, "fmi3Get" #Type, text_format("out of memory"));          \
        fmi3Status status = read_values(c, "fmi3Get" #Type, valueReferences, nValueReferences, kind, nValues,     \
                                        buffer);                                                                  \
        for (size_t i = 0; status == fmi3OK && i < nValues; ++i) values[i] = to_value;                            \
        free(buffer);                                                                                             \
        return status;                                                                                            \
    }                                                                                                             \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[],                  \
                             size_t nValueReferences, const ctype values[], size_t nValues) {                     \
        BEGIN(fmi3Set##Type, fmi3SetValues)                                                                       \
        double *buffer = buffer_of(nValues);                                                                      \
        if (buffer == NULL) return (fmi3Status)refuse(c, "fmi3Set" #Type, text_format("out of memory"));          \
        for (size_t i = 0; i < nValues; ++i) buffer[i] = (double)values[i];                                       \
        fmi3Status status = write_values(c, "fmi3Set" #Type, valueReferences, nValueReferences, kind, nValues,    \
                                         buffer);                                                                 \
        free(buffer);                                                                                             \
        return status;                                                                                            \
    }

DISCRETE_ACCESS(Int32, fmi3Int32, KIND_INTEGER, (fmi3Int32)buffer[i])
DISCRETE_ACCESS(Boolean, fmi3Boolean, KIND_BOOLEAN, buffer[i] != 0.0)

/* Types the blocks have no variable of. */
static fmi3Status none_of_type(Instance *c, const char *function, const char *type, const fmi3ValueReference vr[],
                               size_t nvr) {
    if (nvr == 0) return fmi3OK;
    return (fmi3Status)refuse(c, function, text_format("no %s variable has value reference %u", type, (unsigned)vr[0]));
}

#define NO_SUCH_TYPE(Type, ctype)                                                                                 \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[],                  \
                             size_t nValueReferences, ctype values[], size_t nValues) {                           \
        (void)values, (void)nValues;                                                                              \
        BEGIN(fmi3Get##Type, fmi3GetValues)                                                                       \
        return none_of_type(c, "fmi3Get" #Type, #Type, valueReferences, nValueReferences);                        \
    }                                                                                                             \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[],                  \
                             size_t nValueReferences, const ctype values[], size_t nValues) {                     \
        (void)values, (void)nValues;                                                                              \
        BEGIN(fmi3Set##Type, fmi3SetValues)                                                                       \
        return none_of_type(c, "fmi3Set" #Type, #Type, valueReferences, nValueReferences);                        \
    }

NO_SUCH_TYPE(Float32, fmi3Float32)
NO_SUCH_TYPE(Int8, fmi3Int8)
NO_SUCH_TYPE(UInt8, fmi3UInt8)
NO_SUCH_TYPE(Int16, fmi3Int16)
NO_SUCH_TYPE(UInt16, fmi3UInt16)
NO_SUCH_TYPE(UInt32, fmi3UInt32)
NO_SUCH_TYPE(Int64, fmi3Int64)
NO_SUCH_TYPE(UInt64, fmi3UInt64)
NO_SUCH_TYPE(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)valueSizes, (void)values, (void)nValues;
    BEGIN(fmi3GetBinary, fmi3GetValues)
    return none_of_type(c, "fmi3GetBinary", "Binary", valueReferences, nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)valueSizes, (void)values, (void)nValues;
    BEGIN(fmi3SetBinary, fmi3SetValues)
    return none_of_type(c, "fmi3SetBinary", "Binary", valueReferences, nValueReferences);
}

/* -- FMU states (the core's complete state) ---------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    BEGIN(fmi3GetFMUState, fmi3FMUState)
    return (fmi3Status)get_state(c, "fmi3GetFMUState", FMUState);
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    BEGIN(fmi3SetFMUState, fmi3FMUState)
    return (fmi3Status)set_state(c, "fmi3SetFMUState", FMUState);
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    BEGIN(fmi3FreeFMUState, fmi3FMUState)
    return (fmi3Status)free_state(c, "fmi3FreeFMUState", FMUState);
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    BEGIN(fmi3SerializedFMUStateSize, fmi3FMUState)
    return (fmi3Status)serialized_size(c, "fmi3SerializedFMUStateSize", FMUState, size);
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    BEGIN(fmi3SerializeFMUState, fmi3FMUState)
    return (fmi3Status)serialize_state(c, "fmi3SerializeFMUState", "fmi3SerializedFMUStateSize", FMUState,
                                       serializedState, size);
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    BEGIN(fmi3DeserializeFMUState, fmi3FMUState)
    return (fmi3Status)deserialize_state(c, "fmi3DeserializeFMUState", serializedState, size, FMUState);
}

/* -- what the model description does not declare: refused with a message ------------------ */

/* Their parameters go unused: each of them only says no. */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#define UNSUPPORTED(name, ...) \
    fmi3Status name(fmi3Instance instance, __VA_ARGS__) { return (fmi3Status)unsupported(instance, #name); }
#define UNSUPPORTED_PLAIN(name) \
    fmi3Status name(fmi3Instance instance) { return (fmi3Status)unsupported(instance, #name); }

UNSUPPORTED_PLAIN(fmi3EnterEventMode)
UNSUPPORTED(fmi3GetClock, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Clock values[])
UNSUPPORTED(fmi3SetClock, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3Clock values[])
UNSUPPORTED(fmi3GetNumberOfVariableDependencies, fmi3ValueReference valueReference, size_t *nDependencies)
UNSUPPORTED(fmi3GetVariableDependencies, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
            fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
            fmi3DependencyKind dependencyKinds[], size_t nDependencies)
UNSUPPORTED(fmi3GetDirectionalDerivative, const fmi3ValueReference unknowns[], size_t nUnknowns,
            const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
            fmi3Float64 sensitivity[], size_t nSensitivity)
UNSUPPORTED(fmi3GetAdjointDerivative, const fmi3ValueReference unknowns[], size_t nUnknowns,
            const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
            fmi3Float64 sensitivity[], size_t nSensitivity)
UNSUPPORTED_PLAIN(fmi3EnterConfigurationMode)
UNSUPPORTED_PLAIN(fmi3ExitConfigurationMode)
UNSUPPORTED(fmi3GetIntervalDecimal, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
UNSUPPORTED(fmi3GetIntervalFraction, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
UNSUPPORTED(fmi3GetShiftDecimal, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            fmi3Float64 shifts[])
UNSUPPORTED(fmi3GetShiftFraction, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            fmi3UInt64 counters[], fmi3UInt64 resolutions[])
UNSUPPORTED(fmi3SetIntervalDecimal, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3Float64 intervals[])
UNSUPPORTED(fmi3SetIntervalFraction, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
UNSUPPORTED(fmi3SetShiftDecimal, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3Float64 shifts[])
UNSUPPORTED(fmi3SetShiftFraction, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
UNSUPPORTED_PLAIN(fmi3EvaluateDiscreteStates)
UNSUPPORTED(fmi3UpdateDiscreteStates, fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
            fmi3Boolean *nominalsOfContinuousStatesChanged, fmi3Boolean *valuesOfContinuousStatesChanged,
            fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
UNSUPPORTED_PLAIN(fmi3EnterContinuousTimeMode)
UNSUPPORTED(fmi3CompletedIntegratorStep, fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *enterEventMode,
            fmi3Boolean *terminateSimulation)
UNSUPPORTED(fmi3SetTime, fmi3Float64 time)
UNSUPPORTED(fmi3SetContinuousStates, const fmi3Float64 continuousStates[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetContinuousStateDerivatives, fmi3Float64 derivatives[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetEventIndicators, fmi3Float64 eventIndicators[], size_t nEventIndicators)
UNSUPPORTED(fmi3GetContinuousStates, fmi3Float64 continuousStates[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetNominalsOfContinuousStates, fmi3Float64 nominals[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetNumberOfEventIndicators, size_t *nEventIndicators)
UNSUPPORTED(fmi3GetNumberOfContinuousStates, size_t *nContinuousStates)
UNSUPPORTED_PLAIN(fmi3EnterStepMode)
UNSUPPORTED(fmi3GetOutputDerivatives, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
UNSUPPORTED(fmi3ActivateModelPartition, fmi3ValueReference clockReference, fmi3Float64 activationTime)
#pragma GCC diagnostic pop
