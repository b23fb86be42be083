/* The FMI 2.0 co-simulation shell, the same for every FMU of the project (a Python-free block or
 * the bridge to a Python slave, over block.h): FMI 2.0's state machine (section 4.2.4), the
 * instance name and the host's logger and memory, the time rules, the GUID check, the instances
 * and FMU states handed out, and the FMU-state record. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "block.h"
#include "fmi2Functions.h"
#include "registry.h"
#include "state_record.h"
#include "text.h"
#include "time_rules.h"

/* -- the states, one bit each, and the states each function may be called in -------------- */

/* doStep always completes before it returns, so stepInProgress and stepCanceled never occur. */
typedef enum {
    INSTANTIATED = 1 << 0,
    INITIALIZATION = 1 << 1,
    STEP_COMPLETE = 1 << 2,
    STEP_FAILED = 1 << 3, /* doStep returned fmi2Discard */
    TERMINATED = 1 << 4,
    IN_ERROR = 1 << 5,    /* a call returned fmi2Error: only reset, free and restoring a state */
    EVENT_MODE = 1 << 6,  /* model exchange (section 3.2.3) */
    CONTINUOUS_TIME = 1 << 7,
} Phase;

/* In a function's rule: the function belongs to one interface, refused to an instance of the other. */
enum { COSIMULATION_ONLY = 1 << 8, MODEL_EXCHANGE_ONLY = 1 << 9 };
/* The phases instances of either interface can be in. */
#define SHARED_PHASES (INSTANTIATED | INITIALIZATION | TERMINATED | IN_ERROR)

#define MODEL_EXCHANGE_MODES (EVENT_MODE | CONTINUOUS_TIME)
#define LIVE (INSTANTIATED | INITIALIZATION | STEP_COMPLETE | STEP_FAILED | TERMINATED | IN_ERROR | MODEL_EXCHANGE_MODES)
#define READABLE (INITIALIZATION | STEP_COMPLETE | STEP_FAILED | TERMINATED | IN_ERROR | MODEL_EXCHANGE_MODES)
#define SETTABLE (INSTANTIATED | INITIALIZATION | STEP_COMPLETE | EVENT_MODE)
#define STEPPED (STEP_COMPLETE | STEP_FAILED | TERMINATED)
#define SAVED_IN (INSTANTIATED | INITIALIZATION | STEP_COMPLETE | STEP_FAILED | TERMINATED | MODEL_EXCHANGE_MODES)
/* Where a model-exchange instance computes from its states (the table of section 3.2.3). */
#define EVALUATED (INITIALIZATION | MODEL_EXCHANGE_MODES | TERMINATED | IN_ERROR | MODEL_EXCHANGE_ONLY)

