/* The block of a pythonfmu-flavour FMU (block.h): each call runs the FMU's Python slave class (a
 * BlockSlave, bundled in resources/ under a package name of its own build) in the process's
 * Python interpreter, started if need be by python_start.c; what may be set is the slave's to
 * judge (runtime/access.py).
 *
 * In step mode the Real vector inputs and outputs of a BlockSlave are read and written in place
 * in its value table, without the GIL and without a call into Python; every other value access
 * goes through the slave's get_<type>/set_<type>. Which slave, and the GUID, are the FMU's
 * identity (identity.c, the one file compiled for each FMU). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bridge.h"
#include "text.h"

/* Every call below that runs Python: the interpreter still runs, and the call holds the GIL. */
#define ENTER                                                                        \
    if (!python_running()) {                                                         \
        why->text = text_format("called after the host's Python shut down");         \
        return STATUS_ERROR;                                                         \
    }                                                                                \
    PyGILState_STATE gil = PY(PyGILState_Ensure)();                                  \
    Status status = STATUS_OK;

#define LEAVE                    \
    flush_log(c);                \
    PY(PyGILState_Release)(gil); \
    return status;

/* Calls a method that takes `args` and returns nothing of interest. */
static Status simple_call(Instance *c, const char *method, PyObject *args, Reason *why) {
    PyObject *result = call_slave(c, method, args);
    if (result == NULL) return fail(c, why);
    PY(Py_DecRef)(result);
    return STATUS_OK;
}

/* -- the instance -------------------------------------------------------------------------- */

static void release_block(Instance *c) {
    free(c->name);
    free(c->resources);
    BlockHost host = c->host;
    host.release(host.context, c);
}

/* Imports the slave's module with the resources folder first on sys.path, taking the folder
 * off again: the host's later imports, and processes it spawns (they inherit sys.path), must
 * not see the FMU's files. The module's own later imports work through its package's path. */
static PyObject *import_slave_class(const char *resources) {
    PyObject *sys = PY(PyImport_ImportModule)("sys");
    PyObject *path = sys ? PY(PyObject_GetAttrString)(sys, "path") : NULL;
    PyObject *folder = PY(PyUnicode_FromString)(resources);
    int ok = path != NULL && folder != NULL, inserted = 0;
    if (ok && PY(PySequence_Contains)(path, folder) == 0) ok = inserted = PY(PyList_Insert)(path, 0, folder) == 0;
    PyObject *module = ok ? PY(PyImport_ImportModule)(slave_module) : NULL;
    /* By identity and without running Python code: an import error may be pending. */
    for (Py_ssize_t i = 0; inserted && i < PY(PyList_Size)(path); ++i) {
        if (PY(PyList_GetItem)(path, i) == folder) {
            PY(PyList_SetSlice)(path, i, i + 1, NULL);
            inserted = 0;
        }
    }
    if (folder) PY(Py_DecRef)(folder);
    if (path) PY(Py_DecRef)(path);
    if (sys) PY(Py_DecRef)(sys);
    PyObject *found = module ? PY(PyObject_GetAttrString)(module, slave_class) : NULL;
    if (module) PY(Py_DecRef)(module);
    return found;
}

Block *block_new(const BlockSetup *setup, Reason *why) {
    const char *name = setup->instance_name, *problem = NULL;
    char *resources = resource_folder(setup->resource_location, &problem);
    if (resources == NULL) {
        why->text = text_format("the resource location '%s' cannot be used: %s",
                                setup->resource_location ? setup->resource_location : "(null)", problem);
        return NULL;
    }
    const char *no_python = ensure_python(resources);
    if (no_python != NULL) {
        free(resources);
        why->text = text_format("cannot run %s: %s", slave_class, no_python);
        return NULL;
    }
    Instance *c = setup->host.allocate(setup->host.context, 1, sizeof *c);
    char *name_copy = strdup(name);
    if (c == NULL || name_copy == NULL) {
        if (c) setup->host.release(setup->host.context, c);
        free(name_copy);
        free(resources);
        return NULL;
    }
    c->name = name_copy;
    c->resources = resources;
    c->host = setup->host;
    c->visible = setup->visible;

    PyGILState_STATE gil = PY(PyGILState_Ensure)();
    c->slave_class = import_slave_class(resources);
    if (c->slave_class == NULL || create_slave(c) != 0) {
        char *detail = describe_exception(NULL);
        /* Which Python runs the FMU matters when its module did not import, not when the slave refused. */
        char *recorded = c->slave_class == NULL ? python_location_report() : NULL;
        why->text = text_format("cannot create %s from module '%s' in %s: %s.%s%s", slave_class, slave_module,
                                resources, detail ? detail : "out of memory", recorded ? " " : "",
                                recorded ? recorded : "");
        free(detail);
        free(recorded);
        release_python_objects(c); /* no value table is held before step mode */
        PY(PyGILState_Release)(gil);
        release_block(c);
        return NULL;
    }
    flush_log(c);
    PY(PyGILState_Release)(gil);
    return c;
}

