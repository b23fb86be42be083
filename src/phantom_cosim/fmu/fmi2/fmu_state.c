/* FMU states: what the slave saves (every variable, its internal state, its mode) and what the
 * binary adds: which FMU saved it, its phase, its time and the last doStep status. A state, or
 * serialized state, of another FMU is refused before anything of it is used. */
#include "fmu_state.h"

#include "checksum.h"
#include "registry.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define STATE_MAGIC "phantom-cosim FMU state, v1"
enum { MAGIC_SIZE = 32, GUID_SIZE = 64 };

typedef struct {
    char magic[MAGIC_SIZE];
    char guid[GUID_SIZE];
    Phase phase;
    double time;
    fmi2Status last_step;
    PyObject *variables; /* the slave's fmi_get_state() */
} SavedState;

/* Serialized: the header fields in this order (native byte order: a serialized state is for
 * the platform that wrote it), then the slave's state as JSON, then the checksum of all that
 * (checksum.h), checked before anything of the record is used. */
typedef struct {
    char magic[MAGIC_SIZE];
    char guid[GUID_SIZE];
    int32_t phase;
    int32_t last_step;
    double time;
    uint64_t length;
} SerializedHeader;

static int is_ours(const SavedState *state) {
    return state != NULL && memcmp(state->magic, STATE_MAGIC, sizeof STATE_MAGIC) == 0;
}

/* Why `state` cannot be used by this FMU, or NULL. */
static const char *foreign(const char *magic, const char *guid) {
    if (memcmp(magic, STATE_MAGIC, sizeof STATE_MAGIC) != 0) return "it was not saved by a phantom-cosim FMU";
    if (strncmp(guid, fmu_guid, GUID_SIZE) != 0) return "it was saved by another FMU (another GUID)";
    return NULL;
}

static const char *unusable(const SavedState *state) {
    return state == NULL ? "it is NULL" : foreign(state->magic, state->guid);
}

static fmi2Status refuse(Instance *c, const char *function, const char *why) {
    log_instance(c, fmi2Error, "%s: %s: the state cannot be used: %s (this is %s, GUID %s)", c->name, function, why,
                 slave_class, fmu_guid);
    c->phase = IN_ERROR;
    return fmi2Error;
}

/* A cleared state, registered as live; NULL when memory is exhausted. */
static SavedState *new_state(void) {
    SavedState *state = calloc(1, sizeof *state);
    if (state != NULL && registry_add(&live_states, state) != 0) {
        free(state);
        return NULL;
    }
    return state;
}

fmi2Status save_state(Instance *c, fmi2FMUstate *state) {
    SavedState *saved = *state;
    if (saved != NULL && !is_ours(saved)) return refuse(c, "fmi2GetFMUstate", "the state to overwrite is not one");
    PyObject *variables = call_slave(c, "fmi_get_state", NULL);
    if (variables == NULL) return fail(c, "fmi2GetFMUstate");
    if (saved == NULL) {
        saved = new_state();
        if (saved == NULL) {
            PY(Py_DecRef)(variables);
            log_instance(c, fmi2Error, "%s: fmi2GetFMUstate: out of memory", c->name);
            return fmi2Error;
        }
        memcpy(saved->magic, STATE_MAGIC, sizeof STATE_MAGIC);
        strncpy(saved->guid, fmu_guid, GUID_SIZE - 1);
    } else {
        PY(Py_DecRef)(saved->variables);
    }
    saved->phase = c->phase;
    saved->time = c->time;
    saved->last_step = c->last_step;
    saved->variables = variables;
    *state = saved;
    return fmi2OK;
}

/* Puts the slave and the instance in the saved phase, time and values. */
static fmi2Status restore(Instance *c, const char *function, PyObject *variables, Phase phase, double time,
                          fmi2Status last_step) {
    PY(Py_IncRef)(variables);
    PyObject *result = call_slave(c, "fmi_set_state", tuple_of(1, variables));
    if (result == NULL) return fail(c, function);
    PY(Py_DecRef)(result);
    if ((phase == STEP_COMPLETE || phase == STEP_FAILED) && !c->table.held && acquire_table(c) != 0) {
        c->phase = IN_ERROR;
        return fmi2Error;
    }
    c->phase = phase;
    c->time = time;
    c->last_step = last_step;
    return fmi2OK;
}

fmi2Status restore_state(Instance *c, fmi2FMUstate state) {
    const SavedState *saved = state;
    const char *why = unusable(saved);
    if (why != NULL) return refuse(c, "fmi2SetFMUstate", why);
    return restore(c, "fmi2SetFMUstate", saved->variables, saved->phase, saved->time, saved->last_step);
}

fmi2Status free_state(Instance *c, fmi2FMUstate *state) {
    if (state == NULL || *state == NULL) return fmi2OK;
    SavedState *saved = *state;
    /* Not read unless live: FMI forbids using a freed state, so one freed already is only refused. */
    if (!registry_remove(&live_states, saved))
        return refuse(c, "fmi2FreeFMUstate", "it is not a live state of this FMU (freed already, or never its own)");
    PY(Py_DecRef)(saved->variables);
    free(saved);
    *state = NULL;
    return fmi2OK;
}

