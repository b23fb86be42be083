/* misbehaving2: an FMI 2.0 Co-Simulation planner that holds its first waypoint, until a doStep from fail_at on does
   what MISBEHAVE, given when it is compiled, says: dereference NULL (segfault), abort, _exit(3), never return
   (hang) or recurse without end (stack). The FMU faults that no FMI status can report. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"

/* The FMI signatures carry arguments that most of these functions do not need. */
#pragma GCC diagnostic ignored "-Wunused-parameter"

#define GUID "{3d6c1f0a-7b2e-4c59-8a41-0f9e8d7c6b02}"
#define SEGFAULT 1
#define ABORT 2
#define EXIT 3
#define HANG 4
#define STACK 5
#ifndef MISBEHAVE
#error "compile with -DMISBEHAVE=SEGFAULT, ABORT, EXIT, HANG or STACK"
#endif

enum { R_P_REF, R_V_REF = 3, R_SPEED = 6, R_WAYPOINTS = 7, R_FAIL_AT = 19, N_REAL };
enum { I_N_WAYPOINTS, I_SEGMENT, N_INTEGER };
enum { B_DONE, N_BOOLEAN };

typedef struct {
    fmi2CallbackFunctions cb;
    int stepping;    /* after fmi2ExitInitializationMode */
    double time;
    fmi2Real real[N_REAL];
    fmi2Integer integer[N_INTEGER];
} Instance;

static fmi2Status fail(Instance *m, const char *message)
{
    if (m->cb.logger)
        m->cb.logger(m->cb.componentEnvironment, "misbehaving2", fmi2Error, "logStatusError", "%s", message);
    return fmi2Error;
}

static void start_values(Instance *m)
{
    static const double first[3] = {-0.04, 0.0, 0.04};
    memset(m->real, 0, sizeof m->real);
    for (int row = 0; row < 4; row++)
        memcpy(&m->real[R_WAYPOINTS + 3 * row], first, sizeof first);
    m->real[R_SPEED] = 0.1;
    m->integer[I_N_WAYPOINTS] = 4;
    m->integer[I_SEGMENT] = 1;
    m->stepping = 0;
    m->time = 0;
}

#if MISBEHAVE == STACK
#pragma GCC diagnostic ignored "-Winfinite-recursion"
static int deeper(int depth)
{
    volatile char frame[4096];
    frame[0] = (char)depth;
    return deeper(depth + 1) + frame[0]; /* not a tail call: every frame stays */
}
#endif

static void misbehave(void)
{
#if MISBEHAVE == SEGFAULT
    volatile int *nowhere = NULL;
    *nowhere = 1;
#elif MISBEHAVE == ABORT
    abort();
#elif MISBEHAVE == EXIT
    _exit(3);
#elif MISBEHAVE == HANG
    for (;;)
        pause();
#elif MISBEHAVE == STACK
    deeper(0);
#endif
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[])
{
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    if (!functions || !functions->allocateMemory || fmuType != fmi2CoSimulation || !fmuGUID ||
        strcmp(fmuGUID, GUID) != 0)
        return NULL;
    Instance *m = functions->allocateMemory(1, sizeof *m);
    if (!m)
        return NULL;
    memset(m, 0, sizeof *m);
    m->cb = *functions;
    start_values(m);
    return m;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *m = c;
    if (m)
        m->cb.freeMemory(m);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    ((Instance *)c)->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    ((Instance *)c)->stepping = 1;
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c) { return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c)
{
    start_values(c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *m = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_REAL)
            return fail(m, "fmi2GetReal: no such value reference");
        value[i] = vr[i] < R_V_REF ? m->real[R_WAYPOINTS + vr[i]] : m->real[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_INTEGER)
            return fail(c, "fmi2GetInteger: no such value reference");
        value[i] = ((Instance *)c)->integer[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_BOOLEAN)
            return fail(c, "fmi2GetBoolean: no such value reference");
        value[i] = fmi2True;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    return fail(c, "fmi2GetString: misbehaving2 has no String variable");
}

/* Parameters only, and only before fmi2ExitInitializationMode: outputs and fixed parameters are refused after. */
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *m = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] < R_SPEED || vr[i] >= N_REAL || m->stepping)
            return fail(m, "fmi2SetReal: not a parameter, or set after initialization");
        m->real[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    Instance *m = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != I_N_WAYPOINTS || m->stepping)
            return fail(m, "fmi2SetInteger: not a parameter, or set after initialization");
        m->integer[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    return fail(c, "fmi2SetBoolean: done is an output");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    return fail(c, "fmi2SetString: misbehaving2 has no String variable");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *m = c;
    if (!m->stepping)
        return fail(m, "fmi2DoStep before fmi2ExitInitializationMode");
    if (currentCommunicationPoint >= m->real[R_FAIL_AT] - 1e-9)
        misbehave();
    m->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    *value = ((Instance *)c)->time;
    return s == fmi2LastSuccessfulTime ? fmi2OK : fail(c, "fmi2GetRealStatus: not supported");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    *value = fmi2False;
    return s == fmi2Terminated ? fmi2OK : fail(c, "fmi2GetBooleanStatus: not supported");
}

/* What misbehaving2 does not declare: FMU state, derivatives, asynchronous steps, Model Exchange. */
#define UNSUPPORTED return fail(c, "not supported by misbehaving2")
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { UNSUPPORTED; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { UNSUPPORTED; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { UNSUPPORTED; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { UNSUPPORTED; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { UNSUPPORTED; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { UNSUPPORTED; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk, const fmi2Real dk[], fmi2Real du[])
{
    UNSUPPORTED;
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    UNSUPPORTED;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    UNSUPPORTED;
}
fmi2Status fmi2CancelStep(fmi2Component c) { UNSUPPORTED; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { UNSUPPORTED; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) { UNSUPPORTED; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) { UNSUPPORTED; }
fmi2Status fmi2EnterEventMode(fmi2Component c) { UNSUPPORTED; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) { UNSUPPORTED; }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { UNSUPPORTED; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    UNSUPPORTED;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { UNSUPPORTED; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) { UNSUPPORTED; }
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) { UNSUPPORTED; }
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) { UNSUPPORTED; }
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) { UNSUPPORTED; }
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real n[], size_t nx) { UNSUPPORTED; }
