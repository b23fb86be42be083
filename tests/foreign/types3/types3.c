/* types3: an FMI 3.0 Co-Simulation pass-through of every FMI 3.0 base type, standing in for FMUs that other
   tools export. Each output reads the storage of its input (direct feedthrough); time_out, counter and
   scaled_out are computed. It declares Event Mode and early return but runs without them when the importer
   passes eventModeUsed = earlyReturnAllowed = false. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

/* The FMI signatures carry arguments that most of these functions do not need. */
#pragma GCC diagnostic ignored "-Wunused-parameter"

#define TOKEN "{9c4e2a71-5b3d-4e8f-a0c6-7d1e2f3a4b03}"

/* The value references of modelDescription.xml. */
enum {
    V_TIME, V_F64_IN, V_F64_OUT, V_F32_IN, V_F32_OUT, V_I8_IN, V_I8_OUT, V_I32_IN, V_I32_OUT, V_I64_IN, V_I64_OUT,
    V_U64_IN, V_U64_OUT, V_B_IN, V_B_OUT, V_S_IN, V_S_OUT, V_E_IN, V_E_OUT, V_COUNTER, V_TIME_OUT, V_BLOB_IN,
    V_BLOB_OUT, V_TICK, V_LABEL, V_GAIN, V_SCALED, V_VEC_IN, V_VEC_OUT, V_N, V_SIZED_IN, V_SIZED_OUT, N_VR
};

/* The FMI 3.0 base types by their getters; an Enumeration is read and written as Int64. */
typedef enum { F64, F32, I8, U8, I16, U16, I32, U32, I64, U64, BOOL, STR, BIN, CLK } Kind;
static const size_t SIZE[] = {sizeof(fmi3Float64), sizeof(fmi3Float32), 1, 1, 2, 2, 4, 4, 8, 8, sizeof(fmi3Boolean)};

/* role: 'i' an input, 'p' a fixed parameter, 's' the structural parameter n (the size of sized_in and sized_out,
   which has no Configuration Mode to change it in), '-' computed (an output or the time). source: the value reference
   whose storage the variable reads, which makes each output pass its input through. */
static const struct {
    Kind kind;
    char role;
    size_t count;
    int source;
} VARS[N_VR] = {
    [V_TIME] = {F64, '-', 1, V_TIME},      [V_F64_IN] = {F64, 'i', 1, V_F64_IN},   [V_F64_OUT] = {F64, '-', 1, V_F64_IN},
    [V_F32_IN] = {F32, 'i', 1, V_F32_IN},  [V_F32_OUT] = {F32, '-', 1, V_F32_IN},  [V_I8_IN] = {I8, 'i', 1, V_I8_IN},
    [V_I8_OUT] = {I8, '-', 1, V_I8_IN},    [V_I32_IN] = {I32, 'i', 1, V_I32_IN},   [V_I32_OUT] = {I32, '-', 1, V_I32_IN},
    [V_I64_IN] = {I64, 'i', 1, V_I64_IN},  [V_I64_OUT] = {I64, '-', 1, V_I64_IN},  [V_U64_IN] = {U64, 'i', 1, V_U64_IN},
    [V_U64_OUT] = {U64, '-', 1, V_U64_IN}, [V_B_IN] = {BOOL, 'i', 1, V_B_IN},      [V_B_OUT] = {BOOL, '-', 1, V_B_IN},
    [V_S_IN] = {STR, 'i', 1, V_S_IN},      [V_S_OUT] = {STR, '-', 1, V_S_IN},      [V_E_IN] = {I64, 'i', 1, V_E_IN},
    [V_E_OUT] = {I64, '-', 1, V_E_IN},     [V_COUNTER] = {I32, '-', 1, V_COUNTER}, [V_TIME_OUT] = {F64, '-', 1, V_TIME},
    [V_BLOB_IN] = {BIN, 'i', 1, V_BLOB_IN}, [V_BLOB_OUT] = {BIN, '-', 1, V_BLOB_IN}, [V_TICK] = {CLK, 'i', 1, V_TICK},
    [V_LABEL] = {STR, 'p', 1, V_LABEL},    [V_GAIN] = {F64, 'p', 1, V_GAIN},       [V_SCALED] = {F64, '-', 1, V_SCALED},
    [V_VEC_IN] = {F64, 'i', 3, V_VEC_IN},  [V_VEC_OUT] = {F64, '-', 3, V_VEC_IN},  [V_N] = {U64, 's', 1, V_N},
    [V_SIZED_IN] = {F64, 'i', 3, V_SIZED_IN}, [V_SIZED_OUT] = {F64, '-', 3, V_SIZED_IN},
};

