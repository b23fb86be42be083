/* The core of every Python-free FMU, whatever its FMI version: the instance and its variables,
 * the rules on what may be set when (FMI 2.0 section 2.2.7 and FMI 3.0 section 2.4.7 agree on
 * them; runtime/access.py states them for the Python FMUs), stepping and the complete state. */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "checksum.h"
#include "native.h"
#include "registry.h"
#include "text.h"

void log_instance(const Instance *c, Status status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    c->sink(c, status, text ? text : "(a message was lost: out of memory)");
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

/* "name = value" of the first non-finite input (a new text), or NULL. */
static char *non_finite_input(const Instance *c) {
    char number[FLOAT_TEXT];
    for (size_t vr = 0; vr < block_variable_count; ++vr) {
        const Variable *v = &block_variables[vr];
        if (v->causality == CAUSALITY_INPUT && v->kind == KIND_REAL && !isfinite(c->reals[v->slot]))
            return text_format("%s = %s", v->name, float_repr(c->reals[v->slot], number));
    }
    return NULL;
}

/* -- the instance -------------------------------------------------------------------------- */

void start_values(Instance *c) {
    for (size_t vr = 0; vr < block_variable_count; ++vr) {
        const Variable *v = &block_variables[vr];
        if (v->kind == KIND_REAL) c->reals[v->slot] = v->start;
        else c->integers[v->slot] = (int)v->start;
    }
    memset(c->block, 0, block_data_size);
    c->phase = INSTANTIATED;
    c->start_time = c->time = 0.0;
    c->stop_time_defined = 0;
    c->stop_time = 0.0;
    c->last_step = STATUS_OK;
    c->step_mode = 0;
    c->outputs_stale = 1;
}

static void release_instance(Instance *c) {
    free(c->name);
    free(c->reals);
    free(c->integers);
    free(c->block);
    free(c);
}

void free_instance(Instance *c) {
    /* FMI forbids using a freed instance: a second free (or one of a stranger) is not read, only ignored. */
    if (c != NULL && registry_remove(&live_instances, c)) release_instance(c);
}

Instance *new_instance(const char *name, int logging_on,
                       void (*sink)(const Instance *c, Status status, const char *text)) {
    Instance *c = calloc(1, sizeof *c);
    if (c == NULL) return NULL;
    c->name = strdup(name);
    c->reals = calloc(block_real_count + 1, sizeof *c->reals);
    c->integers = calloc(block_integer_count + 1, sizeof *c->integers);
    c->block = calloc(1, block_data_size + 1);
    if (!c->name || !c->reals || !c->integers || !c->block || registry_add(&live_instances, c) != 0) {
        release_instance(c);
        return NULL;
    }
    c->sink = sink;
    c->logging_on = logging_on;
    start_values(c);
    return c;
}

int out_of_state(Instance *c, int allowed, const char *function) {
    if (allowed) return 0;
    log_instance(c, STATUS_ERROR, "%s: %s may not be called in %s", c->name, function, phase_name(c->phase));
    c->phase = IN_ERROR;
    return 1;
}

Status refuse(Instance *c, const char *function, char *why) {
    log_instance(c, STATUS_ERROR, "%s: %s: %s", c->name, function, why ? why : "out of memory");
    free(why);
    c->phase = IN_ERROR;
    return STATUS_ERROR;
}

Status start_stepping(Instance *c, const char *function) {
    char *why = block_start(c);
    if (why != NULL) return refuse(c, function, why);
    c->step_mode = 1;
    c->outputs_stale = 1;
    c->phase = STEP_COMPLETE;
    return STATUS_OK;
}

Status do_step(Instance *c, const char *function, double point, double step) {
    char *why = step_refusal(c->time, point, step, c->stop_time_defined, c->stop_time);
    if (why != NULL) return refuse(c, function, why);
    Status status = block_do_step(c, point, step, &why);
    if (status == STATUS_ERROR) {
        c->last_step = status;
        return refuse(c, function, why);
    }
    if (status == STATUS_OK) {
        c->time = point + step;
        c->phase = STEP_COMPLETE;
        c->outputs_stale = 1;
    } else {
        c->phase = STEP_FAILED; /* nothing of the step was done: the last successful time stays */
        status = STATUS_DISCARD;
    }
    c->last_step = status;
    return status;
}

/* -- values -------------------------------------------------------------------------------- */

char *outputs_current(Instance *c) {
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

char *not_settable(const Instance *c, size_t index, double value) {
    const Variable *v = &block_variables[index];
    char number[FLOAT_TEXT];
    if (v->causality == CAUSALITY_OUTPUT) return text_format("%s is an output: only the FMU sets it", v->name);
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

double scalar_value(const Instance *c, size_t index) {
    const Variable *v = &block_variables[index];
    if (v->kind == KIND_REAL) return c->reals[v->slot];
    return v->kind == KIND_BOOLEAN ? (double)(c->integers[v->slot] != 0) : (double)c->integers[v->slot];
}

void set_scalar(Instance *c, size_t index, double value) {
    const Variable *v = &block_variables[index];
    if (v->kind == KIND_REAL) c->reals[v->slot] = value;
    else c->integers[v->slot] = v->kind == KIND_BOOLEAN ? value != 0 : (int)value;
}

/* -- the complete state -------------------------------------------------------------------- */

#define STATE_MAGIC "phantom-cosim native FMU state, v1"
enum { MAGIC_SIZE = 40, GUID_SIZE = 64 };

/* Saved and serialized alike (native byte order: a serialized state is for the platform that
 * wrote it): this header, then the reals, the integers and the block's data, then the checksum
 * of all that (checksum.h): a damaged state is refused. */
typedef struct {
    char magic[MAGIC_SIZE];
    char guid[GUID_SIZE];
    int32_t phase, last_step, step_mode, outputs_stale;
    double start_time, time;
    uint64_t size; /* of the whole state, header and checksum included */
} StateHeader;

static size_t state_size(void) {
    return sizeof(StateHeader) + block_real_count * sizeof(double) + block_integer_count * sizeof(int) +
           block_data_size + CHECKSUM_SIZE;
}

/* Why the state with `header` is not one of this FMU's, or NULL. */
static const char *foreign(const StateHeader *header) {
    if (memcmp(header->magic, STATE_MAGIC, sizeof STATE_MAGIC) != 0) return "it was not saved by a phantom-cosim FMU";
    if (strncmp(header->guid, fmu_guid, GUID_SIZE) != 0) return "it was saved by another FMU (another GUID)";
    return NULL;
}

/* Why a state (of `size` bytes, or a saved one when size is 0) cannot be restored here, or NULL.
 * A serialized one is checked against its checksum before anything of it is read. */
static const char *unusable_state(const void *state, size_t size) {
    if (state == NULL) return "it is NULL";
    StateHeader header;
    if (size == 0) { /* a saved state: its header says whose it is, and so its size */
        memcpy(&header, state, sizeof header);
        if (foreign(&header) != NULL) return foreign(&header);
        size = state_size();
    }
    const char *why = record_damage(state, size, sizeof header, STATE_MAGIC);
    if (why != NULL) return why;
    memcpy(&header, state, sizeof header);
    if (foreign(&header) != NULL) return foreign(&header);
    if (header.size != state_size() || size != header.size) return "its size is not the size it records";
    static const Phase phases[] = {INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED};
    int known = 0;
    for (size_t i = 0; i < sizeof phases / sizeof *phases; ++i) known |= header.phase == (int32_t)phases[i];
    if (!known) return "its phase is not one a state is saved in";
    return NULL;
}

static Status refuse_state(Instance *c, const char *function, const char *why) {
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
    unsigned char *next = out + sizeof header;
    memcpy(next, c->reals, block_real_count * sizeof(double));
    next += block_real_count * sizeof(double);
    memcpy(next, c->integers, block_integer_count * sizeof(int));
    next += block_integer_count * sizeof(int);
    memcpy(next, c->block, block_data_size);
    memcpy(out, &header, sizeof header);
    seal_record(out, header.size);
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
    c->last_step = (Status)header.last_step;
    c->step_mode = header.step_mode;
    c->outputs_stale = header.outputs_stale;
    c->start_time = header.start_time;
    c->time = header.time;
}

/* `size` bytes for a new state, registered as live; NULL when memory is exhausted. */
static unsigned char *new_state(size_t size) {
    unsigned char *state = malloc(size);
    if (state != NULL && registry_add(&live_states, state) != 0) {
        free(state);
        return NULL;
    }
    return state;
}

Status get_state(Instance *c, const char *function, void **state) {
    if (state == NULL) return refuse(c, function, text_format("the state pointer is NULL"));
    if (*state != NULL && unusable_state(*state, 0) != NULL)
        return refuse_state(c, function, "the state to overwrite is not one");
    unsigned char *saved = *state != NULL ? *state : new_state(state_size());
    if (saved == NULL) return refuse(c, function, text_format("out of memory"));
    write_state(c, saved);
    *state = saved;
    return STATUS_OK;
}

Status set_state(Instance *c, const char *function, const void *state) {
    const char *why = unusable_state(state, 0);
    if (why != NULL) return refuse_state(c, function, why);
    read_state(c, state);
    return STATUS_OK;
}

Status free_state(Instance *c, const char *function, void **state) {
    if (state == NULL || *state == NULL) return STATUS_OK;
    /* Not read unless live: FMI forbids using a freed state, so one freed already is only refused. */
    if (!registry_remove(&live_states, *state))
        return refuse_state(c, function, "it is not a live state of this FMU (freed already, or never its own)");
    free(*state);
    *state = NULL;
    return STATUS_OK;
}

Status serialized_size(Instance *c, const char *function, const void *state, size_t *size) {
    const char *why = unusable_state(state, 0);
    if (why != NULL) return refuse_state(c, function, why);
    *size = state_size();
    return STATUS_OK;
}

Status serialize_state(Instance *c, const char *function, const char *size_function, const void *state,
                       unsigned char serialized[], size_t size) {
    const char *why = unusable_state(state, 0);
    if (why != NULL) return refuse_state(c, function, why);
    if (size != state_size())
        return refuse(c, function, text_format("the buffer holds %zu bytes, the state needs %zu (from %s)", size,
                                               state_size(), size_function));
    memcpy(serialized, state, size);
    return STATUS_OK;
}

Status deserialize_state(Instance *c, const char *function, const unsigned char serialized[], size_t size,
                         void **state) {
    if (state == NULL) return refuse(c, function, text_format("the state pointer is NULL"));
    const char *why = unusable_state(serialized, size);
    if (why != NULL) return refuse_state(c, function, why);
    if (*state != NULL && unusable_state(*state, 0) != NULL) *state = NULL; /* not ours: a new one */
    unsigned char *saved = *state != NULL ? *state : new_state(size);
    if (saved == NULL) return refuse(c, function, text_format("out of memory"));
    memcpy(saved, serialized, size);
    *state = saved;
    return STATUS_OK;
}

/* -- refusals the layers share ------------------------------------------------------------- */

Status unsupported(Instance *c, const char *function) {
    if (c) log_instance(c, STATUS_ERROR, "%s: %s is not supported by %s (see modelDescription.xml)", c->name,
                        function, block_model);
    return STATUS_ERROR;
}

Status discard_non_finite_input(Instance *c, double time) {
    char *bad = non_finite_input(c);
    if (bad == NULL) return STATUS_OK;
    log_instance(c, STATUS_DISCARD, "%s: input %s at t = %.6g s is not finite", c->name, bad, time);
    free(bad);
    return STATUS_DISCARD;
}
