/* The Python C API as the FMU binary calls it: through a table of function pointers filled
 * once an interpreter is there, so the library links with no Python and loads in any process.
 *
 * Python's headers are not used: the binary is built for other platforms and runs in any
 * CPython 3.10 to 3.13, so it declares only what has the same form in all of them (the
 * functions below, an opaque object, and Py_buffer, whose layout the stable ABI fixes). */
#ifndef PHANTOM_PYTHON_API_H
#define PHANTOM_PYTHON_API_H

#include <stddef.h>
#include <stdint.h>
#include <wchar.h>

typedef struct PythonObject PyObject;
typedef struct PythonThreadState PyThreadState;
typedef intptr_t Py_ssize_t;
typedef enum { PyGILState_LOCKED, PyGILState_UNLOCKED } PyGILState_STATE;

typedef struct {
    void *buf;
    PyObject *obj;
    Py_ssize_t len;
    Py_ssize_t itemsize;
    int readonly;
    int ndim;
    char *format;
    Py_ssize_t *shape;
    Py_ssize_t *strides;
    Py_ssize_t *suboffsets;
    void *internal;
} Py_buffer;

#define PyBUF_WRITABLE 0x0001
#define PyBUF_FORMAT 0x0004
#define PyBUF_ND 0x0008
#define PyBUF_CONTIG (PyBUF_ND | PyBUF_WRITABLE)

/* The oldest Python the FMU runs in (the bundled code's syntax, and the functions below). */
#define OLDEST_PYTHON_MINOR 10
#define SUPPORTED_PYTHONS "3.10 to 3.13"

/* Functions every call needs; all exist with these signatures in Python 3.10 to 3.13. */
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

/* Functions needed only to start an interpreter in a host that has none: the form of the start
 * that all of 3.10 to 3.13 offer with one ABI (PyConfig's layout differs between versions). */
#define PYTHON_STARTUP(X) \
    X(void, Py_SetPythonHome, (const wchar_t *)) \
    X(wchar_t *, Py_DecodeLocale, (const char *, size_t *)) \
    X(void, Py_InitializeEx, (int)) \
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
