/* me_only2: an FMI 2.0 Model Exchange FMU without Co-Simulation, standing in for FMUs that other tools export
   for an importer's own solver: one continuous state x with der(x) = -k x. It exports the common and the Model
   Exchange functions only, as such an FMU may. */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

/* The FMI signatures carry arguments that most of these functions do not need. */
#pragma GCC diagnostic ignored "-Wunused-parameter"

#define GUID "{2e7a9d14-c3b5-4a68-8f90-5b4c3d2e1f04}"

enum { V_TIME, V_X, V_DER_X, V_K, N_VR };

typedef enum { INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED } Phase;

typedef struct {
    fmi2CallbackFunctions cb; /* a copy: the importer's struct need not outlive fmi2Instantiate */
    char *name;
    Phase phase;
    fmi2Real time, x, k;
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

static fmi2Status unsupported(fmi2Component c, const char *function)
{
    return fail(c, "%s is not supported by me_only2", function);
}

static void start_values(Instance *m)
{
    m->time = 0;
    m->x = 1;
    m->k = 1;
    m->phase = INSTANTIATED;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    return c ? fmi2OK : fmi2Error; /* errors are logged whatever the setting; there is nothing else to log */
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    if (!functions || !functions->allocateMemory || !functions->freeMemory)
        return NULL;
    const char *problem = fmuType != fmi2ModelExchange         ? "me_only2 supports Model Exchange only"
                          : !fmuGUID || strcmp(fmuGUID, GUID) ? "the GUID does not match " GUID
                                                               : NULL;
    if (problem) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError", "%s",
                              problem);
        return NULL;
    }
    Instance *m = functions->allocateMemory(1, sizeof *m);
    if (!m)
        return NULL;
    memset(m, 0, sizeof *m); /* not every importer's allocateMemory clears memory as calloc does */
    m->cb = *functions;
    const char *name = instanceName ? instanceName : "me_only2";
    m->name = m->cb.allocateMemory(strlen(name) + 1, 1);
    if (m->name)
        strcpy(m->name, name);
    start_values(m);
    return m;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *m = c;
    if (!m)
        return;
    if (m->name)
        m->cb.freeMemory(m->name);
    m->cb.freeMemory(m);
}

static fmi2Status change_phase(fmi2Component c, const char *function, Phase from, Phase to)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    if (m->phase != from)
        return fail(m, "%s is not allowed in the current state", function);
    m->phase = to;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    if (m->phase != INSTANTIATED)
        return fail(m, "fmi2SetupExperiment is allowed only before fmi2EnterInitializationMode");
    m->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    return change_phase(c, __func__, INSTANTIATED, INITIALIZATION);
}

/* Model Exchange leaves Initialization Mode for Event Mode, where the importer handles the initial event. */
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return change_phase(c, __func__, INITIALIZATION, EVENT); }
fmi2Status fmi2EnterEventMode(fmi2Component c) { return change_phase(c, __func__, CONTINUOUS, EVENT); }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return change_phase(c, __func__, EVENT, CONTINUOUS); }

fmi2Status fmi2Terminate(fmi2Component c)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    if (m->phase != EVENT && m->phase != CONTINUOUS)
        return fail(m, "fmi2Terminate is allowed only after fmi2ExitInitializationMode");
    m->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    if (!c)
        return fmi2Error;
    start_values(c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
        case V_TIME: value[i] = m->time; break;
        case V_X: value[i] = m->x; break;
        case V_DER_X: value[i] = -m->k * m->x; break;
        case V_K: value[i] = m->k; break;
        default: return fail(m, "fmi2GetReal: no Real has value reference %u", vr[i]);
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        /* x (initial="exact") and k (fixed) take values only before initialization ends; after it the
           importer moves x with fmi2SetContinuousStates. */
        if ((vr[i] != V_X && vr[i] != V_K) || (m->phase != INSTANTIATED && m->phase != INITIALIZATION))
            return fail(m, "fmi2SetReal: value reference %u cannot be set now", vr[i]);
        *(vr[i] == V_X ? &m->x : &m->k) = value[i];
    }
    return fmi2OK;
}

/* me_only2 has Real variables only. */
static fmi2Status no_variables(fmi2Component c, const char *function, size_t nvr)
{
    return nvr ? fail(c, "%s: me_only2 has no variables of this type", function) : c ? fmi2OK : fmi2Error;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    return no_variables(c, __func__, nvr);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    return no_variables(c, __func__, nvr);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    return no_variables(c, __func__, nvr);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    return no_variables(c, __func__, nvr);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    return no_variables(c, __func__, nvr);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    return no_variables(c, __func__, nvr);
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    if (m->phase != EVENT)
        return fail(m, "fmi2NewDiscreteStates is allowed only in Event Mode");
    memset(info, 0, sizeof *info); /* no discrete states, no time events, x never jumps */
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    if (!c)
        return fmi2Error;
    *enterEventMode = *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    m->time = time;
    return fmi2OK;
}

static fmi2Status one_state(Instance *m, const char *function, size_t nx)
{
    if (!m)
        return fmi2Error;
    return nx == 1 ? fmi2OK : fail(m, "%s: me_only2 has 1 continuous state, not %zu", function, nx);
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    Instance *m = c;
    if (one_state(m, __func__, nx) != fmi2OK)
        return fmi2Error;
    m->x = x[0];
    return fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    Instance *m = c;
    if (one_state(m, __func__, nx) != fmi2OK)
        return fmi2Error;
    x[0] = m->x;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx)
{
    Instance *m = c;
    if (one_state(m, __func__, nx) != fmi2OK)
        return fmi2Error;
    dx[0] = -m->k * m->x;
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real nominal[], size_t nx)
{
    if (one_state(c, __func__, nx) != fmi2OK)
        return fmi2Error;
    nominal[0] = 1;
    return fmi2OK;
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz)
{
    return nz ? fail(c, "fmi2GetEventIndicators: me_only2 has no event indicators") : c ? fmi2OK : fmi2Error;
}

/* What me_only2 does not declare in modelDescription.xml: FMU state and directional derivatives. */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { return unsupported(c, __func__); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { return unsupported(c, __func__); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { return unsupported(c, __func__); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { return unsupported(c, __func__); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n)
{
    return unsupported(c, __func__);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s)
{
    return unsupported(c, __func__);
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk, const fmi2Real dk[], fmi2Real du[])
{
    return unsupported(c, __func__);
}