void block_free(Block *c) {
    if (c == NULL) return;
    /* A Python host may already have shut its interpreter down: then there is nothing to free. */
    if (python_running()) {
        PyGILState_STATE gil = PY(PyGILState_Ensure)();
        flush_log(c);
        release_table(c);
        release_python_objects(c);
        PY(PyGILState_Release)(gil);
    }
    release_block(c);
}

/* A Python slave's values live in Python: every get and set goes through it. */
void block_values(Block *c, BlockValues *values) {
    (void)c;
    *values = (BlockValues){0};
}

Status block_setup_experiment(Block *c, double start_time, int stop_time_defined, double stop_time,
                              int tolerance_defined, double tolerance, Reason *why) {
    ENTER
    /* None stands for a stop time or tolerance that is not defined. */
    if (!stop_time_defined) PY(Py_IncRef)(py.none);
    if (!tolerance_defined) PY(Py_IncRef)(py.none);
    status = simple_call(c, "setup_experiment",
                         tuple_of(3, PY(PyFloat_FromDouble)(start_time),
                                  stop_time_defined ? PY(PyFloat_FromDouble)(stop_time) : py.none,
                                  tolerance_defined ? PY(PyFloat_FromDouble)(tolerance) : py.none), why);
    LEAVE
}

Status block_enter_initialization(Block *c, Reason *why) {
    ENTER
    status = simple_call(c, "enter_initialization_mode", NULL, why);
    LEAVE
}

Status block_exit_initialization(Block *c, Reason *why) {
    ENTER
    status = simple_call(c, "exit_initialization_mode", NULL, why);
    if (status == STATUS_OK && !c->table.held) status = acquire_table(c, why);
    c->step_mode = status == STATUS_OK;
    LEAVE
}

Status block_terminate(Block *c, Reason *why) {
    /* A Python host's destructors may terminate after its interpreter shut down (PyFMI and fmpy
     * objects freed at exit): there is nothing left to do then. */
    if (!python_running()) return STATUS_OK;
    ENTER
    status = simple_call(c, "terminate", NULL, why);
    if (status == STATUS_OK) c->step_mode = 0;
    LEAVE
}

Status block_reset(Block *c, Reason *why) {
    ENTER
    release_table(c); /* the old slave's: the new one gets its own table at step mode */
    if (create_slave(c) != 0) status = fail(c, why);
    else c->step_mode = 0;
    LEAVE
}

Status block_step(Block *c, double time, double step, Reason *why) {
    ENTER
    PyObject *args = tuple_of(2, PY(PyFloat_FromDouble)(time), PY(PyFloat_FromDouble)(step));
    PyObject *result = args ? PY(PyObject_CallObject)(c->do_step, args) : NULL;
    if (args) PY(Py_DecRef)(args);
    int accepted = result ? PY(PyObject_IsTrue)(result) : -1;
    if (result) PY(Py_DecRef)(result);
    if (accepted == 0) status = STATUS_DISCARD; /* nothing of the step was done */
    else if (accepted < 0) status = fail(c, why);
    LEAVE
}

/* A Python slave is stepped only (pythonfmu's FMUs are co-simulation FMUs). */
const BlockContinuous *block_continuous(void) { return NULL; }

/* -- values -------------------------------------------------------------------------------- */

typedef enum { AS_REAL, AS_INTEGER, AS_BOOLEAN, AS_STRING } ValueType;
static const char *TYPE_NAMES[] = {"real", "integer", "boolean", "string"};

