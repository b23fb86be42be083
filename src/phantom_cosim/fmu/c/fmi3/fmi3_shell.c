/* The FMI 3.0 co-simulation shell of the Python-free FMUs, the same for every block (over
 * block.h): FMI 3.0's own state machine (section 4.2, without Event Mode: hasEventMode="false"),
 * the instance name and logger, the time rules, the instantiation token check, the instances
 * and FMU states handed out, and the FMU-state record. The block's vectors and its waypoint
 * table are arrays here: one value reference each (block_arrays), its elements the block's
 * scalar variables; value reference 0 is the independent variable, time. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "block.h"
#include "block_arrays.h"
#include "fmi3Functions.h"
#include "registry.h"
#include "state_record.h"
#include "text.h"
#include "time_rules.h"

/* -- FMI 3.0's co-simulation states, one bit each, and the states each function may be called in
 *
 * Without Event Mode and clocks, and with no structural parameter (the model descriptions declare
 * none), Configuration and Reconfiguration Mode are never entered: fmi3EnterConfigurationMode is
 * refused where FMI 3.0 allows it (Instantiated, Step Mode). A discarded step changes nothing and
 * leaves the instance in Step Mode (terminateSimulation = false: the host may retry or restore).
 * Values are readable in every state, start values in Instantiated (section 2.3.3). FMI 3.0 has
 * no error state: "If any function called in super state FMUStateSettable returns fmi3Error, the
 * FMU enters state Terminated" (section 2.3.1), where values are read for debugging only and
 * fmi3Reset, fmi3SetFMUState and fmi3FreeInstance continue the instance. */
typedef enum {
    INSTANTIATED = 1 << 0,
    INITIALIZATION_MODE = 1 << 1,
    STEP_MODE = 1 << 2,
    TERMINATED = 1 << 3,
    EVENT_MODE = 1 << 4, /* model exchange (section 3.2 and 2.3.4) */
    CONTINUOUS_TIME_MODE = 1 << 5,
} State;

/* In a function's rule: the function belongs to one interface, refused to an instance of the other. */
enum { COSIMULATION_ONLY = 1 << 8, MODEL_EXCHANGE_ONLY = 1 << 9 };
/* The states instances of either interface can be in. */
#define SHARED_STATES (INSTANTIATED | INITIALIZATION_MODE | TERMINATED)

#define ANY (INSTANTIATED | INITIALIZATION_MODE | STEP_MODE | TERMINATED | EVENT_MODE | CONTINUOUS_TIME_MODE)
#define READABLE ANY
#define SETTABLE (INSTANTIATED | INITIALIZATION_MODE | STEP_MODE | EVENT_MODE)
#define SAVED_IN ANY
/* Where a model-exchange instance computes from its states (sections 2.3.3 to 2.3.5, 3.2). */
#define EVALUATED (INITIALIZATION_MODE | EVENT_MODE | CONTINUOUS_TIME_MODE | TERMINATED | MODEL_EXCHANGE_ONLY)

#define FMI3_FUNCTIONS(X) \
    X(fmi3SetDebugLogging, ANY) \
    X(fmi3EnterInitializationMode, INSTANTIATED) \
    X(fmi3ExitInitializationMode, INITIALIZATION_MODE) \
    X(fmi3EnterConfigurationMode, INSTANTIATED | STEP_MODE) \
    X(fmi3ExitConfigurationMode, 0) \
    X(fmi3Terminate, STEP_MODE | EVENT_MODE | CONTINUOUS_TIME_MODE) \
    X(fmi3Reset, ANY) \
    X(fmi3GetValues, READABLE) \
    X(fmi3SetValues, SETTABLE) \
    X(fmi3SetFloat64, SETTABLE | CONTINUOUS_TIME_MODE) \
    X(fmi3GetFMUState, SAVED_IN) \
    X(fmi3SetFMUState, ANY) \
    X(fmi3FreeFMUState, ANY) \
    X(fmi3SerializedFMUStateSize, ANY) \
    X(fmi3SerializeFMUState, ANY) \
    X(fmi3DeserializeFMUState, ANY) \
    X(fmi3DoStep, STEP_MODE | COSIMULATION_ONLY) \
    X(fmi3EnterEventMode, CONTINUOUS_TIME_MODE | MODEL_EXCHANGE_ONLY) \
    X(fmi3UpdateDiscreteStates, EVENT_MODE | MODEL_EXCHANGE_ONLY) \
    X(fmi3EnterContinuousTimeMode, EVENT_MODE | MODEL_EXCHANGE_ONLY) \
    X(fmi3CompletedIntegratorStep, CONTINUOUS_TIME_MODE | MODEL_EXCHANGE_ONLY) \
    X(fmi3SetTime, CONTINUOUS_TIME_MODE | MODEL_EXCHANGE_ONLY) \
    X(fmi3SetContinuousStates, CONTINUOUS_TIME_MODE | MODEL_EXCHANGE_ONLY) \
    X(fmi3GetContinuousStateDerivatives, EVALUATED) \
    X(fmi3GetEventIndicators, EVALUATED) \
    X(fmi3GetContinuousStates, EVALUATED) \
    X(fmi3GetNominalsOfContinuousStates, EVALUATED) \
    X(fmi3GetNumberOfContinuousStates, INSTANTIATED | EVENT_MODE | MODEL_EXCHANGE_ONLY) \
    X(fmi3GetNumberOfEventIndicators, INSTANTIATED | EVENT_MODE | MODEL_EXCHANGE_ONLY) \
    X(fmi3GetDirectionalDerivative, EVALUATED)

#define AS_RULE(name, mask) RULE_##name = mask,
enum { FMI3_FUNCTIONS(AS_RULE) };

static const char *state_name(State state) {
    switch (state) {
    case INSTANTIATED: return "the Instantiated state";
    case INITIALIZATION_MODE: return "Initialization Mode";
    case STEP_MODE: return "Step Mode";
    case TERMINATED: return "the Terminated state (entered by fmi3Terminate or an fmi3Error; only fmi3Reset, "
                            "fmi3SetFMUState and fmi3FreeInstance continue it)";
    case EVENT_MODE: return "Event Mode";
    case CONTINUOUS_TIME_MODE: return "Continuous-Time Mode";
    }
    return "an unknown state";
}

