/* me_only3: an FMI 3.0 Model Exchange FMU without Co-Simulation, standing in for FMUs that other tools export
   for an importer's own solver: one continuous state x with der(x) = -k x. FMI 3.0 importers (fmpy among them)
   load every fmi3 function, so the Co-Simulation and Scheduled Execution ones are exported as errors. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

/* The FMI signatures carry arguments that most of these functions do not need. */
#pragma GCC diagnostic ignored "-Wunused-parameter"

#define TOKEN "{5d8b1f26-e4c7-4b39-9a02-6c5d4e3f2a05}"

enum { V_TIME, V_X, V_DER_X, V_K, N_VR };

typedef enum { INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED } Phase;

typedef struct {
    char *name;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    Phase phase;
    fmi3Float64 time, x, k;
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
    return fail(instance, "%s is not supported by me_only3", function);
}

static void start_values(Instance *m)
{
    m->time = 0;
    m->x = 1;
    m->k = 1;
    m->phase = INSTANTIATED;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    return instance ? fmi3OK : fmi3Error; /* errors are logged whatever the setting; there is nothing else to log */
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    if (!instantiationToken || strcmp(instantiationToken, TOKEN)) {
        if (logMessage)
            logMessage(instanceEnvironment, fmi3Error, "logStatusError", "the instantiationToken is not " TOKEN);
        return NULL;
    }
    Instance *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    const char *name = instanceName ? instanceName : "me_only3";
    m->name = malloc(strlen(name) + 1);
    if (m->name)
        strcpy(m->name, name);
    m->environment = instanceEnvironment;
    m->log = logMessage;
    start_values(m);
    return m;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *m = instance;
    if (!m)
        return;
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

/* Model Exchange leaves Initialization Mode for Event Mode, where the importer handles the initial event. */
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
    if (!m)
        return fmi3Error;
    if (m->phase != EVENT && m->phase != CONTINUOUS)
        return fail(m, "fmi3Terminate is allowed only after fmi3ExitInitializationMode");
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

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (nValues != nvr)
        return fail(m, "fmi3GetFloat64: nValues = %zu but nValueReferences = %zu", nValues, nvr);
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
        case V_TIME: values[i] = m->time; break;
        case V_X: values[i] = m->x; break;
        case V_DER_X: values[i] = -m->k * m->x; break;
        case V_K: values[i] = m->k; break;
        default: return fail(m, "fmi3GetFloat64: no Float64 has value reference %u", vr[i]);
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (nValues != nvr)
        return fail(m, "fmi3SetFloat64: nValues = %zu but nValueReferences = %zu", nValues, nvr);
    for (size_t i = 0; i < nvr; i++) {
        /* x (initial="exact") and k (fixed) take values only before initialization ends; after it the
           importer moves x with fmi3SetContinuousStates. */
        if ((vr[i] != V_X && vr[i] != V_K) || (m->phase != INSTANTIATED && m->phase != INITIALIZATION))
            return fail(m, "fmi3SetFloat64: value reference %u cannot be set now", vr[i]);
        *(vr[i] == V_X ? &m->x : &m->k) = values[i];
    }
    return fmi3OK;
}

/* me_only3 has Float64 variables only. */
#define FIXTURE "me_only3"
#include "fmi3_model_exchange_only.h"

NO_VARIABLES(Float32)
NO_VARIABLES(Int8)
NO_VARIABLES(UInt8)
NO_VARIABLES(Int16)
NO_VARIABLES(UInt16)
NO_VARIABLES(Int32)
NO_VARIABLES(UInt32)
NO_VARIABLES(Int64)
NO_VARIABLES(UInt64)
NO_VARIABLES(Boolean)
NO_VARIABLES(String)

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    if (m->phase != EVENT)
        return fail(m, "fmi3UpdateDiscreteStates is allowed only in Event Mode");
    /* no discrete states, no time events, x never jumps */
    *discreteStatesNeedUpdate = *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = *valuesOfContinuousStatesChanged = *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    if (!instance)
        return fmi3Error;
    *enterEventMode = *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    Instance *m = instance;
    if (!m)
        return fmi3Error;
    m->time = time;
    return fmi3OK;
}

static fmi3Status one_state(Instance *m, const char *function, size_t nx)
{
    if (!m)
        return fmi3Error;
    return nx == 1 ? fmi3OK : fail(m, "%s: me_only3 has 1 continuous state, not %zu", function, nx);
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t nx)
{
    Instance *m = instance;
    if (one_state(m, __func__, nx) != fmi3OK)
        return fmi3Error;
    m->x = x[0];
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t nx)
{
    Instance *m = instance;
    if (one_state(m, __func__, nx) != fmi3OK)
        return fmi3Error;
    x[0] = m->x;
    return fmi3OK;
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 dx[], size_t nx)
{
    Instance *m = instance;
    if (one_state(m, __func__, nx) != fmi3OK)
        return fmi3Error;
    dx[0] = -m->k * m->x;
    return fmi3OK;
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nx)
{
    if (one_state(instance, __func__, nx) != fmi3OK)
        return fmi3Error;
    nominals[0] = 1;
    return fmi3OK;
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 z[], size_t nz)
{
    return nz ? fail(instance, "fmi3GetEventIndicators: me_only3 has no event indicators")
           : instance ? fmi3OK
                      : fmi3Error;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nx)
{
    if (!instance)
        return fmi3Error;
    *nx = 1;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nz)
{
    if (!instance)
        return fmi3Error;
    *nz = 0;
    return fmi3OK;
}

/* What me_only3 does not declare in modelDescription.xml: FMU state. */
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
