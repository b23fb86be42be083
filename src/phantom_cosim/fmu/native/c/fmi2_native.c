/* FMI 2.0 co-simulation entry points of the Python-free FMUs, the same for every block: FMI
 * 2.0's state table (fmi_states.h, shared with the pythonfmu binary) over the core (native.c). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "emit.h"
#include "fmi2Functions.h"
#include "native.h"
#include "text.h"

static const fmi2CallbackFunctions *callbacks_of(const Instance *c) {
    return (const fmi2CallbackFunctions *)(const void *)c->host;
}

static void fmi2_sink(const Instance *c, Status status, const char *text) {
    emit(c->name, callbacks_of(c), c->logging_on, (fmi2Status)status, text);
}

#define BEGIN(function)                                                                           \
    Instance *c = component;                                                                      \
    if (c == NULL) return fmi2Error;                                                              \
    if (out_of_state(c, allowed_in(CALL_##function, c->phase), #function)) return fmi2Error;

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    BEGIN(fmi2SetDebugLogging)
    c->logging_on = loggingOn != 0;
    return fmi2OK;
}

static fmi2Component not_instantiated(const char *name, const fmi2CallbackFunctions *functions, char *text) {
    emit(name, functions, 1, fmi2Error, text);
    free(text);
    return NULL;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; /* the FMU has no resources */
    (void)visible;
    _Static_assert(sizeof(fmi2CallbackFunctions) <= sizeof ((Instance *)0)->host, "the callbacks fit");
    const char *name = instanceName && *instanceName ? instanceName : block_model;
    if (fmuType != fmi2CoSimulation)
        return not_instantiated(name, functions, text_format("%s: %s is a co-simulation FMU; it cannot be "
                                                             "instantiated for model exchange", name, block_model));
    if (fmuGUID == NULL || strcmp(fmuGUID, fmu_guid) != 0)
        return not_instantiated(name, functions,
                                text_format("%s: GUID '%s' is not this binary's '%s': the binary and "
                                            "modelDescription.xml come from different builds",
                                            name, fmuGUID ? fmuGUID : "(null)", fmu_guid));
    Instance *c = new_instance(name, loggingOn != 0, fmi2_sink);
    if (c == NULL) return not_instantiated(name, functions, text_format("%s: out of memory", name));
    if (functions) memcpy(c->host, functions, sizeof *functions);
    c->exit_initialization = "fmi2ExitInitializationMode";
    return c;
}

void fmi2FreeInstance(fmi2Component component) { free_instance(component); }

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    BEGIN(fmi2SetupExperiment)
    char *why = experiment_refusal(toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
    if (why != NULL) return (fmi2Status)refuse(c, "fmi2SetupExperiment", why);
    c->start_time = c->time = startTime;
    c->stop_time_defined = stopTimeDefined != 0;
    c->stop_time = stopTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    BEGIN(fmi2EnterInitializationMode)
    c->phase = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    BEGIN(fmi2ExitInitializationMode)
    return (fmi2Status)start_stepping(c, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component component) {
    BEGIN(fmi2Terminate)
    c->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component component) {
    BEGIN(fmi2Reset)
    start_values(c);
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN(fmi2DoStep)
    return (fmi2Status)do_step(c, "fmi2DoStep", currentCommunicationPoint, communicationStepSize);
}

fmi2Status fmi2CancelStep(fmi2Component component) {
    Instance *c = component;
    if (c) log_instance(c, STATUS_ERROR, "%s: fmi2CancelStep: doStep never runs asynchronously", c->name);
    return fmi2Error;
}

#define STATUS_QUERY(function) BEGIN(function)

static fmi2Status no_such_status(Instance *c, const char *function, fmi2StatusKind kind) {
    log_instance(c, STATUS_ERROR, "%s: %s has no status of kind %d (doStep never returns fmi2Pending)", c->name,
                 function, (int)kind);
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component component, const fmi2StatusKind s, fmi2Status *value) {
    STATUS_QUERY(fmi2GetStatus)
    if (s != fmi2DoStepStatus) return no_such_status(c, "fmi2GetStatus", s);
    *value = (fmi2Status)c->last_step;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value) {
    STATUS_QUERY(fmi2GetRealStatus)
    if (s != fmi2LastSuccessfulTime) return no_such_status(c, "fmi2GetRealStatus", s);
    *value = c->time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component component, const fmi2StatusKind s, fmi2Integer *value) {
    (void)value;
    STATUS_QUERY(fmi2GetIntegerStatus)
    return no_such_status(c, "fmi2GetIntegerStatus", s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component component, const fmi2StatusKind s, fmi2Boolean *value) {
    STATUS_QUERY(fmi2GetBooleanStatus)
    if (s != fmi2Terminated) return no_such_status(c, "fmi2GetBooleanStatus", s);
    *value = fmi2False; /* a discarded step can be retried from a restored state */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component component, const fmi2StatusKind s, fmi2String *value) {
    (void)value;
    STATUS_QUERY(fmi2GetStringStatus)
    return no_such_status(c, "fmi2GetStringStatus", s);
}

/* -- values -------------------------------------------------------------------------------- */

static const char *KIND_NAMES[] = {"Real", "Integer", "Boolean"};

/* Why a vr is not a variable of `kind` (a new text), or NULL. */
static char *unknown_reference(const fmi2ValueReference vr[], size_t nvr, Kind kind) {
    for (size_t i = 0; i < nvr; ++i)
        if (vr[i] >= block_variable_count || block_variables[vr[i]].kind != kind)
            return text_format("no %s variable has value reference %u", KIND_NAMES[kind], (unsigned)vr[i]);
    return NULL;
}

static fmi2Status read_values(Instance *c, const char *function, const fmi2ValueReference vr[], size_t nvr,
                              Kind kind, double reals[], int integers[]) {
    if (nvr == 0) return fmi2OK;
    char *why = unknown_reference(vr, nvr, kind);
    if (why == NULL) why = outputs_current(c);
    if (why != NULL) return (fmi2Status)refuse(c, function, why);
    for (size_t i = 0; i < nvr; ++i) {
        if (kind == KIND_REAL) reals[i] = scalar_value(c, vr[i]);
        else integers[i] = (int)scalar_value(c, vr[i]);
    }
    return fmi2OK;
}

/* Every value is checked before any is set: a refused call changes nothing. */
static fmi2Status write_values(Instance *c, const char *function, const fmi2ValueReference vr[], size_t nvr,
                               Kind kind, const double reals[], const int integers[]) {
    if (nvr == 0) return fmi2OK;
    char *why = unknown_reference(vr, nvr, kind);
    for (size_t i = 0; why == NULL && i < nvr; ++i)
        why = not_settable(c, vr[i], kind == KIND_REAL ? reals[i] : (double)(kind == KIND_BOOLEAN ? integers[i] != 0
                                                                                                   : integers[i]));
    if (why != NULL) return (fmi2Status)refuse(c, function, why);
    for (size_t i = 0; i < nvr; ++i) set_scalar(c, vr[i], kind == KIND_REAL ? reals[i] : (double)integers[i]);
    c->outputs_stale = 1;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    BEGIN(fmi2GetReal)
    return read_values(c, "fmi2GetReal", vr, nvr, KIND_REAL, value, NULL);
}

fmi2Status fmi2GetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    BEGIN(fmi2GetInteger)
    return read_values(c, "fmi2GetInteger", vr, nvr, KIND_INTEGER, NULL, value);
}

fmi2Status fmi2GetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    BEGIN(fmi2GetBoolean)
    return read_values(c, "fmi2GetBoolean", vr, nvr, KIND_BOOLEAN, NULL, value);
}