/* -- the instance -------------------------------------------------------------------------- */

/* The usual get or set of one Float64 array without calling the block (BlockValues): the slots of
 * its elements among the block's readable ones and among its input ones, NULL where not every
 * element has one. */
typedef struct {
    size_t count;
    const int *readable_slots, *input_slots;
} DirectArray;

typedef struct {
    char *name;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log_message;
    int logging_on;
    State state;
    double start_time;
    double time;           /* the communication point the next doStep starts from */
    int stop_time_defined; /* by the host: no step may end past stop_time */
    double stop_time;
    fmi3Status last_step;  /* what the last doStep returned */
    int model_exchange;    /* instantiated for model exchange: the host integrates */
    double accepted_time;  /* model exchange: of the last completed integrator step or event, the earliest settable */
    StateStore states;     /* the FMU states of this instance not yet freed */
    Block *block;
    BlockValues values;    /* what a get or set of one Float64 array does without calling the block */
    DirectArray *direct;   /* by FMI 3.0 value reference: each array's part of them */
} Instance;

/* FMI 3.0 has no memory callbacks: the C library's. */
static void *block_allocate(void *context, size_t count, size_t size) {
    (void)context;
    return calloc(count, size);
}

static void block_release(void *context, void *pointer) {
    (void)context;
    free(pointer);
}

static const char *category_of(Status status) {
    static const char *categories[] = {"logAll", "logStatusWarning", "logStatusDiscard", "logStatusError"};
    return status <= STATUS_ERROR ? categories[status] : "logAll";
}

/* FMI 3.0's logger takes the message as it is (not a format) and no instance name. */
static void log_text(const Instance *c, Status status, const char *text) {
    if (!c->logging_on && status < STATUS_WARNING) return;
    if (text == NULL) text = "(the message could not be formatted: out of memory)";
    if (c->log_message == NULL) fprintf(stderr, "%s: %s\n", c->name, text);
    else c->log_message(c->environment, (fmi3Status)status, category_of(status), text);
}

static void log_instance(const Instance *c, Status status, const char *format, ...)
    __attribute__((format(printf, 3, 4)));
static void log_instance(const Instance *c, Status status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    log_text(c, status, text);
    free(text);
}

static void block_log(void *context, Status status, const char *text) { log_text(context, status, text); }

/* The refusals are out of line and cold: the calls of a simulation loop keep no registers for them. */
#define REFUSAL static __attribute__((noinline, cold))

/* The interface flag of the functions an instance of the other interface may not call. */
static inline unsigned foreign_interface(const Instance *c) {
    return c->model_exchange ? COSIMULATION_ONLY : MODEL_EXCHANGE_ONLY;
}

/* `function` (its name) called in a state that forbids it, or a function of the interface the
 * instance was not instantiated for: logged, the instance Terminated. */
REFUSAL int called_out_of_state(Instance *c, unsigned allowed, const char *function) {
    if ((allowed & foreign_interface(c)) != 0)
        log_instance(c, STATUS_ERROR, "%s: %s is a function of %s; this instance was instantiated for %s", c->name,
                     function, interface_name(!c->model_exchange), interface_name(c->model_exchange));
    else
        log_instance(c, STATUS_ERROR, "%s: %s may not be called in %s", c->name, function, state_name(c->state));
    c->state = TERMINATED;
    return 1;
}

static inline int out_of_state(Instance *c, unsigned allowed, const char *function) {
    /* The other interface's instances are never in one interface's own states: only a function
     * allowed in a state both share needs its interface checked (folded away for the rest). */
    return ((allowed & c->state) == 0 ||
            ((allowed & SHARED_STATES) != 0 && (allowed & foreign_interface(c)) != 0)) &&
           called_out_of_state(c, allowed, function);
}

/* A refused or failed call: logged as "<instance>: <function>: <why>", the instance Terminated;
 * the reason's text is freed. */
REFUSAL fmi3Status refuse(Instance *c, const char *function, Reason why) {
    log_instance(c, STATUS_ERROR, "%s: %s%s %s", c->name, function, why.failed ? " failed:" : ":",
                 why.text ? why.text : "out of memory");
    free(why.text);
    c->state = TERMINATED;
    return fmi3Error;
}

REFUSAL fmi3Status refuse_text(Instance *c, const char *function, char *text) {
    return refuse(c, function, (Reason){text, 0});
}

