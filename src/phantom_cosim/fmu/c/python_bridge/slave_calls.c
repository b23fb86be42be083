/* Calling the Python slave, and turning its exceptions and log queue into FMI messages. */
#include "bridge.h"

#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include "text.h"

void log_instance(Instance *c, Status status, const char *format, ...) {
    va_list args;
    va_start(args, format);
    char *text = text_vformat(format, args);
    va_end(args);
    c->host.log(c->host.context, status, text ? text : "(a message was lost: out of memory)");
    free(text);
}

PyObject *tuple_of(int n, ...) {
    va_list items;
    va_start(items, n);
    PyObject *tuple = PY(PyTuple_New)(n);
    int complete = tuple != NULL;
    for (int i = 0; i < n; ++i) {
        PyObject *item = va_arg(items, PyObject *);
        if (item == NULL) complete = 0;
        else if (tuple == NULL) PY(Py_DecRef)(item);
        else PY(PyTuple_SetItem)(tuple, i, item);
    }
    va_end(items);
    if (!complete && tuple != NULL) {
        PY(Py_DecRef)(tuple);
        return NULL;
    }
    return tuple;
}

PyObject *reference_list(const unsigned vr[], size_t n) {
    PyObject *list = PY(PyList_New)((Py_ssize_t)n);
    for (size_t i = 0; list != NULL && i < n; ++i) {
        PyObject *item = PY(PyLong_FromUnsignedLong)(vr[i]);
        if (item == NULL) {
            PY(Py_DecRef)(list);
            return NULL;
        }
        PY(PyList_SetItem)(list, (Py_ssize_t)i, item);
    }
    return list;
}

PyObject *call_slave(Instance *c, const char *method, PyObject *args) {
    PyObject *function = PY(PyObject_GetAttrString)(c->slave, method);
    PyObject *result = NULL;
    if (function != NULL) {
        result = PY(PyObject_CallObject)(function, args);
        PY(Py_DecRef)(function);
    }
    if (args) PY(Py_DecRef)(args);
    return result;
}

static char *append(char *text, const char *more) {
    char *longer = text_format("%s%s", text ? text : "", more);
    free(text);
    return longer;
}

char *describe_exception(int *refusal) {
    PyObject *type = NULL, *value = NULL, *trace = NULL;
    PY(PyErr_Fetch)(&type, &value, &trace);
    if (refusal) *refusal = 0;
    if (type == NULL) return text_format("unknown error");
    PY(PyErr_NormalizeException)(&type, &value, &trace);
    char *out = NULL;
    /* A refusal (runtime.Refusal) says all in its message: no type, no place. */
    if (value != NULL && PY(PyObject_HasAttrString)(value, "fmi_refusal")) {
        PyObject *text = PY(PyObject_Str)(value);
        const char *message = text ? PY(PyUnicode_AsUTF8)(text) : NULL;
        out = text_format("%s", message ? message : "refused");
        if (text) PY(Py_DecRef)(text);
        if (refusal) *refusal = 1;
    } else {
        PyObject *traceback = PY(PyImport_ImportModule)("traceback");
        PyObject *format = traceback ? PY(PyObject_GetAttrString)(traceback, "format_exception_only") : NULL;
        PyObject *args = NULL;
        if (value != NULL) {
            PY(Py_IncRef)(type);
            PY(Py_IncRef)(value);
            args = tuple_of(2, type, value);
        }
        PyObject *lines = format && args ? PY(PyObject_CallObject)(format, args) : NULL;
        if (args) PY(Py_DecRef)(args);
        for (Py_ssize_t i = 0; lines && i < PY(PyList_Size)(lines); ++i) {
            const char *line = PY(PyUnicode_AsUTF8)(PY(PyList_GetItem)(lines, i));
            if (line) out = append(out, line);
        }
        for (size_t n = out ? strlen(out) : 0; n > 0 && out[n - 1] == '\n'; --n) out[n - 1] = '\0';
        PyObject *extract = trace && traceback ? PY(PyObject_GetAttrString)(traceback, "extract_tb") : NULL;
        if (extract) PY(Py_IncRef)(trace);
        PyObject *frames = extract ? PY(PyObject_CallObject)(extract, tuple_of(1, trace)) : NULL;
        Py_ssize_t count = frames ? PY(PyList_Size)(frames) : 0;
        if (count > 0) {
            PyObject *frame = PY(PyList_GetItem)(frames, count - 1);
            PyObject *name = PY(PyObject_GetAttrString)(frame, "name");
            PyObject *file = PY(PyObject_GetAttrString)(frame, "filename");
            PyObject *line = PY(PyObject_GetAttrString)(frame, "lineno");
            const char *name_text = name ? PY(PyUnicode_AsUTF8)(name) : NULL;
            const char *file_text = file ? PY(PyUnicode_AsUTF8)(file) : NULL;
            char *where = text_format(" (in %s, %s:%ld)", name_text ? name_text : "?", file_text ? file_text : "?",
                                      line ? PY(PyLong_AsLong)(line) : 0L);
            if (where) out = append(out, where);
            free(where);
            if (name) PY(Py_DecRef)(name);
            if (file) PY(Py_DecRef)(file);
            if (line) PY(Py_DecRef)(line);
        }
        if (frames) PY(Py_DecRef)(frames);
        if (extract) PY(Py_DecRef)(extract);
        if (lines) PY(Py_DecRef)(lines);
        if (format) PY(Py_DecRef)(format);
        if (traceback) PY(Py_DecRef)(traceback);
    }
    PY(PyErr_Clear)();
    PY(Py_DecRef)(type);
    if (value) PY(Py_DecRef)(value);
    if (trace) PY(Py_DecRef)(trace);
    return out;
}

