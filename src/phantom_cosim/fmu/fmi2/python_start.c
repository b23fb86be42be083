/* Starting Python, once per process, whichever FMU binary comes first.
 *
 * A host that is a Python process (fmpy, libcosimpy) runs the FMU in its interpreter. Any other
 * host gets an interpreter of the Python named in resources/python.txt (or by the
 * PHANTOM_COSIM_* environment variables), loaded with RTLD_GLOBAL and started here; it is never
 * finalized: it ends with the process, which keeps every exit order of the host safe.
 *
 * Several FMU binaries (the three blocks, other builds) may be instantiated at the same moment
 * from threads of one process, and Python may be started only once. Each binary exports the
 * process record below; all of them use the record of the earliest loaded binary that has
 * one (the dynamic linker's list of loaded objects is in load order, the same for all), so the
 * start is serialized by one lock and a failure is remembered for the whole process. */
#define _GNU_SOURCE
#include "python_api.h"

#include <ctype.h>
#include <dlfcn.h>
#include <link.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "text.h"

PythonApi py;

/* The process-wide record. Its layout is frozen for the symbol's version: binaries of other
 * builds read it. */
typedef struct {
    pthread_mutex_t lock;
    int running;         /* an interpreter runs (the host's, or started by a binary) */
    const char *failure; /* why no interpreter could be had; final for the process */
} ProcessPython;

__attribute__((visibility("default"))) ProcessPython phantom_cosim_python_process_v1 = {
    PTHREAD_MUTEX_INITIALIZER, 0, NULL};
#define PROCESS_SYMBOL "phantom_cosim_python_process_v1"

static ProcessPython *process;
static pthread_once_t process_found = PTHREAD_ONCE_INIT;
static int table_filled; /* this binary's `py`; written under the process lock */

typedef struct {
    char **names;
    size_t count, capacity;
} NameList;

static int collect_name(struct dl_phdr_info *info, size_t size, void *data) {
    (void)size;
    NameList *list = data;
    if (info->dlpi_name == NULL || info->dlpi_name[0] == '\0') return 0;
    if (list->count == list->capacity) {
        size_t capacity = list->capacity ? 2 * list->capacity : 64;
        char **names = realloc(list->names, capacity * sizeof *names);
        if (names == NULL) return 1;
        list->names = names;
        list->capacity = capacity;
    }
    char *name = strdup(info->dlpi_name);
    if (name == NULL) return 1;
    list->names[list->count++] = name;
    return 0;
}

/* The record of the earliest loaded binary that exports one; that binary stays loaded. Without
 * memory for the list, this binary's own record (a process that short of memory fails anyway). */
static void find_process_record(void) {
    NameList list = {NULL, 0, 0};
    dl_iterate_phdr(collect_name, &list);
    for (size_t i = 0; i < list.count && process == NULL; ++i) {
        void *handle = dlopen(list.names[i], RTLD_NOLOAD | RTLD_LAZY);
        if (handle == NULL) continue;
        ProcessPython *record = dlsym(handle, PROCESS_SYMBOL);
        if (record != NULL && dlopen(list.names[i], RTLD_NOLOAD | RTLD_LAZY | RTLD_NODELETE) != NULL)
            process = record;
        dlclose(handle);
    }
    for (size_t i = 0; i < list.count; ++i) free(list.names[i]);
    free(list.names);
    if (process == NULL) process = &phantom_cosim_python_process_v1;
}

int python_running(void) { return table_filled && PY(Py_IsInitialized)(); }

/* -- where the Python is ------------------------------------------------------------------- */

typedef struct {
    char *library;
    char *home;
    char *paths;  /* ':'-separated site folders */
    char *source; /* resources/python.txt, for messages */
} PythonLocation;

static void free_location(PythonLocation *where) {
    free(where->library);
    free(where->home);
    free(where->paths);
    free(where->source);
}