#define BEGIN(function, rule)                                     \
    Instance *c = instance;                                       \
    if (c == NULL) return fmi3Error;                              \
    if (out_of_state(c, RULE_##rule, #function)) return fmi3Error; \
    Reason why = {NULL, 0};

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[]) {
    (void)nCategories;
    (void)categories;
    BEGIN(fmi3SetDebugLogging, fmi3SetDebugLogging)
    (void)why;
    c->logging_on = loggingOn;
    return fmi3OK;
}

static fmi3Instance not_instantiated(const char *name, fmi3InstanceEnvironment environment,
                                     fmi3LogMessageCallback log_message, char *text) {
    const char *message = text ? text : "out of memory";
    if (log_message) log_message(environment, fmi3Error, "logStatusError", message);
    else fprintf(stderr, "%s: %s\n", name, message);
    free(text);
    return NULL;
}

static void release_instance(Instance *c) {
    clear_state_store(&c->states);
    block_free(c->block);
    free(c->direct);
    free(c->name);
    free(c);
}

/* Why `token` is not this binary's (a new text), or NULL. */
static char *token_refusal(const char *name, fmi3String token) {
    if (token != NULL && strcmp(token, fmu_guid) == 0) return NULL;
    return text_format("%s: instantiation token '%s' is not this binary's '%s': the binary and modelDescription.xml "
                       "come from different builds", name, token ? token : "(null)", fmu_guid);
}

static fmi3Instance new_instance(const char *name, fmi3String resourcePath, fmi3Boolean visible,
                                 fmi3Boolean loggingOn, int model_exchange, fmi3InstanceEnvironment instanceEnvironment,
                                 fmi3LogMessageCallback logMessage);

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate) {
    (void)earlyReturnAllowed, (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables, (void)intermediateUpdate;
    const char *name = instanceName && *instanceName ? instanceName : block_model;
    char *wrong = token_refusal(name, instantiationToken);
    if (wrong != NULL) return not_instantiated(name, instanceEnvironment, logMessage, wrong);
    if (eventModeUsed)
        return not_instantiated(name, instanceEnvironment, logMessage,
                                text_format("%s: %s has no event mode (hasEventMode=\"false\")", name, block_model));
    return new_instance(name, resourcePath, visible, loggingOn, 0, instanceEnvironment, logMessage);
}

/* The slots of the n scalars from `first` on in `slots` (BlockValues' readable or input ones), or
 * NULL when one has none. */
static const int *array_slots(const BlockValues *v, const int *slots, size_t first, size_t n) {
    if (first + n > v->count) return NULL;
    for (size_t i = 0; i < n; ++i)
        if (slots[first + i] < 0) return NULL;
    return slots + first;
}

/* The DirectArray of every FMI 3.0 value reference, a new table (NULL: out of memory); time (0)
 * and the arrays not of Float64 have none. */
static DirectArray *direct_arrays(const BlockValues *v) {
    DirectArray *table = calloc(block_array_count + 1, sizeof *table);
    for (size_t vr = 1; table != NULL && vr <= block_array_count; ++vr) {
        const ArrayVariable *array = &block_arrays[vr - 1];
        if (array->kind == KIND_REAL)
            table[vr] = (DirectArray){array->count, array_slots(v, v->readable_slots, array->first, array->count),
                                      array_slots(v, v->input_slots, array->first, array->count)};
    }
    return table;
}

static fmi3Instance new_instance(const char *name, fmi3String resourcePath, fmi3Boolean visible,
                                 fmi3Boolean loggingOn, int model_exchange, fmi3InstanceEnvironment instanceEnvironment,
                                 fmi3LogMessageCallback logMessage) {
    Instance *c = calloc(1, sizeof *c);
    char *name_copy = c ? strdup(name) : NULL;
    if (c == NULL || name_copy == NULL) {
        free(c);
        return not_instantiated(name, instanceEnvironment, logMessage, text_format("%s: out of memory", name));
    }
    c->name = name_copy;
    c->environment = instanceEnvironment;
    c->log_message = logMessage;
    c->logging_on = loggingOn;
    c->state = INSTANTIATED;
    c->model_exchange = model_exchange;
    BlockSetup setup = {name, resourcePath, visible, "fmi3ExitInitializationMode", state_name(TERMINATED),
                        {block_allocate, block_release, block_log, c}, model_exchange};
    c->states.memory = setup.host;
    c->states.saved_phases = SAVED_IN;
    Reason why = {NULL, 0};
    c->block = block_new(&setup, &why);
    if (c->block == NULL || registry_add(&live_instances, c) != 0) {
        char *text = text_format("%s: %s", name, why.text ? why.text : "out of memory");
        free(why.text);
        release_instance(c);
        return not_instantiated(name, instanceEnvironment, logMessage, text);
    }
    block_values(c->block, &c->values);
    c->direct = direct_arrays(&c->values);
    if (c->direct == NULL) {
        release_instance(c);
        return not_instantiated(name, instanceEnvironment, logMessage, text_format("%s: out of memory", name));
    }
    return c;
}

static fmi3Instance not_co_simulation(fmi3String instanceName, fmi3InstanceEnvironment environment,
                                      fmi3LogMessageCallback log_message, const char *interface) {
    const char *name = instanceName && *instanceName ? instanceName : block_model;
    return not_instantiated(name, environment, log_message,
                            text_format("%s: %s is a co-simulation FMU; it cannot be instantiated for %s", name,
                                        block_model, interface));
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    if (block_continuous() == NULL)
        return not_co_simulation(instanceName, instanceEnvironment, logMessage, "model exchange");
    const char *name = instanceName && *instanceName ? instanceName : block_model;
    char *wrong = token_refusal(name, instantiationToken);
    if (wrong != NULL) return not_instantiated(name, instanceEnvironment, logMessage, wrong);
    return new_instance(name, resourcePath, visible, loggingOn, 1, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn, (void)clockUpdate;
    (void)lockPreemption, (void)unlockPreemption;
    return not_co_simulation(instanceName, instanceEnvironment, logMessage, "scheduled execution");
}

void fmi3FreeInstance(fmi3Instance instance) {
    /* FMI forbids using a freed instance: a second free (or one of a stranger) is not read, only ignored. */
    if (instance != NULL && registry_remove(&live_instances, instance)) release_instance(instance);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    BEGIN(fmi3EnterInitializationMode, fmi3EnterInitializationMode)
    char *refusal = experiment_refusal(toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
    if (refusal != NULL) return refuse_text(c, "fmi3EnterInitializationMode", refusal);
    if (block_setup_experiment(c->block, startTime, stopTimeDefined, stopTime, toleranceDefined, tolerance, &why) !=
            STATUS_OK ||
        block_enter_initialization(c->block, &why) != STATUS_OK)
        return refuse(c, "fmi3EnterInitializationMode", why);
    c->start_time = c->time = c->accepted_time = startTime;
    c->stop_time_defined = stopTimeDefined != 0;
    c->stop_time = stopTime;
    c->state = INITIALIZATION_MODE;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    BEGIN(fmi3ExitInitializationMode, fmi3ExitInitializationMode)
    if (block_exit_initialization(c->block, &why) != STATUS_OK) return refuse(c, "fmi3ExitInitializationMode", why);
    c->state = c->model_exchange ? EVENT_MODE : STEP_MODE; /* section 3.2: Event Mode follows for Model Exchange */
    return fmi3OK;
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance) {
    BEGIN(fmi3EnterConfigurationMode, fmi3EnterConfigurationMode)
    (void)why;
    return refuse_text(c, "fmi3EnterConfigurationMode",
                       text_format("%s has no structural parameter (modelDescription.xml declares none), so it has "
                                   "no Configuration or Reconfiguration Mode", block_model));
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance) {
    BEGIN(fmi3ExitConfigurationMode, fmi3ExitConfigurationMode)
    (void)why;
    return fmi3Error; /* never reached: no state allows it */
}

fmi3Status fmi3Terminate(fmi3Instance instance) {
    BEGIN(fmi3Terminate, fmi3Terminate)
    if (block_terminate(c->block, &why) != STATUS_OK) return refuse(c, "fmi3Terminate", why);
    c->state = TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance) {
    BEGIN(fmi3Reset, fmi3Reset)
    if (block_reset(c->block, &why) != STATUS_OK) return refuse(c, "fmi3Reset", why);
    c->state = INSTANTIATED;
    c->start_time = c->time = c->accepted_time = 0.0;
    c->stop_time_defined = 0;
    c->stop_time = 0.0;
    c->last_step = fmi3OK;
    return fmi3OK;
}

/* A step refused or failed (`why`): nothing of it done, logged, the instance Terminated. */
REFUSAL fmi3Status step_not_done(Instance *c, fmi3Float64 *lastSuccessfulTime, Reason why) {
    if (lastSuccessfulTime) *lastSuccessfulTime = c->time;
    c->last_step = fmi3Error;
    return refuse(c, "fmi3DoStep", why);
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN(fmi3DoStep, fmi3DoStep)
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False; /* a discarded step can be retried */
    if (earlyReturn) *earlyReturn = fmi3False;
    char *refusal = step_refusal(c->time, currentCommunicationPoint, communicationStepSize, c->stop_time_defined,
                                 c->stop_time);
    if (refusal != NULL) return step_not_done(c, lastSuccessfulTime, (Reason){refusal, 0});
    Status status = block_step(c->block, currentCommunicationPoint, communicationStepSize, &why);
    if (status == STATUS_ERROR) return step_not_done(c, lastSuccessfulTime, why);
    if (status == STATUS_OK) c->time = currentCommunicationPoint + communicationStepSize;
    if (lastSuccessfulTime) *lastSuccessfulTime = c->time;
    c->last_step = (fmi3Status)status;
    return (fmi3Status)status; /* a discarded step changed nothing: still Step Mode */
}

/* -- values: arrays of the block's scalars, one block call per FMI call --------------------- */

static const char *KIND_NAMES[] = {"Float64", "Int32", "Boolean"};

/* Why `vr` (nvr of them, to hold nValues values) are not variables of `kind`, as a new text, or
 * NULL; *scalars then counts the block's scalar values among them (time, vr 0, is the shell's). */
static char *unknown_references(const fmi3ValueReference vr[], size_t nvr, Kind kind, size_t nValues,
                                size_t *scalars) {
    size_t total = 0;
    *scalars = 0;
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] == 0 && kind == KIND_REAL) {
            total += 1;
            continue;
        }
        if (vr[i] == 0 || vr[i] > block_array_count || block_arrays[vr[i] - 1].kind != kind)
            return text_format("no %s variable has value reference %u", KIND_NAMES[kind], (unsigned)vr[i]);
        total += block_arrays[vr[i] - 1].count;
        *scalars += block_arrays[vr[i] - 1].count;
    }
    if (total != nValues)
        return text_format("the %zu value reference(s) hold %zu values, but nValues is %zu", nvr, total, nValues);
    return NULL;
}

