/* The Python C API as the FMU binary calls it: through a table of function pointers filled
 * by dlsym once an interpreter is there (Python's headers give the types and the PyConfig
 * layout only), so the library links with --no-undefined and loads in any process. */
#ifndef PHANTOM_PYTHON_API_H
#define PHANTOM_PYTHON_API_H

#include <Python.h>

#define STRINGIFY(x) #x
#define VERSION_TEXT(major, minor) STRINGIFY(major) "." STRINGIFY(minor)
#define BUILT_FOR_PYTHON VERSION_TEXT(PY_MAJOR_VERSION, PY_MINOR_VERSION)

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

#define DECLARE_PYTHON_FUNCTION(ret, name, args) ret(*fn_##name) args;
typedef struct {
    PYTHON_CALLS(DECLARE_PYTHON_FUNCTION)
    PYTHON_STARTUP(DECLARE_PYTHON_FUNCTION)
    PyObject *none; /* the object _Py_NoneStruct */
} PythonApi;

/* This binary's table; filled by ensure_python (python_start.c). */
extern PythonApi py;
#define PY(name) py.fn_##name

/* Makes sure this process runs a Python interpreter and this binary's table is filled.
 * Returns NULL, or why not (a text that stays valid for the life of the process). */
const char *ensure_python(const char *resources);

/* Whether the interpreter still runs (a Python host may have shut its interpreter down). */
int python_running(void);

#endif