static char *trimmed(char *text) {
    while (isspace((unsigned char)*text)) ++text;
    size_t n = strlen(text);
    while (n > 0 && isspace((unsigned char)text[n - 1])) text[--n] = '\0';
    return text;
}

static void replace(char **field, const char *value) {
    char *copy = strdup(value);
    if (copy == NULL) return;
    free(*field);
    *field = copy;
}

static void append_path(char **paths, const char *path) {
    if (*path == '\0') return;
    char *joined = *paths ? text_format("%s:%s", *paths, path) : strdup(path);
    if (joined == NULL) return;
    free(*paths);
    *paths = joined;
}

/* resources/python.txt: "key = value" lines (library, home, path; path may repeat); then the
 * environment variables, which take precedence. Returns -1 when out of memory. */
static int read_location(const char *resources, PythonLocation *where) {
    memset(where, 0, sizeof *where);
    where->source = text_format("%s/python.txt", resources);
    if (where->source == NULL) return -1;
    FILE *file = fopen(where->source, "r");
    if (file != NULL) {
        char *line = NULL;
        size_t capacity = 0;
        while (getline(&line, &capacity, file) > 0) {
            char *equals = strchr(line, '=');
            if (line[0] == '#' || equals == NULL) continue;
            *equals = '\0';
            const char *key = trimmed(line), *value = trimmed(equals + 1);
            if (strcmp(key, "library") == 0) replace(&where->library, value);
            else if (strcmp(key, "home") == 0) replace(&where->home, value);
            else if (strcmp(key, "path") == 0) append_path(&where->paths, value);
        }
        free(line);
        fclose(file);
    }
    const char *library = getenv("PHANTOM_COSIM_LIBPYTHON");
    const char *home = getenv("PHANTOM_COSIM_PYTHONHOME");
    const char *paths = getenv("PHANTOM_COSIM_PYTHONPATH");
    if (library && *library) replace(&where->library, library);
    if (home && *home) replace(&where->home, home);
    if (paths && *paths) replace(&where->paths, paths);
    return 0;
}

#define HOW_TO_POINT \
    "The FMU runs its model in Python " BUILT_FOR_PYTHON " with numpy. Point it at such a Python " \
    "with the environment variables PHANTOM_COSIM_LIBPYTHON (its shared library, " \
    "libpython" BUILT_FOR_PYTHON ".so.1.0), PHANTOM_COSIM_PYTHONHOME (its sys.base_prefix) and " \
    "PHANTOM_COSIM_PYTHONPATH (site-packages folders with numpy, ':'-separated), or edit the " \
    "'library', 'home' and 'path' lines of %s."

static const char *exists(const char *path) {
    struct stat info;
    return stat(path, &info) == 0 ? "present" : "MISSING";
}

char *python_location_report(const char *resources) {
    PythonLocation where;
    if (read_location(resources, &where) != 0) {
        free_location(&where);
        return NULL;
    }
    char *report = text_format("This FMU looks for Python at: library %s (%s), home %s (%s), site folders:",
                               where.library ? where.library : "(none)", where.library ? exists(where.library) : "-",
                               where.home ? where.home : "(none)", where.home ? exists(where.home) : "-");
    char *paths = where.paths ? strdup(where.paths) : NULL;
    for (char *save = NULL, *path = paths ? strtok_r(paths, ":", &save) : NULL; report && path;
         path = strtok_r(NULL, ":", &save)) {
        char *longer = text_format("%s %s (%s)", report, path, exists(path));
        free(report);
        report = longer;
    }
    free(paths);
    char *full = report ? text_format("%s. " HOW_TO_POINT, report, where.source) : NULL;
    free(report);
    free_location(&where);
    return full;
}

/* A text saying why Python cannot run; never NULL, never freed (the process keeps it). */
static char *failure_text(const char *format, ...) __attribute__((format(printf, 1, 2)));
static char *failure_text(const char *format, ...) {
    static char out_of_memory[] = "out of memory while looking for Python";
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    return text ? text : out_of_memory;
}

