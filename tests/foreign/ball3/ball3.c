/* ball3: the FMI 3.0 twin of ball2, a Model Exchange FMU with a state event and a time event: the ball of
   ../ball_model.h. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ball_model.h"
#include "fmi3Functions.h"

/* The FMI signatures carry arguments that most of these functions do not need. */
#pragma GCC diagnostic ignored "-Wunused-parameter"

#define TOKEN "{3b7e9a41-5c2d-4f80-b6e1-9d0a8c7f6e53}"

typedef struct {
    char name[64];
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    Ball s;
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
    return fail(instance, "%s is not supported by ball3", function);
}

#define FIXTURE "ball3"
#include "fmi3_model_exchange_only.h"

/* ball3 has Float64 and Int32 variables. */
NO_VARIABLES(Float32)
NO_VARIABLES(Int8)
NO_VARIABLES(UInt8)
NO_VARIABLES(Int16)
NO_VARIABLES(UInt16)
NO_VARIABLES(UInt32)
NO_VARIABLES(Int64)
NO_VARIABLES(UInt64)
NO_VARIABLES(Boolean)
NO_VARIABLES(String)

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    return instance ? fmi3OK : fmi3Error;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    if (!instantiationToken || strcmp(instantiationToken, TOKEN))
        return NULL;
    Instance *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    snprintf(m->name, sizeof m->name, "%s", instanceName ? instanceName : "ball3");
    m->environment = instanceEnvironment;
    m->log = logMessage;
    ball_start(&m->s);
    return m;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

static fmi3Status change_phase(fmi3Instance instance, const char *function, Phase from, Phase to)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (m->s.phase != from)
        return fail(m, "%s is not allowed in the current state", function);
    m->s.phase = to;
    return fmi3OK;
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    Instance *m = instance;
    if (change_phase(instance, __func__, INSTANTIATED, INITIALIZATION) != fmi3OK)
        return fmi3Error;
    m->s.time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    return change_phase(instance, __func__, INITIALIZATION, EVENT);
}
fmi3Status fmi3EnterEventMode(fmi3Instance instance) { return change_phase(instance, __func__, CONTINUOUS, EVENT); }
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return change_phase(instance, __func__, EVENT, CONTINUOUS);
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    Instance *m = instance;
    if (!m || (m->s.phase != EVENT && m->s.phase != CONTINUOUS))
        return fail(m, "fmi3Terminate is allowed only after fmi3ExitInitializationMode");
    m->s.phase = TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    ball_start(&m->s);
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    Instance *m = instance;
    if (!m || nValues != nvr)
        return fail(m, "fmi3GetFloat64: nValues = %zu but nValueReferences = %zu", nValues, nvr);
    for (size_t i = 0; i < nvr; i++)
        if (!ball_get(&m->s, vr[i], &values[i]))
            return fail(m, "fmi3GetFloat64: no Float64 has value reference %u", vr[i]);
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    Instance *m = instance;
    if (!m || nValues != nvr)
        return fail(m, "fmi3SetFloat64: nValues = %zu but nValueReferences = %zu", nValues, nvr);
    for (size_t i = 0; i < nvr; i++)
        if (!ball_set(&m->s, vr[i], values[i]))
            return fail(m, "fmi3SetFloat64: value reference %u cannot be set now", vr[i]);
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    for (size_t i = 0; i < nvr; i++)
        if (!ball_get_integer(&m->s, vr[i], &values[i]))
            return fail(m, "fmi3GetInt32: no Int32 has value reference %u", vr[i]);
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    for (size_t i = 0; i < nvr; i++)
        if (!ball_set_integer(&m->s, vr[i], values[i]))
            return fail(m, "fmi3SetInt32: value reference %u cannot be set now", vr[i]);
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (m->s.phase != EVENT)
        return fail(m, "fmi3UpdateDiscreteStates is allowed only in Event Mode");
    *discreteStatesNeedUpdate = *terminateSimulation = *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = ball_event(&m->s, nextEventTimeDefined, nextEventTime);
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    if (!instance)
        return fmi3Error;
    *enterEventMode = ball_step_event(&((Instance *)instance)->s);
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    m->s.time = time;
    return fmi3OK;
}

static fmi3Status sized(Instance *m, const char *function, size_t n, size_t expected)
{
    if (!m)
        return fmi3Error;
    return n == expected ? fmi3OK : fail(m, "%s: %zu values, ball3 has %zu", function, n, expected);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx)
{
    Instance *m = instance;
    if (sized(m, __func__, nx, N_STATES) != fmi3OK)
        return fmi3Error;
    m->s.h = x[0];
    m->s.v = x[1];
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx)
{
    Instance *m = instance;
    if (sized(m, __func__, nx, N_STATES) != fmi3OK)
        return fmi3Error;
    x[0] = m->s.h;
    x[1] = m->s.v;
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[], size_t nx)
{
    Instance *m = instance;
    if (sized(m, __func__, nx, N_STATES) != fmi3OK)
        return fmi3Error;
    ball_derivatives(&m->s, dx);
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nx)
{
    if (sized(instance, __func__, nx, N_STATES) != fmi3OK)
        return fmi3Error;
    nominals[0] = nominals[1] = 1;
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 z[], size_t nz)
{
    Instance *m = instance;
    if (sized(m, __func__, nz, N_EVENT_INDICATORS) != fmi3OK)
        return fmi3Error;
    z[0] = m->s.h;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nx)
{
    *nx = N_STATES;
    return instance ? fmi3OK : fmi3Error;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nz)
{
    *nz = N_EVENT_INDICATORS;
    return instance ? fmi3OK : fmi3Error;
}

/* FMU states: copies of the Ball struct. */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *saved)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (!*saved && !(*saved = malloc(sizeof(Ball))))
        return fail(m, "fmi3GetFMUState: out of memory");
    memcpy(*saved, &m->s, sizeof(Ball));
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState saved)
{
    Instance *m = instance;
    if (!m || !saved)
        return fail(m, "fmi3SetFMUState: no state given");
    memcpy(&m->s, saved, sizeof(Ball));
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *saved)
{
    free(*saved);
    *saved = NULL;
    return instance ? fmi3OK : fmi3Error;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState saved, size_t *size)
{
    *size = sizeof(Ball);
    return instance ? fmi3OK : fmi3Error;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState saved, fmi3Byte bytes[], size_t size)
{
    if (sized(instance, __func__, size, sizeof(Ball)) != fmi3OK)
        return fmi3Error;
    memcpy(bytes, saved, sizeof(Ball));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte bytes[], size_t size, fmi3FMUState *saved)
{
    Instance *m = instance;
    if (sized(m, __func__, size, sizeof(Ball)) != fmi3OK)
        return fmi3Error;
    if (!*saved && !(*saved = malloc(sizeof(Ball))))
        return fail(m, "fmi3DeserializeFMUState: out of memory");
    memcpy(*saved, bytes, sizeof(Ball));
    return fmi3OK;
}
