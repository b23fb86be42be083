/* FMI 2.0 co-simulation entry points of the phantom-cosim FMUs.
 *
 * Each runs the FMU's Python slave class (a BlockSlave, bundled in resources/ under a package
 * name of its own build) in the process's Python interpreter, started if need be by
 * python_start.c. Every function is first checked against FMI 2.0's table of the states it may
 * be called in (one row each below); what may be set is the slave's to judge (runtime/access.py).
 *
 * In step mode the Real vector inputs and outputs of a BlockSlave are read and written in
 * place in its value table, without the GIL and without a call into Python; every other value
 * access goes through the slave's get_<type>/set_<type>. Which slave, and the GUID, are the
 * FMU's identity (identity.c, the one file compiled for each FMU). */
#include <stdlib.h>
#include <string.h>

#include "fmu_state.h"
#include "instance.h"
#include "emit.h"
#include "registry.h"
#include "text.h"

/* -- the states each function may be called in: fmi_states.h ---------------------------- */

/* Whether `function` may not be called now: then it is logged, the instance is in error. */
static int out_of_state(Instance *c, int function) {
    if (allowed_in(function, c->phase)) return 0;
    log_instance(c, fmi2Error, "%s: %s may not be called in %s", c->name, function_name(function), phase_name(c->phase));
    c->phase = IN_ERROR;
    return 1;
}

/* Every function below that calls Python: the instance exists, the call is allowed in its
 * state, the interpreter still runs, and the call holds the GIL. */