/* Up to SMALL values of a call go through buffers on the stack, more through the heap: the calls
 * of a simulation loop allocate nothing. */
enum { SMALL = 64 };

/* `small` (SMALL elements) if n fit in it, else n new elements of `size` bytes (NULL when out of memory). */
static void *scratch(void *small, size_t n, size_t size) { return n <= SMALL ? small : malloc(n * size); }

static void release_scratch(void *buffer, const void *small) {
    if (buffer != small) free(buffer);
}

/* The block's scalar value references of the arrays `vr` (time left out) into out[]. */
static void scalar_references(const fmi3ValueReference vr[], size_t nvr, unsigned out[]) {
    size_t k = 0;
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] == 0) continue;
        const ArrayVariable *array = &block_arrays[vr[i] - 1];
        for (size_t j = 0; j < array->count; ++j) out[k++] = (unsigned)(array->first + j);
    }
}

/* The block's values of kind `kind` for `scalars` value references, as doubles (Int32 and Boolean
 * are exact in one). */
static Status block_read(Block *b, Kind kind, const unsigned scalar_vr[], size_t scalars, double out[],
                         Reason *why) {
    if (kind == KIND_REAL) return block_get_reals(b, scalar_vr, scalars, out, why);
    int small[SMALL], *integers = scratch(small, scalars, sizeof *integers);
    if (integers == NULL) return STATUS_ERROR;
    Status status = kind == KIND_INTEGER ? block_get_integers(b, scalar_vr, scalars, integers, why)
                                         : block_get_booleans(b, scalar_vr, scalars, integers, why);
    for (size_t i = 0; status == STATUS_OK && i < scalars; ++i) out[i] = integers[i];
    release_scratch(integers, small);
    return status;
}

static Status block_write(Block *b, Kind kind, const unsigned scalar_vr[], size_t scalars, const double in[],
                          Reason *why) {
    if (kind == KIND_REAL) return block_set_reals(b, scalar_vr, scalars, in, why);
    int small[SMALL], *integers = scratch(small, scalars, sizeof *integers);
    if (integers == NULL) return STATUS_ERROR;
    for (size_t i = 0; i < scalars; ++i) integers[i] = (int)in[i];
    Status status = kind == KIND_INTEGER ? block_set_integers(b, scalar_vr, scalars, integers, why)
                                         : block_set_booleans(b, scalar_vr, scalars, integers, why);
    release_scratch(integers, small);
    return status;
}

/* The quick path of a call whose arrays `vr` are all of `kind` (no time) and hold nValues <= SMALL
 * values: their scalar value references into out[] in one pass; 0 for any other call, which the
 * complete checks then take. */
static int quick_references(const fmi3ValueReference vr[], size_t nvr, Kind kind, size_t nValues, unsigned out[]) {
    size_t k = 0;
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] == 0 || vr[i] > block_array_count) return 0;
        const ArrayVariable *array = &block_arrays[vr[i] - 1];
        if (array->kind != kind || k + array->count > SMALL) return 0;
        for (size_t j = 0; j < array->count; ++j) out[k++] = (unsigned)(array->first + j);
    }
    return k == nValues;
}