typedef enum { INSTANTIATED, INITIALIZATION, EVENT, STEP, TERMINATED } Phase;

typedef struct {
    char *name;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    fmi3Boolean event_mode_used;
    Phase phase;
    fmi3Float64 time;
    fmi3Clock tick;
    double store[N_VR][3]; /* the numeric values, as raw bytes of their kind (doubles for alignment) */
    char *text[N_VR];      /* owned copies of the strings */
    fmi3Byte *blob[N_VR];  /* owned copies of the binaries */
    size_t blob_size[N_VR];
} Instance;

__attribute__((format(printf, 2, 3))) static fmi3Status fail(Instance *m, const char *format, ...)
{
    char message[512];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    if (m && m->log)
        m->log(m->environment, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

static fmi3Status unsupported(fmi3Instance instance, const char *function)
{
    return fail(instance, "%s is not supported by types3", function);
}

static char *copy_text(const char *text)
{
    char *owned = malloc(strlen(text) + 1);
    if (owned)
        strcpy(owned, text);
    return owned;
}

static void set_text(Instance *m, int vr, char *owned)
{
    free(m->text[vr]);
    m->text[vr] = owned;
}

static void set_blob(Instance *m, int vr, fmi3Byte *owned, size_t size)
{
    free(m->blob[vr]);
    m->blob[vr] = owned;
    m->blob_size[vr] = size;
}

#define PUT(vr, value) memcpy(m->store[vr], &(value), sizeof(value))

static void start_values(Instance *m)
{
    static const fmi3Byte blob[] = {0x0a, 0x0b};
    memset(m->store, 0, sizeof m->store);
    m->time = 0;
    m->tick = fmi3ClockInactive;
    PUT(V_F64_IN, (fmi3Float64){0.5});
    PUT(V_F32_IN, (fmi3Float32){0.1f});
    PUT(V_I8_IN, (fmi3Int8){-5});
    PUT(V_I32_IN, (fmi3Int32){-100000});
    PUT(V_I64_IN, (fmi3Int64){1234567890123LL});
    PUT(V_U64_IN, (fmi3UInt64){UINT64_MAX});
    PUT(V_B_IN, (fmi3Boolean){fmi3True});
    PUT(V_E_IN, (fmi3Int64){3});
    PUT(V_COUNTER, (fmi3Int32){0});
    PUT(V_GAIN, (fmi3Float64){2});
    PUT(V_N, (fmi3UInt64){3});
    for (int i = 0; i < 3; i++) {
        m->store[V_VEC_IN][i] = i + 1;
        m->store[V_SIZED_IN][i] = i + 7;
    }
    set_text(m, V_S_IN, copy_text("fmi3"));
    set_text(m, V_LABEL, copy_text("none"));
    fmi3Byte *owned = malloc(sizeof blob);
    if (owned)
        memcpy(owned, blob, sizeof blob);
    set_blob(m, V_BLOB_IN, owned, owned ? sizeof blob : 0);
    m->phase = INSTANTIATED;
}

/* Brings the computed variables up to date before they are read. */
static void refresh(Instance *m)
{
    m->store[V_TIME][0] = m->time;
    m->store[V_SCALED][0] = m->store[V_GAIN][0] * m->store[V_F64_IN][0];
}

/* Whether vr is a variable of this kind that may be read, or set in the current phase. */
static int allowed(Instance *m, const char *function, fmi3ValueReference vr, Kind kind, int set)
{
    if (!m)
        return 0;
    if (vr >= N_VR || VARS[vr].kind != kind) {
        fail(m, "%s: value reference %u is not a variable of this type", function, vr);
        return 0;
    }
    if (set && VARS[vr].role == '-') {
        fail(m, "%s: value reference %u is an output or the time and cannot be set", function, vr);
        return 0;
    }
    if (set && VARS[vr].role == 's') {
        fail(m, "%s: value reference %u is a structural parameter, settable only in Configuration Mode, which this "
             "FMU does not have", function, vr);
        return 0;
    }
    if (set && VARS[vr].role == 'p' && m->phase != INSTANTIATED && m->phase != INITIALIZATION) {
        fail(m, "%s: value reference %u is a fixed parameter, settable only before fmi3ExitInitializationMode",
             function, vr);
        return 0;
    }
    return 1;
}

/* Copies the values of the numeric variables vr into out (a getter) or from in (a setter). */
static fmi3Status transfer(Instance *m, const char *function, const fmi3ValueReference vr[], size_t nvr, Kind kind,
                           void *out, const void *in, size_t nValues)
{
    size_t size = SIZE[kind], k = 0;
    if (!m)
        return fmi3Error;
    refresh(m);
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, function, vr[i], kind, in != NULL))
            return fmi3Error;
        size_t n = VARS[vr[i]].count;
        if (k + n > nValues)
            return fail(m, "%s: nValues = %zu is fewer than the variables' elements", function, nValues);
        if (out) {
            memcpy((char *)out + k * size, m->store[VARS[vr[i]].source], n * size);
        } else {
            if (vr[i] == V_E_IN) { /* e_in is of type Mode, whose items are 1 to 3 */
                fmi3Int64 item;
                memcpy(&item, (const char *)in + k * size, sizeof item);
                if (item < 1 || item > 3)
                    return fail(m, "%s: %lld is not an item of Mode", function, (long long)item);
            }
            memcpy(m->store[vr[i]], (const char *)in + k * size, n * size);
        }
        k += n;
    }
    if (k != nValues)
        return fail(m, "%s: nValues = %zu but the variables have %zu elements", function, nValues, k);
    return fmi3OK;
}

