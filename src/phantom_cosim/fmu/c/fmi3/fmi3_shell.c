/* The FMI 3.0 co-simulation shell of the Python-free FMUs, the same for every block (over
 * block.h): FMI 3.0's own state machine (section 4.2, without Event Mode: hasEventMode="false"),
 * the instance name and logger, the time rules, the instantiation token check, the instances
 * and FMU states handed out, and the FMU-state record. The block's vectors and its waypoint
 * table are arrays here: one value reference each (block_arrays), its elements the block's
 * scalar variables; value reference 0 is the independent variable, time. */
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
} State;

#define ANY (INSTANTIATED | INITIALIZATION_MODE | STEP_MODE | TERMINATED)
#define READABLE ANY
#define SETTABLE (INSTANTIATED | INITIALIZATION_MODE | STEP_MODE)
#define SAVED_IN ANY

#define FMI3_FUNCTIONS(X) \
    X(fmi3SetDebugLogging, ANY) \
    X(fmi3EnterInitializationMode, INSTANTIATED) \
    X(fmi3ExitInitializationMode, INITIALIZATION_MODE) \
    X(fmi3EnterConfigurationMode, INSTANTIATED | STEP_MODE) \
    X(fmi3ExitConfigurationMode, 0) \
    X(fmi3Terminate, STEP_MODE) \
    X(fmi3Reset, ANY) \
    X(fmi3GetValues, READABLE) \
    X(fmi3SetValues, SETTABLE) \
    X(fmi3GetFMUState, SAVED_IN) \
    X(fmi3SetFMUState, ANY) \
    X(fmi3FreeFMUState, ANY) \
    X(fmi3SerializedFMUStateSize, ANY) \
    X(fmi3SerializeFMUState, ANY) \
    X(fmi3DeserializeFMUState, ANY) \
    X(fmi3DoStep, STEP_MODE)

#define AS_RULE(name, mask) RULE_##name = mask,
enum { FMI3_FUNCTIONS(AS_RULE) };

static const char *state_name(State state) {
    switch (state) {
    case INSTANTIATED: return "the Instantiated state";
    case INITIALIZATION_MODE: return "Initialization Mode";
    case STEP_MODE: return "Step Mode";
    case TERMINATED: return "the Terminated state (entered by fmi3Terminate or an fmi3Error; only fmi3Reset, "
                            "fmi3SetFMUState and fmi3FreeInstance continue it)";
    }
    return "an unknown state";
}

/* -- the instance -------------------------------------------------------------------------- */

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
    StateStore states;     /* the FMU states of this instance not yet freed */
    Block *block;
    BlockValues values;    /* what a get or set of one Float64 array does without calling the block */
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

/* `function` (its name) called in a state that forbids it: logged, the instance Terminated. */
REFUSAL int called_out_of_state(Instance *c, const char *function) {
    log_instance(c, STATUS_ERROR, "%s: %s may not be called in %s", c->name, function, state_name(c->state));
    c->state = TERMINATED;
    return 1;
}

