/* One FMU instance: its phase in FMI 2.0's co-simulation state machine, its Python slave, and
 * the value table the fast paths use. */
#ifndef PHANTOM_INSTANCE_H
#define PHANTOM_INSTANCE_H

#include "python_api.h"

#include "fmi2Functions.h"
#include "fmi_states.h"

/* The FMU's identity (identity.c): its slave's module and class, and its GUID. */
extern const char slave_module[], slave_class[], fmu_guid[];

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
    double time;                /* the communication point the next doStep starts from */
    int stop_time_defined;      /* by the host: no step may end past stop_time */
    double stop_time;
    fmi2Status last_step;       /* what the last doStep returned */
    PyObject *slave_class;
    PyObject *slave;
    PyObject *log_queue;
    PyObject *do_step;          /* the slave's bound do_step */
    PyObject *strings;          /* the last fmi2GetString values, alive until the next call */
    ValueTable table;
} Instance;

/* A message of the instance to the host's logger, printf-formatted. */
void log_instance(Instance *c, fmi2Status status, const char *format, ...) __attribute__((format(printf, 3, 4)));

/* -- calling the slave (slave_calls.c); every one with the GIL held ----------------------- */

/* Creates the Python slave object (at instantiation and at fmi2Reset); -1 with an exception. */
int create_slave(Instance *c);
/* slave.method(*args); steals args (may be NULL); returns a new reference or NULL. */
PyObject *call_slave(Instance *c, const char *method, PyObject *args);
/* A tuple of n new references (stolen); NULL if one is NULL (the others released). */
PyObject *tuple_of(int n, ...);
/* A list of value references. */
PyObject *reference_list(const fmi2ValueReference vr[], size_t n);
/* Logs the pending Python exception as the failure of `function`: the instance is in IN_ERROR. */
fmi2Status fail(Instance *c, const char *function);
/* Sends the messages the slave queued with Fmi2Slave.log to the host's logger. */
void flush_log(Instance *c);
/* The pending exception as a newly allocated text (never NULL unless out of memory); clears it. */
char *describe_exception(int *refusal);
void release_python_objects(Instance *c);

/* -- the value table (value_table.c) ---------------------------------------------------------- */
int acquire_table(Instance *c);
void release_table(Instance *c);
int table_covers(const Py_buffer *slots, const fmi2ValueReference vr[], size_t nvr);

/* -- resource locations (resources.c) -------------------------------------------------------- */
/* The local folder of a file URI, newly allocated; NULL with `why` set when it names none. */
char *resource_folder(const char *location, const char **why);

/* -- python_start.c ---------------------------------------------------------------------------- */
/* Which Python the process runs the FMU in, and from where, with how to point it elsewhere;
 * newly allocated, or NULL. */
char *python_location_report(void);

#endif
