/* Starting Python, once per process, whichever FMU binary comes first.
 *
 * A host that is a Python process (fmpy, libcosimpy) runs the FMU in its interpreter. Any other
 * host gets an interpreter of the Python that python_search.c finds, loaded so that its
 * extension modules see it, and started here; it is never finalized: it ends with the
 * process, which keeps every exit order of the host safe.
 *
 * Several FMU binaries (the three blocks, other builds) may be instantiated at the same moment
 * from threads of one process, and Python may be started only once. Each binary exports the
 * process record below; all of them use the record of the earliest loaded binary that has
 * one (the loader's list of loaded libraries is in load order, the same for all), so the start
 * is serialized by one lock and its outcome is remembered for the whole process. */
#include "python_api.h"

#include <ctype.h>
#include <stdlib.h>
#include <string.h>

#include "platform.h"
#include "python_search.h"
#include "text.h"

PythonApi py;

/* The process-wide record. Its layout is frozen for the symbol's version: binaries of other
 * builds read it. */
typedef struct {
    ProcessLock lock;
    const char *failure;     /* why no interpreter could be had; final for the process */
    const char *description; /* which Python runs, and from where; for messages */
} ProcessPython;

EXPORTED ProcessPython phantom_cosim_python_process_v2 = {PROCESS_LOCK_INIT, NULL, NULL};

static ProcessPython *process;
static RunOnce process_found = RUN_ONCE_INIT;
static int table_filled; /* this binary's `py`; written under the process lock */

static void find_process_record(void) {
    process = earliest_exported("phantom_cosim_python_process_v2");
    if (process == NULL) process = &phantom_cosim_python_process_v2; /* out of memory: this binary's own */
}

int python_running(void) { return table_filled && PY(Py_IsInitialized)(); }

#ifdef _WIN32
#define LIBRARY_EXAMPLE "python311.dll"
#elif defined(__APPLE__)
#define LIBRARY_EXAMPLE "libpython3.11.dylib"
#else
#define LIBRARY_EXAMPLE "libpython3.11.so.1.0"
#endif

#define HOW_TO_POINT \
    "The FMU runs its model in Python " SUPPORTED_PYTHONS " with numpy. Point it at such a Python with the " \
    "environment variables PHANTOM_COSIM_LIBPYTHON (its shared library, such as " LIBRARY_EXAMPLE "), " \
    "PHANTOM_COSIM_PYTHONHOME (its sys.base_prefix) and PHANTOM_COSIM_PYTHONPATH (site folders with numpy, " \
    PATH_LIST_SEPARATOR_TEXT "-separated), or edit the 'library', 'home' and 'path' lines of resources/python.txt."

char *python_location_report(void) {
    return text_format("%s. " HOW_TO_POINT, process->description ? process->description : "");
}

/* A text saying why Python cannot run, or which one runs; never NULL, never freed (the
 * process keeps it). */
static char *lasting_text(const char *format, ...) __attribute__((format(printf, 1, 2)));
static char *lasting_text(const char *format, ...) {
    static char out_of_memory[] = "out of memory while looking for Python";
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    return text ? text : out_of_memory;
}

/* -- filling the table ---------------------------------------------------------------------- */

