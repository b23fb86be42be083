/* The slave's value table (BlockSlave.fmi_value_table): Real vector inputs and outputs, and
 * Integer and Boolean outputs, read and written in place in step mode without the GIL. */
#include "bridge.h"
#include "text.h"

#include <string.h>

void release_table(Instance *c) {
    if (!c->table.held) return;
    for (int i = 0; i < TABLE_BUFFERS; ++i) PY(PyBuffer_Release)(&c->table.views[i]);
    if (c->table.refresh) PY(Py_DecRef)(c->table.refresh);
    memset(&c->table, 0, sizeof c->table);
}

Status acquire_table(Instance *c, Reason *why) {
    if (!PY(PyObject_HasAttrString)(c->slave, "fmi_value_table")) return STATUS_OK;
    PyObject *table = call_slave(c, "fmi_value_table", NULL);
    if (table == NULL) return fail(c, why);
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
        why->text = text_format("fmi_value_table() of %s is malformed: %s", slave_class, problem);
        return STATUS_ERROR;
    }
    if (refresh != py.none) {
        PY(Py_IncRef)(refresh);
        c->table.refresh = refresh;
    }
    c->table.held = 1;
    PY(Py_DecRef)(table);
    return STATUS_OK;
}

int table_covers(const Py_buffer *slots, const unsigned vr[], size_t nvr) {
    const int *slot = slots->buf;
    size_t n = (size_t)slots->len / sizeof(int);
    for (size_t i = 0; i < nvr; ++i)
        if (vr[i] >= n || slot[vr[i]] < 0) return 0;
    return 1;
}