/* The slave's part of `state` as JSON bytes (a new reference) with their data and length; NULL
 * with the refusal or failure of `function` logged in `status`. */
static PyObject *state_json(Instance *c, const char *function, fmi2FMUstate state, char **data, Py_ssize_t *length,
                            fmi2Status *status) {
    const SavedState *saved = state;
    const char *why = unusable(saved);
    if (why != NULL) {
        *status = refuse(c, function, why);
        return NULL;
    }
    PY(Py_IncRef)(saved->variables);
    PyObject *bytes = call_slave(c, "fmi_state_to_bytes", tuple_of(1, saved->variables));
    if (bytes == NULL || PY(PyBytes_AsStringAndSize)(bytes, data, length) != 0) {
        if (bytes) PY(Py_DecRef)(bytes);
        *status = fail(c, function);
        return NULL;
    }
    return bytes;
}

fmi2Status serialized_size(Instance *c, fmi2FMUstate state, size_t *size) {
    char *data;
    Py_ssize_t length;
    fmi2Status status = fmi2OK;
    PyObject *bytes = state_json(c, "fmi2SerializedFMUstateSize", state, &data, &length, &status);
    if (bytes == NULL) return status;
    *size = sizeof(SerializedHeader) + (size_t)length + CHECKSUM_SIZE;
    PY(Py_DecRef)(bytes);
    return fmi2OK;
}

fmi2Status serialize_state(Instance *c, fmi2FMUstate state, fmi2Byte serialized[], size_t size) {
    char *data;
    Py_ssize_t length;
    fmi2Status status = fmi2OK;
    PyObject *bytes = state_json(c, "fmi2SerializeFMUstate", state, &data, &length, &status);
    if (bytes == NULL) return status;
    const SavedState *saved = state;
    size_t needed = sizeof(SerializedHeader) + (size_t)length + CHECKSUM_SIZE;
    if (needed != size) {
        log_instance(c, fmi2Error, "%s: fmi2SerializeFMUstate: the buffer holds %zu bytes, the state needs %zu "
                     "(from fmi2SerializedFMUstateSize)", c->name, size, needed);
        status = fmi2Error;
    } else {
        SerializedHeader header;
        memset(&header, 0, sizeof header);
        memcpy(header.magic, saved->magic, MAGIC_SIZE);
        memcpy(header.guid, saved->guid, GUID_SIZE);
        header.phase = (int32_t)saved->phase;
        header.last_step = (int32_t)saved->last_step;
        header.time = saved->time;
        header.length = (uint64_t)length;
        memcpy(serialized, &header, sizeof header);
        memcpy(serialized + sizeof header, data, (size_t)length);
        seal_record((unsigned char *)serialized, size);
    }
    PY(Py_DecRef)(bytes);
    return status;
}

fmi2Status deserialize_state(Instance *c, const fmi2Byte serialized[], size_t size, fmi2FMUstate *state) {
    SerializedHeader header;
    const char *why = record_damage((const unsigned char *)serialized, size, sizeof header, STATE_MAGIC);
    if (why != NULL) return refuse(c, "fmi2DeSerializeFMUstate", why);
    memcpy(&header, serialized, sizeof header);
    why = foreign(header.magic, header.guid);
    if (why == NULL && header.length != size - sizeof header - CHECKSUM_SIZE)
        why = "its size is not the size it records";
    static const Phase phases[] = {INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED};
    int known_phase = 0;
    for (size_t i = 0; i < sizeof phases / sizeof *phases; ++i) known_phase |= header.phase == (int32_t)phases[i];
    if (why == NULL && !known_phase) why = "its phase is not one a state is saved in";
    if (why != NULL) return refuse(c, "fmi2DeSerializeFMUstate", why);
    PyObject *json = PY(PyBytes_FromStringAndSize)(serialized + sizeof header, (Py_ssize_t)header.length);
    PyObject *variables = json ? call_slave(c, "fmi_state_from_bytes", tuple_of(1, json)) : NULL;
    if (variables == NULL) return fail(c, "fmi2DeSerializeFMUstate");
    SavedState *saved = *state != NULL && is_ours(*state) ? *state : new_state();
    if (saved == NULL) {
        PY(Py_DecRef)(variables);
        log_instance(c, fmi2Error, "%s: fmi2DeSerializeFMUstate: out of memory", c->name);
        return fmi2Error;
    }
    if (saved == *state) PY(Py_DecRef)(saved->variables);
    memcpy(saved->magic, header.magic, MAGIC_SIZE);
    memcpy(saved->guid, header.guid, GUID_SIZE);
    saved->phase = (Phase)header.phase;
    saved->last_step = (fmi2Status)header.last_step;
    saved->time = header.time;
    saved->variables = variables;
    *state = saved;
    return fmi2OK;
}
