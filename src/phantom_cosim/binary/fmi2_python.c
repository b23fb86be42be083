/* FMI 2.0 co-simulation binary of the phantom-cosim FMUs.
 *
 * It runs the FMU's Python slave class (a pythonfmu Fmi2Slave, bundled in resources/) in the
 * Python interpreter of the host process. A host that is not a Python process gets an
 * interpreter of the Python the FMU was built with, named in resources/python.txt (or by the
 * PHANTOM_COSIM_* environment variables): the library is loaded and started here, so a native
 * host needs no LD_PRELOAD, PYTHONHOME or PYTHONPATH.
 *
 * Python's headers give the types and the PyConfig layout only: every Python function is
 * called through a table filled by dlsym once an interpreter is there, and the library is
 * linked with --no-undefined, so it loads in any process. The interpreter is never finalized:
 * it ends with the process, which keeps every exit order of the host safe.
 *
 * In step mode the Real vector inputs and outputs of a BlockSlave are read and written in
 * place in its value table (BlockSlave.fmi_value_table), without the GIL and without a call
 * into Python; every other value access goes through the slave's get_<type>/set_<type>.
 *
 * Compiled by phantom_cosim.build with SLAVE_MODULE, SLAVE_CLASS and FMU_GUID defined. */
#include <Python.h>

#include <ctype.h>
#include <dlfcn.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fmi2Functions.h"

#if !defined(SLAVE_MODULE) || !defined(SLAVE_CLASS) || !defined(FMU_GUID)
#error "compile with -DSLAVE_MODULE=... -DSLAVE_CLASS=... -DFMU_GUID=..."
#endif

#define STRINGIFY(x) #x
#define VERSION_TEXT(major, minor) STRINGIFY(major) "." STRINGIFY(minor)
#define BUILT_FOR_PYTHON VERSION_TEXT(PY_MAJOR_VERSION, PY_MINOR_VERSION)

/* -- the Python C API, resolved at run time ------------------------------------------------ */

/* Functions every call needs; all exist with these signatures in Python 3.9 to 3.13. */
#define PYTHON_CALLS(X) \
    X(int, Py_IsInitialized, (void)) \
    X(const char *, Py_GetVersion, (void)) \
    X(PyGILState_STATE, PyGILState_Ensure, (void)) \
    X(void, PyGILState_Release, (PyGILState_STATE)) \
    X(void, Py_IncRef, (PyObject *)) \
    X(void, Py_DecRef, (PyObject *)) \
    X(PyObject *, PyImport_ImportModule, (const char *)) \
    X(PyObject *, PyObject_GetAttrString, (PyObject *, const char *)) \
    X(PyObject *, PyObject_Call, (PyObject *, PyObject *, PyObject *)) \
    X(PyObject *, PyObject_CallObject, (PyObject *, PyObject *)) \
    X(PyObject *, PyObject_CallNoArgs, (PyObject *)) \
    X(PyObject *, PyObject_Vectorcall, (PyObject *, PyObject *const *, size_t, PyObject *)) \
    X(int, PyObject_HasAttrString, (PyObject *, const char *)) \
    X(int, PyObject_GetBuffer, (PyObject *, Py_buffer *, int)) \
    X(void, PyBuffer_Release, (Py_buffer *)) \
    X(PyObject *, PyObject_Str, (PyObject *)) \
    X(int, PyObject_IsTrue, (PyObject *)) \
    X(PyObject *, PyUnicode_FromString, (const char *)) \
    X(const char *, PyUnicode_AsUTF8, (PyObject *)) \
    X(PyObject *, PyFloat_FromDouble, (double)) \
    X(double, PyFloat_AsDouble, (PyObject *)) \
    X(PyObject *, PyLong_FromLong, (long)) \
    X(PyObject *, PyLong_FromUnsignedLong, (unsigned long)) \
    X(long, PyLong_AsLong, (PyObject *)) \
    X(PyObject *, PyBool_FromLong, (long)) \
    X(PyObject *, PyList_New, (Py_ssize_t)) \
    X(Py_ssize_t, PyList_Size, (PyObject *)) \
    X(PyObject *, PyList_GetItem, (PyObject *, Py_ssize_t)) \
    X(int, PyList_SetItem, (PyObject *, Py_ssize_t, PyObject *)) \
    X(int, PyList_Insert, (PyObject *, Py_ssize_t, PyObject *)) \
    X(int, PyList_SetSlice, (PyObject *, Py_ssize_t, Py_ssize_t, PyObject *)) \
    X(int, PySequence_Contains, (PyObject *, PyObject *)) \
    X(PyObject *, PyTuple_New, (Py_ssize_t)) \
    X(int, PyTuple_SetItem, (PyObject *, Py_ssize_t, PyObject *)) \
    X(Py_ssize_t, PyTuple_Size, (PyObject *)) \
    X(PyObject *, PyTuple_GetItem, (PyObject *, Py_ssize_t)) \
    X(PyObject *, PyDict_New, (void)) \
    X(int, PyDict_SetItemString, (PyObject *, const char *, PyObject *)) \
    X(PyObject *, PyBytes_FromStringAndSize, (const char *, Py_ssize_t)) \
    X(int, PyBytes_AsStringAndSize, (PyObject *, char **, Py_ssize_t *)) \
    X(PyObject *, PyErr_Occurred, (void)) \
    X(void, PyErr_Fetch, (PyObject **, PyObject **, PyObject **)) \
    X(void, PyErr_NormalizeException, (PyObject **, PyObject **, PyObject **)) \
    X(void, PyErr_Clear, (void))