#define FMI2_FUNCTIONS(X) \
    X(fmi2SetDebugLogging, LIVE) \
    X(fmi2SetupExperiment, INSTANTIATED) \
    X(fmi2EnterInitializationMode, INSTANTIATED) \
    X(fmi2ExitInitializationMode, INITIALIZATION) \
    X(fmi2Terminate, STEP_COMPLETE | STEP_FAILED | MODEL_EXCHANGE_MODES) \
    X(fmi2Reset, LIVE) \
    X(fmi2GetReal, READABLE) \
    X(fmi2GetInteger, READABLE) \
    X(fmi2GetBoolean, READABLE) \
    X(fmi2GetString, READABLE) \
    X(fmi2SetReal, SETTABLE | CONTINUOUS_TIME) \
    X(fmi2SetInteger, SETTABLE) \
    X(fmi2SetBoolean, SETTABLE) \
    X(fmi2SetString, SETTABLE) \
    X(fmi2GetFMUstate, LIVE) \
    X(fmi2SetFMUstate, LIVE) \
    X(fmi2FreeFMUstate, LIVE) \
    X(fmi2SerializedFMUstateSize, LIVE) \
    X(fmi2SerializeFMUstate, LIVE) \
    X(fmi2DeSerializeFMUstate, LIVE) \
    X(fmi2DoStep, STEP_COMPLETE | COSIMULATION_ONLY) \
    X(fmi2GetStatus, STEPPED | COSIMULATION_ONLY) \
    X(fmi2GetRealStatus, STEPPED | COSIMULATION_ONLY) \
    X(fmi2GetIntegerStatus, STEPPED | COSIMULATION_ONLY) \
    X(fmi2GetBooleanStatus, STEPPED | COSIMULATION_ONLY) \
    X(fmi2GetStringStatus, STEPPED | COSIMULATION_ONLY) \
    X(fmi2GetDirectionalDerivative, (EVALUATED & ~MODEL_EXCHANGE_ONLY) | STEP_COMPLETE | STEP_FAILED) \
    X(fmi2EnterEventMode, MODEL_EXCHANGE_MODES | MODEL_EXCHANGE_ONLY) \
    X(fmi2NewDiscreteStates, EVENT_MODE | MODEL_EXCHANGE_ONLY) \
    X(fmi2EnterContinuousTimeMode, EVENT_MODE | MODEL_EXCHANGE_ONLY) \
    X(fmi2CompletedIntegratorStep, CONTINUOUS_TIME | MODEL_EXCHANGE_ONLY) \
    X(fmi2SetTime, MODEL_EXCHANGE_MODES | MODEL_EXCHANGE_ONLY) \
    X(fmi2SetContinuousStates, CONTINUOUS_TIME | MODEL_EXCHANGE_ONLY) \
    X(fmi2GetEventIndicators, EVALUATED) \
    X(fmi2GetContinuousStates, EVALUATED) \
    X(fmi2GetDerivatives, EVALUATED) \
    X(fmi2GetNominalsOfContinuousStates, EVALUATED | INSTANTIATED)

#define AS_RULE(name, mask) RULE_##name = mask,
enum { FMI2_FUNCTIONS(AS_RULE) };

static const char *phase_name(Phase phase) {
    switch (phase) {
    case INSTANTIATED: return "the instantiated state";
    case INITIALIZATION: return "Initialization Mode";
    case STEP_COMPLETE: return "step mode (stepComplete)";
    case STEP_FAILED: return "stepFailed (after a discarded step)";
    case TERMINATED: return "the terminated state";
    case IN_ERROR: return "the error state (only fmi2Reset, fmi2FreeInstance and fmi2SetFMUstate remain)";
    case EVENT_MODE: return "Event Mode";
    case CONTINUOUS_TIME: return "Continuous-Time Mode";
    }
    return "an unknown state";
}

/* -- the instance -------------------------------------------------------------------------- */

typedef struct {
    char *name;
    fmi2CallbackFunctions callbacks; /* all NULL when the host gave none */
    int logging_on;
    Phase phase;
    double start_time;
    double time;           /* the communication point the next doStep starts from */
    int stop_time_defined; /* by the host: no step may end past stop_time */
    double stop_time;
    fmi2Status last_step;  /* what the last doStep returned */
    int model_exchange;    /* instantiated for model exchange: the host integrates */
    double accepted_time;  /* model exchange: of the last completed integrator step or event, the earliest settable */
    StateStore states;     /* the FMU states of this instance not yet freed */
    Block *block;
    BlockValues values;    /* what a get or set of one Real does without calling the block */
} Instance;

/* The host's memory (FMI 2.0 section 2.1.5: the FMU shall allocate through it), calloc and free
 * when it gave none. */
static void *allocate_with(const fmi2CallbackFunctions *callbacks, size_t count, size_t size) {
    if (callbacks != NULL && callbacks->allocateMemory != NULL && callbacks->freeMemory != NULL)
        return callbacks->allocateMemory(count, size);
    return calloc(count, size);
}

static void release_with(const fmi2CallbackFunctions *callbacks, void *pointer) {
    if (pointer == NULL) return;
    if (callbacks != NULL && callbacks->allocateMemory != NULL && callbacks->freeMemory != NULL)
        callbacks->freeMemory(pointer);
    else
        free(pointer);
}