/* The usual call, one whole array of `kind` (not time): its scalar value references as they are
 * (block_scalar_references), or NULL for any other call. */
static inline const unsigned *one_array(const fmi3ValueReference vr[], size_t nvr, Kind kind, size_t nValues) {
    if (nvr != 1 || vr[0] == 0 || vr[0] > block_array_count) return NULL;
    const ArrayVariable *array = &block_arrays[vr[0] - 1];
    return array->kind == kind && array->count == nValues ? &block_scalar_references[array->first] : NULL;
}

static __attribute__((noinline)) fmi3Status read_arrays(Instance *c, const char *function,
                                                        const fmi3ValueReference vr[], size_t nvr, Kind kind,
                                                        size_t nValues, double out[]) {
    unsigned quick_vr[SMALL];
    if (quick_references(vr, nvr, kind, nValues, quick_vr)) {
        Reason why = {NULL, 0};
        return block_read(c->block, kind, quick_vr, nValues, out, &why) == STATUS_OK ? fmi3OK
                                                                                      : refuse(c, function, why);
    }
    size_t scalars;
    char *refusal = unknown_references(vr, nvr, kind, nValues, &scalars);
    if (refusal != NULL) return refuse_text(c, function, refusal);
    unsigned small_vr[SMALL], *scalar_vr = scratch(small_vr, scalars, sizeof *scalar_vr);
    /* Without time among them, the block's values are all of out. */
    double small_values[SMALL], *values = scalars == nValues ? out : scratch(small_values, scalars, sizeof *values);
    Reason why = {NULL, 0};
    Status status = STATUS_ERROR;
    if (scalar_vr && values) {
        scalar_references(vr, nvr, scalar_vr);
        status = block_read(c->block, kind, scalar_vr, scalars, values, &why);
    }
    for (size_t i = 0, k = 0, s = 0; status == STATUS_OK && values != out && i < nvr; ++i) {
        if (vr[i] == 0) {
            out[k++] = c->time;
            continue;
        }
        for (size_t j = 0; j < block_arrays[vr[i] - 1].count; ++j) out[k++] = values[s++];
    }
    release_scratch(scalar_vr, small_vr);
    if (values != out) release_scratch(values, small_values);
    return status == STATUS_OK ? fmi3OK : refuse(c, function, why);
}

/* Every value is checked before any is set: a refused call changes nothing. */
static __attribute__((noinline)) fmi3Status write_arrays(Instance *c, const char *function,
                                                         const fmi3ValueReference vr[], size_t nvr, Kind kind,
                                                         size_t nValues, const double in[]) {
    unsigned quick_vr[SMALL];
    if (quick_references(vr, nvr, kind, nValues, quick_vr)) {
        Reason why = {NULL, 0};
        return block_write(c->block, kind, quick_vr, nValues, in, &why) == STATUS_OK ? fmi3OK
                                                                                      : refuse(c, function, why);
    }
    size_t scalars;
    char *refusal = unknown_references(vr, nvr, kind, nValues, &scalars);
    for (size_t i = 0; refusal == NULL && i < nvr; ++i)
        if (vr[i] == 0) refusal = text_format("time is the independent variable: only the FMU sets it");
    if (refusal != NULL) return refuse_text(c, function, refusal);
    unsigned small_vr[SMALL], *scalar_vr = scratch(small_vr, scalars, sizeof *scalar_vr);
    Reason why = {NULL, 0};
    Status status = STATUS_ERROR;
    if (scalar_vr) {
        scalar_references(vr, nvr, scalar_vr);
        status = block_write(c->block, kind, scalar_vr, scalars, in, &why);
    }
    release_scratch(scalar_vr, small_vr);
    return status == STATUS_OK ? fmi3OK : refuse(c, function, why);
}

/* A call of one array goes to the block as it is, any other through read_arrays and write_arrays. */
static inline fmi3Status read_values(Instance *c, const char *function, const fmi3ValueReference vr[], size_t nvr,
                                     Kind kind, size_t nValues, double out[]) {
    const unsigned *scalars = one_array(vr, nvr, kind, nValues);
    if (scalars == NULL) return read_arrays(c, function, vr, nvr, kind, nValues, out);
    Reason why = {NULL, 0};
    return block_read(c->block, kind, scalars, nValues, out, &why) == STATUS_OK ? fmi3OK : refuse(c, function, why);
}

static inline fmi3Status write_values(Instance *c, const char *function, const fmi3ValueReference vr[], size_t nvr,
                                      Kind kind, size_t nValues, const double in[]) {
    const unsigned *scalars = one_array(vr, nvr, kind, nValues);
    if (scalars == NULL) return write_arrays(c, function, vr, nvr, kind, nValues, in);
    Reason why = {NULL, 0};
    return block_write(c->block, kind, scalars, nValues, in, &why) == STATUS_OK ? fmi3OK : refuse(c, function, why);
}

/* The usual call, one whole Float64 array in a state that allows it (`rule`): its DirectArray
 * when it holds nValues values, else NULL (any other call). */
static inline const DirectArray *direct_array(const Instance *c, unsigned rule, const fmi3ValueReference vr[],
                                              size_t nvr, size_t nValues) {
    if (c == NULL || (c->state & rule) == 0 || nvr != 1 || vr[0] > block_array_count) return NULL;
    const DirectArray *array = &c->direct[vr[0]];
    return array->count == nValues ? array : NULL;
}

/* Any Float64 get or set but the usual one: the block's. */
static __attribute__((noinline)) fmi3Status get_float64s(fmi3Instance instance, const fmi3ValueReference vr[],
                                                         size_t nvr, fmi3Float64 values[], size_t nValues) {
    BEGIN(fmi3GetFloat64, fmi3GetValues)
    (void)why;
    return read_values(c, "fmi3GetFloat64", vr, nvr, KIND_REAL, nValues, values);
}

static __attribute__((noinline)) fmi3Status set_float64s(fmi3Instance instance, const fmi3ValueReference vr[],
                                                         size_t nvr, const fmi3Float64 values[], size_t nValues) {
    BEGIN(fmi3SetFloat64, fmi3SetFloat64)
    (void)why;
    return write_values(c, "fmi3SetFloat64", vr, nvr, KIND_REAL, nValues, values);
}