/* -- filling the table ---------------------------------------------------------------------- */

#define RESOLVE(ret, name, args) \
    if (missing == NULL && (*(void **)&py.fn_##name = dlsym(handle, #name)) == NULL) missing = #name;

/* The version text of the Python in `handle` ("3.11.7"), or NULL if it has none. */
static const char *version_of(void *handle) {
    const char *(*version)(void) = (const char *(*)(void))dlsym(handle, "Py_GetVersion");
    return version ? version() : NULL;
}

/* Fills the table from `handle`; NULL, or why not. `what` names the library for messages. */
static char *resolve_calls(void *handle, const char *what, const char *version, const char *source) {
    const char *missing = NULL;
    PYTHON_CALLS(RESOLVE)
    if (missing != NULL)
        return failure_text("%s (Python %.*s) has no function %s, which the FMU calls: the FMU runs in Python "
                           BUILT_FOR_PYTHON " and later versions. " HOW_TO_POINT,
                           what, (int)strcspn(version, " "), version, missing, source);
    if ((py.none = dlsym(handle, "_Py_NoneStruct")) == NULL)
        return failure_text("%s does not export Python's None object (_Py_NoneStruct): it is not a Python "
                           "library. " HOW_TO_POINT, what, source);
    return NULL;
}

/* Starts the interpreter of `where` (its functions in `handle`); NULL, or why not. The GIL is
 * released on every path once the interpreter runs. */
static char *start_interpreter(void *handle, const PythonLocation *where, const char *what) {
    const char *missing = NULL;
    PYTHON_STARTUP(RESOLVE)
    if (missing != NULL)
        return failure_text("%s has no function %s: it is not a Python " BUILT_FOR_PYTHON " library. " HOW_TO_POINT,
                           what, missing, where->source);
    if (where->home != NULL) {
        char *stdlib = text_format("%s/lib/python" BUILT_FOR_PYTHON "/os.py", where->home);
        struct stat info;
        int found = stdlib != NULL && stat(stdlib, &info) == 0;
        char *failure = found ? NULL
                              : failure_text("the Python home '%s' has no standard library of Python " BUILT_FOR_PYTHON
                                            " (no %s). " HOW_TO_POINT, where->home, stdlib ? stdlib : "os.py",
                                            where->source);
        free(stdlib);
        if (!found) return failure;
    }
    PyConfig config;
    PY(PyConfig_InitPythonConfig)(&config);
    config.install_signal_handlers = 0; /* the host's signals stay the host's */
    config.parse_argv = 0;
    PyStatus status = {0};
    if (where->home != NULL) status = PY(PyConfig_SetBytesString)(&config, &config.home, where->home);
    if (!PY(PyStatus_Exception)(status)) status = PY(Py_InitializeFromConfig)(&config);
    PY(PyConfig_Clear)(&config);
    if (PY(PyStatus_Exception)(status))
        return failure_text("Python %s (home '%s') failed to start: %s%s%s. " HOW_TO_POINT, what,
                           where->home ? where->home : "", status.func ? status.func : "", status.func ? ": " : "",
                           status.err_msg ? status.err_msg : "unknown error", where->source);
    /* The site folders of the build (a virtual environment's, say) go on sys.path with their
     * .pth files, as site.addsitedir does for site-packages. */
    int failed = 0;
    PyObject *site = PY(PyImport_ImportModule)("site");
    PyObject *add = site ? PY(PyObject_GetAttrString)(site, "addsitedir") : NULL;
    char *paths = where->paths ? strdup(where->paths) : NULL;
    for (char *save = NULL, *path = paths ? strtok_r(paths, ":", &save) : NULL; add && path;
         path = strtok_r(NULL, ":", &save)) {
        PyObject *args = PY(PyTuple_New)(1);
        PyObject *folder = PY(PyUnicode_FromString)(path);
        PyObject *result = NULL;
        if (args != NULL && folder != NULL && PY(PyTuple_SetItem)(args, 0, folder) == 0) {
            folder = NULL; /* the tuple holds it */
            result = PY(PyObject_CallObject)(add, args);
        }
        if (folder) PY(Py_DecRef)(folder);
        if (args) PY(Py_DecRef)(args);
        if (result == NULL) failed = 1;
        else PY(Py_DecRef)(result);
    }
    free(paths);
    if (site == NULL || add == NULL || failed) PY(PyErr_Clear)();
    if (add) PY(Py_DecRef)(add);
    if (site) PY(Py_DecRef)(site);
    PY(PyEval_SaveThread)(); /* let any thread of the host take the interpreter */
    if (site == NULL || add == NULL || failed)
        return failure_text("Python %s started, but its module 'site' failed to add '%s'. " HOW_TO_POINT, what,
                           where->paths ? where->paths : "", where->source);
    return NULL;
}

/* Under the process lock: the host's interpreter, the one an earlier binary started, or a new
 * one; NULL, or why none. */
static char *join_or_start(const char *resources) {
    int (*running)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (running != NULL && running()) {
        const char *version = version_of(RTLD_DEFAULT);
        return resolve_calls(RTLD_DEFAULT, "the host's Python", version ? version : "?", "resources/python.txt");
    }
    PythonLocation where;
    if (read_location(resources, &where) != 0) {
        free_location(&where);
        return failure_text("out of memory while looking for Python");
    }
    char *failure = NULL;
    void *handle = NULL;
    char *what = NULL;
    if (running != NULL) {
        handle = RTLD_DEFAULT; /* libpython is loaded but not started: start that one */
        what = strdup("the host's libpython");
    } else if (where.library == NULL) {
        failure = failure_text("the host process has no Python and %s names no Python library. " HOW_TO_POINT,
                              where.source, where.source);
    } else if ((handle = dlopen(where.library, RTLD_NOW | RTLD_GLOBAL)) == NULL) {
        failure = failure_text("the host process has no Python, and the Python library '%s' cannot be loaded (%s). "
                              HOW_TO_POINT, where.library, dlerror(), where.source);
    } else {
        what = strdup(where.library);
    }
    if (failure == NULL && handle != NULL) {
        const char *version = version_of(handle);
        size_t n = strlen(BUILT_FOR_PYTHON);
        if (what == NULL) {
            failure = failure_text("out of memory");
        } else if (version == NULL) {
            failure = failure_text("%s has no function Py_GetVersion: it is not a Python library. " HOW_TO_POINT, what,
                                  where.source);
        } else if (strncmp(version, BUILT_FOR_PYTHON, n) != 0 || isdigit((unsigned char)version[n])) {
            /* PyConfig's layout is that of the Python this file was compiled with. */
            failure = failure_text("%s is Python %.*s, but this FMU can start only Python " BUILT_FOR_PYTHON
                                  " (the version it was built with; in a Python host it runs in Python "
                                  BUILT_FOR_PYTHON " and later). " HOW_TO_POINT,
                                  what, (int)strcspn(version, " "), version, where.source);
        } else {
            failure = resolve_calls(handle, what, version, where.source);
            if (failure == NULL) failure = start_interpreter(handle, &where, what);
        }
    }
    free(what);
    free_location(&where);
    return failure;
}

const char *ensure_python(const char *resources) {
    pthread_once(&process_found, find_process_record);
    pthread_mutex_lock(&process->lock);
    const char *failure = process->failure;
    if (failure == NULL && !table_filled) {
        char *why = join_or_start(resources);
        /* A text is never freed: it is the process's answer from now on. */
        if (why != NULL) failure = process->failure = why;
        else process->running = table_filled = 1;
    }
    pthread_mutex_unlock(&process->lock);
    return failure;
}