/* Functions needed only to start an interpreter in a host that has none. */
#define PYTHON_STARTUP(X) \
    X(void, PyConfig_InitPythonConfig, (PyConfig *)) \
    X(PyStatus, PyConfig_SetBytesString, (PyConfig *, wchar_t **, const char *)) \
    X(PyStatus, Py_InitializeFromConfig, (const PyConfig *)) \
    X(void, PyConfig_Clear, (PyConfig *)) \
    X(int, PyStatus_Exception, (PyStatus)) \
    X(PyThreadState *, PyEval_SaveThread, (void))

#define DECLARE(ret, name, args) ret(*fn_##name) args;
static struct {
    PYTHON_CALLS(DECLARE)
    PYTHON_STARTUP(DECLARE)
    PyObject *none; /* the object _Py_NoneStruct */
} py;
#define PY(name) py.fn_##name

static pthread_mutex_t python_lock = PTHREAD_MUTEX_INITIALIZER;
static int python_ready;          /* the table is filled and an interpreter runs */
static char python_failure[8192]; /* why no interpreter could be had; final for the process */

/* -- instances ----------------------------------------------------------------------------- */

typedef enum { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED, FAILED } Phase;
static const char *PHASE_NAMES[] = {"instantiated", "initialization mode", "step mode", "terminated",
                                    "failed"};

/* The slave's value table, held from step mode on (BlockSlave.fmi_value_table). */
enum { TABLE_REALS, TABLE_GET_SLOTS, TABLE_SET_SLOTS, TABLE_STALE, TABLE_INTEGERS, TABLE_INTEGER_SLOTS,
       TABLE_BUFFERS };

typedef struct {
    int held;                       /* the buffers below are acquired */
    /* double reals[], int get_slots[], int set_slots[], uint8 stale, int integers[], int integer_slots[] */
    Py_buffer views[TABLE_BUFFERS];
    PyObject *refresh;              /* called before a read while *stale; NULL if never */
} ValueTable;

typedef struct {
    char *name;
    char *resources;
    fmi2CallbackFunctions callbacks;
    int logging_on;
    int visible;
    Phase phase;
    PyObject *slave_class;
    PyObject *slave;
    PyObject *log_queue;
    PyObject *do_step; /* the slave's bound do_step */
    PyObject *strings; /* the last fmi2GetString values, alive until the next call */
    ValueTable table;
} Instance;

static void emit(const char *instance_name, const fmi2CallbackFunctions *callbacks, int logging_on,
                 fmi2Status status, const char *category, const char *text) {
    if (!logging_on && status < fmi2Warning) return;
    if (callbacks == NULL || callbacks->logger == NULL) {
        fprintf(stderr, "%s: %s\n", instance_name, text);
        return;
    }
    /* The logger takes a printf format: a literal '%' is doubled, and no arguments follow. */
    size_t length = strlen(text), percents = 0;
    for (size_t i = 0; i < length; ++i) percents += text[i] == '%';
    char *format = malloc(length + percents + 1);
    if (format == NULL) return;
    char *out = format;
    for (size_t i = 0; i < length; ++i) {
        *out++ = text[i];
        if (text[i] == '%') *out++ = '%';
    }
    *out = '\0';
    callbacks->logger(callbacks->componentEnvironment, instance_name, status, category, format);
    free(format);
}

static void logf_instance(Instance *c, fmi2Status status, const char *format, ...) {
    char text[8192];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    static const char *categories[] = {"logAll", "logStatusWarning", "logStatusDiscard",
                                       "logStatusError", "logStatusFatal", "logAll"};
    emit(c->name, &c->callbacks, c->logging_on, status, categories[status], text);
}

/* -- starting Python ----------------------------------------------------------------------- */

typedef struct {
    char library[4096];
    char home[4096];
    char paths[16384]; /* ':'-separated site directories */
    char source[4200]; /* where the values came from, for messages */
} PythonLocation;

static void trim(char *text) {
    size_t n = strlen(text);
    while (n > 0 && isspace((unsigned char)text[n - 1])) text[--n] = '\0';
    size_t start = 0;
    while (text[start] && isspace((unsigned char)text[start])) ++start;
    memmove(text, text + start, n - start + 1);
}

static void append_path(char *paths, size_t size, const char *path) {
    if (*path == '\0') return;
    size_t used = strlen(paths);
    snprintf(paths + used, size - used, "%s%s", used ? ":" : "", path);
}

/* resources/python.txt: "key = value" lines (library, home, path; path may repeat). */
static void read_location(const char *resources, PythonLocation *where) {
    memset(where, 0, sizeof *where);
    snprintf(where->source, sizeof where->source, "%s/python.txt", resources);
    FILE *file = fopen(where->source, "r");
    if (file != NULL) {
        char line[8192];
        while (fgets(line, sizeof line, file)) {
            char *equals = strchr(line, '=');
            if (line[0] == '#' || equals == NULL) continue;
            *equals = '\0';
            char *key = line, *value = equals + 1;
            trim(key);
            trim(value);
            if (strcmp(key, "library") == 0) snprintf(where->library, sizeof where->library, "%s", value);
            else if (strcmp(key, "home") == 0) snprintf(where->home, sizeof where->home, "%s", value);
            else if (strcmp(key, "path") == 0) append_path(where->paths, sizeof where->paths, value);
        }
        fclose(file);
    }
    const char *library = getenv("PHANTOM_COSIM_LIBPYTHON");
    const char *home = getenv("PHANTOM_COSIM_PYTHONHOME");
    const char *paths = getenv("PHANTOM_COSIM_PYTHONPATH");
    if (library && *library) snprintf(where->library, sizeof where->library, "%s", library);
    if (home && *home) snprintf(where->home, sizeof where->home, "%s", home);
    if (paths && *paths) snprintf(where->paths, sizeof where->paths, "%s", paths);
}