fmi2Status fmi2SetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    BEGIN(fmi2SetReal)
    return write_values(c, "fmi2SetReal", vr, nvr, KIND_REAL, value, NULL);
}

fmi2Status fmi2SetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    BEGIN(fmi2SetInteger)
    return write_values(c, "fmi2SetInteger", vr, nvr, KIND_INTEGER, NULL, value);
}

fmi2Status fmi2SetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    BEGIN(fmi2SetBoolean)
    return write_values(c, "fmi2SetBoolean", vr, nvr, KIND_BOOLEAN, NULL, value);
}

/* The blocks have no String variable. */
static fmi2Status no_strings(Instance *c, const char *function, const fmi2ValueReference vr[], size_t nvr) {
    if (nvr == 0) return fmi2OK;
    return (fmi2Status)refuse(c, function, text_format("no String variable has value reference %u", (unsigned)vr[0]));
}

fmi2Status fmi2GetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    (void)value;
    BEGIN(fmi2GetString)
    return no_strings(c, "fmi2GetString", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)value;
    BEGIN(fmi2SetString)
    return no_strings(c, "fmi2SetString", vr, nvr);
}

/* -- FMU states (the core's complete state) ---------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state) {
    BEGIN(fmi2GetFMUstate)
    return (fmi2Status)get_state(c, "fmi2GetFMUstate", state);
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state) {
    BEGIN(fmi2SetFMUstate)
    return (fmi2Status)set_state(c, "fmi2SetFMUstate", state);
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state) {
    BEGIN(fmi2FreeFMUstate)
    return (fmi2Status)free_state(c, "fmi2FreeFMUstate", state);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size) {
    BEGIN(fmi2SerializedFMUstateSize)
    return (fmi2Status)serialized_size(c, "fmi2SerializedFMUstateSize", state, size);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte serialized[], size_t size) {
    BEGIN(fmi2SerializeFMUstate)
    return (fmi2Status)serialize_state(c, "fmi2SerializeFMUstate", "fmi2SerializedFMUstateSize", state,
                                       (unsigned char *)serialized, size);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate *state) {
    BEGIN(fmi2DeSerializeFMUstate)
    return (fmi2Status)deserialize_state(c, "fmi2DeSerializeFMUstate", (const unsigned char *)serialized, size, state);
}

/* -- declared unsupported by the model description: refused with a message ---------------- */

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                        fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)dz;
    return (fmi2Status)unsupported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return (fmi2Status)unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return (fmi2Status)unsupported(c, "fmi2GetRealOutputDerivatives");
}