/* The ten numeric types differ only in their element type. */
#define NUMERIC_ACCESS(Type, kind)                                                                                   \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3##Type values[], \
                             size_t nValues)                                                                         \
    {                                                                                                                \
        return transfer(instance, __func__, vr, nvr, kind, values, NULL, nValues);                                  \
    }                                                                                                                \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,                      \
                             const fmi3##Type values[], size_t nValues)                                              \
    {                                                                                                                \
        return transfer(instance, __func__, vr, nvr, kind, NULL, values, nValues);                                  \
    }
NUMERIC_ACCESS(Float64, F64)
NUMERIC_ACCESS(Float32, F32)
NUMERIC_ACCESS(Int8, I8)
NUMERIC_ACCESS(UInt8, U8)
NUMERIC_ACCESS(Int16, I16)
NUMERIC_ACCESS(UInt16, U16)
NUMERIC_ACCESS(Int32, I32)
NUMERIC_ACCESS(UInt32, U32)
NUMERIC_ACCESS(Int64, I64)
NUMERIC_ACCESS(UInt64, U64)

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    return transfer(instance, __func__, vr, nvr, BOOL, values, NULL, nValues);
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    return transfer(instance, __func__, vr, nvr, BOOL, NULL, values, nValues);
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues)
{
    Instance *m = instance;
    if (nValues != nvr)
        return fail(m, "%s: nValues = %zu but nValueReferences = %zu", __func__, nValues, nvr);
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], STR, 0))
            return fmi3Error;
        values[i] = m->text[VARS[vr[i]].source]; /* valid until this string is next set */
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t nValues)
{
    Instance *m = instance;
    if (nValues != nvr)
        return fail(m, "%s: nValues = %zu but nValueReferences = %zu", __func__, nValues, nvr);
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], STR, 1))
            return fmi3Error;
        if (!values[i])
            return fail(m, "%s: NULL for value reference %u", __func__, vr[i]);
        char *owned = copy_text(values[i]); /* the importer's string may be freed as soon as this returns */
        if (!owned)
            return fail(m, "%s: out of memory", __func__);
        set_text(m, vr[i], owned);
    }
    return fmi3OK;
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    Instance *m = instance;
    if (nValues != nvr)
        return fail(m, "%s: nValues = %zu but nValueReferences = %zu", __func__, nValues, nvr);
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], BIN, 0))
            return fmi3Error;
        values[i] = m->blob[VARS[vr[i]].source];
        valueSizes[i] = m->blob_size[VARS[vr[i]].source];
    }
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    Instance *m = instance;
    if (nValues != nvr)
        return fail(m, "%s: nValues = %zu but nValueReferences = %zu", __func__, nValues, nvr);
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], BIN, 1))
            return fmi3Error;
        if (!values[i] && valueSizes[i])
            return fail(m, "%s: NULL for value reference %u", __func__, vr[i]);
        fmi3Byte *owned = malloc(valueSizes[i] ? valueSizes[i] : 1);
        if (!owned)
            return fail(m, "%s: out of memory", __func__);
        if (valueSizes[i])
            memcpy(owned, values[i], valueSizes[i]);
        set_blob(m, vr[i], owned, valueSizes[i]);
    }
    return fmi3OK;
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (m->phase != EVENT)
        return fail(m, "%s is allowed only in Event Mode", __func__);
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], CLK, 1))
            return fmi3Error;
        m->tick = values[i]; /* nothing depends on tick */
    }
    return fmi3OK;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    return instance ? fmi3OK : fmi3Error; /* errors are logged whatever the setting; there is nothing else to log */
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    if (!instantiationToken || strcmp(instantiationToken, TOKEN)) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError", "the instantiationToken is not " TOKEN);
        return NULL;
    }
    Instance *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    m->name = copy_text(instanceName ? instanceName : "types3");
    m->environment = instanceEnvironment;
    m->log = logMessage;
    m->event_mode_used = eventModeUsed; /* types3 never returns early, so earlyReturnAllowed changes nothing */
    start_values(m);
    return m;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError", "types3 supports Co-Simulation only");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError", "types3 supports Co-Simulation only");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *m = instance;
    if (!m)
        return;
    for (int vr = 0; vr < N_VR; vr++) {
        free(m->text[vr]);
        free(m->blob[vr]);
    }
    free(m->name);
    free(m);
}

