/* The core of every Python-free block: the block interface (block.h) over the block's
 * variables (variables.c), the rules on what may be set when (FMI 2.0 section 2.2.7 and FMI 3.0
 * section 2.4.7 agree on them; runtime/access.py states them for the Python FMUs) and its
 * complete state; the block's file computes (native.h's last section). */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "native.h"
#include "text.h"
#include "variables.h" /* BLOCK_STATE_COUNT */

static void *allocate(const Instance *c, size_t count, size_t size) {
    return c->host.allocate(c->host.context, count, size);
}

static void release(const Instance *c, void *pointer) {
    if (pointer != NULL) c->host.release(c->host.context, pointer);
}

void log_instance(const Instance *c, Status status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    c->host.log(c->host.context, status, text ? text : "(a message was lost: out of memory)");
    free(text);
}

void warn(Instance *c, const char *format, ...) {
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    log_instance(c, STATUS_WARNING, "%s: %s", c->name, text ? text : "(out of memory)");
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

/* The name of the Real variable in `slot`. */
static const char *real_name(int slot) {
    for (size_t vr = 0; vr < block_variable_count; ++vr)
        if (block_variables[vr].kind == KIND_REAL && block_variables[vr].slot == slot) return block_variables[vr].name;
    return "?"; /* never: every slot has its variable */
}

/* The slot of the first non-finite Real input, or -1. */
static int non_finite_input(const Instance *c) {
    for (const int *slot = block_real_input_slots; *slot >= 0; ++slot)
        if (!isfinite(c->reals[*slot])) return *slot;
    return -1;
}

/* -- the instance -------------------------------------------------------------------------- */

/* Every variable at its start value, the block's data cleared. */
static void start_values(Instance *c) {
    for (size_t vr = 0; vr < block_variable_count; ++vr) {
        const Variable *v = &block_variables[vr];
        if (v->kind == KIND_REAL) c->reals[v->slot] = v->start;
        else c->integers[v->slot] = (int)v->start;
    }
    memset(c->block, 0, block_data_size);
    c->start_time = c->time = 0.0;
    c->step_mode = 0;
    c->outputs_stale = 1;
    c->non_finite_seen = NAN; /* the first step looks */
}

/* BlockValues' refresh_outputs: a direct-feedthrough block's (in model exchange every block's)
 * outputs from its inputs (and time and states). */
static void refresh_outputs(Block *c) {
    block_refresh_outputs(c);
    c->outputs_stale = 0;
}

void block_free(Block *c) {
    if (c == NULL) return;
    release(c, c->name);
    release(c, c->reals);
    release(c, c->integers);
    release(c, c->block);
    release(c, c->value_slots);
    BlockHost host = c->host;
    host.release(host.context, c);
}

Block *block_new(const BlockSetup *setup, Reason *why) {
    Instance *c = setup->host.allocate(setup->host.context, 1, sizeof *c);
    if (c == NULL) return NULL;
    c->host = setup->host;
    c->model_exchange = setup->model_exchange;
    c->exit_initialization = setup->exit_initialization;
    c->error_state = setup->error_state;
    size_t length = strlen(setup->instance_name) + 1;
    c->name = allocate(c, length, 1);
    if (c->name) memcpy(c->name, setup->instance_name, length);
    c->reals = allocate(c, block_real_count + 1, sizeof *c->reals);
    c->integers = allocate(c, block_integer_count + 1, sizeof *c->integers);
    c->block = allocate(c, 1, block_data_size + 1);
    c->value_slots = allocate(c, 2 * block_variable_count + 1, sizeof *c->value_slots);
    if (!c->name || !c->reals || !c->integers || !c->block || !c->value_slots) {
        block_free(c);
        why->text = NULL; /* out of memory */
        return NULL;
    }
    int *readable = c->value_slots, *inputs = c->value_slots + block_variable_count;
    for (size_t vr = 0; vr < block_variable_count; ++vr) {
        const Variable *v = &block_variables[vr];
        readable[vr] = v->kind == KIND_REAL ? v->slot : -1;
        inputs[vr] = v->kind == KIND_REAL && v->causality == CAUSALITY_INPUT ? v->slot : -1;
    }
    /* In Model Exchange the outputs follow the states and the time the host sets, as a direct
     * feedthrough block's follow its inputs. */
    c->values = (BlockValues){block_variable_count, readable, inputs, c->reals, &c->step_mode,
                              block_direct_feedthrough || c->model_exchange, &c->outputs_stale,
                              &c->non_finite_seen, c, refresh_outputs};
    start_values(c);
    return c;
}

void block_values(Block *c, BlockValues *values) { *values = c->values; }

/* A refusal of the call: *why takes `text` (a new text). */
static Status refused(Reason *why, char *text) {
    why->text = text;
    return STATUS_ERROR;
}

Status block_reset(Block *c, Reason *why) {
    (void)why;
    start_values(c);
    return STATUS_OK;
}

Status block_setup_experiment(Block *c, double start_time, int stop_time_defined, double stop_time,
                              int tolerance_defined, double tolerance, Reason *why) {
    (void)stop_time_defined, (void)stop_time, (void)tolerance_defined, (void)tolerance, (void)why;
    c->start_time = c->time = start_time;
    return STATUS_OK;
}

Status block_enter_initialization(Block *c, Reason *why) {
    (void)c, (void)why;
    return STATUS_OK;
}

Status block_exit_initialization(Block *c, Reason *why) {
    char *text = block_start(c);
    if (text != NULL) return refused(why, text);
    c->step_mode = 1;
    c->outputs_stale = 1;
    return STATUS_OK;
}

Status block_terminate(Block *c, Reason *why) {
    (void)c, (void)why;
    return STATUS_OK;
}

Status block_step(Block *c, double time, double step, Reason *why) {
    Status status = block_do_step(c, time, step, &why->text); /* the text of a refusal */
    if (status == STATUS_ERROR) return STATUS_ERROR;
    if (status == STATUS_OK) c->outputs_stale = 1;
    else status = STATUS_DISCARD; /* nothing of the step was done */
    return status;
}

/* -- values -------------------------------------------------------------------------------- */

/* Before a read: the outputs computed from the parameters and inputs (NULL, or why not). */
static char *outputs_current(Instance *c) {
    if (!c->step_mode) {
        char *why = block_initial_outputs(c);
        if (why != NULL) return why;
    }
    block_refresh_stale(&c->values);
    return NULL;
}

static int is_state(const Variable *v);

/* Why `value` may not be set into the scalar variable `index` now (a new text), or NULL. */
static char *not_settable(const Instance *c, size_t index, double value) {
    const Variable *v = &block_variables[index];
    char number[FLOAT_TEXT];
    /* FMI 2.0 section 3.2.3 condition 5, FMI 3.0 section 3.2: a host that integrates sets them. */
    if (c->model_exchange && c->step_mode && is_state(v))
        return isfinite(value) ? NULL : text_format("the continuous state %s = %s is not a finite number", v->name,
                                                    float_repr(value, number));
    if (v->causality == CAUSALITY_OUTPUT) return text_format("%s is an output: only the FMU sets it", v->name);
    if (v->causality == CAUSALITY_LOCAL) return text_format("%s is computed by the FMU: it cannot be set", v->name);
    if (v->causality != CAUSALITY_PARAMETER) return NULL;
    if (v->fixed && c->step_mode)
        return text_format("%s is a fixed parameter: it may be set only before %s", v->name, c->exit_initialization);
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

static const char *KIND_NAMES[] = {"Real", "Integer", "Boolean"};

/* Why a vr is not a variable of `kind` (a new text), or NULL. */
static char *unknown_reference(const unsigned vr[], size_t n, Kind kind) {
    for (size_t i = 0; i < n; ++i)
        if (vr[i] >= block_variable_count || block_variables[vr[i]].kind != kind)
            return text_format("no %s variable has value reference %u", KIND_NAMES[kind], vr[i]);
    return NULL;
}

/* The values go through the functions below, inlined into each of block_get_reals ...
 * block_set_booleans with `kind` a constant: a call whose values need no more than a comparison
 * each (values of `kind` in step mode; inputs to set) costs a few instructions per value;
 * any other call takes the path with the complete checks, which say why it is refused. */
#define VALUE_PATH static inline __attribute__((always_inline))
#define CHECKED_PATH static __attribute__((noinline))

/* Whether every vr is an input of `kind`: settable in every state the shell lets a set through,
 * with any value (a step discards a non-finite one), so that nothing else needs checking. */
VALUE_PATH int all_inputs(const unsigned vr[], size_t n, Kind kind) {
    ONE_AT_A_TIME
    for (size_t i = 0; i < n; ++i)
        if (vr[i] >= block_variable_count || block_variables[vr[i]].kind != kind ||
            block_variables[vr[i]].causality != CAUSALITY_INPUT)
            return 0;
    return 1;
}

/* Value i of a read: variable v's, into reals[i] (KIND_REAL) or integers[i]. */
VALUE_PATH void copy_out_one(const Instance *c, const Variable *v, Kind kind, double reals[], int integers[],
                             size_t i) {
    if (kind == KIND_REAL) reals[i] = c->reals[v->slot];
    else integers[i] = kind == KIND_BOOLEAN ? c->integers[v->slot] != 0 : c->integers[v->slot];
}

VALUE_PATH void copy_out(const Instance *c, const unsigned vr[], size_t n, Kind kind, double reals[],
                         int integers[]) {
    ONE_AT_A_TIME
    for (size_t i = 0; i < n; ++i) copy_out_one(c, &block_variables[vr[i]], kind, reals, integers, i);
}

VALUE_PATH void copy_in(Instance *c, const unsigned vr[], size_t n, Kind kind, const double reals[],
                        const int integers[]) {
    ONE_AT_A_TIME
    for (size_t i = 0; i < n; ++i) {
        int slot = block_variables[vr[i]].slot;
        if (kind == KIND_REAL) block_set_inputs(&c->values, &slot, 1, &reals[i]);
        else c->integers[slot] = kind == KIND_BOOLEAN ? integers[i] != 0 : integers[i];
    }
    c->outputs_stale = 1;
}

/* A read with its checks and the outputs computed first, into `values` (doubles for KIND_REAL,
 * else ints: six arguments, so that the value path jumps here without a frame of its own). */
CHECKED_PATH Status read_checked(Instance *c, const unsigned vr[], size_t n, Kind kind, void *values, Reason *why) {
    double *reals = kind == KIND_REAL ? values : NULL;
    int *integers = kind == KIND_REAL ? NULL : values;
    char *text = unknown_reference(vr, n, kind);
    if (text == NULL) text = outputs_current(c);
    if (text != NULL) return refused(why, text);
    copy_out(c, vr, n, kind, reals, integers);
    return STATUS_OK;
}

/* A write with every value checked before any is set: a refused call changes nothing. */
CHECKED_PATH Status write_checked(Instance *c, const unsigned vr[], size_t n, Kind kind, const void *values,
                                  Reason *why) {
    const double *reals = kind == KIND_REAL ? values : NULL;
    const int *integers = kind == KIND_REAL ? NULL : values;
    char *text = unknown_reference(vr, n, kind);
    for (size_t i = 0; text == NULL && i < n; ++i)
        text = not_settable(c, vr[i], kind == KIND_REAL ? reals[i] : kind == KIND_BOOLEAN ? integers[i] != 0
                                                                                            : integers[i]);
    if (text != NULL) return refused(why, text);
    copy_in(c, vr, n, kind, reals, integers);
    return STATUS_OK;
}

/* The values of `n` variables of `kind` into reals[] (KIND_REAL) or integers[]: copied while
 * they are of `kind`, in step mode (the outputs computed first if stale); a call that is not is
 * refused (or its initial outputs computed) by the complete checks, which copy it whole. */
VALUE_PATH Status read_n(Instance *c, const unsigned vr[], size_t n, Kind kind, double reals[], int integers[],
                         Reason *why) {
    void *values = kind == KIND_REAL ? (void *)reals : (void *)integers;
    if (!block_outputs_current(&c->values)) return read_checked(c, vr, n, kind, values, why);
    ONE_AT_A_TIME
    for (size_t i = 0; i < n; ++i) {
        if (vr[i] >= block_variable_count || block_variables[vr[i]].kind != kind)
            return read_checked(c, vr, n, kind, values, why);
        copy_out_one(c, &block_variables[vr[i]], kind, reals, integers, i);
    }
    return STATUS_OK;
}

VALUE_PATH Status write_n(Instance *c, const unsigned vr[], size_t n, Kind kind, const double reals[],
                          const int integers[], Reason *why) {
    if (!all_inputs(vr, n, kind))
        return write_checked(c, vr, n, kind, kind == KIND_REAL ? (const void *)reals : (const void *)integers, why);
    copy_in(c, vr, n, kind, reals, integers);
    return STATUS_OK;
}

/* read_n and write_n, also inlined with n = 1 (an FMI 2.0 host's call of one connection): its
 * own straight code, without loops. */
VALUE_PATH Status read_values(Instance *c, const unsigned vr[], size_t n, Kind kind, double reals[], int integers[],
                              Reason *why) {
    if (__builtin_expect(n == 1, 1)) return read_n(c, vr, 1, kind, reals, integers, why);
    return n == 0 ? STATUS_OK : read_n(c, vr, n, kind, reals, integers, why);
}

VALUE_PATH Status write_values(Instance *c, const unsigned vr[], size_t n, Kind kind, const double reals[],
                               const int integers[], Reason *why) {
    if (__builtin_expect(n == 1, 1)) return write_n(c, vr, 1, kind, reals, integers, why);
    return n == 0 ? STATUS_OK : write_n(c, vr, n, kind, reals, integers, why);
}

Status block_get_reals(Block *c, const unsigned vr[], size_t n, double values[], Reason *why) {
    return read_values(c, vr, n, KIND_REAL, values, NULL, why);
}

Status block_get_integers(Block *c, const unsigned vr[], size_t n, int values[], Reason *why) {
    return read_values(c, vr, n, KIND_INTEGER, NULL, values, why);
}

Status block_get_booleans(Block *c, const unsigned vr[], size_t n, int values[], Reason *why) {
    return read_values(c, vr, n, KIND_BOOLEAN, NULL, values, why);
}

Status block_set_reals(Block *c, const unsigned vr[], size_t n, const double values[], Reason *why) {
    return write_values(c, vr, n, KIND_REAL, values, NULL, why);
}

Status block_set_integers(Block *c, const unsigned vr[], size_t n, const int values[], Reason *why) {
    return write_values(c, vr, n, KIND_INTEGER, NULL, values, why);
}

Status block_set_booleans(Block *c, const unsigned vr[], size_t n, const int values[], Reason *why) {
    return write_values(c, vr, n, KIND_BOOLEAN, NULL, values, why);
}

/* The blocks have no String variable. */
static Status no_strings(const unsigned vr[], size_t n, Reason *why) {
    if (n == 0) return STATUS_OK;
    return refused(why, text_format("no String variable has value reference %u", vr[0]));
}

Status block_get_strings(Block *c, const unsigned vr[], size_t n, const char *values[], Reason *why) {
    (void)c, (void)values;
    return no_strings(vr, n, why);
}

Status block_set_strings(Block *c, const unsigned vr[], size_t n, const char *const values[], Reason *why) {
    (void)c, (void)values;
    return no_strings(vr, n, why);
}

/* -- the complete state -------------------------------------------------------------------- */

/* The blob (native byte order, checked by the shell's checksum): this header, then the reals,
 * the integers and the block's data. */
typedef struct {
    int32_t step_mode, outputs_stale, model_exchange;
    double start_time, time;
} CoreHeader;

static size_t blob_size(void) {
    return sizeof(CoreHeader) + block_real_count * sizeof(double) + block_integer_count * sizeof(int) +
           block_data_size;
}

Status block_save(Block *c, unsigned char **blob, size_t *size, Reason *why) {
    unsigned char *out = allocate(c, 1, blob_size());
    if (out == NULL) return refused(why, NULL);
    CoreHeader header = {c->step_mode, c->outputs_stale, c->model_exchange, c->start_time, c->time};
    memcpy(out, &header, sizeof header);
    unsigned char *next = out + sizeof header;
    memcpy(next, c->reals, block_real_count * sizeof(double));
    next += block_real_count * sizeof(double);
    memcpy(next, c->integers, block_integer_count * sizeof(int));
    next += block_integer_count * sizeof(int);
    memcpy(next, c->block, block_data_size);
    *blob = out;
    *size = blob_size();
    return STATUS_OK;
}

Status block_restore(Block *c, const unsigned char blob[], size_t size, Reason *why) {
    if (size != blob_size())
        return refused(why, text_format("its block part holds %zu bytes, %s's holds %zu", size, block_model,
                                        blob_size()));
    CoreHeader header;
    memcpy(&header, blob, sizeof header);
    if (header.model_exchange != c->model_exchange)
        return refused(why, text_format("it was saved by an instance for %s, this one is for %s",
                                        interface_name(header.model_exchange),
                                        interface_name(c->model_exchange)));
    const unsigned char *in = blob + sizeof header;
    memcpy(c->reals, in, block_real_count * sizeof(double));
    in += block_real_count * sizeof(double);
    memcpy(c->integers, in, block_integer_count * sizeof(int));
    in += block_integer_count * sizeof(int);
    memcpy(c->block, in, block_data_size);
    c->step_mode = header.step_mode;
    c->outputs_stale = header.outputs_stale;
    c->non_finite_seen = NAN; /* the next step looks */
    c->start_time = header.start_time;
    c->time = header.time;
    return STATUS_OK;
}

/* -- for the blocks' files ----------------------------------------------------------------- */

Status discard_non_finite_input(Instance *c, double time) {
    if (c->non_finite_seen == 0.0) return STATUS_OK; /* the inputs set since the last look were finite */
    int slot = non_finite_input(c);
    if (slot < 0) {
        c->non_finite_seen = 0.0;
        return STATUS_OK;
    }
    char number[FLOAT_TEXT];
    log_instance(c, STATUS_DISCARD, "%s: input %s = %s at t = %.6g s is not finite", c->name, real_name(slot),
                 float_repr(c->reals[slot], number), time);
    return STATUS_DISCARD;
}

/* -- continuous states a host integrates (block.h's BlockContinuous) ----------------------- */

static const size_t state_count = BLOCK_STATE_COUNT; /* a variable: no warning on a loop to 0 */

static Status set_time(Block *c, double time, Reason *why) {
    (void)why;
    c->time = time;
    c->outputs_stale = 1;
    return STATUS_OK;
}

static int is_state(const Variable *v) {
    for (size_t i = 0; v->kind == KIND_REAL && i < state_count; ++i)
        if (block_state_slots[i] == v->slot) return 1;
    return 0;
}

static Status get_states(Block *c, double x[], Reason *why) {
    (void)why;
    for (size_t i = 0; i < state_count; ++i) x[i] = c->reals[block_state_slots[i]];
    return STATUS_OK;
}

static Status set_states(Block *c, const double x[], Reason *why) {
    char number[FLOAT_TEXT];
    for (size_t i = 0; i < state_count; ++i)
        if (!isfinite(x[i]))
            return refused(why, text_format("the continuous state %s = %s is not a finite number: the states keep "
                                            "their values at t = %.6g s", real_name(block_state_slots[i]),
                                            float_repr(x[i], number), c->time));
    for (size_t i = 0; i < state_count; ++i) c->reals[block_state_slots[i]] = x[i];
    c->outputs_stale = 1;
    return STATUS_OK;
}

static Status get_derivatives(Block *c, double dx[], Reason *why) {
    if (discard_non_finite_input(c, c->time) != STATUS_OK) return STATUS_DISCARD;
    char *text = outputs_current(c);
    if (text != NULL) return refused(why, text);
    for (size_t i = 0; i < state_count; ++i) dx[i] = c->reals[block_derivative_slots[i]];
    return STATUS_OK;
}

static Status get_nominals(Block *c, double nominal[], Reason *why) {
    (void)c, (void)why;
    for (size_t i = 0; i < state_count; ++i) nominal[i] = 1.0; /* none is declared */
    return STATUS_OK;
}

/* The Python-free blocks change at time events only (the planner's segment switches). */
static Status get_event_indicators(Block *c, double z[], Reason *why) {
    (void)c, (void)z, (void)why;
    return STATUS_OK;
}

static Status update_discrete_states(Block *c, int *next_event_defined, double *next_event_time, Reason *why) {
    *next_event_defined = 0;
    *next_event_time = 0.0;
    char *text = block_hooks->at_event ? block_hooks->at_event(c, next_event_defined, next_event_time) : NULL;
    if (text != NULL) return refused(why, text);
    c->outputs_stale = 1;
    return STATUS_OK;
}

static Status completed_integrator_step(Block *c, Reason *why) {
    (void)why;
    if (block_hooks->accepted_step) block_hooks->accepted_step(c);
    return STATUS_OK;
}

/* The slot of Real variable `vr` when it is one of the continuous states or a Real input
 * (knowns) or, with `unknown`, any Real the block computes (a state, a derivative, an output);
 * -1 if not. */
static int directional_slot(unsigned vr, int unknown) {
    if (vr >= block_variable_count || block_variables[vr].kind != KIND_REAL) return -1;
    const Variable *v = &block_variables[vr];
    if (v->causality == CAUSALITY_INPUT && !unknown) return v->slot;
    for (size_t i = 0; i < state_count; ++i)
        if (block_state_slots[i] == v->slot || (unknown && block_derivative_slots[i] == v->slot)) return v->slot;
    return unknown && v->causality == CAUSALITY_OUTPUT ? v->slot : -1;
}

static Status directional_derivative(Block *c, const unsigned unknowns[], size_t n_unknowns, const unsigned knowns[],
                                     size_t n_knowns, const double seed[], double sensitivity[], Reason *why) {
    for (size_t i = 0; i < n_knowns; ++i)
        if (directional_slot(knowns[i], 0) < 0)
            return refused(why, text_format("value reference %u is neither a continuous state nor a Real input: "
                                            "there is no derivative with respect to it", knowns[i]));
    for (size_t i = 0; i < n_unknowns; ++i)
        if (directional_slot(unknowns[i], 1) < 0)
            return refused(why, text_format("value reference %u is neither a continuous state, a state derivative "
                                            "nor a Real output: it has no derivative", unknowns[i]));
    char *text = outputs_current(c); /* the block set up for its current values */
    if (text != NULL) return refused(why, text);
    double *seeds = allocate(c, 2 * block_real_count + 1, sizeof *seeds), *tangent = seeds + block_real_count;
    if (seeds == NULL) return refused(why, NULL);
    for (size_t i = 0; i < n_knowns; ++i) seeds[directional_slot(knowns[i], 0)] += seed[i];
    block_hooks->tangent(c, seeds, tangent);
    for (size_t i = 0; i < n_unknowns; ++i) sensitivity[i] = tangent[directional_slot(unknowns[i], 1)];
    release(c, seeds);
    return STATUS_OK;
}

const BlockContinuous *block_continuous(void) {
    static const BlockContinuous with_tangents = {BLOCK_STATE_COUNT, 0, set_time, get_states, set_states,
                                                  get_derivatives, get_nominals, get_event_indicators,
                                                  update_discrete_states, completed_integrator_step,
                                                  directional_derivative},
                                 without = {BLOCK_STATE_COUNT, 0, set_time, get_states, set_states, get_derivatives,
                                            get_nominals, get_event_indicators, update_discrete_states,
                                            completed_integrator_step, NULL};
    if (block_hooks == NULL) return NULL;
    return block_hooks->tangent != NULL ? &with_tangents : &without;
}
