/* types2: an FMI 2.0 Co-Simulation pass-through of every FMI 2.0 type, standing in for FMUs that other tools
   export. Outputs are computed from the inputs whenever they are read (direct feedthrough). Value references
   restart at 0 for each base type, as in modelDescription.xml. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"

/* The FMI signatures carry arguments that most of these functions do not need. */
#pragma GCC diagnostic ignored "-Wunused-parameter"

#define GUID "{6b0f3c1e-2d4a-4f57-9e83-1a2b3c4d5e02}"

enum { R_TIME, R_IN, R_OUT, R_SCALED, R_TIME_OUT, R_SPARE, R_GAIN, N_REAL };  /* real_alias shares R_OUT */
enum { I_IN, I_OUT, I_COUNTER, I_ENUM_IN, I_ENUM_OUT, I_MODE, I_MODE_OUT, N_INTEGER };
enum { B_IN, B_OUT, N_BOOLEAN };
enum { S_IN, S_OUT, S_LABEL, S_LABEL_OUT, N_STRING };

/* Per value reference: 'i' an input, 'p' a fixed parameter, '-' computed (output or time). */
static const char REAL_ROLE[N_REAL] = "-i---ip";
static const char INTEGER_ROLE[N_INTEGER] = "i--i-p-";
static const char BOOLEAN_ROLE[N_BOOLEAN] = "i-";
static const char STRING_ROLE[N_STRING] = "i-p-";

/* Per value reference: the stored value it reads, so that every output passes its input through. */
static const int REAL_SOURCE[N_REAL] = {R_TIME, R_IN, R_IN, R_SCALED, R_TIME, R_SPARE, R_GAIN};
static const int INTEGER_SOURCE[N_INTEGER] = {I_IN, I_IN, I_COUNTER, I_ENUM_IN, I_ENUM_IN, I_MODE, I_MODE};
static const int BOOLEAN_SOURCE[N_BOOLEAN] = {B_IN, B_IN};
static const int STRING_SOURCE[N_STRING] = {S_IN, S_IN, S_LABEL, S_LABEL};

typedef enum { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED } Phase;

typedef struct {
    fmi2CallbackFunctions cb; /* a copy: the importer's struct need not outlive fmi2Instantiate */
    char *name;
    Phase phase;
    fmi2Real real[N_REAL];
    fmi2Integer integer[N_INTEGER];
    fmi2Boolean boolean[N_BOOLEAN];
    char *string[N_STRING]; /* owned copies, allocated with the importer's allocateMemory */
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
    return fail(c, "%s is not supported by types2", function);
}

static char *copy(Instance *m, const char *text)
{
    char *owned = m->cb.allocateMemory(strlen(text) + 1, 1);
    if (owned)
        strcpy(owned, text);
    return owned;
}

static void set_string(Instance *m, int vr, char *owned)
{
    if (m->string[vr])
        m->cb.freeMemory(m->string[vr]);
    m->string[vr] = owned;
}

static void start_values(Instance *m)
{
    memset(m->real, 0, sizeof m->real);
    m->real[R_IN] = 1.5;
    m->real[R_SPARE] = 7.5;
    m->real[R_GAIN] = 2;
    memset(m->integer, 0, sizeof m->integer);
    m->integer[I_IN] = 3;
    m->integer[I_ENUM_IN] = 2;
    m->integer[I_MODE] = 1;
    m->boolean[B_IN] = fmi2False;
    set_string(m, S_IN, copy(m, "hello"));
    set_string(m, S_LABEL, copy(m, "none"));
    m->phase = INSTANTIATED;
}

/* Whether vr (of the type whose roles are given) may be read, or set in the current phase. */
static int allowed(Instance *m, const char *function, fmi2ValueReference vr, size_t n, const char *roles, int set)
{
    if (!m)
        return 0;
    if (vr >= n) {
        fail(m, "%s: no variable of this type has value reference %u", function, vr);
        return 0;
    }
    if (set && roles[vr] == '-') {
        fail(m, "%s: value reference %u is an output or the time and cannot be set", function, vr);
        return 0;
    }
    if (set && roles[vr] == 'p' && m->phase != INSTANTIATED && m->phase != INITIALIZATION) {
        fail(m, "%s: value reference %u is a fixed parameter, settable only before fmi2ExitInitializationMode",
             function, vr);
        return 0;
    }
    return 1;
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
    const char *problem = fmuType != fmi2CoSimulation          ? "types2 supports Co-Simulation only"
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
    m->name = copy(m, instanceName ? instanceName : "types2");
    start_values(m);
    return m;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *m = c;
    if (!m)
        return;
    for (int i = 0; i < N_STRING; i++)
        set_string(m, i, NULL);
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
    m->real[R_TIME] = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    return change_phase(c, __func__, INSTANTIATED, INITIALIZATION);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) { return change_phase(c, __func__, INITIALIZATION, STEPPING); }