static fmi3Status change_phase(fmi3Instance instance, const char *function, Phase from, Phase to)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (m->phase != from)
        return fail(m, "%s is not allowed in the current state", function);
    m->phase = to;
    return fmi3OK;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    Instance *m = instance;
    if (change_phase(instance, __func__, INSTANTIATED, INITIALIZATION) != fmi3OK)
        return fmi3Error;
    m->time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    Instance *m = instance;
    /* With Event Mode in use, the importer gets the initial event; otherwise stepping starts at once. */
    return change_phase(instance, __func__, INITIALIZATION, m && m->event_mode_used ? EVENT : STEP);
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    Instance *m = instance;
    if (m && !m->event_mode_used)
        return fail(m, "%s: the instance was created with eventModeUsed = false", __func__);
    return change_phase(instance, __func__, STEP, EVENT);
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance) { return change_phase(instance, __func__, EVENT, STEP); }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (m->phase != EVENT)
        return fail(m, "%s is allowed only in Event Mode", __func__);
    m->tick = fmi3ClockInactive;
    *discreteStatesNeedUpdate = *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = *valuesOfContinuousStatesChanged = *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (m->phase != STEP && m->phase != EVENT)
        return fail(m, "%s is allowed only in Step Mode or Event Mode", __func__);
    m->phase = TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    if (!instance)
        return fmi3Error;
    start_values(instance);
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (m->phase != STEP)
        return fail(m, "fmi3DoStep is allowed only in Step Mode");
    if (fabs(currentCommunicationPoint - m->time) > 1e-9 * fmax(1.0, fabs(m->time)))
        return fail(m, "fmi3DoStep: currentCommunicationPoint %.17g is not the current time %.17g",
                    currentCommunicationPoint, m->time);
    if (communicationStepSize < 0)
        return fail(m, "fmi3DoStep: negative communicationStepSize %g", communicationStepSize);
    fmi3Int32 counter;
    memcpy(&counter, m->store[V_COUNTER], sizeof counter);
    PUT(V_COUNTER, (fmi3Int32){counter + 1});
    m->time = currentCommunicationPoint + communicationStepSize;
    *eventHandlingNeeded = *terminateSimulation = *earlyReturn = fmi3False;
    *lastSuccessfulTime = m->time;
    return fmi3OK;
}

/* What types3 does not declare in modelDescription.xml: clock intervals and output clocks, FMU state,
   derivatives, dependencies per element, configuration, Model Exchange and Scheduled Execution. */
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference vr, size_t *n)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t elements[],
                                       fmi3ValueReference independents[], size_t independentElements[],
                                       fmi3DependencyKind kinds[], size_t n)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *state) { return unsupported(instance, __func__); }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState state) { return unsupported(instance, __func__); }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *state) { return unsupported(instance, __func__); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState state, size_t *size)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState state, fmi3Byte bytes[], size_t size)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte bytes[], size_t size, fmi3FMUState *state)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) { return unsupported(instance, __func__); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) { return unsupported(instance, __func__); }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[])
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 intervals[])
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Float64 shifts[])
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance) { return unsupported(instance, __func__); }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { return unsupported(instance, __func__); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { return unsupported(instance, __func__); }
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[], size_t nx)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 z[], size_t nz)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nx)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nz) { return unsupported(instance, __func__); }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nx)
{
    return unsupported(instance, __func__);
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    return unsupported(instance, __func__);
}
