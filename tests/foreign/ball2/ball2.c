/* ball2: an FMI 2.0 Model Exchange FMU with a state event and a time event, for an importer's event handling:
   the ball of ../ball_model.h. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "ball_model.h"
#include "fmi2Functions.h"

/* The FMI signatures carry arguments that most of these functions do not need. */
#pragma GCC diagnostic ignored "-Wunused-parameter"

#define GUID "{8c1d3f52-7a9e-4b6d-a0c4-2f5e6d7b8a09}"

typedef struct {
    fmi2CallbackFunctions cb; /* a copy: the importer's struct need not outlive fmi2Instantiate */
    char name[64];
    Ball s;
} Instance;

__attribute__((format(printf, 2, 3))) static fmi2Status fail(Instance *m, const char *format, ...)
{
    char message[512];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    if (m && m->cb.logger)
        m->cb.logger(m->cb.componentEnvironment, m->name, fmi2Error, "logStatusError", "%s", message);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    return c ? fmi2OK : fmi2Error;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    if (!functions || !functions->allocateMemory || !functions->freeMemory || fmuType != fmi2ModelExchange ||
        !fmuGUID || strcmp(fmuGUID, GUID))
        return NULL;
    Instance *m = functions->allocateMemory(1, sizeof *m);
    if (!m)
        return NULL;
    memset(m, 0, sizeof *m);
    m->cb = *functions;
    snprintf(m->name, sizeof m->name, "%s", instanceName ? instanceName : "ball2");
    ball_start(&m->s);
    return m;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *m = c;
    if (m)
        m->cb.freeMemory(m);
}

static fmi2Status change_phase(fmi2Component c, const char *function, Phase from, Phase to)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    if (m->s.phase != from)
        return fail(m, "%s is not allowed in the current state", function);
    m->s.phase = to;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *m = c;
    if (!m || m->s.phase != INSTANTIATED)
        return fail(m, "fmi2SetupExperiment is allowed only before fmi2EnterInitializationMode");
    m->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return change_phase(c, __func__, INSTANTIATED, INITIALIZATION); }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return change_phase(c, __func__, INITIALIZATION, EVENT); }
fmi2Status fmi2EnterEventMode(fmi2Component c) { return change_phase(c, __func__, CONTINUOUS, EVENT); }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return change_phase(c, __func__, EVENT, CONTINUOUS); }

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *m = c;
    if (!m || (m->s.phase != EVENT && m->s.phase != CONTINUOUS))
        return fail(m, "fmi2Terminate is allowed only after fmi2ExitInitializationMode");
    m->s.phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    ball_start(&m->s);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (!ball_get(&m->s, vr[i], &value[i]))
            return fail(m, "fmi2GetReal: no Real has value reference %u", vr[i]);
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (!ball_set(&m->s, vr[i], value[i]))
            return fail(m, "fmi2SetReal: value reference %u cannot be set now", vr[i]);
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (!ball_get_integer(&m->s, vr[i], &value[i]))
            return fail(m, "fmi2GetInteger: no Integer has value reference %u", vr[i]);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++)
        if (!ball_set_integer(&m->s, vr[i], value[i]))
            return fail(m, "fmi2SetInteger: value reference %u cannot be set now", vr[i]);
    return fmi2OK;
}

static fmi2Status none_of_this_type(fmi2Component c, const char *function, size_t nvr)
{
    return nvr ? fail(c, "%s: ball2 has no variables of this type", function) : c ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    return none_of_this_type(c, __func__, nvr);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    return none_of_this_type(c, __func__, nvr);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    return none_of_this_type(c, __func__, nvr);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    return none_of_this_type(c, __func__, nvr);
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    if (m->s.phase != EVENT)
        return fail(m, "fmi2NewDiscreteStates is allowed only in Event Mode");
    memset(info, 0, sizeof *info);
    bool defined;
    info->valuesOfContinuousStatesChanged = ball_event(&m->s, &defined, &info->nextEventTime);
    info->nextEventTimeDefined = defined;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    if (!c)
        return fmi2Error;
    *enterEventMode = ball_step_event(&((Instance *)c)->s);
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    m->s.time = time;
    return fmi2OK;
}

static fmi2Status two_states(Instance *m, const char *function, size_t nx)
{
    if (!m)
        return fmi2Error;
    return nx == N_STATES ? fmi2OK : fail(m, "%s: ball2 has %d continuous states, not %zu", function, N_STATES, nx);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    Instance *m = c;
    if (two_states(m, __func__, nx) != fmi2OK)
        return fmi2Error;
    m->s.h = x[0];
    m->s.v = x[1];
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    Instance *m = c;
    if (two_states(m, __func__, nx) != fmi2OK)
        return fmi2Error;
    x[0] = m->s.h;
    x[1] = m->s.v;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx)
{
    Instance *m = c;
    if (two_states(m, __func__, nx) != fmi2OK)
        return fmi2Error;
    ball_derivatives(&m->s, dx);
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominal[], size_t nx)
{
    if (two_states(c, __func__, nx) != fmi2OK)
        return fmi2Error;
    nominal[0] = nominal[1] = 1;
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    if (nz != N_EVENT_INDICATORS)
        return fail(m, "fmi2GetEventIndicators: ball2 has %d event indicator, not %zu", N_EVENT_INDICATORS, nz);
    z[0] = m->s.h;
    return fmi2OK;
}

/* FMU states: copies of the Ball struct, allocated with the importer's allocator. */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *saved)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    if (!*saved && !(*saved = m->cb.allocateMemory(1, sizeof(Ball))))
        return fail(m, "fmi2GetFMUstate: out of memory");
    memcpy(*saved, &m->s, sizeof(Ball));
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate saved)
{
    Instance *m = c;
    if (!m || !saved)
        return fail(m, "fmi2SetFMUstate: no state given");
    memcpy(&m->s, saved, sizeof(Ball));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *saved)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    m->cb.freeMemory(*saved);
    *saved = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate saved, size_t *size)
{
    *size = sizeof(Ball);
    return c ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate saved, fmi2Byte bytes[], size_t size)
{
    if (size != sizeof(Ball))
        return fail(c, "fmi2SerializeFMUstate: %zu bytes, not %zu", size, sizeof(Ball));
    memcpy(bytes, saved, sizeof(Ball));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *saved)
{
    Instance *m = c;
    if (size != sizeof(Ball))
        return fail(m, "fmi2DeSerializeFMUstate: %zu bytes, not %zu", size, sizeof(Ball));
    if (!*saved && !(*saved = m->cb.allocateMemory(1, sizeof(Ball))))
        return fail(m, "fmi2DeSerializeFMUstate: out of memory");
    memcpy(*saved, bytes, sizeof(Ball));
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk, const fmi2Real dk[], fmi2Real du[])
{
    return fail(c, "fmi2GetDirectionalDerivative is not supported by ball2");
}
