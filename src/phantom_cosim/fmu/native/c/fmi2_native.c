/* FMI 2.0 co-simulation entry points of the Python-free FMUs, the same for every block: the
 * state machine of fmi_states.h, FMI 2.0's rules on what may be set when (section 2.2.7, as
 * runtime/access.py states them for the Python FMUs), the values, the FMU states and the
 * messages. What the block computes is in its own file (native.h). */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "native.h"
#include "text.h"

void log_instance(Instance *c, fmi2Status status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    emit(c->name, &c->callbacks, c->logging_on, status, text);
    free(text);
}

void warn(Instance *c, const char *format, ...) {
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    log_instance(c, fmi2Warning, "%s: %s", c->name, text ? text : "(out of memory)");
    free(text);
}

int real_slot(const char *name) {
    for (size_t vr = 0; vr < block_variable_count; ++vr)
        if (block_variables[vr].kind == KIND_REAL && strcmp(block_variables[vr].name, name) == 0)
            return block_variables[vr].slot;
    return -1;
}

char *value_refusal(const Instance *c, const char *name, double value, double lower, double upper,
                    int lower_inclusive, const char *unit) {
    char number[FLOAT_TEXT];
    const char *space = unit && *unit ? " " : "";
    if (!isfinite(value))
        return text_format("%s: parameter %s = %s is not a finite number", c->name, name, float_repr(value, number));
    if (value < lower || (value == lower && !lower_inclusive) || value > upper)
        return text_format("%s: parameter %s = %s%s%s is outside the allowed range %c%g, %g]%s%s", c->name, name,
                           float_repr(value, number), space, unit ? unit : "", lower_inclusive ? '[' : '(', lower,
                           upper, space, unit ? unit : "");
    return NULL;
}

char *non_finite_input(const Instance *c) {
    char number[FLOAT_TEXT];
    for (size_t vr = 0; vr < block_variable_count; ++vr) {
        const Variable *v = &block_variables[vr];
        if (v->causality == CAUSALITY_INPUT && v->kind == KIND_REAL && !isfinite(c->reals[v->slot]))
            return text_format("%s = %s", v->name, float_repr(c->reals[v->slot], number));
    }
    return NULL;
}

/* -- the state machine --------------------------------------------------------------------- */

static int out_of_state(Instance *c, int function) {
    if (allowed_in(function, c->phase)) return 0;
    log_instance(c, fmi2Error, "%s: %s may not be called in %s", c->name, function_name(function),
                 phase_name(c->phase));
    c->phase = IN_ERROR;
    return 1;
}