/* The usual get's copy of the array's n values. */
static inline void copy_readable(const Instance *c, const DirectArray *array, fmi3Float64 values[], size_t n) {
    const int *slots = array->readable_slots;
    const double *reals = c->values.reals;
    ONE_AT_A_TIME
    for (size_t i = 0; i < n; ++i) values[i] = reals[slots[i]];
}

/* The usual get of outputs to compute first (an input changed since): the block computes, the
 * shell copies (before initialization ends, the block's get). */
static __attribute__((noinline)) fmi3Status get_computed(fmi3Instance instance, const DirectArray *array,
                                                         const fmi3ValueReference vr[], size_t nvr,
                                                         fmi3Float64 values[], size_t nValues) {
    const Instance *c = instance;
    if (!block_outputs_current(&c->values)) return get_float64s(instance, vr, nvr, values, nValues);
    copy_readable(c, array, values, nValues);
    return fmi3OK;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    const Instance *direct = instance;
    const DirectArray *array = direct_array(direct, RULE_fmi3GetValues, valueReferences, nValueReferences, nValues);
    if (array == NULL || array->readable_slots == NULL)
        return get_float64s(instance, valueReferences, nValueReferences, values, nValues);
    if (!block_outputs_ready(&direct->values))
        return get_computed(instance, array, valueReferences, nValueReferences, values, nValues);
    copy_readable(direct, array, values, nValues);
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    const Instance *direct = instance;
    const DirectArray *array = direct_array(direct, RULE_fmi3SetFloat64, valueReferences, nValueReferences, nValues);
    if (array == NULL || array->input_slots == NULL)
        return set_float64s(instance, valueReferences, nValueReferences, values, nValues);
    block_set_inputs(&direct->values, array->input_slots, nValues, values);
    return fmi3OK;
}