static inline int out_of_state(Instance *c, unsigned allowed, const char *function) {
    return (allowed & c->state) == 0 && called_out_of_state(c, function);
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
    free(c->name);
    free(c);
}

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
    if (instantiationToken == NULL || strcmp(instantiationToken, fmu_guid) != 0)
        return not_instantiated(name, instanceEnvironment, logMessage,
                                text_format("%s: instantiation token '%s' is not this binary's '%s': the binary and "
                                            "modelDescription.xml come from different builds", name,
                                            instantiationToken ? instantiationToken : "(null)", fmu_guid));
    if (eventModeUsed)
        return not_instantiated(name, instanceEnvironment, logMessage,
                                text_format("%s: %s has no event mode (hasEventMode=\"false\")", name, block_model));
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
    BlockSetup setup = {name, resourcePath, visible, "fmi3ExitInitializationMode", state_name(TERMINATED),
                        {block_allocate, block_release, block_log, c}};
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
    (void)instantiationToken, (void)resourcePath, (void)visible, (void)loggingOn;
    return not_co_simulation(instanceName, instanceEnvironment, logMessage, "model exchange");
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
    c->start_time = c->time = startTime;
    c->stop_time_defined = stopTimeDefined != 0;
    c->stop_time = stopTime;
    c->state = INITIALIZATION_MODE;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) {
    BEGIN(fmi3ExitInitializationMode, fmi3ExitInitializationMode)
    if (block_exit_initialization(c->block, &why) != STATUS_OK) return refuse(c, "fmi3ExitInitializationMode", why);
    c->state = STEP_MODE;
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
    c->start_time = c->time = 0.0;
    c->stop_time_defined = 0;
    c->stop_time = 0.0;
    c->last_step = fmi3OK;
    return fmi3OK;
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
    Status status = refusal != NULL ? STATUS_ERROR
                                    : block_step(c->block, currentCommunicationPoint, communicationStepSize, &why);
    if (status == STATUS_OK) c->time = currentCommunicationPoint + communicationStepSize;
    if (lastSuccessfulTime) *lastSuccessfulTime = c->time;
    c->last_step = (fmi3Status)status;
    if (refusal != NULL) return refuse_text(c, "fmi3DoStep", refusal);
    if (status == STATUS_ERROR) return refuse(c, "fmi3DoStep", why);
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

/* The scalars of the usual Float64 call, one whole array, in a state that allows it (`rule`);
 * NULL for any other call. */
static inline const unsigned *direct_array(const Instance *c, unsigned rule, const fmi3ValueReference vr[],
                                           size_t nvr, size_t nValues) {
    if (c == NULL || (c->state & rule) == 0) return NULL;
    return one_array(vr, nvr, KIND_REAL, nValues);
}

/* An array's few values go one at a time (unrolled, a call of three paid for the set-up of four). */
#define ONE_AT_A_TIME _Pragma("GCC unroll 1")

/* Whether each of the n scalars from `first` on (an array's) has a slot in `slots` (BlockValues'
 * readable or input slots). */
static inline int all_direct(const BlockValues *v, const int *slots, size_t first, size_t n) {
    if (first + n > v->count) return 0;
    ONE_AT_A_TIME
    for (size_t i = 0; i < n; ++i)
        if (slots[first + i] < 0) return 0;
    return 1;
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
    BEGIN(fmi3SetFloat64, fmi3SetValues)
    (void)why;
    return write_values(c, "fmi3SetFloat64", vr, nvr, KIND_REAL, nValues, values);
}

/* The usual call of one array whose outputs the block computes first. */
static __attribute__((noinline)) fmi3Status get_computed(Instance *c, const unsigned scalars[], size_t n,
                                                         fmi3Float64 values[]) {
    Reason why = {NULL, 0};
    return block_get_reals(c->block, scalars, n, values, &why) == STATUS_OK ? fmi3OK
                                                                             : refuse(c, "fmi3GetFloat64", why);
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues) {
    const Instance *direct = instance;
    const unsigned *scalars = direct_array(direct, RULE_fmi3GetValues, valueReferences, nValueReferences, nValues);
    if (scalars == NULL || !all_direct(&direct->values, direct->values.readable_slots, scalars[0], nValues))
        return get_float64s(instance, valueReferences, nValueReferences, values, nValues);
    if (!block_outputs_ready(&direct->values)) return get_computed(instance, scalars, nValues, values);
    const int *slots = direct->values.readable_slots + scalars[0];
    ONE_AT_A_TIME
    for (size_t i = 0; i < nValues; ++i) values[i] = direct->values.reals[slots[i]];
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues) {
    const Instance *direct = instance;
    const unsigned *scalars = direct_array(direct, RULE_fmi3SetValues, valueReferences, nValueReferences, nValues);
    if (scalars == NULL || !all_direct(&direct->values, direct->values.input_slots, scalars[0], nValues))
        return set_float64s(instance, valueReferences, nValueReferences, values, nValues);
    const int *slots = direct->values.input_slots + scalars[0];
    ONE_AT_A_TIME
    for (size_t i = 0; i < nValues; ++i) block_set_input(&direct->values, slots[i], values[i]);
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
    c->time = shell.time;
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

UNSUPPORTED_PLAIN(fmi3EnterEventMode)
UNSUPPORTED(fmi3GetClock, const fmi3ValueReference valueReferences[], size_t nValueReferences, fmi3Clock values[])
UNSUPPORTED(fmi3SetClock, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3Clock values[])
UNSUPPORTED(fmi3GetNumberOfVariableDependencies, fmi3ValueReference valueReference, size_t *nDependencies)
UNSUPPORTED(fmi3GetVariableDependencies, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
            fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
            fmi3DependencyKind dependencyKinds[], size_t nDependencies)
UNSUPPORTED(fmi3GetDirectionalDerivative, const fmi3ValueReference unknowns[], size_t nUnknowns,
            const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
            fmi3Float64 sensitivity[], size_t nSensitivity)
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
UNSUPPORTED(fmi3UpdateDiscreteStates, fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
            fmi3Boolean *nominalsOfContinuousStatesChanged, fmi3Boolean *valuesOfContinuousStatesChanged,
            fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
UNSUPPORTED_PLAIN(fmi3EnterContinuousTimeMode)
UNSUPPORTED(fmi3CompletedIntegratorStep, fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *enterEventMode,
            fmi3Boolean *terminateSimulation)
UNSUPPORTED(fmi3SetTime, fmi3Float64 time)
UNSUPPORTED(fmi3SetContinuousStates, const fmi3Float64 continuousStates[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetContinuousStateDerivatives, fmi3Float64 derivatives[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetEventIndicators, fmi3Float64 eventIndicators[], size_t nEventIndicators)
UNSUPPORTED(fmi3GetContinuousStates, fmi3Float64 continuousStates[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetNominalsOfContinuousStates, fmi3Float64 nominals[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetNumberOfEventIndicators, size_t *nEventIndicators)
UNSUPPORTED(fmi3GetNumberOfContinuousStates, size_t *nContinuousStates)
UNSUPPORTED_PLAIN(fmi3EnterStepMode)
UNSUPPORTED(fmi3GetOutputDerivatives, const fmi3ValueReference valueReferences[], size_t nValueReferences,
            const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
UNSUPPORTED(fmi3ActivateModelPartition, fmi3ValueReference clockReference, fmi3Float64 activationTime)
#pragma GCC diagnostic pop
