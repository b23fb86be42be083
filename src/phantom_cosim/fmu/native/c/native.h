/* One instance of a Python-free FMU. The core (native.c) keeps its variables, FMI's rules on
 * setting them and its complete state; an FMI layer (fmi2_native.c, fmi3_native.c, each the
 * same for every block) maps its version's calls onto it; the block's file (plant.c,
 * controller.c, planner.c) computes, through the functions at the end. */
#ifndef PHANTOM_NATIVE_H
#define PHANTOM_NATIVE_H

#include <stddef.h>

#include "fmi_states.h"

/* The statuses FMI 2.0 and 3.0 share, with their values. */
typedef enum { STATUS_OK = 0, STATUS_WARNING = 1, STATUS_DISCARD = 2, STATUS_ERROR = 3 } Status;

typedef enum { KIND_REAL, KIND_INTEGER, KIND_BOOLEAN } Kind;
typedef enum { CAUSALITY_PARAMETER, CAUSALITY_INPUT, CAUSALITY_OUTPUT } Causality;

/* One scalar variable (an FMI 2.0 variable, an element of an FMI 3.0 array); its FMI 2.0
 * value reference is its index in block_variables. */
typedef struct {
    const char *name;
    Kind kind;
    Causality causality;
    int fixed;      /* a fixed parameter: settable only before initialization ends */
    int slot;       /* its place in Instance.reals (Real) or Instance.integers (Integer, Boolean) */
    double minimum, maximum, start;
} Variable;

/* The block's variables (<block>_variables.c, written by the build from the Python FMU). */
extern const Variable block_variables[];
extern const size_t block_variable_count, block_real_count, block_integer_count;
extern const char block_model[], fmu_guid[];
extern const int block_direct_feedthrough; /* every output depends on every input at once */

/* An FMI 3.0 variable: a scalar or an array of `count` consecutive scalar variables from
 * `first` (FMI 3.0 value reference = its index + 1; 0 is time). Written with the others. */
typedef struct {
    const char *name;
    Kind kind;
    size_t first, count;
} ArrayVariable;

extern const ArrayVariable block_arrays[];
extern const size_t block_array_count;

typedef struct Instance Instance;

struct Instance {
    char *name;
    void (*sink)(const Instance *c, Status status, const char *text); /* the FMI layer's logger */
    unsigned char host[64]; /* what the FMI layer keeps of the host's callbacks */
    const char *exit_initialization; /* the layer's name of the call that leaves Initialization Mode */
    int logging_on;
    Phase phase;
    double start_time;      /* of the experiment */
    int stop_time_defined;  /* by the host: no step may end past stop_time */
    double stop_time;
    double time;            /* the communication point the next doStep starts from */
    Status last_step;       /* what the last doStep returned */
    int step_mode;          /* initialization ended: block_start ran */
    int outputs_stale;      /* an input or parameter changed since the outputs were computed */
    double *reals;
    int *integers;          /* Integer and Boolean variables */
    void *block;            /* block_data_size bytes of plain data (no pointers): saved with the state */
};

/* -- the core (native.c) --------------------------------------------------------------------- */

/* A new instance at its start values, logging through `sink` (the layer fills `host` after);
 * NULL when memory is exhausted. */
Instance *new_instance(const char *name, int logging_on,
                       void (*sink)(const Instance *c, Status status, const char *text));
void free_instance(Instance *c);
/* Every variable at its start value, the block's data cleared: fmi2Reset, fmi3Reset. */
void start_values(Instance *c);
/* Why the phase forbids `function` (its name), logged, the instance in error; 0 when allowed. */
int out_of_state(Instance *c, int allowed, const char *function);
/* A refused call: logged as "<instance>: <function>: <why>", the instance in error; `why` (a
 * new text, NULL meaning out of memory) is freed. Returns STATUS_ERROR. */
Status refuse(Instance *c, const char *function, char *why);
/* Leaving initialization: the block's start, then step mode. */
Status start_stepping(Instance *c, const char *function);
/* One doStep from `point` over `step`, checked against the last point. */
Status do_step(Instance *c, const char *function, double point, double step);
/* Before a read: the outputs computed from the parameters and inputs (NULL, or why not). */
char *outputs_current(Instance *c);
/* Why `value` may not be set into the scalar variable `index` now (a new text), or NULL. */
char *not_settable(const Instance *c, size_t index, double value);
/* The scalar variable `index` as a double (an Integer or Boolean converted), and set from one. */
double scalar_value(const Instance *c, size_t index);
void set_scalar(Instance *c, size_t index, double value);

/* The FMU-state calls of both FMI versions (`function` names the caller in messages): a state
 * is one flat copy of the instance (its variables, the block's data, phase and times) with a
 * header and a checksum; a state of another FMU, or a damaged one, is refused. */
Status get_state(Instance *c, const char *function, void **state);
Status set_state(Instance *c, const char *function, const void *state);
Status free_state(Instance *c, const char *function, void **state);
Status serialized_size(Instance *c, const char *function, const void *state, size_t *size);
Status serialize_state(Instance *c, const char *function, const char *size_function, const void *state,
                       unsigned char serialized[], size_t size);
Status deserialize_state(Instance *c, const char *function, const unsigned char serialized[], size_t size,
                         void **state);

/* "<function> is not supported by <model>", an error (a NULL instance is only refused). */
Status unsupported(Instance *c, const char *function);
/* BlockSlave.non_finite_input and discard: STATUS_DISCARD, logged naming the first non-finite
 * input, its value and the time; STATUS_OK when every input is finite. */
Status discard_non_finite_input(Instance *c, double time);

/* The slot in Instance.reals of the Real variable `name`, or -1. */
int real_slot(const char *name);

/* A message of the instance to the host's logger, printf-formatted. */
void log_instance(const Instance *c, Status status, const char *format, ...) __attribute__((format(printf, 3, 4)));
/* "<instance>: <message>" as a warning. */
void warn(Instance *c, const char *format, ...) __attribute__((format(printf, 2, 3)));

/* model.check_value: why `value` of parameter `name` is outside [lower, upper] (or (lower, upper]
 * when !lower_inclusive), as a new text naming the component, or NULL. */
char *value_refusal(const Instance *c, const char *name, double value, double lower, double upper,
                    int lower_inclusive, const char *unit);

/* -- what each block defines --------------------------------------------------------------- */
extern const size_t block_data_size;
/* The outputs from the current parameters and inputs, before step mode; NULL or why not (new text). */
char *block_initial_outputs(Instance *c);
/* Checks the parameters and sets the block up for step mode; NULL or why not (new text). */
char *block_start(Instance *c);
/* A direct-feedthrough block's outputs from its inputs (never called for the others). */
void block_refresh_outputs(Instance *c);
/* One communication step: STATUS_OK, STATUS_DISCARD with the reason logged (nothing changed), or
 * STATUS_ERROR with *why (a new text) saying why the step cannot be taken (nothing changed). */
Status block_do_step(Instance *c, double time, double step, char **why);

#endif