static const char *category_of(fmi2Status status) {
    static const char *categories[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                       "logStatusFatal", "logAll"};
    return status >= fmi2OK && status <= fmi2Pending ? categories[status] : "logAll";
}

/* Sends `text` to the host's logger (stderr when it has none); `text` may hold '%'. Messages
 * below fmi2Warning go out only while logging is on. */
static void emit(const char *instance_name, const fmi2CallbackFunctions *callbacks, int logging_on,
                 fmi2Status status, const char *text) {
    if (!logging_on && status < fmi2Warning) return;
    if (text == NULL) text = "(the message could not be formatted: out of memory)";
    if (callbacks == NULL || callbacks->logger == NULL) {
        fprintf(stderr, "%s: %s\n", instance_name, text);
        return;
    }
    /* The logger takes a printf format: a literal '%' is doubled, and no arguments follow. */
    size_t length = strlen(text), percents = 0;
    for (size_t i = 0; i < length; ++i) percents += text[i] == '%';
    char *format = allocate_with(callbacks, length + percents + 1, 1);
    if (format == NULL) {
        callbacks->logger(callbacks->componentEnvironment, instance_name, status, category_of(status),
                          "(a message was lost: out of memory)");
        return;
    }
    char *out = format;
    for (size_t i = 0; i < length; ++i) {
        *out++ = text[i];
        if (text[i] == '%') *out++ = '%';
    }
    *out = '\0';
    callbacks->logger(callbacks->componentEnvironment, instance_name, status, category_of(status), format);
    release_with(callbacks, format);
}

static void log_text(const Instance *c, fmi2Status status, const char *text) {
    emit(c->name, &c->callbacks, c->logging_on, status, text);
}

/* A message of the instance, printf-formatted. */
static void log_instance(const Instance *c, fmi2Status status, const char *format, ...)
    __attribute__((format(printf, 3, 4)));
static void log_instance(const Instance *c, fmi2Status status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    log_text(c, status, text);
    free(text);
}

/* What the block gets of the host, through the instance. */
static void *block_allocate(void *context, size_t count, size_t size) {
    return allocate_with(&((Instance *)context)->callbacks, count, size);
}

static void block_release(void *context, void *pointer) { release_with(&((Instance *)context)->callbacks, pointer); }

static void block_log(void *context, Status status, const char *text) {
    log_text(context, (fmi2Status)status, text);
}

/* The refusals are out of line and cold: the calls of a simulation loop keep no registers for them. */
#define REFUSAL static __attribute__((noinline, cold))

/* The interface flag of the functions an instance of the other interface may not call. */
static inline unsigned foreign_interface(const Instance *c) {
    return c->model_exchange ? COSIMULATION_ONLY : MODEL_EXCHANGE_ONLY;
}

/* `function` (its name) called in a phase that forbids it, or a function of the interface the
 * instance was not instantiated for: logged, the instance in error. */
REFUSAL int called_out_of_state(Instance *c, unsigned allowed, const char *function) {
    if ((allowed & foreign_interface(c)) != 0)
        log_instance(c, fmi2Error, "%s: %s is a function of %s; this instance was instantiated for %s", c->name,
                     function, interface_name(!c->model_exchange), interface_name(c->model_exchange));
    else
        log_instance(c, fmi2Error, "%s: %s may not be called in %s", c->name, function, phase_name(c->phase));
    c->phase = IN_ERROR;
    return 1;
}

/* Whether the phase (or the instance's interface) forbids `function`: then it is logged, the instance in error. */
static inline int out_of_state(Instance *c, unsigned allowed, const char *function) {
    /* The other interface's instances are never in one interface's own phases: only a function
     * allowed in a phase both share needs its interface checked (folded away for the rest). */
    return ((allowed & c->phase) == 0 ||
            ((allowed & SHARED_PHASES) != 0 && (allowed & foreign_interface(c)) != 0)) &&
           called_out_of_state(c, allowed, function);
}