#define HOW_TO_POINT \
    "The FMU runs its model in Python " BUILT_FOR_PYTHON " with numpy. Point it at such a Python " \
    "with the environment variables PHANTOM_COSIM_LIBPYTHON (its shared library, " \
    "libpython" BUILT_FOR_PYTHON ".so.1.0), PHANTOM_COSIM_PYTHONHOME (its sys.base_prefix) and " \
    "PHANTOM_COSIM_PYTHONPATH (site-packages folders with numpy, ':'-separated), or edit the " \
    "'library', 'home' and 'path' lines of %s."

#define RESOLVE(ret, name, args) \
    if ((*(void **)&py.fn_##name = dlsym(handle, #name)) == NULL) missing = #name;

static const char *resolve_calls(void *handle) {
    const char *missing = NULL;
    PYTHON_CALLS(RESOLVE)
    if ((py.none = dlsym(handle, "_Py_NoneStruct")) == NULL) missing = "_Py_NoneStruct";
    return missing;
}

static const char *resolve_startup(void *handle) {
    const char *missing = NULL;
    PYTHON_STARTUP(RESOLVE)
    return missing;
}

/* Starts the interpreter of `where` in this process; returns 0 or writes why not. */
static int start_interpreter(void *handle, const PythonLocation *where, const char *library_name) {
    const char *missing = resolve_startup(handle);
    if (missing != NULL) {
        snprintf(python_failure, sizeof python_failure,
                 "%s has no function %s: it is not a Python " BUILT_FOR_PYTHON " library. " HOW_TO_POINT,
                 library_name, missing, where->source);
        return -1;
    }
    /* PyConfig's layout is that of the Python this file was compiled with: refuse another. */
    const char *version = PY(Py_GetVersion)();
    size_t n = strlen(BUILT_FOR_PYTHON);
    if (strncmp(version, BUILT_FOR_PYTHON, n) != 0 || isdigit((unsigned char)version[n])) {
        snprintf(python_failure, sizeof python_failure,
                 "%s is Python %.*s, but the FMU was built for Python " BUILT_FOR_PYTHON ". " HOW_TO_POINT,
                 library_name, (int)strcspn(version, " "), version, where->source);
        return -1;
    }
    if (where->home[0] != '\0') {
        char stdlib[4200];
        struct stat info;
        snprintf(stdlib, sizeof stdlib, "%s/lib/python" BUILT_FOR_PYTHON "/os.py", where->home);
        if (stat(stdlib, &info) != 0) {
            snprintf(python_failure, sizeof python_failure,
                     "the Python home '%s' has no standard library of Python " BUILT_FOR_PYTHON " (no %s). "
                     HOW_TO_POINT, where->home, stdlib, where->source);
            return -1;
        }
    }
    PyConfig config;
    PY(PyConfig_InitPythonConfig)(&config);
    config.install_signal_handlers = 0; /* the host's signals stay the host's */
    config.parse_argv = 0;
    PyStatus status = {0};
    if (where->home[0] != '\0') status = PY(PyConfig_SetBytesString)(&config, &config.home, where->home);
    if (!PY(PyStatus_Exception)(status)) status = PY(Py_InitializeFromConfig)(&config);
    PY(PyConfig_Clear)(&config);
    if (PY(PyStatus_Exception)(status)) {
        snprintf(python_failure, sizeof python_failure,
                 "Python %s (home '%s') failed to start: %s%s%s. " HOW_TO_POINT, library_name,
                 where->home, status.func ? status.func : "", status.func ? ": " : "",
                 status.err_msg ? status.err_msg : "unknown error", where->source);
        return -1;
    }
    /* The site folders of the build (a virtual environment's, say) go on sys.path with their
     * .pth files, as site.addsitedir does for site-packages. */
    int failed = 0;
    PyObject *site = PY(PyImport_ImportModule)("site");
    PyObject *add = site ? PY(PyObject_GetAttrString)(site, "addsitedir") : NULL;
    char paths[sizeof where->paths];
    snprintf(paths, sizeof paths, "%s", where->paths);
    for (char *save = NULL, *path = strtok_r(paths, ":", &save); add && path; path = strtok_r(NULL, ":", &save)) {
        PyObject *args = PY(PyTuple_New)(1);
        PY(PyTuple_SetItem)(args, 0, PY(PyUnicode_FromString)(path));
        PyObject *result = PY(PyObject_CallObject)(add, args);
        PY(Py_DecRef)(args);
        if (result == NULL) failed = 1;
        else PY(Py_DecRef)(result);
    }
    if (site == NULL || add == NULL || failed) {
        PY(PyErr_Clear)();
        snprintf(python_failure, sizeof python_failure,
                 "Python %s started, but its module 'site' failed to add '%s'. " HOW_TO_POINT,
                 library_name, where->paths, where->source);
        return -1;
    }
    if (add) PY(Py_DecRef)(add);
    if (site) PY(Py_DecRef)(site);
    PY(PyEval_SaveThread)(); /* let any thread of the host take the interpreter */
    return 0;
}

/* Makes sure this process runs a Python interpreter; returns 0, or -1 with python_failure set. */
static int ensure_python(const char *resources) {
    pthread_mutex_lock(&python_lock);
    int result = 0;
    if (python_ready || python_failure[0] != '\0') {
        result = python_ready ? 0 : -1;
        pthread_mutex_unlock(&python_lock);
        return result;
    }
    int (*running)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (running != NULL && running()) {
        /* A Python host (fmpy, libcosimpy, ...): its interpreter runs the FMU. */
        const char *missing = resolve_calls(RTLD_DEFAULT);
        if (missing != NULL) {
            snprintf(python_failure, sizeof python_failure,
                     "the host's Python has no function %s", missing);
            result = -1;
        }
    } else {
        PythonLocation where;
        read_location(resources, &where);
        void *handle = NULL;
        const char *library_name = where.library;
        if (running != NULL) {
            handle = RTLD_DEFAULT; /* libpython is loaded but not started: start that one */
            library_name = "the host's libpython";
        } else if (where.library[0] == '\0') {
            snprintf(python_failure, sizeof python_failure,
                     "the host process has no Python and %s names no Python library. " HOW_TO_POINT,
                     where.source, where.source);
            result = -1;
        } else if ((handle = dlopen(where.library, RTLD_NOW | RTLD_GLOBAL)) == NULL) {
            snprintf(python_failure, sizeof python_failure,
                     "the host process has no Python, and the Python library '%s' cannot be loaded (%s). "
                     HOW_TO_POINT, where.library, dlerror(), where.source);
            result = -1;
        }
        if (result == 0) {
            const char *missing = resolve_calls(handle);
            if (missing != NULL) {
                snprintf(python_failure, sizeof python_failure,
                         "%s has no function %s: it is not a Python library. " HOW_TO_POINT,
                         library_name, missing, where.source);
                result = -1;
            } else {
                result = start_interpreter(handle, &where, library_name);
            }
        }
    }
    python_ready = result == 0;
    pthread_mutex_unlock(&python_lock);
    return result;
}

/* -- calling the slave --------------------------------------------------------------------- */

static void append_text(char *out, size_t size, const char *text) {
    size_t used = strlen(out);
    snprintf(out + used, size - used, "%s", text);
}

/* The pending Python exception as "Type: message (in function, file:line)"; clears it. */
static void describe_exception(char *out, size_t size) {
    PyObject *type = NULL, *value = NULL, *trace = NULL;
    out[0] = '\0';
    PY(PyErr_Fetch)(&type, &value, &trace);
    if (type == NULL) {
        snprintf(out, size, "unknown error");
        return;
    }
    PY(PyErr_NormalizeException)(&type, &value, &trace);
    PyObject *traceback = PY(PyImport_ImportModule)("traceback");
    PyObject *format = traceback ? PY(PyObject_GetAttrString)(traceback, "format_exception_only") : NULL;
    PyObject *args = PY(PyTuple_New)(2);
    PY(Py_IncRef)(type);
    PY(PyTuple_SetItem)(args, 0, type);
    PY(Py_IncRef)(value);
    PY(PyTuple_SetItem)(args, 1, value);
    PyObject *lines = format ? PY(PyObject_CallObject)(format, args) : NULL;
    PY(Py_DecRef)(args);
    for (Py_ssize_t i = 0; lines && i < PY(PyList_Size)(lines); ++i) {
        const char *line = PY(PyUnicode_AsUTF8)(PY(PyList_GetItem)(lines, i));
        if (line) append_text(out, size, line);
    }
    size_t n = strlen(out);
    while (n > 0 && out[n - 1] == '\n') out[--n] = '\0';
    if (trace != NULL && traceback != NULL) {
        PyObject *extract = PY(PyObject_GetAttrString)(traceback, "extract_tb");
        PyObject *extract_args = PY(PyTuple_New)(1);
        PY(Py_IncRef)(trace);
        PY(PyTuple_SetItem)(extract_args, 0, trace);
        PyObject *frames = extract ? PY(PyObject_CallObject)(extract, extract_args) : NULL;
        PY(Py_DecRef)(extract_args);
        Py_ssize_t count = frames ? PY(PyList_Size)(frames) : 0;
        if (count > 0) {
            PyObject *frame = PY(PyList_GetItem)(frames, count - 1);
            PyObject *name = PY(PyObject_GetAttrString)(frame, "name");
            PyObject *file = PY(PyObject_GetAttrString)(frame, "filename");
            PyObject *line = PY(PyObject_GetAttrString)(frame, "lineno");
            char where[1024];
            snprintf(where, sizeof where, " (in %s, %s:%ld)", name ? PY(PyUnicode_AsUTF8)(name) : "?",
                     file ? PY(PyUnicode_AsUTF8)(file) : "?", line ? PY(PyLong_AsLong)(line) : 0L);
            append_text(out, size, where);
            if (name) PY(Py_DecRef)(name);
            if (file) PY(Py_DecRef)(file);
            if (line) PY(Py_DecRef)(line);
        }
        if (frames) PY(Py_DecRef)(frames);
        if (extract) PY(Py_DecRef)(extract);
    }
    if (lines) PY(Py_DecRef)(lines);
    if (format) PY(Py_DecRef)(format);
    if (traceback) PY(Py_DecRef)(traceback);
    PY(PyErr_Clear)();
    PY(Py_DecRef)(type);
    if (value) PY(Py_DecRef)(value);
    if (trace) PY(Py_DecRef)(trace);
}

/* Sends the messages the slave queued with Fmi2Slave.log to the host's logger. */
static void flush_log(Instance *c) {
    if (c->log_queue == NULL) return;
    Py_ssize_t n = PY(PyList_Size)(c->log_queue);
    for (Py_ssize_t i = 0; i < n; ++i) {
        PyObject *message = PY(PyList_GetItem)(c->log_queue, i);
        PyObject *status = PY(PyObject_GetAttrString)(message, "status");
        PyObject *category = PY(PyObject_GetAttrString)(message, "category");
        PyObject *text = PY(PyObject_GetAttrString)(message, "msg");
        PyObject *text_str = text ? PY(PyObject_Str)(text) : NULL;
        PyObject *category_str = category ? PY(PyObject_Str)(category) : NULL;
        long level = status ? PY(PyLong_AsLong)(status) : fmi2Error;
        if (level < fmi2OK || level > fmi2Fatal) level = fmi2Error;
        const char *body = text_str ? PY(PyUnicode_AsUTF8)(text_str) : NULL;
        const char *kind = category_str ? PY(PyUnicode_AsUTF8)(category_str) : NULL;
        PY(PyErr_Clear)();
        emit(c->name, &c->callbacks, c->logging_on, (fmi2Status)level, kind ? kind : "logAll",
             body ? body : "(unprintable message)");
        if (status) PY(Py_DecRef)(status);
        if (category) PY(Py_DecRef)(category);
        if (text) PY(Py_DecRef)(text);
        if (text_str) PY(Py_DecRef)(text_str);
        if (category_str) PY(Py_DecRef)(category_str);
    }
    if (n > 0) PY(PyList_SetSlice)(c->log_queue, 0, n, NULL);
    PY(PyErr_Clear)();
}

/* Logs the pending exception as the failure of `function`; the instance can only be reset. */
static fmi2Status fail(Instance *c, const char *function) {
    char detail[6000];
    describe_exception(detail, sizeof detail);
    flush_log(c);
    logf_instance(c, fmi2Error, "%s: %s failed: %s", c->name, function, detail);
    c->phase = FAILED;
    return fmi2Error;
}

/* slave.method(*args); steals args (may be NULL); returns a new reference or NULL. */
static PyObject *call(Instance *c, const char *method, PyObject *args) {
    PyObject *function = PY(PyObject_GetAttrString)(c->slave, method);
    PyObject *result = NULL;
    if (function != NULL) {
        result = PY(PyObject_CallObject)(function, args);
        PY(Py_DecRef)(function);
    }
    if (args) PY(Py_DecRef)(args);
    return result;
}

static PyObject *tuple_of(int n, ...) {
    va_list items;
    va_start(items, n);
    PyObject *tuple = PY(PyTuple_New)(n);
    for (int i = 0; i < n; ++i) PY(PyTuple_SetItem)(tuple, i, va_arg(items, PyObject *));
    va_end(items);
    return tuple;
}

static PyObject *references(const fmi2ValueReference vr[], size_t n) {
    PyObject *list = PY(PyList_New)((Py_ssize_t)n);
    for (size_t i = 0; i < n; ++i) PY(PyList_SetItem)(list, (Py_ssize_t)i, PY(PyLong_FromUnsignedLong)(vr[i]));
    return list;
}

static void release_table(Instance *c);

/* Creates the Python slave object (at instantiation and at fmi2Reset). */
static int create_slave(Instance *c) {
    PyObject *kwargs = PY(PyDict_New)();
    PyObject *name = PY(PyUnicode_FromString)(c->name);
    PyObject *resources = PY(PyUnicode_FromString)(c->resources);
    PyObject *visible = PY(PyBool_FromLong)(c->visible);
    PY(PyDict_SetItemString)(kwargs, "instance_name", name);
    PY(PyDict_SetItemString)(kwargs, "resources", resources);
    PY(PyDict_SetItemString)(kwargs, "visible", visible);
    PY(Py_DecRef)(name);
    PY(Py_DecRef)(resources);
    PY(Py_DecRef)(visible);
    PyObject *args = PY(PyTuple_New)(0);
    PyObject *slave = PY(PyObject_Call)(c->slave_class, args, kwargs);
    PY(Py_DecRef)(args);
    PY(Py_DecRef)(kwargs);
    if (slave == NULL) return -1;
    PyObject *queue = PY(PyObject_GetAttrString)(slave, "log_queue");
    PyObject *do_step = queue ? PY(PyObject_GetAttrString)(slave, "do_step") : NULL;
    if (do_step == NULL) {
        if (queue) PY(Py_DecRef)(queue);
        PY(Py_DecRef)(slave);
        return -1;
    }
    release_table(c);
    if (c->slave) PY(Py_DecRef)(c->slave);
    if (c->log_queue) PY(Py_DecRef)(c->log_queue);
    if (c->do_step) PY(Py_DecRef)(c->do_step);
    c->slave = slave;
    c->log_queue = queue;
    c->do_step = do_step;
    return 0;
}

/* -- the value table ----------------------------------------------------------------------- */

static void release_table(Instance *c) {
    if (!c->table.held) return;
    for (int i = 0; i < TABLE_BUFFERS; ++i) PY(PyBuffer_Release)(&c->table.views[i]);
    if (c->table.refresh) PY(Py_DecRef)(c->table.refresh);
    memset(&c->table, 0, sizeof c->table);
}

/* Takes the slave's value table, if it has one; -1 (logged) if it is malformed. */
static int acquire_table(Instance *c) {
    if (!PY(PyObject_HasAttrString)(c->slave, "fmi_value_table")) return 0;
    PyObject *table = call(c, "fmi_value_table", NULL);
    if (table == NULL) return -1;
    /* The tuple: reals, get_slots, set_slots, stale, refresh, integers, integer_slots. */
    static const int positions[TABLE_BUFFERS] = {0, 1, 2, 3, 5, 6};
    static const char *formats[TABLE_BUFFERS] = {"d", "i", "i", "B", "i", "i"};
    static const Py_ssize_t sizes[TABLE_BUFFERS] = {sizeof(double), sizeof(int), sizeof(int), 1, sizeof(int),
                                                   sizeof(int)};
    const char *problem = PY(PyTuple_Size)(table) == TABLE_BUFFERS + 1 ? NULL : "it is not a 7-tuple";
    int acquired = 0;
    for (; problem == NULL && acquired < TABLE_BUFFERS; ++acquired) {
        Py_buffer *view = &c->table.views[acquired];
        if (PY(PyObject_GetBuffer)(PY(PyTuple_GetItem)(table, positions[acquired]), view,
                                   PyBUF_CONTIG | PyBUF_FORMAT) != 0) {
            PY(PyErr_Clear)();
            problem = "an item is not a writable contiguous array";
            break;
        }
        if (view->itemsize != sizes[acquired] || strcmp(view->format, formats[acquired]) != 0) {
            problem = "an item has the wrong element type";
            ++acquired;
            break;
        }
    }
    if (problem == NULL && c->table.views[TABLE_STALE].len < 1) problem = "the stale flag is empty";
    /* Every slot must lie inside its value array: the table is then safe to index without checks. */
    static const int slot_arrays[3] = {TABLE_GET_SLOTS, TABLE_SET_SLOTS, TABLE_INTEGER_SLOTS};
    for (int k = 0; problem == NULL && k < 3; ++k) {
        int values = slot_arrays[k] == TABLE_INTEGER_SLOTS ? TABLE_INTEGERS : TABLE_REALS;
        Py_ssize_t n_values = c->table.views[values].len / c->table.views[values].itemsize;
        const int *slot = c->table.views[slot_arrays[k]].buf;
        for (Py_ssize_t i = 0; i < c->table.views[slot_arrays[k]].len / (Py_ssize_t)sizeof(int); ++i)
            if (slot[i] < -1 || slot[i] >= n_values) problem = "a slot lies outside the value array";
    }
    PyObject *refresh = problem == NULL ? PY(PyTuple_GetItem)(table, 4) : NULL;
    if (problem != NULL) {
        for (int i = 0; i < acquired; ++i) PY(PyBuffer_Release)(&c->table.views[i]);
        memset(&c->table, 0, sizeof c->table);
        PY(Py_DecRef)(table);
        logf_instance(c, fmi2Error, "%s: fmi_value_table() of %s is malformed: %s", c->name, SLAVE_CLASS, problem);
        return -1;
    }
    if (refresh != py.none) {
        PY(Py_IncRef)(refresh);
        c->table.refresh = refresh;
    }
    c->table.held = 1;
    PY(Py_DecRef)(table);
    return 0;
}

/* Whether every vr[] has a slot in one slot array. */
static int table_covers(const Py_buffer *slots, const fmi2ValueReference vr[], size_t nvr) {
    const int *slot = slots->buf;
    size_t n = (size_t)slots->len / sizeof(int);
    for (size_t i = 0; i < nvr; ++i)
        if (vr[i] >= n || slot[vr[i]] < 0) return 0;
    return 1;
}

/* -- resource locations -------------------------------------------------------------------- */

static int hex_value(char ch) {
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* The local folder of a file URI (file:///p, file:/p, file://localhost/p, percent-encoded),
 * or of a plain absolute path; NULL with `why` set when it names none. */
static char *resource_folder(const char *location, const char **why) {
    if (location == NULL || *location == '\0') {
        *why = "no resource location was given";
        return NULL;
    }
    const char *path = location;
    if (strncasecmp(location, "file:", 5) == 0) {
        path = location + 5;
        if (strncmp(path, "//", 2) == 0) {
            path += 2;
            if (strncasecmp(path, "localhost/", 10) == 0) path += 9;
            else if (*path != '/') {
                *why = "it names a file on another host (only file:///path, file:/path and "
                       "file://localhost/path are local)";
                return NULL;
            }
        }
    } else if (strstr(location, "://") != NULL) {
        *why = "it is not a file URI";
        return NULL;
    }
    if (*path != '/') {
        *why = "its path is not absolute";
        return NULL;
    }
    char *folder = malloc(strlen(path) + 1), *out = folder;
    for (const char *in = path; *in && *in != '?' && *in != '#'; ++in) {
        if (*in == '%') {
            int high = hex_value(in[1]), low = high < 0 ? -1 : hex_value(in[2]);
            if (low < 0) {
                free(folder);
                *why = "it has a '%' that is not followed by two hexadecimal digits";
                return NULL;
            }
            *out++ = (char)(high * 16 + low);
            in += 2;
        } else {
            *out++ = *in;
        }
    }
    *out = '\0';
    while (out - folder > 1 && out[-1] == '/') *--out = '\0';
    struct stat info;
    if (stat(folder, &info) != 0 || !S_ISDIR(info.st_mode)) {
        free(folder);
        *why = "that folder does not exist";
        return NULL;
    }
    return folder;
}

/* -- FMI functions ------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    if (component == NULL) return fmi2Error;
    ((Instance *)component)->logging_on = loggingOn != 0;
    return fmi2OK;
}

static void release_python_objects(Instance *c) {
    release_table(c);
    PyObject **objects[] = {&c->slave, &c->log_queue, &c->do_step, &c->strings, &c->slave_class};
    for (size_t i = 0; i < sizeof objects / sizeof *objects; ++i) {
        if (*objects[i]) PY(Py_DecRef)(*objects[i]);
        *objects[i] = NULL;
    }
}

static void free_instance(Instance *c) {
    free(c->name);
    free(c->resources);
    free(c);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    const char *name = instanceName && *instanceName ? instanceName : SLAVE_CLASS;
    char message[6000];
    const char *why = NULL;
    if (fmuType != fmi2CoSimulation) {
        snprintf(message, sizeof message, "%s: %s is a co-simulation FMU; it cannot be instantiated "
                 "for model exchange", name, SLAVE_CLASS);
        emit(name, functions, 1, fmi2Error, "logStatusError", message);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, FMU_GUID) != 0) {
        snprintf(message, sizeof message, "%s: GUID '%s' is not this binary's '%s': the binary and "
                 "modelDescription.xml come from different builds", name, fmuGUID ? fmuGUID : "(null)", FMU_GUID);
        emit(name, functions, 1, fmi2Error, "logStatusError", message);
        return NULL;
    }
    char *resources = resource_folder(fmuResourceLocation, &why);
    if (resources == NULL) {
        snprintf(message, sizeof message, "%s: the resource location '%s' cannot be used: %s",
                 name, fmuResourceLocation ? fmuResourceLocation : "(null)", why);
        emit(name, functions, 1, fmi2Error, "logStatusError", message);
        return NULL;
    }
    if (ensure_python(resources) != 0) {
        snprintf(message, sizeof message, "%s: cannot run %s: %s", name, SLAVE_CLASS, python_failure);
        emit(name, functions, 1, fmi2Error, "logStatusError", message);
        free(resources);
        return NULL;
    }
    Instance *c = calloc(1, sizeof *c);
    c->name = strdup(name);
    c->resources = resources;
    if (functions) c->callbacks = *functions;
    c->logging_on = loggingOn != 0;
    c->visible = visible != 0;
    c->phase = INSTANTIATED;

    PyGILState_STATE gil = PY(PyGILState_Ensure)();
    /* The bundled code goes first on sys.path while the slave module is imported, as with
     * pythonfmu's own binary, and is taken off again: the host's later imports, and processes
     * it spawns (they inherit sys.path), must not find the bundled copy of the package. The
     * slave's own later imports of its package still work through the package's __path__. */
    PyObject *sys = PY(PyImport_ImportModule)("sys");
    PyObject *path = sys ? PY(PyObject_GetAttrString)(sys, "path") : NULL;
    PyObject *folder = PY(PyUnicode_FromString)(resources);
    int ok = path != NULL && folder != NULL, inserted = 0;
    if (ok && PY(PySequence_Contains)(path, folder) == 0) ok = inserted = PY(PyList_Insert)(path, 0, folder) == 0;
    PyObject *module = ok ? PY(PyImport_ImportModule)(SLAVE_MODULE) : NULL;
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
    if (module) {
        c->slave_class = PY(PyObject_GetAttrString)(module, SLAVE_CLASS);
        PY(Py_DecRef)(module);
    }
    ok = c->slave_class != NULL && create_slave(c) == 0;
    if (!ok) {
        describe_exception(message, sizeof message);
        char text[7000];
        snprintf(text, sizeof text, "%s: cannot create %s from module '%s' in %s: %s", name, SLAVE_CLASS,
                 SLAVE_MODULE, resources, message);
        emit(name, functions, 1, fmi2Error, "logStatusError", text);
        release_python_objects(c);
        PY(PyGILState_Release)(gil);
        free_instance(c);
        return NULL;
    }
    flush_log(c);
    PY(PyGILState_Release)(gil);
    return c;
}

void fmi2FreeInstance(fmi2Component component) {
    Instance *c = component;
    if (c == NULL) return;
    /* A Python host may already have shut its interpreter down: then there is nothing to free. */
    if (PY(Py_IsInitialized)()) {
        PyGILState_STATE gil = PY(PyGILState_Ensure)();
        flush_log(c);
        release_python_objects(c);
        PY(PyGILState_Release)(gil);
    }
    free_instance(c);
}

/* Every function below: the instance may not be in the FAILED phase (only reset and free are
 * left then), the interpreter must still run, and the call holds the GIL. */
#define BEGIN(function, allowed)                                                                \
    Instance *c = component;                                                                    \
    if (c == NULL) return fmi2Error;                                                            \
    if (!(allowed)) {                                                                           \
        logf_instance(c, fmi2Error, "%s: %s is not allowed in %s", c->name, function,           \
                      PHASE_NAMES[c->phase]);                                                   \
        return fmi2Error;                                                                       \
    }                                                                                           \
    if (!PY(Py_IsInitialized)()) {                                                              \
        logf_instance(c, fmi2Error, "%s: %s after the host's Python shut down", c->name, function); \
        return fmi2Error;                                                                       \
    }                                                                                           \
    PyGILState_STATE gil = PY(PyGILState_Ensure)();                                             \
    fmi2Status status = fmi2OK;

#define END        \
    flush_log(c);  \
    PY(PyGILState_Release)(gil); \
    return status;

/* Calls a method that takes `args` and returns nothing of interest. */
static fmi2Status simple_call(Instance *c, const char *function, const char *method, PyObject *args) {
    PyObject *result = call(c, method, args);
    if (result == NULL) return fail(c, function);
    PY(Py_DecRef)(result);
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    BEGIN("fmi2SetupExperiment", c->phase == INSTANTIATED)
    /* None stands for a stop time or tolerance that is not defined. */
    PY(Py_IncRef)(py.none);
    PY(Py_IncRef)(py.none);
    PyObject *stop = stopTimeDefined ? PY(PyFloat_FromDouble)(stopTime) : py.none;
    PyObject *tolerance_value = toleranceDefined ? PY(PyFloat_FromDouble)(tolerance) : py.none;
    if (stopTimeDefined) PY(Py_DecRef)(py.none);
    if (toleranceDefined) PY(Py_DecRef)(py.none);
    status = simple_call(c, "fmi2SetupExperiment", "setup_experiment",
                         tuple_of(3, PY(PyFloat_FromDouble)(startTime), stop, tolerance_value));
    END
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    BEGIN("fmi2EnterInitializationMode", c->phase == INSTANTIATED)
    status = simple_call(c, "fmi2EnterInitializationMode", "enter_initialization_mode", NULL);
    if (status == fmi2OK) c->phase = INITIALIZATION;
    END
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    BEGIN("fmi2ExitInitializationMode", c->phase == INITIALIZATION)
    status = simple_call(c, "fmi2ExitInitializationMode", "exit_initialization_mode", NULL);
    if (status == fmi2OK && !c->table.held && acquire_table(c) != 0) {
        c->phase = FAILED;
        status = fmi2Error;
    }
    if (status == fmi2OK) c->phase = STEPPING;
    END
}

fmi2Status fmi2Terminate(fmi2Component component) {
    BEGIN("fmi2Terminate", c->phase == STEPPING || c->phase == INITIALIZATION)
    status = simple_call(c, "fmi2Terminate", "terminate", NULL);
    if (status == fmi2OK) c->phase = TERMINATED;
    END
}

fmi2Status fmi2Reset(fmi2Component component) {
    BEGIN("fmi2Reset", 1)
    if (create_slave(c) != 0) status = fail(c, "fmi2Reset");
    else c->phase = INSTANTIATED;
    END
}

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    (void)noSetFMUStatePriorToCurrentPoint;
    BEGIN("fmi2DoStep", c->phase == STEPPING)
    PyObject *args[2] = {PY(PyFloat_FromDouble)(currentCommunicationPoint),
                         PY(PyFloat_FromDouble)(communicationStepSize)};
    PyObject *result = PY(PyObject_Vectorcall)(c->do_step, args, 2, NULL);
    PY(Py_DecRef)(args[0]);
    PY(Py_DecRef)(args[1]);
    if (result == NULL) {
        status = fail(c, "fmi2DoStep");
    } else {
        int accepted = PY(PyObject_IsTrue)(result);
        PY(Py_DecRef)(result);
        status = accepted > 0 ? fmi2OK : accepted == 0 ? fmi2Discard : fail(c, "fmi2DoStep");
    }
    END
}

fmi2Status fmi2CancelStep(fmi2Component component) {
    Instance *c = component;
    if (c) logf_instance(c, fmi2Error, "%s: fmi2CancelStep: doStep never runs asynchronously", c->name);
    return fmi2Error;
}

/* Values: get_<type>(vrs) returns a list; set_<type>(vrs, values). */
#define GETTER(Type, type_name, ctype, convert)                                                   \
    static fmi2Status python_get_##type_name(fmi2Component component, const fmi2ValueReference vr[], \
                                              size_t nvr, ctype value[]) {                         \
        BEGIN("fmi2Get" #Type, c->phase != FAILED)                                                \
        if (nvr == 0) { END }                                                                      \
        PyObject *list = call(c, "get_" #type_name, tuple_of(1, references(vr, nvr)));             \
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
        BEGIN("fmi2Set" #Type, c->phase != FAILED && c->phase != TERMINATED)                      \
        if (nvr == 0) { END }                                                                      \
        PyObject *values = PY(PyList_New)((Py_ssize_t)nvr);                                        \
        for (size_t i = 0; i < nvr; ++i) PY(PyList_SetItem)(values, (Py_ssize_t)i, convert);        \
        status = simple_call(c, "fmi2Set" #Type, "set_" #type_name,                                 \
                             tuple_of(2, references(vr, nvr), values));                            \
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
    return c != NULL && c->phase == STEPPING && c->table.held && PY(Py_IsInitialized)() &&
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

/* FMU states are the slave's state objects (a dict), held as Python references. */
fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state) {
    BEGIN("fmi2GetFMUstate", c->phase != FAILED)
    PyObject *saved = call(c, "_get_fmu_state", NULL);
    if (saved == NULL) {
        status = fail(c, "fmi2GetFMUstate");
    } else {
        if (*state) PY(Py_DecRef)((PyObject *)*state);
        *state = saved;
    }
    END
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state) {
    BEGIN("fmi2SetFMUstate", state != NULL)
    PY(Py_IncRef)((PyObject *)state);
    status = simple_call(c, "fmi2SetFMUstate", "_set_fmu_state", tuple_of(1, (PyObject *)state));
    if (status == fmi2OK && c->phase == FAILED) c->phase = STEPPING;
    END
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state) {
    BEGIN("fmi2FreeFMUstate", 1)
    if (state && *state) PY(Py_DecRef)((PyObject *)*state);
    if (state) *state = NULL;
    END
}

/* The state as bytes (Fmi2Slave._fmu_state_to_bytes); a new reference or NULL. */
static PyObject *state_bytes(Instance *c, fmi2FMUstate state) {
    PY(Py_IncRef)((PyObject *)state);
    return call(c, "_fmu_state_to_bytes", tuple_of(1, (PyObject *)state));
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size) {
    BEGIN("fmi2SerializedFMUstateSize", state != NULL)
    PyObject *bytes = state_bytes(c, state);
    char *data;
    Py_ssize_t length;
    if (bytes == NULL || PY(PyBytes_AsStringAndSize)(bytes, &data, &length) != 0) status = fail(c, "fmi2SerializedFMUstateSize");
    else *size = (size_t)length;
    if (bytes) PY(Py_DecRef)(bytes);
    END
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte serialized[],
                                 size_t size) {
    BEGIN("fmi2SerializeFMUstate", state != NULL)
    PyObject *bytes = state_bytes(c, state);
    char *data;
    Py_ssize_t length;
    if (bytes == NULL || PY(PyBytes_AsStringAndSize)(bytes, &data, &length) != 0) {
        status = fail(c, "fmi2SerializeFMUstate");
    } else if ((size_t)length != size) {
        logf_instance(c, fmi2Error, "%s: fmi2SerializeFMUstate: the buffer holds %zu bytes, the state "
                      "needs %zd (from fmi2SerializedFMUstateSize)", c->name, size, length);
        status = fmi2Error;
    } else {
        memcpy(serialized, data, size);
    }
    if (bytes) PY(Py_DecRef)(bytes);
    END
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate *state) {
    BEGIN("fmi2DeSerializeFMUstate", 1)
    PyObject *saved = call(c, "_fmu_state_from_bytes",
                           tuple_of(1, PY(PyBytes_FromStringAndSize)(serialized, (Py_ssize_t)size)));
    if (saved == NULL) {
        status = fail(c, "fmi2DeSerializeFMUstate");
    } else {
        if (*state) PY(Py_DecRef)((PyObject *)*state);
        *state = saved;
    }
    END
}

/* Declared unsupported by the model description: refused with a message. */
static fmi2Status unsupported(fmi2Component component, const char *function) {
    Instance *c = component;
    if (c) logf_instance(c, fmi2Error, "%s: %s is not supported by %s (see modelDescription.xml)",
                         c->name, function, SLAVE_CLASS);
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

/* doStep always completes before it returns: there is no pending status to report. */
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)s, (void)value;
    return unsupported(c, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    (void)s, (void)value;
    return unsupported(c, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)s, (void)value;
    return unsupported(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)s, (void)value;
    return unsupported(c, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)s, (void)value;
    return unsupported(c, "fmi2GetStringStatus");
}
