/* The block of a pythonfmu-flavour FMU (block.h): its Python slave, and the value table the
 * fast paths use (python_block.c, slave_calls.c, value_table.c). */
#ifndef PHANTOM_BRIDGE_H
#define PHANTOM_BRIDGE_H

#include "python_api.h"

#include "block.h"

/* The FMU's identity (identity.c): its slave's module and class (also block_model), and its GUID. */
extern const char slave_module[], slave_class[];

/* The slave's value table, held from step mode on (BlockSlave.fmi_value_table). */
enum { TABLE_REALS, TABLE_GET_SLOTS, TABLE_SET_SLOTS, TABLE_STALE, TABLE_INTEGERS, TABLE_INTEGER_SLOTS,
       TABLE_BUFFERS };

typedef struct {
    int held;                       /* the buffers below are acquired */
    /* double reals[], int get_slots[], int set_slots[], uint8 stale, int integers[], int integer_slots[] */
    Py_buffer views[TABLE_BUFFERS];
    PyObject *refresh;              /* called before a read while *stale; NULL if never */
} ValueTable;

typedef struct Block Instance;

struct Block {
    char *name;
    char *resources;
    BlockHost host;
    int visible;
    int step_mode;              /* initialization ended and not terminated: the value table's paths */
    PyObject *slave_class;
    PyObject *slave;
    PyObject *log_queue;
    PyObject *do_step;          /* the slave's bound do_step */
    PyObject *strings;          /* the last block_get_strings values, alive until the next call */
    ValueTable table;
};

/* A message of the instance to the host's logger, printf-formatted. */
void log_instance(Instance *c, Status status, const char *format, ...) __attribute__((format(printf, 3, 4)));

/* -- calling the slave (slave_calls.c); every one with the GIL held ----------------------- */

/* Creates the Python slave object (at block_new and block_reset, the old slave's value table
 * released first); -1 with an exception. */
int create_slave(Instance *c);
/* slave.method(*args); steals args (may be NULL); returns a new reference or NULL. */
PyObject *call_slave(Instance *c, const char *method, PyObject *args);
/* A tuple of n new references (stolen); NULL if one is NULL (the others released). */
PyObject *tuple_of(int n, ...);
/* A list of value references. */
PyObject *reference_list(const unsigned vr[], size_t n);
/* The pending Python exception as the reason of a failed call (a refusal of the slave's own, or
 * a failure), the slave's queued messages sent first; STATUS_ERROR. */
Status fail(Instance *c, Reason *why);
/* Sends the messages the slave queued with Fmi2Slave.log to the host's logger. */
void flush_log(Instance *c);
/* The pending exception as a newly allocated text (never NULL unless out of memory); clears it. */
char *describe_exception(int *refusal);
/* The slave and the objects taken from it (its value table released first). */
void release_python_objects(Instance *c);

/* -- the value table (value_table.c) ---------------------------------------------------------- */
/* Takes the slave's value table, if it has one; STATUS_ERROR with *why if it is malformed. */
Status acquire_table(Instance *c, Reason *why);
void release_table(Instance *c);
int table_covers(const Py_buffer *slots, const unsigned vr[], size_t nvr);

/* -- resource locations (resources.c) -------------------------------------------------------- */
/* The local folder of a file URI, newly allocated; NULL with `why` set when it names none. */
char *resource_folder(const char *location, const char **why);

/* -- python_start.c ---------------------------------------------------------------------------- */
/* Which Python the process runs the FMU in, and from where, with how to point it elsewhere;
 * newly allocated, or NULL. */
char *python_location_report(void);

#endif