void flush_log(Instance *c) {
    if (c->log_queue == NULL) return;
    Py_ssize_t n = PY(PyList_Size)(c->log_queue);
    for (Py_ssize_t i = 0; i < n; ++i) {
        PyObject *message = PY(PyList_GetItem)(c->log_queue, i);
        PyObject *status = PY(PyObject_GetAttrString)(message, "status");
        PyObject *text = PY(PyObject_GetAttrString)(message, "msg");
        PyObject *text_str = text ? PY(PyObject_Str)(text) : NULL;
        long level = status ? PY(PyLong_AsLong)(status) : STATUS_ERROR;
        if (level < STATUS_OK || level > STATUS_ERROR) level = STATUS_ERROR; /* a fatal message too: block.h has no fatal status */
        const char *body = text_str ? PY(PyUnicode_AsUTF8)(text_str) : NULL;
        PY(PyErr_Clear)();
        c->host.log(c->host.context, (Status)level, body ? body : "(unprintable message)");
        if (status) PY(Py_DecRef)(status);
        if (text) PY(Py_DecRef)(text);
        if (text_str) PY(Py_DecRef)(text_str);
    }
    if (n > 0) PY(PyList_SetSlice)(c->log_queue, 0, n, NULL);
    PY(PyErr_Clear)();
}

Status fail(Instance *c, Reason *why) {
    int refusal = 0;
    char *detail = describe_exception(&refusal);
    flush_log(c);
    why->text = detail;
    why->failed = !refusal;
    return STATUS_ERROR;
}

int create_slave(Instance *c) {
    PyObject *kwargs = PY(PyDict_New)();
    PyObject *values[] = {PY(PyUnicode_FromString)(c->name), PY(PyUnicode_FromString)(c->resources),
                          PY(PyBool_FromLong)(c->visible)};
    static const char *keys[] = {"instance_name", "resources", "visible"};
    int ok = kwargs != NULL;
    for (int i = 0; i < 3; ++i) {
        if (values[i] == NULL || (ok && PY(PyDict_SetItemString)(kwargs, keys[i], values[i]) != 0)) ok = 0;
        if (values[i]) PY(Py_DecRef)(values[i]);
    }
    PyObject *args = ok ? PY(PyTuple_New)(0) : NULL;
    PyObject *slave = args ? PY(PyObject_Call)(c->slave_class, args, kwargs) : NULL;
    if (args) PY(Py_DecRef)(args);
    if (kwargs) PY(Py_DecRef)(kwargs);
    if (slave == NULL) return -1;
    PyObject *queue = PY(PyObject_GetAttrString)(slave, "log_queue");
    PyObject *do_step = queue ? PY(PyObject_GetAttrString)(slave, "do_step") : NULL;
    if (do_step == NULL) {
        if (queue) PY(Py_DecRef)(queue);
        PY(Py_DecRef)(slave);
        return -1;
    }
    if (c->slave) PY(Py_DecRef)(c->slave);
    if (c->log_queue) PY(Py_DecRef)(c->log_queue);
    if (c->do_step) PY(Py_DecRef)(c->do_step);
    c->slave = slave;
    c->log_queue = queue;
    c->do_step = do_step;
    return 0;
}

void release_python_objects(Instance *c) {
    PyObject **objects[] = {&c->slave, &c->log_queue, &c->do_step, &c->strings, &c->slave_class};
    for (size_t i = 0; i < sizeof objects / sizeof *objects; ++i) {
        if (*objects[i]) PY(Py_DecRef)(*objects[i]);
        *objects[i] = NULL;
    }
}