#define BEGIN(function)                                                                          \
    Instance *c = component;                                                                     \
    if (c == NULL) return fmi2Error;                                                             \
    if (out_of_state(c, CALL_##function)) return fmi2Error;                                      \
    if (!python_running()) {                                                                     \
        log_instance(c, fmi2Error, "%s: %s after the host's Python shut down", c->name, #function); \
        return fmi2Error;                                                                        \
    }                                                                                            \
    PyGILState_STATE gil = PY(PyGILState_Ensure)();                                              \
    fmi2Status status = fmi2OK;

#define END                      \
    flush_log(c);                \
    PY(PyGILState_Release)(gil); \
    return status;

/* A refused call: logged, fmi2Error, the instance in error. */
static fmi2Status refuse(Instance *c, const char *function, const char *why) {
    log_instance(c, fmi2Error, "%s: %s: %s", c->name, function, why);
    c->phase = IN_ERROR;
    return fmi2Error;
}

/* Calls a method that takes `args` and returns nothing of interest. */
static fmi2Status simple_call(Instance *c, const char *function, const char *method, PyObject *args) {
    PyObject *result = call_slave(c, method, args);
    if (result == NULL) return fail(c, function);
    PY(Py_DecRef)(result);
    return fmi2OK;
}

/* -- instances ----------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    Instance *c = component;
    if (c == NULL || out_of_state(c, CALL_fmi2SetDebugLogging)) return fmi2Error;
    c->logging_on = loggingOn != 0;
    return fmi2OK;
}

static void release_instance(Instance *c) {
    free(c->name);
    free(c->resources);
    free(c);
}

/* A failed instantiation: the message to the host, NULL returned. */
static fmi2Component not_instantiated(const char *name, const fmi2CallbackFunctions *functions, char *text) {
    emit(name, functions, 1, fmi2Error, text);
    free(text);
    return NULL;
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

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    const char *name = instanceName && *instanceName ? instanceName : slave_class;
    const char *why = NULL;
    if (fmuType != fmi2CoSimulation)
        return not_instantiated(name, functions, text_format("%s: %s is a co-simulation FMU; it cannot be "
                                                             "instantiated for model exchange", name, slave_class));
    if (fmuGUID == NULL || strcmp(fmuGUID, fmu_guid) != 0)
        return not_instantiated(name, functions,
                                text_format("%s: GUID '%s' is not this binary's '%s': the binary and "
                                            "modelDescription.xml come from different builds",
                                            name, fmuGUID ? fmuGUID : "(null)", fmu_guid));
    char *resources = resource_folder(fmuResourceLocation, &why);
    if (resources == NULL)
        return not_instantiated(name, functions, text_format("%s: the resource location '%s' cannot be used: %s", name,
                                                             fmuResourceLocation ? fmuResourceLocation : "(null)", why));
    const char *no_python = ensure_python(resources);
    if (no_python != NULL) {
        free(resources);
        return not_instantiated(name, functions, text_format("%s: cannot run %s: %s", name, slave_class, no_python));
    }
    Instance *c = calloc(1, sizeof *c);
    char *name_copy = strdup(name);
    if (c == NULL || name_copy == NULL || registry_add(&live_instances, c) != 0) {
        free(c);
        free(name_copy);
        free(resources);
        return not_instantiated(name, functions, text_format("%s: out of memory", name));
    }
    c->name = name_copy;
    c->resources = resources;
    if (functions) c->callbacks = *functions;
    c->logging_on = loggingOn != 0;
    c->visible = visible != 0;
    c->phase = INSTANTIATED;

    PyGILState_STATE gil = PY(PyGILState_Ensure)();
    c->slave_class = import_slave_class(resources);
    if (c->slave_class == NULL || create_slave(c) != 0) {
        char *detail = describe_exception(NULL);
        /* Which Python runs the FMU matters when its module did not import, not when the slave refused. */
        char *recorded = c->slave_class == NULL ? python_location_report() : NULL;
        char *text = text_format("%s: cannot create %s from module '%s' in %s: %s.%s%s", name, slave_class,
                                 slave_module, resources, detail ? detail : "out of memory", recorded ? " " : "",
                                 recorded ? recorded : "");
        free(detail);
        free(recorded);
        release_python_objects(c);
        PY(PyGILState_Release)(gil);
        registry_remove(&live_instances, c);
        release_instance(c);
        return not_instantiated(name, functions, text);
    }
    flush_log(c);
    PY(PyGILState_Release)(gil);
    return c;
}

void fmi2FreeInstance(fmi2Component component) {
    Instance *c = component;
    /* FMI forbids using a freed instance: a second free (or one of a stranger) is not read, only ignored. */
    if (c == NULL || !registry_remove(&live_instances, c)) return;
    /* A Python host may already have shut its interpreter down: then there is nothing to free. */
    if (python_running()) {
        PyGILState_STATE gil = PY(PyGILState_Ensure)();
        flush_log(c);
        release_python_objects(c);
        PY(PyGILState_Release)(gil);
    }
    release_instance(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    BEGIN(fmi2SetupExperiment)
    char *why = experiment_refusal(toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
    if (why != NULL) {
        status = refuse(c, "fmi2SetupExperiment", why);
        free(why);
    } else {
        /* None stands for a stop time or tolerance that is not defined. */
        if (!stopTimeDefined) PY(Py_IncRef)(py.none);
        if (!toleranceDefined) PY(Py_IncRef)(py.none);
        status = simple_call(c, "fmi2SetupExperiment", "setup_experiment",
                             tuple_of(3, PY(PyFloat_FromDouble)(startTime),
                                      stopTimeDefined ? PY(PyFloat_FromDouble)(stopTime) : py.none,
                                      toleranceDefined ? PY(PyFloat_FromDouble)(tolerance) : py.none));
        if (status == fmi2OK) {
            c->time = startTime;
            c->stop_time_defined = stopTimeDefined != 0;
            c->stop_time = stopTime;
        }
    }
    END
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    BEGIN(fmi2EnterInitializationMode)
    status = simple_call(c, "fmi2EnterInitializationMode", "enter_initialization_mode", NULL);
    if (status == fmi2OK) c->phase = INITIALIZATION;
    END
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    BEGIN(fmi2ExitInitializationMode)
    status = simple_call(c, "fmi2ExitInitializationMode", "exit_initialization_mode", NULL);
    if (status == fmi2OK && !c->table.held && acquire_table(c) != 0) {
        c->phase = IN_ERROR;
        status = fmi2Error;
    }
    if (status == fmi2OK) c->phase = STEP_COMPLETE;
    END
}

fmi2Status fmi2Terminate(fmi2Component component) {
    /* A Python host's destructors may terminate after its interpreter shut down (PyFMI and fmpy
     * objects freed at exit): there is nothing left to do then. */
    Instance *dying = component;
    if (dying != NULL && !python_running() && (dying->phase & (STEP_COMPLETE | STEP_FAILED))) {
        dying->phase = TERMINATED;
        return fmi2OK;
    }
    BEGIN(fmi2Terminate)
    status = simple_call(c, "fmi2Terminate", "terminate", NULL);
    if (status == fmi2OK) c->phase = TERMINATED;
    END
}

fmi2Status fmi2Reset(fmi2Component component) {
    BEGIN(fmi2Reset)
    if (create_slave(c) != 0) {
        status = fail(c, "fmi2Reset");
    } else {
        c->phase = INSTANTIATED;
        c->time = 0.0;
        c->stop_time_defined = 0;
        c->last_step = fmi2OK;
    }
    END
}

/* -- stepping ------------------------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN(fmi2DoStep)
    char *why = step_refusal(c->time, currentCommunicationPoint, communicationStepSize, c->stop_time_defined,
                             c->stop_time);
    if (why != NULL) {
        status = refuse(c, "fmi2DoStep", why);
        free(why);
        END
    }
    PyObject *args = tuple_of(2, PY(PyFloat_FromDouble)(currentCommunicationPoint),
                              PY(PyFloat_FromDouble)(communicationStepSize));
    PyObject *result = args ? PY(PyObject_CallObject)(c->do_step, args) : NULL;
    if (args) PY(Py_DecRef)(args);
    int accepted = result ? PY(PyObject_IsTrue)(result) : -1;
    if (result) PY(Py_DecRef)(result);
    if (accepted > 0) {
        c->time = currentCommunicationPoint + communicationStepSize;
        c->phase = STEP_COMPLETE;
        status = fmi2OK;
    } else if (accepted == 0) {
        c->phase = STEP_FAILED; /* nothing of the step was done: the last successful time stays */
        status = fmi2Discard;
    } else {
        status = fail(c, "fmi2DoStep");
    }
    c->last_step = status;
    END
}

fmi2Status fmi2CancelStep(fmi2Component component) {
    Instance *c = component;
    if (c) log_instance(c, fmi2Error, "%s: fmi2CancelStep: doStep never runs asynchronously", c->name);
    return fmi2Error;
}

/* doStep completes before it returns: there is never a pending step. */
#define STATUS_QUERY(function)                                                                  \
    Instance *c = component;                                                                    \
    if (c == NULL || out_of_state(c, CALL_##function)) return fmi2Error;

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

/* get_<type>(vrs) returns a list; set_<type>(vrs, values). */
#define GETTER(Type, type_name, ctype, convert)                                                   \
    static fmi2Status python_get_##type_name(fmi2Component component, const fmi2ValueReference vr[], \
                                              size_t nvr, ctype value[]) {                         \
        BEGIN(fmi2Get##Type)                                                                       \
        if (nvr == 0) { END }                                                                      \
        PyObject *list = call_slave(c, "get_" #type_name, tuple_of(1, reference_list(vr, nvr)));   \
        if (list == NULL || PY(PyList_Size)(list) != (Py_ssize_t)nvr) {                            \
            if (list) PY(Py_DecRef)(list);                                                         \
            status = fail(c, "fmi2Get" #Type);                                                     \
        } else {                                                                                   \
            for (size_t i = 0; i < nvr; ++i) {                                                     \
                PyObject *item = PY(PyList_GetItem)(list, (Py_ssize_t)i);                          \
                value[i] = convert;                                                                \
            }                                                                                      \
            if (PY(PyErr_Occurred)()) status = fail(c, "fmi2Get" #Type);                           \
            finish_get_##type_name(c, list);                                                       \
        }                                                                                          \
        END                                                                                        \
    }

#define SETTER(Type, type_name, ctype, convert)                                                   \
    static fmi2Status python_set_##type_name(fmi2Component component, const fmi2ValueReference vr[], \
                                              size_t nvr, const ctype value[]) {                   \
        BEGIN(fmi2Set##Type)                                                                       \
        if (nvr == 0) { END }                                                                      \
        PyObject *values = PY(PyList_New)((Py_ssize_t)nvr);                                        \
        for (size_t i = 0; values != NULL && i < nvr; ++i) {                                       \
            PyObject *item = convert;                                                              \
            if (item == NULL) {                                                                    \
                PY(Py_DecRef)(values);                                                             \
                values = NULL;                                                                     \
            } else {                                                                               \
                PY(PyList_SetItem)(values, (Py_ssize_t)i, item);                                   \
            }                                                                                      \
        }                                                                                          \
        status = simple_call(c, "fmi2Set" #Type, "set_" #type_name,                                 \
                             values ? tuple_of(2, reference_list(vr, nvr), values) : NULL);        \
        END                                                                                        \
    }

static void finish_get_real(Instance *c, PyObject *list) { (void)c; PY(Py_DecRef)(list); }
static void finish_get_integer(Instance *c, PyObject *list) { (void)c; PY(Py_DecRef)(list); }
static void finish_get_boolean(Instance *c, PyObject *list) { (void)c; PY(Py_DecRef)(list); }
/* The strings handed out stay valid until the next fmi2GetString of this instance. */
static void finish_get_string(Instance *c, PyObject *list) {
    if (c->strings) PY(Py_DecRef)(c->strings);
    c->strings = list;
}

GETTER(Real, real, fmi2Real, PY(PyFloat_AsDouble)(item))
GETTER(Integer, integer, fmi2Integer, (fmi2Integer)PY(PyLong_AsLong)(item))
GETTER(Boolean, boolean, fmi2Boolean, PY(PyObject_IsTrue)(item) > 0)
GETTER(String, string, fmi2String, PY(PyUnicode_AsUTF8)(item))
SETTER(Real, real, fmi2Real, PY(PyFloat_FromDouble)(value[i]))
SETTER(Integer, integer, fmi2Integer, PY(PyLong_FromLong)(value[i]))
SETTER(Boolean, boolean, fmi2Boolean, PY(PyBool_FromLong)(value[i]))
SETTER(String, string, fmi2String, PY(PyUnicode_FromString)(value[i] ? value[i] : ""))

/* In step mode, with the interpreter still there (checked before the table's memory is touched)
 * and every vr in the table. */
static int through_table(const Instance *c, int slots, const fmi2ValueReference vr[], size_t nvr) {
    return c != NULL && c->phase == STEP_COMPLETE && c->table.held && python_running() &&
           table_covers(&c->table.views[slots], vr, nvr);
}

/* A direct-feedthrough slave's outputs computed again (with the GIL) if an input changed. */
static fmi2Status refresh_if_stale(Instance *c, const char *function) {
    if (!c->table.refresh || !*(unsigned char *)c->table.views[TABLE_STALE].buf) return fmi2OK;
    PyGILState_STATE gil = PY(PyGILState_Ensure)();
    PyObject *result = PY(PyObject_CallNoArgs)(c->table.refresh);
    fmi2Status status = result ? fmi2OK : fail(c, function);
    if (result) PY(Py_DecRef)(result);
    flush_log(c);
    PY(PyGILState_Release)(gil);
    return status;
}

fmi2Status fmi2GetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *c = component;
    if (!through_table(c, TABLE_GET_SLOTS, vr, nvr))
        return python_get_real(component, vr, nvr, value);
    fmi2Status status = refresh_if_stale(c, "fmi2GetReal");
    if (status != fmi2OK) return status;
    const double *reals = c->table.views[TABLE_REALS].buf;
    const int *slot = c->table.views[TABLE_GET_SLOTS].buf;
    for (size_t i = 0; i < nvr; ++i) value[i] = reals[slot[vr[i]]];
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance *c = component;
    if (!through_table(c, TABLE_SET_SLOTS, vr, nvr))
        return python_set_real(component, vr, nvr, value);
    double *reals = c->table.views[TABLE_REALS].buf;
    const int *slot = c->table.views[TABLE_SET_SLOTS].buf;
    for (size_t i = 0; i < nvr; ++i) reals[slot[vr[i]]] = value[i];
    *(unsigned char *)c->table.views[TABLE_STALE].buf = 1;
    return fmi2OK;
}

/* Integer and Boolean outputs are read from their mirrors (fmi2Boolean is an int too); every
 * other Integer, Boolean or String access goes through Python. */
#define MIRRORED(Type, type_name, ctype)                                                            \
    fmi2Status fmi2Get##Type(fmi2Component component, const fmi2ValueReference vr[], size_t nvr,    \
                             ctype value[]) {                                                       \
        Instance *c = component;                                                                    \
        if (!through_table(c, TABLE_INTEGER_SLOTS, vr, nvr))                                        \
            return python_get_##type_name(component, vr, nvr, value);                               \
        fmi2Status status = refresh_if_stale(c, "fmi2Get" #Type);                                   \
        if (status != fmi2OK) return status;                                                        \
        const int *integers = c->table.views[TABLE_INTEGERS].buf;                                   \
        const int *slot = c->table.views[TABLE_INTEGER_SLOTS].buf;                                  \
        for (size_t i = 0; i < nvr; ++i) value[i] = integers[slot[vr[i]]];                          \
        return fmi2OK;                                                                              \
    }                                                                                               \
    fmi2Status fmi2Set##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,           \
                             const ctype value[]) {                                                 \
        return python_set_##type_name(c, vr, nvr, value);                                           \
    }
MIRRORED(Integer, integer, fmi2Integer)
MIRRORED(Boolean, boolean, fmi2Boolean)

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    return python_get_string(c, vr, nvr, value);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    return python_set_string(c, vr, nvr, value);
}

/* -- FMU states (fmu_state.c) ---------------------------------------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state) {
    BEGIN(fmi2GetFMUstate)
    status = state == NULL ? refuse(c, "fmi2GetFMUstate", "the state pointer is NULL") : save_state(c, state);
    END
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state) {
    BEGIN(fmi2SetFMUstate)
    status = restore_state(c, state);
    END
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state) {
    BEGIN(fmi2FreeFMUstate)
    status = free_state(c, state);
    END
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size) {
    BEGIN(fmi2SerializedFMUstateSize)
    status = serialized_size(c, state, size);
    END
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte serialized[],
                                 size_t size) {
    BEGIN(fmi2SerializeFMUstate)
    status = serialize_state(c, state, serialized, size);
    END
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate *state) {
    BEGIN(fmi2DeSerializeFMUstate)
    status = state == NULL ? refuse(c, "fmi2DeSerializeFMUstate", "the state pointer is NULL")
                           : deserialize_state(c, serialized, size, state);
    END
}

/* -- declared unsupported by the model description: refused with a message ---------------- */

static fmi2Status unsupported(fmi2Component component, const char *function) {
    Instance *c = component;
    if (c) log_instance(c, fmi2Error, "%s: %s is not supported by %s (see modelDescription.xml)", c->name, function,
                        slave_class);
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