/* Values of the other types pass through doubles: Int32 and Boolean are exact in one. */
#define DISCRETE_ACCESS(Type, ctype, kind, to_value)                                                              \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[],                  \
                             size_t nValueReferences, ctype values[], size_t nValues) {                           \
        BEGIN(fmi3Get##Type, fmi3GetValues)                                                                       \
        (void)why;                                                                                                \
        double small[SMALL], *buffer = scratch(small, nValues, sizeof *buffer);                                   \
        if (buffer == NULL) return refuse_text(c, "fmi3Get" #Type, NULL);                                         \
        fmi3Status status = read_values(c, "fmi3Get" #Type, valueReferences, nValueReferences, kind, nValues,     \
                                        buffer);                                                                  \
        for (size_t i = 0; status == fmi3OK && i < nValues; ++i) values[i] = to_value;                            \
        release_scratch(buffer, small);                                                                           \
        return status;                                                                                            \
    }                                                                                                             \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[],                  \
                             size_t nValueReferences, const ctype values[], size_t nValues) {                     \
        BEGIN(fmi3Set##Type, fmi3SetValues)                                                                       \
        (void)why;                                                                                                \
        double small[SMALL], *buffer = scratch(small, nValues, sizeof *buffer);                                   \
        if (buffer == NULL) return refuse_text(c, "fmi3Set" #Type, NULL);                                         \
        for (size_t i = 0; i < nValues; ++i) buffer[i] = (double)values[i];                                       \
        fmi3Status status = write_values(c, "fmi3Set" #Type, valueReferences, nValueReferences, kind, nValues,    \
                                         buffer);                                                                 \
        release_scratch(buffer, small);                                                                           \
        return status;                                                                                            \
    }

DISCRETE_ACCESS(Int32, fmi3Int32, KIND_INTEGER, (fmi3Int32)buffer[i])
DISCRETE_ACCESS(Boolean, fmi3Boolean, KIND_BOOLEAN, buffer[i] != 0.0)

/* Types the blocks have no variable of. */
static fmi3Status none_of_type(Instance *c, const char *function, const char *type, const fmi3ValueReference vr[],
                               size_t nvr) {
    if (nvr == 0) return fmi3OK;
    return refuse_text(c, function, text_format("no %s variable has value reference %u", type, (unsigned)vr[0]));
}

#define NO_SUCH_TYPE(Type, ctype)                                                                                 \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[],                  \
                             size_t nValueReferences, ctype values[], size_t nValues) {                           \
        (void)values, (void)nValues;                                                                              \
        BEGIN(fmi3Get##Type, fmi3GetValues)                                                                       \
        (void)why;                                                                                                \
        return none_of_type(c, "fmi3Get" #Type, #Type, valueReferences, nValueReferences);                        \
    }                                                                                                             \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[],                  \
                             size_t nValueReferences, const ctype values[], size_t nValues) {                     \
        (void)values, (void)nValues;                                                                              \
        BEGIN(fmi3Set##Type, fmi3SetValues)                                                                       \
        (void)why;                                                                                                \
        return none_of_type(c, "fmi3Set" #Type, #Type, valueReferences, nValueReferences);                        \
    }

NO_SUCH_TYPE(Float32, fmi3Float32)
NO_SUCH_TYPE(Int8, fmi3Int8)
NO_SUCH_TYPE(UInt8, fmi3UInt8)
NO_SUCH_TYPE(Int16, fmi3Int16)
NO_SUCH_TYPE(UInt16, fmi3UInt16)
NO_SUCH_TYPE(UInt32, fmi3UInt32)
NO_SUCH_TYPE(Int64, fmi3Int64)
NO_SUCH_TYPE(UInt64, fmi3UInt64)
NO_SUCH_TYPE(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues) {
    (void)valueSizes, (void)values, (void)nValues;
    BEGIN(fmi3GetBinary, fmi3GetValues)
    (void)why;
    return none_of_type(c, "fmi3GetBinary", "Binary", valueReferences, nValueReferences);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues) {
    (void)valueSizes, (void)values, (void)nValues;
    BEGIN(fmi3SetBinary, fmi3SetValues)
    (void)why;
    return none_of_type(c, "fmi3SetBinary", "Binary", valueReferences, nValueReferences);
}

/* -- FMU states: records of the shell's fields and the block's blob (state_record.h) -------- */

static fmi3Status refuse_state(Instance *c, const char *function, const char *why) {
    return refuse_text(c, function, text_format("the state cannot be used: %s (this is %s, instantiation token %s)",
                                                why, block_model, fmu_guid));
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    BEGIN(fmi3GetFMUState, fmi3GetFMUState)
    if (FMUState == NULL) return refuse_text(c, "fmi3GetFMUState", text_format("the state pointer is NULL"));
    if (*FMUState != NULL && stored_state_unusable(&c->states, *FMUState) != NULL)
        return refuse_state(c, "fmi3GetFMUState", "the state to overwrite is not one");
    ShellFields shell = {(int32_t)c->state, (int32_t)c->last_step, c->stop_time_defined, c->start_time, c->time,
                         c->stop_time};
    if (save_state(&c->states, c->block, &shell, FMUState, &why) != STATUS_OK)
        return refuse(c, "fmi3GetFMUState", why);
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) {
    BEGIN(fmi3SetFMUState, fmi3SetFMUState)
    const char *unusable = stored_state_unusable(&c->states, FMUState);
    if (unusable != NULL) return refuse_state(c, "fmi3SetFMUState", unusable);
    ShellFields shell;
    if (restore_state(c->block, FMUState, &shell, &why) != STATUS_OK) return refuse(c, "fmi3SetFMUState", why);
    c->state = (State)shell.phase;
    c->last_step = (fmi3Status)shell.last_status;
    c->stop_time_defined = shell.stop_time_defined;
    c->start_time = shell.start_time;
    c->time = c->accepted_time = shell.time;
    c->stop_time = shell.stop_time;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) {
    BEGIN(fmi3FreeFMUState, fmi3FreeFMUState)
    (void)why;
    if (FMUState == NULL || *FMUState == NULL) return fmi3OK;
    /* Not read unless live: FMI forbids using a freed state, so one freed already is only refused. */
    if (!free_stored_state(&c->states, *FMUState)) return refuse_state(c, "fmi3FreeFMUState", NOT_A_LIVE_STATE);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size) {
    BEGIN(fmi3SerializedFMUStateSize, fmi3SerializedFMUStateSize)
    (void)why;
    const char *unusable = stored_state_unusable(&c->states, FMUState);
    if (unusable != NULL) return refuse_state(c, "fmi3SerializedFMUStateSize", unusable);
    *size = record_length(FMUState);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size) {
    BEGIN(fmi3SerializeFMUState, fmi3SerializeFMUState)
    (void)why;
    const char *unusable = stored_state_unusable(&c->states, FMUState);
    if (unusable != NULL) return refuse_state(c, "fmi3SerializeFMUState", unusable);
    if (size != record_length(FMUState))
        return refuse_text(c, "fmi3SerializeFMUState",
                           text_format("the buffer holds %zu bytes, the state needs %zu (from "
                                       "fmi3SerializedFMUStateSize)", size, record_length(FMUState)));
    memcpy(serializedState, FMUState, size);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState) {
    BEGIN(fmi3DeserializeFMUState, fmi3DeserializeFMUState)
    (void)why;
    if (FMUState == NULL) return refuse_text(c, "fmi3DeserializeFMUState", text_format("the state pointer is NULL"));
    const char *unusable = record_unusable(serializedState, size, SAVED_IN);
    if (unusable != NULL) return refuse_state(c, "fmi3DeserializeFMUState", unusable);
    unsigned char *saved = stored_record(&c->states, *FMUState, size);
    if (saved == NULL) return refuse_text(c, "fmi3DeserializeFMUState", NULL);
    memcpy(saved, serializedState, size);
    *FMUState = saved;
    return fmi3OK;
}

/* -- what the model description does not declare: refused with a message ------------------ */

/* An error like any other: the instance Terminated (a NULL instance is only refused). */
static fmi3Status unsupported(Instance *c, const char *function) {
    if (c == NULL) return fmi3Error;
    return refuse_text(c, function, text_format("not supported by %s (see modelDescription.xml)", block_model));
}

/* Their parameters go unused: each of them only says no. */
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#define UNSUPPORTED(name, ...) \
    fmi3Status name(fmi3Instance instance, __VA_ARGS__) { return unsupported(instance, #name); }
#define UNSUPPORTED_PLAIN(name) \
    fmi3Status name(fmi3Instance instance) { return unsupported(instance, #name); }

UNSUPPORTED(fmi3GetClock, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Clock values[])
UNSUPPORTED(fmi3SetClock, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3Clock values[])
UNSUPPORTED(fmi3GetNumberOfVariableDependencies, fmi3ValueReference valueReference, size_t *nDependencies)
UNSUPPORTED(fmi3GetVariableDependencies, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
            fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
            fmi3DependencyKind dependencyKinds[], size_t nDependencies)
UNSUPPORTED(fmi3GetAdjointDerivative, const fmi3ValueReference unknowns[], size_t nUnknowns,
            const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
            fmi3Float64 sensitivity[], size_t nSensitivity)
UNSUPPORTED(fmi3GetIntervalDecimal, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
UNSUPPORTED(fmi3GetIntervalFraction, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
UNSUPPORTED(fmi3GetShiftDecimal, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            fmi3Float64 shifts[])
UNSUPPORTED(fmi3GetShiftFraction, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            fmi3UInt64 counters[], fmi3UInt64 resolutions[])
UNSUPPORTED(fmi3SetIntervalDecimal, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3Float64 intervals[])
UNSUPPORTED(fmi3SetIntervalFraction, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
UNSUPPORTED(fmi3SetShiftDecimal, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3Float64 shifts[])
UNSUPPORTED(fmi3SetShiftFraction, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
UNSUPPORTED_PLAIN(fmi3EvaluateDiscreteStates)
UNSUPPORTED_PLAIN(fmi3EnterStepMode)
UNSUPPORTED(fmi3GetOutputDerivatives, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
UNSUPPORTED(fmi3ActivateModelPartition, fmi3ValueReference clockReference, fmi3Float64 activationTime)
#pragma GCC diagnostic pop

/* -- model exchange (section 3): the host integrates the block's continuous states ---------- */

/* A vector of `given` elements where the block has `expected`: refused naming both. */
static int wrong_length(Instance *c, const char *function, const char *what, size_t given, size_t expected) {
    if (given == expected) return 0;
    refuse_text(c, function, text_format("%s has %zu elements; %s has %zu", what, given, block_model, expected));
    return 1;
}

/* The block's status as the call's, a discard passed on (the block logged why). */
static fmi3Status continuous_status(Instance *c, const char *function, Status status, Reason why) {
    if (status == STATUS_ERROR) return refuse(c, function, why);
    return status == STATUS_DISCARD ? fmi3Discard : fmi3OK;
}

/* The body of a function passing a vector of the block's (`count`: state_count or
 * event_indicator_count), its length checked first. */
#define VECTOR_CALL(function, what, given, count, call)                                  \
    BEGIN(function, function)                                                             \
    const BlockContinuous *continuous = block_continuous();                               \
    if (wrong_length(c, #function, what, given, continuous->count)) return fmi3Error;     \
    return continuous_status(c, #function, continuous->call, why);

fmi3Status fmi3EnterEventMode(fmi3Instance instance) {
    BEGIN(fmi3EnterEventMode, fmi3EnterEventMode)
    (void)why;
    c->state = EVENT_MODE;
    c->accepted_time = c->time;
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime) {
    BEGIN(fmi3UpdateDiscreteStates, fmi3UpdateDiscreteStates)
    int next_defined = 0;
    double next_time = 0.0;
    if (block_continuous()->update_discrete_states(c->block, &next_defined, &next_time, &why) != STATUS_OK)
        return refuse(c, "fmi3UpdateDiscreteStates", why);
    /* One pass settles the discrete variables: they follow from the time alone. */
    *discreteStatesNeedUpdate = *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = next_defined != 0;
    *nextEventTime = next_time;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) {
    BEGIN(fmi3EnterContinuousTimeMode, fmi3EnterContinuousTimeMode)
    (void)why;
    c->state = CONTINUOUS_TIME_MODE;
    return fmi3OK;
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN(fmi3CompletedIntegratorStep, fmi3CompletedIntegratorStep)
    if (block_continuous()->completed_integrator_step(c->block, &why) != STATUS_OK)
        return refuse(c, "fmi3CompletedIntegratorStep", why);
    c->accepted_time = c->time;
    *enterEventMode = fmi3False; /* no step event: the blocks' events are time events */
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) {
    BEGIN(fmi3SetTime, fmi3SetTime)
    if (!isfinite(time) || time < c->accepted_time)
        return refuse_text(c, "fmi3SetTime", text_format("time = %g s is not finite or before t = %.17g s, the last "
                                                         "completed integrator step or event: going back over it is "
                                                         "not allowed (section 3.2.1)", time, c->accepted_time));
    if (block_continuous()->set_time(c->block, time, &why) != STATUS_OK) return refuse(c, "fmi3SetTime", why);
    c->time = time;
    return fmi3OK;
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates) {
    VECTOR_CALL(fmi3SetContinuousStates, "the state vector", nContinuousStates, state_count,
                set_states(c->block, continuousStates, &why))
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates) {
    VECTOR_CALL(fmi3GetContinuousStates, "the state vector", nContinuousStates, state_count,
                get_states(c->block, continuousStates, &why))
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates) {
    VECTOR_CALL(fmi3GetContinuousStateDerivatives, "the derivative vector", nContinuousStates, state_count,
                get_derivatives(c->block, derivatives, &why))
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators) {
    VECTOR_CALL(fmi3GetEventIndicators, "the event indicator vector", nEventIndicators, event_indicator_count,
                get_event_indicators(c->block, eventIndicators, &why))
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates) {
    VECTOR_CALL(fmi3GetNominalsOfContinuousStates, "the nominal vector", nContinuousStates, state_count,
                get_nominals(c->block, nominals, &why))
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates) {
    BEGIN(fmi3GetNumberOfContinuousStates, fmi3GetNumberOfContinuousStates)
    (void)why;
    *nContinuousStates = block_continuous()->state_count;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators) {
    BEGIN(fmi3GetNumberOfEventIndicators, fmi3GetNumberOfEventIndicators)
    (void)why;
    *nEventIndicators = block_continuous()->event_indicator_count;
    return fmi3OK;
}

/* The block's scalar value references of the Float64 arrays `vr` (time refused) into *scalar_vr,
 * a new array of `values` elements; NULL and *why filled in when they are not. */
static unsigned *float64_scalars(const fmi3ValueReference vr[], size_t nvr, size_t values, Reason *why) {
    size_t scalars;
    char *refusal = unknown_references(vr, nvr, KIND_REAL, values, &scalars);
    if (refusal == NULL && scalars != values)
        refusal = text_format("time is the independent variable: it has no directional derivative here");
    unsigned *out = refusal == NULL ? malloc((values + 1) * sizeof *out) : NULL;
    if (refusal == NULL && out != NULL) scalar_references(vr, nvr, out);
    why->text = refusal;
    return out;
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity) {
    BEGIN(fmi3GetDirectionalDerivative, fmi3GetDirectionalDerivative)
    const BlockContinuous *continuous = block_continuous();
    if (continuous->directional_derivative == NULL)
        return refuse_text(c, "fmi3GetDirectionalDerivative",
                           text_format("not supported by %s (see modelDescription.xml: providesDirectionalDerivatives)",
                                       block_model));
    unsigned *scalar_unknowns = float64_scalars(unknowns, nUnknowns, nSensitivity, &why);
    unsigned *scalar_knowns = scalar_unknowns ? float64_scalars(knowns, nKnowns, nSeed, &why) : NULL;
    Status status = scalar_knowns == NULL ? STATUS_ERROR
                                          : continuous->directional_derivative(c->block, scalar_unknowns, nSensitivity,
                                                                               scalar_knowns, nSeed, seed, sensitivity,
                                                                               &why);
    free(scalar_unknowns);
    free(scalar_knowns);
    return status == STATUS_OK ? fmi3OK : refuse(c, "fmi3GetDirectionalDerivative", why);
}