/* slave.get_<type>(vrs), a list, into `values`. */
static Status python_get(Instance *c, ValueType type, const unsigned vr[], size_t n, void *values, Reason *why) {
    if (n == 0) return STATUS_OK;
    ENTER
    char method[16];
    snprintf(method, sizeof method, "get_%s", TYPE_NAMES[type]);
    PyObject *list = call_slave(c, method, tuple_of(1, reference_list(vr, n)));
    if (list == NULL || PY(PyList_Size)(list) != (Py_ssize_t)n) {
        if (list) PY(Py_DecRef)(list);
        status = fail(c, why);
        LEAVE
    }
    for (size_t i = 0; i < n; ++i) {
        PyObject *item = PY(PyList_GetItem)(list, (Py_ssize_t)i);
        switch (type) {
        case AS_REAL: ((double *)values)[i] = PY(PyFloat_AsDouble)(item); break;
        case AS_INTEGER: ((int *)values)[i] = (int)PY(PyLong_AsLong)(item); break;
        case AS_BOOLEAN: ((int *)values)[i] = PY(PyObject_IsTrue)(item) > 0; break;
        case AS_STRING: ((const char **)values)[i] = PY(PyUnicode_AsUTF8)(item); break;
        }
    }
    if (PY(PyErr_Occurred)()) status = fail(c, why);
    if (type == AS_STRING) { /* the strings handed out stay valid until the next get of strings */
        if (c->strings) PY(Py_DecRef)(c->strings);
        c->strings = list;
    } else {
        PY(Py_DecRef)(list);
    }
    LEAVE
}

/* slave.set_<type>(vrs, values). */
static Status python_set(Instance *c, ValueType type, const unsigned vr[], size_t n, const void *values,
                         Reason *why) {
    if (n == 0) return STATUS_OK;
    ENTER
    PyObject *list = PY(PyList_New)((Py_ssize_t)n);
    for (size_t i = 0; list != NULL && i < n; ++i) {
        PyObject *item = NULL;
        switch (type) {
        case AS_REAL: item = PY(PyFloat_FromDouble)(((const double *)values)[i]); break;
        case AS_INTEGER: item = PY(PyLong_FromLong)(((const int *)values)[i]); break;
        case AS_BOOLEAN: item = PY(PyBool_FromLong)(((const int *)values)[i]); break;
        case AS_STRING: {
            const char *text = ((const char *const *)values)[i];
            item = PY(PyUnicode_FromString)(text ? text : "");
            break;
        }
        }
        if (item == NULL) {
            PY(Py_DecRef)(list);
            list = NULL;
        } else {
            PY(PyList_SetItem)(list, (Py_ssize_t)i, item);
        }
    }
    char method[16];
    snprintf(method, sizeof method, "set_%s", TYPE_NAMES[type]);
    status = simple_call(c, method, list ? tuple_of(2, reference_list(vr, n), list) : NULL, why);
    LEAVE
}

/* In step mode, with the interpreter still there (checked before the table's memory is touched)
 * and every vr in the table. */
static int through_table(const Instance *c, int slots, const unsigned vr[], size_t n) {
    return c->step_mode && c->table.held && python_running() && table_covers(&c->table.views[slots], vr, n);
}

/* A direct-feedthrough slave's outputs computed again (with the GIL) if an input changed. */
static Status refresh_if_stale(Instance *c, Reason *why) {
    if (!c->table.refresh || !*(unsigned char *)c->table.views[TABLE_STALE].buf) return STATUS_OK;
    PyGILState_STATE gil = PY(PyGILState_Ensure)();
    PyObject *result = PY(PyObject_CallNoArgs)(c->table.refresh);
    Status status = result ? STATUS_OK : fail(c, why);
    if (result) PY(Py_DecRef)(result);
    flush_log(c);
    PY(PyGILState_Release)(gil);
    return status;
}

Status block_get_reals(Block *c, const unsigned vr[], size_t n, double values[], Reason *why) {
    if (!through_table(c, TABLE_GET_SLOTS, vr, n)) return python_get(c, AS_REAL, vr, n, values, why);
    if (refresh_if_stale(c, why) != STATUS_OK) return STATUS_ERROR;
    const double *reals = c->table.views[TABLE_REALS].buf;
    const int *slot = c->table.views[TABLE_GET_SLOTS].buf;
    for (size_t i = 0; i < n; ++i) values[i] = reals[slot[vr[i]]];
    return STATUS_OK;
}