#define RESOLVE(ret, name, args) \
    if (missing == NULL && (*(void **)&py.fn_##name = library_symbol(library, #name)) == NULL) missing = #name;

/* The version text of the Python in `library` ("3.11.7 (main, ...)"), or NULL if it has none. */
static const char *version_of(void *library) {
    const char *(*version)(void) = (const char *(*)(void))library_symbol(library, "Py_GetVersion");
    return version ? version() : NULL;
}

/* Fills the table from `library`; NULL, or why not. `what` names the library for messages. */
static char *resolve_calls(void *library, const char *what) {
    const char *version = version_of(library);
    if (version == NULL)
        return lasting_text("%s has no function Py_GetVersion: it is not a Python library. " HOW_TO_POINT, what);
    int minor = strncmp(version, "3.", 2) == 0 && isdigit((unsigned char)version[2]) ? atoi(version + 2) : -1;
    if (minor < OLDEST_PYTHON_MINOR)
        return lasting_text("%s is Python %.*s; the FMU runs in Python " SUPPORTED_PYTHONS ". " HOW_TO_POINT, what,
                            (int)strcspn(version, " "), version);
    const char *missing = NULL;
    PYTHON_CALLS(RESOLVE)
    if (missing != NULL)
        return lasting_text("%s (Python %.*s) has no function %s, which the FMU calls. " HOW_TO_POINT, what,
                            (int)strcspn(version, " "), version, missing);
    if ((py.none = library_symbol(library, "_Py_NoneStruct")) == NULL)
        return lasting_text("%s does not export Python's None object (_Py_NoneStruct): it is not a Python "
                            "library. " HOW_TO_POINT, what);
    return NULL;
}

/* The site folders of the chosen Python (a virtual environment's, say) go on sys.path with
 * their .pth files, as site.addsitedir does for site-packages; 0, or -1 with no exception. */
static int add_site_folders(const char *paths) {
    int failed = 0;
    PyObject *site = PY(PyImport_ImportModule)("site");
    PyObject *add = site ? PY(PyObject_GetAttrString)(site, "addsitedir") : NULL;
    const char *cursor = paths;
    for (char *path; add && (path = next_path(&cursor, PATH_LIST_SEPARATOR)) != NULL; free(path)) {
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
    if (site == NULL || add == NULL || failed) PY(PyErr_Clear)();
    if (add) PY(Py_DecRef)(add);
    if (site) PY(Py_DecRef)(site);
    return site == NULL || add == NULL || failed ? -1 : 0;
}

/* Starts the interpreter of `chosen`, whose functions are in `library`; NULL, or why not. The
 * GIL is released on every path once the interpreter runs. */
static char *start_interpreter(void *library, const PythonCandidate *chosen) {
    const char *missing = NULL;
    PYTHON_STARTUP(RESOLVE)
    if (missing != NULL)
        return lasting_text("%s has no function %s, which starting Python " SUPPORTED_PYTHONS " takes. " HOW_TO_POINT,
                            chosen->library, missing);
    if (chosen->home != NULL) {
#ifdef _WIN32
        wchar_t *home = wide_of_utf8(chosen->home);
#else
        wchar_t *home = PY(Py_DecodeLocale)(chosen->home, NULL);
#endif
        if (home == NULL) return lasting_text("the Python home '%s' cannot be decoded. " HOW_TO_POINT, chosen->home);
        PY(Py_SetPythonHome)(home); /* Python keeps the pointer: never freed */
    }
    PY(Py_InitializeEx)(0); /* 0: the host's signals stay the host's */
    int failed = add_site_folders(chosen->paths);
    PY(PyEval_SaveThread)(); /* let any thread of the host take the interpreter */
    if (failed)
        return lasting_text("Python %s started, but its module 'site' failed to add '%s'. " HOW_TO_POINT,
                            chosen->library, chosen->paths ? chosen->paths : "");
    return NULL;
}

/* Under the process lock: the host's interpreter, the one an earlier binary started, or a new
 * one; NULL, or why none. */
static char *join_or_start(const char *resources) {
    void *library = loaded_python();
    int (*running)(void) = library ? (int (*)(void))library_symbol(library, "Py_IsInitialized") : NULL;
    if (running != NULL && running()) {
        char *failure = resolve_calls(library, "the host's Python");
        if (failure == NULL && process->description == NULL) /* else an earlier binary started it */
            process->description = lasting_text("The FMU runs in the host's Python %s", version_of(library));
        return failure;
    }
    PythonCandidate chosen;
    char *looked = NULL;
    if (find_python(resources, &chosen, &looked) != 0) {
        char *failure = lasting_text("the host process has no Python, and none usable was found: %s. " HOW_TO_POINT,
                                     looked ? looked : "out of memory");
        free(looked);
        return failure;
    }
    char *error = NULL, *failure = NULL;
    if (library == NULL && (library = library_load(chosen.library, &error)) == NULL)
        failure = lasting_text("the host process has no Python, and the Python library '%s' (from %s) cannot be "
                               "loaded (%s). " HOW_TO_POINT, chosen.library, chosen.origin,
                               error ? error : "out of memory");
    /* Else `library` is the host's libpython, loaded but not started: that one starts. */
    if (failure == NULL) failure = resolve_calls(library, chosen.library);
    if (failure == NULL) failure = start_interpreter(library, &chosen);
    if (failure == NULL)
        process->description = lasting_text("The FMU runs in Python %.*s from %s (home %s, site folders %s), found in "
                                            "%s%s%s", (int)strcspn(version_of(library), " "), version_of(library),
                                            chosen.library, chosen.home ? chosen.home : "as Python finds it",
                                            chosen.paths ? chosen.paths : "none", chosen.origin,
                                            looked ? "; passed over: " : "", looked ? looked : "");
    free(error);
    free(looked);
    free_candidate(&chosen);
    return failure;
}

const char *ensure_python(const char *resources) {
    run_once(&process_found, find_process_record);
    process_lock(&process->lock);
    const char *failure = process->failure;
    if (failure == NULL && !table_filled) {
        char *why = join_or_start(resources);
        /* A text is never freed: it is the process's answer from now on. */
        if (why != NULL) failure = process->failure = why;
        else table_filled = 1;
    }
    process_unlock(&process->lock);
    return failure;
}