/* A refused or failed call: logged as "<instance>: <function>: <why>" (or "<function> failed:"),
 * the instance in error; the reason's text is freed. */
REFUSAL fmi2Status refuse(Instance *c, const char *function, Reason why) {
    log_instance(c, fmi2Error, "%s: %s%s %s", c->name, function, why.failed ? " failed:" : ":",
                 why.text ? why.text : "out of memory");
    free(why.text);
    c->phase = IN_ERROR;
    return fmi2Error;
}

REFUSAL fmi2Status refuse_text(Instance *c, const char *function, char *text) {
    return refuse(c, function, (Reason){text, 0});
}

#define BEGIN(function)                                          \
    Instance *c = component;                                     \
    if (c == NULL) return fmi2Error;                             \
    if (out_of_state(c, RULE_##function, #function)) return fmi2Error; \
    Reason why = {NULL, 0};

/* The block's status as the call's: an error is logged and puts the instance in error. */
#define BLOCK_CALL(function, call) \
    ((call) == STATUS_ERROR ? refuse(c, #function, why) : fmi2OK)

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    BEGIN(fmi2SetDebugLogging)
    (void)why;
    c->logging_on = loggingOn != 0;
    return fmi2OK;
}

static fmi2Component not_instantiated(const char *name, const fmi2CallbackFunctions *functions, char *text) {
    emit(name, functions, 1, fmi2Error, text);
    free(text);
    return NULL;
}

static void release_instance(Instance *c) {
    const fmi2CallbackFunctions callbacks = c->callbacks;
    clear_state_store(&c->states);
    block_free(c->block);
    release_with(&callbacks, c->name);
    release_with(&callbacks, c);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    const char *name = instanceName && *instanceName ? instanceName : block_model;
    if (fmuType != fmi2CoSimulation && (fmuType != fmi2ModelExchange || block_continuous() == NULL))
        return not_instantiated(name, functions, text_format("%s: %s is a co-simulation FMU; it cannot be "
                                                             "instantiated for model exchange", name, block_model));
    if (fmuGUID == NULL || strcmp(fmuGUID, fmu_guid) != 0)
        return not_instantiated(name, functions,
                                text_format("%s: GUID '%s' is not this binary's '%s': the binary and "
                                            "modelDescription.xml come from different builds",
                                            name, fmuGUID ? fmuGUID : "(null)", fmu_guid));
    Instance *c = allocate_with(functions, 1, sizeof *c);
    size_t length = strlen(name) + 1;
    char *name_copy = c ? allocate_with(functions, length, 1) : NULL;
    if (c == NULL || name_copy == NULL) {
        release_with(functions, c);
        return not_instantiated(name, functions, text_format("%s: out of memory", name));
    }
    memcpy(name_copy, name, length);
    c->name = name_copy;
    if (functions) c->callbacks = *functions;
    c->logging_on = loggingOn != 0;
    c->phase = INSTANTIATED;
    c->model_exchange = fmuType == fmi2ModelExchange;
    BlockSetup setup = {name, fmuResourceLocation, visible != 0, "fmi2ExitInitializationMode",
                        "the error state (only reset, free and restoring a saved state remain)",
                        {block_allocate, block_release, block_log, c}, c->model_exchange};
    c->states.memory = setup.host;
    c->states.saved_phases = SAVED_IN;
    Reason why = {NULL, 0};
    c->block = block_new(&setup, &why);
    if (c->block == NULL || registry_add(&live_instances, c) != 0) {
        char *text = text_format("%s: %s", name, why.text ? why.text : "out of memory");
        free(why.text);
        release_instance(c);
        return not_instantiated(name, functions, text);
    }
    block_values(c->block, &c->values);
    return c;
}

void fmi2FreeInstance(fmi2Component component) {
    /* FMI forbids using a freed instance: a second free (or one of a stranger) is not read, only ignored. */
    if (component != NULL && registry_remove(&live_instances, component)) release_instance(component);
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    BEGIN(fmi2SetupExperiment)
    char *refusal = experiment_refusal(toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
    if (refusal != NULL) return refuse_text(c, "fmi2SetupExperiment", refusal);
    if (block_setup_experiment(c->block, startTime, stopTimeDefined != 0, stopTime, toleranceDefined != 0, tolerance,
                               &why) != STATUS_OK)
        return refuse(c, "fmi2SetupExperiment", why);
    c->start_time = c->time = c->accepted_time = startTime;
    c->stop_time_defined = stopTimeDefined != 0;
    c->stop_time = stopTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    BEGIN(fmi2EnterInitializationMode)
    if (block_enter_initialization(c->block, &why) != STATUS_OK) return refuse(c, "fmi2EnterInitializationMode", why);
    c->phase = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    BEGIN(fmi2ExitInitializationMode)
    if (block_exit_initialization(c->block, &why) != STATUS_OK) return refuse(c, "fmi2ExitInitializationMode", why);
    c->phase = c->model_exchange ? EVENT_MODE : STEP_COMPLETE; /* section 3.2.3: "Event Mode is directly entered" */
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component component) {
    BEGIN(fmi2Terminate)
    if (block_terminate(c->block, &why) != STATUS_OK) return refuse(c, "fmi2Terminate", why);
    c->phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component component) {
    BEGIN(fmi2Reset)
    if (block_reset(c->block, &why) != STATUS_OK) return refuse(c, "fmi2Reset", why);
    c->phase = INSTANTIATED;
    c->start_time = c->time = c->accepted_time = 0.0;
    c->stop_time_defined = 0;
    c->stop_time = 0.0;
    c->last_step = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN(fmi2DoStep)
    char *refusal = step_refusal(c->time, currentCommunicationPoint, communicationStepSize, c->stop_time_defined,
                                 c->stop_time);
    if (refusal != NULL) return refuse_text(c, "fmi2DoStep", refusal);
    Status status = block_step(c->block, currentCommunicationPoint, communicationStepSize, &why);
    if (status == STATUS_ERROR) {
        c->last_step = fmi2Error;
        return refuse(c, "fmi2DoStep", why);
    }
    if (status == STATUS_DISCARD) {
        c->phase = STEP_FAILED; /* nothing of the step was done: the last successful time stays */
        c->last_step = fmi2Discard;
        return fmi2Discard;
    }
    c->time = currentCommunicationPoint + communicationStepSize;
    c->phase = STEP_COMPLETE;
    c->last_step = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component component) {
    Instance *c = component;
    if (c == NULL) return fmi2Error;
    return refuse_text(c, "fmi2CancelStep", text_format("doStep never runs asynchronously (canRunAsynchronuously is "
                                                        "not declared), so there is no step to cancel"));
}

/* -- status queries: doStep completes before it returns, there is never a pending step ------ */

/* FMI 2.0.5 section 4.2.3: "If a status is required which cannot be retrieved by the slave it
 * returns fmi2Discard" (not an error: the instance stays in its state). */
static fmi2Status no_such_status(Instance *c, const char *function, fmi2StatusKind kind) {
    log_instance(c, fmi2Discard, "%s: %s has no status of kind %d (doStep never returns fmi2Pending)", c->name,
                 function, (int)kind);
    return fmi2Discard;
}

#define STATUS_QUERY(function) \
    BEGIN(function)            \
    (void)why;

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

/* -- values: the block's, one call per vector ---------------------------------------------- */

/* The slot of the block's Real for the usual call, one value (an FMI 2.0 host's per connection)
 * in a phase that allows the call (`rule`), from BlockValues' input slots or readable ones; -1
 * for any other call, which then takes the complete path. */
static inline int direct_slot(const Instance *c, unsigned rule, int input, const fmi2ValueReference vr[],
                              size_t nvr) {
    if (c == NULL || (c->phase & rule) == 0 || nvr != 1 || vr[0] >= c->values.count) return -1;
    return (input ? c->values.input_slots : c->values.readable_slots)[vr[0]];
}

/* Any get or set of Reals but the usual one: the block's. */
static __attribute__((noinline)) fmi2Status get_reals(fmi2Component component, const fmi2ValueReference vr[],
                                                      size_t nvr, fmi2Real value[]) {
    BEGIN(fmi2GetReal)
    return BLOCK_CALL(fmi2GetReal, block_get_reals(c->block, vr, nvr, value, &why));
}

static __attribute__((noinline)) fmi2Status set_reals(fmi2Component component, const fmi2ValueReference vr[],
                                                      size_t nvr, const fmi2Real value[]) {
    BEGIN(fmi2SetReal)
    return BLOCK_CALL(fmi2SetReal, block_set_reals(c->block, vr, nvr, value, &why));
}

/* The usual get of an output to compute first (an input changed since), in `slot`: the block
 * computes, the shell copies (before initialization ends, the block's get). */
static __attribute__((noinline)) fmi2Status get_computed(fmi2Component component, int slot,
                                                         const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    const Instance *c = component;
    if (!block_outputs_current(&c->values)) return get_reals(component, vr, nvr, value);
    value[0] = c->values.reals[slot];
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    const Instance *direct = component;
    int slot = direct_slot(direct, RULE_fmi2GetReal, 0, vr, nvr);
    if (slot < 0) return get_reals(component, vr, nvr, value);
    if (!block_outputs_ready(&direct->values)) return get_computed(component, slot, vr, nvr, value);
    value[0] = direct->values.reals[slot];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    BEGIN(fmi2GetInteger)
    return BLOCK_CALL(fmi2GetInteger, block_get_integers(c->block, vr, nvr, value, &why));
}

fmi2Status fmi2GetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    BEGIN(fmi2GetBoolean)
    return BLOCK_CALL(fmi2GetBoolean, block_get_booleans(c->block, vr, nvr, value, &why));
}

fmi2Status fmi2GetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    BEGIN(fmi2GetString)
    return BLOCK_CALL(fmi2GetString, block_get_strings(c->block, vr, nvr, value, &why));
}

fmi2Status fmi2SetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    const Instance *direct = component;
    int slot = direct_slot(direct, RULE_fmi2SetReal, 1, vr, nvr);
    if (slot < 0) return set_reals(component, vr, nvr, value);
    block_set_inputs(&direct->values, &slot, 1, value);
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    BEGIN(fmi2SetInteger)
    return BLOCK_CALL(fmi2SetInteger, block_set_integers(c->block, vr, nvr, value, &why));
}

fmi2Status fmi2SetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    BEGIN(fmi2SetBoolean)
    return BLOCK_CALL(fmi2SetBoolean, block_set_booleans(c->block, vr, nvr, value, &why));
}

fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    BEGIN(fmi2SetString)
    return BLOCK_CALL(fmi2SetString, block_set_strings(c->block, vr, nvr, value, &why));
}

/* -- FMU states: records of the shell's fields and the block's blob (state_record.h) -------- */

static fmi2Status refuse_state(Instance *c, const char *function, const char *why) {
    return refuse_text(c, function, text_format("the state cannot be used: %s (this is %s, GUID %s)", why,
                                                block_model, fmu_guid));
}

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state) {
    BEGIN(fmi2GetFMUstate)
    if (state == NULL) return refuse_text(c, "fmi2GetFMUstate", text_format("the state pointer is NULL"));
    if (*state != NULL && stored_state_unusable(&c->states, *state) != NULL)
        return refuse_state(c, "fmi2GetFMUstate", "the state to overwrite is not one");
    ShellFields shell = {(int32_t)c->phase, (int32_t)c->last_step, c->stop_time_defined, c->start_time, c->time,
                         c->stop_time};
    if (save_state(&c->states, c->block, &shell, state, &why) != STATUS_OK) return refuse(c, "fmi2GetFMUstate", why);
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state) {
    BEGIN(fmi2SetFMUstate)
    const char *unusable = stored_state_unusable(&c->states, state);
    if (unusable != NULL) return refuse_state(c, "fmi2SetFMUstate", unusable);
    ShellFields shell;
    if (restore_state(c->block, state, &shell, &why) != STATUS_OK) return refuse(c, "fmi2SetFMUstate", why);
    c->phase = (Phase)shell.phase;
    c->last_step = (fmi2Status)shell.last_status;
    c->stop_time_defined = shell.stop_time_defined;
    c->start_time = shell.start_time;
    c->time = c->accepted_time = shell.time;
    c->stop_time = shell.stop_time;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state) {
    BEGIN(fmi2FreeFMUstate)
    (void)why;
    if (state == NULL || *state == NULL) return fmi2OK;
    /* Not read unless live: FMI forbids using a freed state, so one freed already is only refused. */
    if (!free_stored_state(&c->states, *state)) return refuse_state(c, "fmi2FreeFMUstate", NOT_A_LIVE_STATE);
    *state = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size) {
    BEGIN(fmi2SerializedFMUstateSize)
    (void)why;
    const char *unusable = stored_state_unusable(&c->states, state);
    if (unusable != NULL) return refuse_state(c, "fmi2SerializedFMUstateSize", unusable);
    *size = record_length(state);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte serialized[], size_t size) {
    BEGIN(fmi2SerializeFMUstate)
    (void)why;
    const char *unusable = stored_state_unusable(&c->states, state);
    if (unusable != NULL) return refuse_state(c, "fmi2SerializeFMUstate", unusable);
    if (size != record_length(state))
        return refuse_text(c, "fmi2SerializeFMUstate",
                           text_format("the buffer holds %zu bytes, the state needs %zu (from "
                                       "fmi2SerializedFMUstateSize)", size, record_length(state)));
    memcpy(serialized, state, size);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate *state) {
    BEGIN(fmi2DeSerializeFMUstate)
    (void)why;
    if (state == NULL) return refuse_text(c, "fmi2DeSerializeFMUstate", text_format("the state pointer is NULL"));
    const char *unusable = record_unusable((const unsigned char *)serialized, size, SAVED_IN);
    if (unusable != NULL) return refuse_state(c, "fmi2DeSerializeFMUstate", unusable);
    unsigned char *saved = stored_record(&c->states, *state, size);
    if (saved == NULL) return refuse_text(c, "fmi2DeSerializeFMUstate", NULL);
    memcpy(saved, serialized, size);
    *state = saved;
    return fmi2OK;
}