Status block_set_reals(Block *c, const unsigned vr[], size_t n, const double values[], Reason *why) {
    if (!through_table(c, TABLE_SET_SLOTS, vr, n)) return python_set(c, AS_REAL, vr, n, values, why);
    double *reals = c->table.views[TABLE_REALS].buf;
    const int *slot = c->table.views[TABLE_SET_SLOTS].buf;
    for (size_t i = 0; i < n; ++i) reals[slot[vr[i]]] = values[i];
    *(unsigned char *)c->table.views[TABLE_STALE].buf = 1;
    return STATUS_OK;
}

/* Integer and Boolean outputs are read from their mirrors; every other Integer, Boolean or
 * String access goes through Python. */
static Status mirrored_get(Instance *c, ValueType type, const unsigned vr[], size_t n, int values[], Reason *why) {
    if (!through_table(c, TABLE_INTEGER_SLOTS, vr, n)) return python_get(c, type, vr, n, values, why);
    if (refresh_if_stale(c, why) != STATUS_OK) return STATUS_ERROR;
    const int *integers = c->table.views[TABLE_INTEGERS].buf;
    const int *slot = c->table.views[TABLE_INTEGER_SLOTS].buf;
    for (size_t i = 0; i < n; ++i) values[i] = integers[slot[vr[i]]];
    return STATUS_OK;
}

Status block_get_integers(Block *c, const unsigned vr[], size_t n, int values[], Reason *why) {
    return mirrored_get(c, AS_INTEGER, vr, n, values, why);
}

Status block_get_booleans(Block *c, const unsigned vr[], size_t n, int values[], Reason *why) {
    return mirrored_get(c, AS_BOOLEAN, vr, n, values, why);
}

Status block_get_strings(Block *c, const unsigned vr[], size_t n, const char *values[], Reason *why) {
    return python_get(c, AS_STRING, vr, n, values, why);
}

Status block_set_integers(Block *c, const unsigned vr[], size_t n, const int values[], Reason *why) {
    return python_set(c, AS_INTEGER, vr, n, values, why);
}

Status block_set_booleans(Block *c, const unsigned vr[], size_t n, const int values[], Reason *why) {
    return python_set(c, AS_BOOLEAN, vr, n, values, why);
}

Status block_set_strings(Block *c, const unsigned vr[], size_t n, const char *const values[], Reason *why) {
    return python_set(c, AS_STRING, vr, n, values, why);
}

/* -- the complete state: a byte for step mode, then the slave's state as JSON --------------- */

Status block_save(Block *c, unsigned char **blob, size_t *size, Reason *why) {
    ENTER
    PyObject *variables = call_slave(c, "fmi_get_state", NULL);
    PyObject *bytes = variables ? call_slave(c, "fmi_state_to_bytes", tuple_of(1, variables)) : NULL;
    char *data;
    Py_ssize_t length;
    if (bytes == NULL || PY(PyBytes_AsStringAndSize)(bytes, &data, &length) != 0) {
        status = fail(c, why);
    } else {
        unsigned char *out = c->host.allocate(c->host.context, (size_t)length + 1, 1);
        if (out == NULL) {
            status = STATUS_ERROR; /* out of memory: no text */
        } else {
            out[0] = (unsigned char)c->step_mode;
            memcpy(out + 1, data, (size_t)length);
            *blob = out;
            *size = (size_t)length + 1;
        }
    }
    if (bytes) PY(Py_DecRef)(bytes);
    LEAVE
}

Status block_restore(Block *c, const unsigned char blob[], size_t size, Reason *why) {
    if (size < 1) {
        why->text = text_format("its block part is empty");
        return STATUS_ERROR;
    }
    ENTER
    PyObject *json = PY(PyBytes_FromStringAndSize)((const char *)blob + 1, (Py_ssize_t)(size - 1));
    PyObject *variables = json ? call_slave(c, "fmi_state_from_bytes", tuple_of(1, json)) : NULL;
    PyObject *result = variables ? call_slave(c, "fmi_set_state", tuple_of(1, variables)) : NULL;
    if (result == NULL) {
        status = fail(c, why);
        LEAVE
    }
    PY(Py_DecRef)(result);
    int step_mode = blob[0] != 0;
    if (step_mode && !c->table.held) status = acquire_table(c, why);
    if (status == STATUS_OK) c->step_mode = step_mode;
    LEAVE
}