fmi2Status fmi2Terminate(fmi2Component c) { return change_phase(c, __func__, STEPPING, TERMINATED); }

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
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], N_REAL, REAL_ROLE, 0))
            return fmi2Error;
        value[i] = vr[i] == R_SCALED ? m->real[R_GAIN] * m->real[R_IN] : m->real[REAL_SOURCE[vr[i]]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    Instance *m = c;
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], N_INTEGER, INTEGER_ROLE, 0))
            return fmi2Error;
        value[i] = m->integer[INTEGER_SOURCE[vr[i]]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    Instance *m = c;
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], N_BOOLEAN, BOOLEAN_ROLE, 0))
            return fmi2Error;
        value[i] = m->boolean[BOOLEAN_SOURCE[vr[i]]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    Instance *m = c;
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], N_STRING, STRING_ROLE, 0))
            return fmi2Error;
        value[i] = m->string[STRING_SOURCE[vr[i]]]; /* valid until this string is next set */
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *m = c;
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], N_REAL, REAL_ROLE, 1))
            return fmi2Error;
        m->real[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    Instance *m = c;
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], N_INTEGER, INTEGER_ROLE, 1))
            return fmi2Error;
        /* enum_in and mode are of type Mode, whose items are 1 to 3 */
        if ((vr[i] == I_ENUM_IN || vr[i] == I_MODE) && (value[i] < 1 || value[i] > 3))
            return fail(m, "%s: %d is not an item of Mode (value reference %u)", __func__, value[i], vr[i]);
        m->integer[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    Instance *m = c;
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], N_BOOLEAN, BOOLEAN_ROLE, 1))
            return fmi2Error;
        m->boolean[vr[i]] = value[i] ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    Instance *m = c;
    for (size_t i = 0; i < nvr; i++) {
        if (!allowed(m, __func__, vr[i], N_STRING, STRING_ROLE, 1))
            return fmi2Error;
        if (!value[i])
            return fail(m, "%s: NULL for value reference %u", __func__, vr[i]);
        char *owned = copy(m, value[i]); /* the importer's string may be freed as soon as this returns */
        if (!owned)
            return fail(m, "%s: out of memory", __func__);
        set_string(m, vr[i], owned);
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *m = c;
    if (!m)
        return fmi2Error;
    if (m->phase != STEPPING)
        return fail(m, "fmi2DoStep is allowed only after fmi2ExitInitializationMode");
    if (fabs(currentCommunicationPoint - m->real[R_TIME]) > 1e-9 * fmax(1.0, fabs(m->real[R_TIME])))
        return fail(m, "fmi2DoStep: currentCommunicationPoint %.17g is not the current time %.17g",
                    currentCommunicationPoint, m->real[R_TIME]);
    if (communicationStepSize < 0)
        return fail(m, "fmi2DoStep: negative communicationStepSize %g", communicationStepSize);
    m->real[R_TIME] = currentCommunicationPoint + communicationStepSize;
    m->integer[I_COUNTER]++;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *m = c;
    if (!m || s != fmi2LastSuccessfulTime)
        return unsupported(c, "fmi2GetRealStatus other than fmi2LastSuccessfulTime");
    *value = m->real[R_TIME];
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (!c || s != fmi2Terminated)
        return unsupported(c, "fmi2GetBooleanStatus other than fmi2Terminated");
    *value = fmi2False; /* types2 never asks to end the simulation */
    return fmi2OK;
}

/* What types2 does not declare in modelDescription.xml: FMU state, derivatives, asynchronous steps, Model
   Exchange. */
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
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    return unsupported(c, __func__);
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    return unsupported(c, __func__);
}
fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, __func__); }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) { return unsupported(c, __func__); }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v)
{
    return unsupported(c, __func__);
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v)
{
    return unsupported(c, __func__);
}
fmi2Status fmi2EnterEventMode(fmi2Component c) { return unsupported(c, __func__); }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) { return unsupported(c, __func__); }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return unsupported(c, __func__); }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    return unsupported(c, __func__);
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { return unsupported(c, __func__); }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) { return unsupported(c, __func__); }
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) { return unsupported(c, __func__); }
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz) { return unsupported(c, __func__); }
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) { return unsupported(c, __func__); }
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real n[], size_t nx)
{
    return unsupported(c, __func__);
}