#define BEGIN(function)                                   \
    Instance *c = component;                              \
    if (c == NULL) return fmi2Error;                      \
    if (out_of_state(c, CALL_##function)) return fmi2Error;

/* A refused call: logged, fmi2Error, the instance in error; `why` (a new text) is freed. */
static fmi2Status refuse(Instance *c, const char *function, char *why) {
    log_instance(c, fmi2Error, "%s: %s: %s", c->name, function, why ? why : "out of memory");
    free(why);
    c->phase = IN_ERROR;
    return fmi2Error;
}

/* Every variable at its start value, the block's data cleared: a new instance, or fmi2Reset. */
static void start_values(Instance *c) {
    for (size_t vr = 0; vr < block_variable_count; ++vr) {
        const Variable *v = &block_variables[vr];
        if (v->kind == KIND_REAL) c->reals[v->slot] = v->start;
        else c->integers[v->slot] = (int)v->start;
    }
    memset(c->block, 0, block_data_size);
    c->phase = INSTANTIATED;
    c->start_time = c->time = 0.0;
    c->last_step = fmi2OK;
    c->step_mode = 0;
    c->outputs_stale = 1;
}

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

static void free_instance(Instance *c) {
    if (c == NULL) return;
    free(c->name);
    free(c->reals);
    free(c->integers);
    free(c->block);
    free(c);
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
    const char *name = instanceName && *instanceName ? instanceName : block_model;
    if (fmuType != fmi2CoSimulation)
        return not_instantiated(name, functions, text_format("%s: %s is a co-simulation FMU; it cannot be "
                                                             "instantiated for model exchange", name, block_model));
    if (fmuGUID == NULL || strcmp(fmuGUID, fmu_guid) != 0)
        return not_instantiated(name, functions,
                                text_format("%s: GUID '%s' is not this binary's '%s': the binary and "
                                            "modelDescription.xml come from different builds",
                                            name, fmuGUID ? fmuGUID : "(null)", fmu_guid));
    Instance *c = calloc(1, sizeof *c);
    if (c != NULL) {
        c->name = strdup(name);
        c->reals = calloc(block_real_count + 1, sizeof *c->reals);
        c->integers = calloc(block_integer_count + 1, sizeof *c->integers);
        c->block = calloc(1, block_data_size + 1);
    }
    if (c == NULL || !c->name || !c->reals || !c->integers || !c->block) {
        free_instance(c);
        return not_instantiated(name, functions, text_format("%s: out of memory", name));
    }
    if (functions) c->callbacks = *functions;
    c->logging_on = loggingOn != 0;
    start_values(c);
    return c;
}

void fmi2FreeInstance(fmi2Component component) { free_instance(component); }

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    BEGIN(fmi2SetupExperiment)
    char *why = experiment_refusal(toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
    if (why != NULL) return refuse(c, "fmi2SetupExperiment", why);
    c->start_time = c->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    BEGIN(fmi2EnterInitializationMode)
    c->phase = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    BEGIN(fmi2ExitInitializationMode)
    char *why = block_start(c);
    if (why != NULL) return refuse(c, "fmi2ExitInitializationMode", why);
    c->step_mode = 1;
    c->outputs_stale = 1;
    c->phase = STEP_COMPLETE;
    return fmi2OK;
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

/* -- stepping ------------------------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN(fmi2DoStep)
    char *why = step_refusal(c->time, currentCommunicationPoint, communicationStepSize);
    if (why != NULL) return refuse(c, "fmi2DoStep", why);
    fmi2Status status = block_do_step(c, currentCommunicationPoint, communicationStepSize);
    if (status == fmi2OK) {
        c->time = currentCommunicationPoint + communicationStepSize;
        c->phase = STEP_COMPLETE;
        c->outputs_stale = 1;
    } else {
        c->phase = STEP_FAILED; /* nothing of the step was done: the last successful time stays */
        status = fmi2Discard;
    }
    c->last_step = status;
    return status;
}

fmi2Status fmi2CancelStep(fmi2Component component) {
    Instance *c = component;
    if (c) log_instance(c, fmi2Error, "%s: fmi2CancelStep: doStep never runs asynchronously", c->name);
    return fmi2Error;
}

#define STATUS_QUERY(function) BEGIN(function)

static fmi2Status no_such_status(Instance *c, const char *function, fmi2StatusKind kind) {
    log_instance(c, fmi2Error, "%s: %s has no status of kind %d (doStep never returns fmi2Pending)", c->name,
                 function, (int)kind);
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component component, const fmi2StatusKind s, fmi2Status *value) {
    STATUS_QUERY(fmi2GetStatus)
    if (s != fmi2DoStepStatus) return no_such_status(c, "fmi2GetStatus", s);
    *value = c->last_step;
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

/* Before a read: the outputs from the parameters and inputs before step mode, and those of a
 * direct-feedthrough block computed again after an input changed (runtime/access.py). */
static char *outputs_current(Instance *c) {
    if (!c->step_mode) {
        char *why = block_initial_outputs(c);
        if (why != NULL) return why;
    }
    if (block_direct_feedthrough && c->outputs_stale) {
        block_refresh_outputs(c);
        c->outputs_stale = 0;
    }
    return NULL;
}

static fmi2Status read_values(Instance *c, const char *function, const fmi2ValueReference vr[], size_t nvr,
                              Kind kind, double reals[], int integers[]) {
    if (nvr == 0) return fmi2OK;
    char *why = unknown_reference(vr, nvr, kind);
    if (why == NULL) why = outputs_current(c);
    if (why != NULL) return refuse(c, function, why);
    for (size_t i = 0; i < nvr; ++i) {
        const Variable *v = &block_variables[vr[i]];
        if (kind == KIND_REAL) reals[i] = c->reals[v->slot];
        else integers[i] = kind == KIND_BOOLEAN ? c->integers[v->slot] != 0 : c->integers[v->slot];
    }
    return fmi2OK;
}

/* ValueAccess.settable: why `value` may not be set into variable `vr` now (new text), or NULL. */
static char *not_settable(const Instance *c, fmi2ValueReference vr, double value) {
    const Variable *v = &block_variables[vr];
    char number[FLOAT_TEXT];
    if (v->causality == CAUSALITY_OUTPUT) return text_format("%s is an output: only the FMU sets it", v->name);
    if (v->causality != CAUSALITY_PARAMETER) return NULL;
    if (v->fixed && c->step_mode)
        return text_format("%s is a fixed parameter: it may be set only before fmi2ExitInitializationMode", v->name);
    if (v->kind == KIND_REAL && !isfinite(value))
        return text_format("parameter %s = %s is not a finite number", v->name, float_repr(value, number));
    if (!(v->minimum <= value && value <= v->maximum)) {
        if (v->kind == KIND_REAL) float_repr(value, number);
        else if (v->kind == KIND_BOOLEAN) strcpy(number, value != 0 ? "True" : "False");
        else snprintf(number, sizeof number, "%d", (int)value);
        return text_format("parameter %s = %s is outside its range [%g, %g]", v->name, number, v->minimum, v->maximum);
    }
    return NULL;
}

/* Every value is checked before any is set: a refused call changes nothing. */
static fmi2Status write_values(Instance *c, const char *function, const fmi2ValueReference vr[], size_t nvr,
                               Kind kind, const double reals[], const int integers[]) {
    if (nvr == 0) return fmi2OK;
    char *why = unknown_reference(vr, nvr, kind);
    for (size_t i = 0; why == NULL && i < nvr; ++i)
        why = not_settable(c, vr[i], kind == KIND_REAL ? reals[i] : (double)(kind == KIND_BOOLEAN ? integers[i] != 0
                                                                                                   : integers[i]));
    if (why != NULL) return refuse(c, function, why);
    for (size_t i = 0; i < nvr; ++i) {
        const Variable *v = &block_variables[vr[i]];
        if (kind == KIND_REAL) c->reals[v->slot] = reals[i];
        else c->integers[v->slot] = kind == KIND_BOOLEAN ? integers[i] != 0 : integers[i];
    }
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
    return refuse(c, function, text_format("no String variable has value reference %u", (unsigned)vr[0]));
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

/* -- FMU states: everything of the instance but its name, callbacks and logging ------------ */

#define STATE_MAGIC "phantom-cosim native FMU state, v1"
enum { MAGIC_SIZE = 40, GUID_SIZE = 64 };

/* Saved and serialized alike (native byte order: a serialized state is for the platform that
 * wrote it): this header, then the reals, the integers and the block's data. */
typedef struct {
    char magic[MAGIC_SIZE];
    char guid[GUID_SIZE];
    int32_t phase, last_step, step_mode, outputs_stale;
    double start_time, time;
    uint64_t size;     /* of the whole state, header included */
    uint64_t checksum; /* FNV-1a of what follows the header: a damaged state is refused */
} StateHeader;

static uint64_t checksum(const unsigned char *data, size_t size) {
    uint64_t hash = 14695981039346656037u;
    for (size_t i = 0; i < size; ++i) hash = (hash ^ data[i]) * 1099511628211u;
    return hash;
}

static size_t state_size(void) {
    return sizeof(StateHeader) + block_real_count * sizeof(double) + block_integer_count * sizeof(int) +
           block_data_size;
}

/* Why `state` (`size` bytes, or a saved state when size is 0) cannot be restored here, or NULL. */
static const char *unusable(const void *state, size_t size) {
    if (state == NULL) return "it is NULL";
    if (size != 0 && size < sizeof(StateHeader)) return "it is too short";
    StateHeader header;
    memcpy(&header, state, sizeof header);
    if (memcmp(header.magic, STATE_MAGIC, sizeof STATE_MAGIC) != 0) return "it was not saved by a phantom-cosim FMU";
    if (strncmp(header.guid, fmu_guid, GUID_SIZE) != 0) return "it was saved by another FMU (another GUID)";
    if (header.size != state_size() || (size != 0 && size != header.size)) return "its size is not the size it records";
    static const Phase phases[] = {INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED};
    int known = 0;
    for (size_t i = 0; i < sizeof phases / sizeof *phases; ++i) known |= header.phase == (int32_t)phases[i];
    if (!known) return "its phase is not one a state is saved in";
    if (header.checksum != checksum((const unsigned char *)state + sizeof header, header.size - sizeof header))
        return "the serialized FMU state is damaged (its contents do not match their checksum)";
    return NULL;
}

static fmi2Status refuse_state(Instance *c, const char *function, const char *why) {
    return refuse(c, function, text_format("the state cannot be used: %s (this is %s, GUID %s)", why, block_model,
                                           fmu_guid));
}

static void write_state(const Instance *c, unsigned char *out) {
    StateHeader header;
    memset(&header, 0, sizeof header);
    memcpy(header.magic, STATE_MAGIC, sizeof STATE_MAGIC);
    strncpy(header.guid, fmu_guid, GUID_SIZE - 1);
    header.phase = (int32_t)c->phase;
    header.last_step = (int32_t)c->last_step;
    header.step_mode = c->step_mode;
    header.outputs_stale = c->outputs_stale;
    header.start_time = c->start_time;
    header.time = c->time;
    header.size = state_size();
    unsigned char *payload = out + sizeof header, *next = payload;
    memcpy(next, c->reals, block_real_count * sizeof(double));
    next += block_real_count * sizeof(double);
    memcpy(next, c->integers, block_integer_count * sizeof(int));
    next += block_integer_count * sizeof(int);
    memcpy(next, c->block, block_data_size);
    header.checksum = checksum(payload, header.size - sizeof header);
    memcpy(out, &header, sizeof header);
}

static void read_state(Instance *c, const unsigned char *in) {
    StateHeader header;
    memcpy(&header, in, sizeof header);
    in += sizeof header;
    memcpy(c->reals, in, block_real_count * sizeof(double));
    in += block_real_count * sizeof(double);
    memcpy(c->integers, in, block_integer_count * sizeof(int));
    in += block_integer_count * sizeof(int);
    memcpy(c->block, in, block_data_size);
    c->phase = (Phase)header.phase;
    c->last_step = (fmi2Status)header.last_step;
    c->step_mode = header.step_mode;
    c->outputs_stale = header.outputs_stale;
    c->start_time = header.start_time;
    c->time = header.time;
}

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state) {
    BEGIN(fmi2GetFMUstate)
    if (state == NULL) return refuse(c, "fmi2GetFMUstate", text_format("the state pointer is NULL"));
    if (*state != NULL && unusable(*state, 0) != NULL)
        return refuse_state(c, "fmi2GetFMUstate", "the state to overwrite is not one");
    unsigned char *saved = *state != NULL ? *state : malloc(state_size());
    if (saved == NULL) return refuse(c, "fmi2GetFMUstate", text_format("out of memory"));
    write_state(c, saved);
    *state = saved;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state) {
    BEGIN(fmi2SetFMUstate)
    const char *why = unusable(state, 0);
    if (why != NULL) return refuse_state(c, "fmi2SetFMUstate", why);
    read_state(c, state);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state) {
    BEGIN(fmi2FreeFMUstate)
    if (state == NULL || *state == NULL) return fmi2OK;
    const char *why = unusable(*state, 0);
    if (why != NULL) return refuse_state(c, "fmi2FreeFMUstate", why);
    memset(*state, 0, MAGIC_SIZE); /* a second free is then refused, not a crash */
    free(*state);
    *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size) {
    BEGIN(fmi2SerializedFMUstateSize)
    const char *why = unusable(state, 0);
    if (why != NULL) return refuse_state(c, "fmi2SerializedFMUstateSize", why);
    *size = state_size();
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte serialized[], size_t size) {
    BEGIN(fmi2SerializeFMUstate)
    const char *why = unusable(state, 0);
    if (why != NULL) return refuse_state(c, "fmi2SerializeFMUstate", why);
    if (size != state_size())
        return refuse(c, "fmi2SerializeFMUstate", text_format("the buffer holds %zu bytes, the state needs %zu (from "
                                                              "fmi2SerializedFMUstateSize)", size, state_size()));
    memcpy(serialized, state, size);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate *state) {
    BEGIN(fmi2DeSerializeFMUstate)
    if (state == NULL) return refuse(c, "fmi2DeSerializeFMUstate", text_format("the state pointer is NULL"));
    const char *why = unusable(serialized, size);
    if (why != NULL) return refuse_state(c, "fmi2DeSerializeFMUstate", why);
    if (*state != NULL && unusable(*state, 0) != NULL) *state = NULL; /* not ours: a new one, the host's left alone */
    unsigned char *saved = *state != NULL ? *state : malloc(size);
    if (saved == NULL) return refuse(c, "fmi2DeSerializeFMUstate", text_format("out of memory"));
    memcpy(saved, serialized, size);
    *state = saved;
    return fmi2OK;
}

/* -- declared unsupported by the model description: refused with a message ---------------- */

static fmi2Status unsupported(fmi2Component component, const char *function) {
    Instance *c = component;
    if (c) log_instance(c, fmi2Error, "%s: %s is not supported by %s (see modelDescription.xml)", c->name, function,
                        block_model);
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],
                                        fmi2Real dz[]) {
    (void)u, (void)nu, (void)z, (void)nz, (void)dv, (void)dz;
    return unsupported(c, "fmi2GetDirectionalDerivative");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)nvr, (void)order, (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives");
}
