/* One instance of a Python-free FMU: the FMI 2.0 layer (fmi2_native.c, the same for every block)
 * keeps the variables and the state machine; the block's file (plant.c, controller.c,
 * planner.c) computes, through the functions at the end. */
#ifndef PHANTOM_NATIVE_H
#define PHANTOM_NATIVE_H

#include <stddef.h>

#include "fmi2Functions.h"
#include "fmi_states.h"

typedef enum { KIND_REAL, KIND_INTEGER, KIND_BOOLEAN } Kind;
typedef enum { CAUSALITY_PARAMETER, CAUSALITY_INPUT, CAUSALITY_OUTPUT } Causality;

/* One variable of the model description; value reference = its index in block_variables. */
typedef struct {
    const char *name;
    Kind kind;
    Causality causality;
    int fixed;      /* a fixed parameter: settable only before fmi2ExitInitializationMode */
    int slot;       /* its place in Instance.reals (Real) or Instance.integers (Integer, Boolean) */
    double minimum, maximum, start;
} Variable;

/* The block's variables (<block>_variables.c, written by the build from the Python FMU). */
extern const Variable block_variables[];
extern const size_t block_variable_count, block_real_count, block_integer_count;
extern const char block_model[], fmu_guid[];
extern const int block_direct_feedthrough; /* every output depends on every input at once */

typedef struct {
    char *name;
    fmi2CallbackFunctions callbacks;
    int logging_on;
    Phase phase;
    double start_time;      /* of fmi2SetupExperiment */
    double time;            /* the communication point the next doStep starts from */
    fmi2Status last_step;   /* what the last doStep returned */
    int step_mode;          /* fmi2ExitInitializationMode succeeded: block_start ran */
    int outputs_stale;      /* an input or parameter changed since the outputs were computed */
    double *reals;
    int *integers;          /* Integer and Boolean variables */
    void *block;            /* block_data_size bytes of plain data (no pointers): saved with the state */
} Instance;

/* The slot in Instance.reals of the Real variable `name`, or -1. */
int real_slot(const char *name);

/* A message of the instance to the host's logger, printf-formatted. */
void log_instance(Instance *c, fmi2Status status, const char *format, ...) __attribute__((format(printf, 3, 4)));
/* "<instance>: <message>" as fmi2Warning. */
void warn(Instance *c, const char *format, ...) __attribute__((format(printf, 2, 3)));

/* model.check_value: why `value` of parameter `name` is outside [lower, upper] (or (lower, upper]
 * when !lower_inclusive), as a new text naming the component, or NULL. */
char *value_refusal(const Instance *c, const char *name, double value, double lower, double upper,
                    int lower_inclusive, const char *unit);
/* BlockSlave.non_finite_input: "name = value" of the first non-finite input, new text, or NULL. */
char *non_finite_input(const Instance *c);

/* -- what each block defines --------------------------------------------------------------- */
extern const size_t block_data_size;
/* The outputs from the current parameters and inputs, before step mode; NULL or why not (new text). */
char *block_initial_outputs(Instance *c);
/* Checks the parameters and sets the block up for step mode; NULL or why not (new text). */
char *block_start(Instance *c);
/* A direct-feedthrough block's outputs from its inputs (never called for the others). */
void block_refresh_outputs(Instance *c);
/* One communication step: fmi2OK, or fmi2Discard with the reason logged (nothing changed). */
fmi2Status block_do_step(Instance *c, double time, double step);

#endif