/* -- declared unsupported by the model description: refused with a message ---------------- */

/* An error like any other (section 2.1.3): the instance is in the error state after it. */
static fmi2Status unsupported(fmi2Component component, const char *function) {
    Instance *c = component;
    if (c == NULL) return fmi2Error;
    return refuse_text(c, function, text_format("not supported by %s (see modelDescription.xml)", block_model));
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

/* -- model exchange (section 3.2): the host integrates the block's continuous states -------- */

/* A vector of `given` elements where the block has `expected`: refused naming both. */
static int wrong_length(Instance *c, const char *function, const char *what, size_t given, size_t expected) {
    if (given == expected) return 0;
    refuse_text(c, function, text_format("%s has %zu elements; %s has %zu", what, given, block_model, expected));
    return 1;
}

/* The block's status as the call's, a discard passed on (the block logged why). */
static fmi2Status continuous_status(Instance *c, const char *function, Status status, Reason why) {
    if (status == STATUS_ERROR) return refuse(c, function, why);
    return status == STATUS_DISCARD ? fmi2Discard : fmi2OK;
}

fmi2Status fmi2EnterEventMode(fmi2Component component) {
    BEGIN(fmi2EnterEventMode)
    (void)why;
    c->phase = EVENT_MODE;
    c->accepted_time = c->time;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component component, fmi2EventInfo *info) {
    BEGIN(fmi2NewDiscreteStates)
    int next_defined = 0;
    double next_time = 0.0;
    if (block_continuous()->update_discrete_states(c->block, &next_defined, &next_time, &why) != STATUS_OK)
        return refuse(c, "fmi2NewDiscreteStates", why);
    /* One pass settles the discrete variables: they follow from the time alone. */
    *info = (fmi2EventInfo){fmi2False, fmi2False, fmi2False, fmi2False, next_defined ? fmi2True : fmi2False,
                            next_time};
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component component) {
    BEGIN(fmi2EnterContinuousTimeMode)
    (void)why;
    c->phase = CONTINUOUS_TIME;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component component, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN(fmi2CompletedIntegratorStep)
    if (block_continuous()->completed_integrator_step(c->block, &why) != STATUS_OK)
        return refuse(c, "fmi2CompletedIntegratorStep", why);
    c->accepted_time = c->time;
    *enterEventMode = fmi2False; /* no step event: the blocks' events are time events */
    *terminateSimulation = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component component, fmi2Real time) {
    BEGIN(fmi2SetTime)
    const BlockContinuous *continuous = block_continuous();
    if (c->phase == EVENT_MODE && continuous->state_count > 0)
        return refuse_text(c, "fmi2SetTime", text_format("%s has continuous states: time moves in Continuous-Time "
                                                         "Mode only (in Event Mode only for a pure discrete-time FMU, "
                                                         "FMI 2.0 section 3.2.3, condition 8)", block_model));
    if (!isfinite(time) || time < c->accepted_time)
        return refuse_text(c, "fmi2SetTime", text_format("time = %g s is not finite or before t = %.17g s, the last "
                                                         "completed integrator step or event: going back over it is "
                                                         "not allowed (section 3.2.2)", time, c->accepted_time));
    if (continuous->set_time(c->block, time, &why) != STATUS_OK) return refuse(c, "fmi2SetTime", why);
    c->time = time;
    return fmi2OK;
}

/* The body of a function passing a vector of the block's (`count`: state_count or
 * event_indicator_count), its length checked first. */
#define VECTOR_CALL(function, what, given, count, call)                                  \
    BEGIN(function)                                                                       \
    const BlockContinuous *continuous = block_continuous();                               \
    if (wrong_length(c, #function, what, given, continuous->count)) return fmi2Error;     \
    return continuous_status(c, #function, continuous->call, why);

fmi2Status fmi2SetContinuousStates(fmi2Component component, const fmi2Real x[], size_t nx) {
    VECTOR_CALL(fmi2SetContinuousStates, "the state vector", nx, state_count, set_states(c->block, x, &why))
}

fmi2Status fmi2GetContinuousStates(fmi2Component component, fmi2Real x[], size_t nx) {
    VECTOR_CALL(fmi2GetContinuousStates, "the state vector", nx, state_count, get_states(c->block, x, &why))
}

fmi2Status fmi2GetDerivatives(fmi2Component component, fmi2Real derivatives[], size_t nx) {
    VECTOR_CALL(fmi2GetDerivatives, "the derivative vector", nx, state_count,
                get_derivatives(c->block, derivatives, &why))
}

fmi2Status fmi2GetEventIndicators(fmi2Component component, fmi2Real eventIndicators[], size_t ni) {
    VECTOR_CALL(fmi2GetEventIndicators, "the event indicator vector", ni, event_indicator_count,
                get_event_indicators(c->block, eventIndicators, &why))
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component component, fmi2Real x_nominal[], size_t nx) {
    VECTOR_CALL(fmi2GetNominalsOfContinuousStates, "the nominal vector", nx, state_count,
                get_nominals(c->block, x_nominal, &why))
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component component, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    BEGIN(fmi2GetDirectionalDerivative)
    const BlockContinuous *continuous = c->model_exchange ? block_continuous() : NULL;
    if (continuous == NULL || continuous->directional_derivative == NULL)
        return refuse_text(c, "fmi2GetDirectionalDerivative",
                           text_format("not supported by %s%s (see modelDescription.xml: providesDirectionalDerivative)",
                                       block_model, c->model_exchange ? "" : " in Co-Simulation"));
    return BLOCK_CALL(fmi2GetDirectionalDerivative,
                      continuous->directional_derivative(c->block, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown,
                                                         dvUnknown, &why));
}
