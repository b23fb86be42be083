/* The Python-free blocks' core (native.c): one implementation of the block interface
 * (block.h) for every Python-free block, keeping its variables, the rules on setting them and
 * its complete state; the block's file (plant.c, controller.c, planner.c) computes, through the
 * functions at the end. */
#ifndef PHANTOM_NATIVE_H
#define PHANTOM_NATIVE_H

#include <stddef.h>

#include "block.h"

typedef enum { CAUSALITY_PARAMETER, CAUSALITY_INPUT, CAUSALITY_OUTPUT, CAUSALITY_LOCAL } Causality;

/* One scalar variable (an FMI 2.0 variable, an element of an FMI 3.0 array); its value
 * reference is its index in block_variables. */
typedef struct {
    const char *name;
    Kind kind;
    Causality causality;
    int fixed;      /* a fixed parameter: settable only before initialization ends */
    int slot;       /* its place in Instance.reals (Real) or Instance.integers (Integer, Boolean) */
    double minimum, maximum, start;
} Variable;

/* The block's variables (variables.c, written by the build from the Python FMU). */
extern const Variable block_variables[];
extern const size_t block_variable_count, block_real_count, block_integer_count;
extern const int block_direct_feedthrough; /* every output depends on every input at once */
/* The slots of the Real inputs, in value-reference order, ended by -1: what a step checks is finite. */
extern const int block_real_input_slots[];

/* A Python-free block's instance: the Block of block.h. */
typedef struct Block Instance;

struct Block {
    char *name;
    BlockHost host;
    const char *exit_initialization; /* the shell's name of the call that leaves initialization */
    const char *error_state;         /* the shell's name of the state an error leaves */
    double start_time;      /* of the experiment */
    int step_mode;          /* initialization ended: block_start ran */
    int outputs_stale;      /* an input or parameter changed since the outputs were computed */
    int model_exchange;     /* the host integrates the continuous states: every read computes first */
    double time;            /* the host's time, as it last set it (model exchange) */
    double non_finite_seen; /* 0 while the Reals set since the step last looked are finite, else NaN */
    double *reals;
    int *integers;          /* Integer and Boolean variables */
    void *block;            /* block_data_size bytes of plain data (no pointers): saved with the state */
    int *value_slots;       /* BlockValues' readable slots, then its input slots */
    BlockValues values;     /* over this instance's fields */
};

/* What a block whose continuous states a host integrates defines beside the functions below
 * (the block file's `continuous_hooks`, named by variables.c); a NULL hook: nothing to do. */
typedef struct {
    /* At an event at c->time (and at the start): the discrete variables, the warnings; when the
     * next time event is. NULL, or why not (a new text). */
    char *(*at_event)(Instance *c, int *next_event_defined, double *next_event_time);
    /* The host accepted its step up to c->time: what the block warns of. */
    void (*accepted_step)(Instance *c);
    /* Along seed[slot] of the states and inputs, tangent[slot] of every Real the block computes
     * from them (the states', their derivatives', the outputs'), slots of Instance.reals; NULL
     * when the block provides no directional derivatives. */
    void (*tangent)(Instance *c, const double seed[], double tangent[]);
} ContinuousHooks;

/* variables.c: the block's hooks, or NULL for a block that is stepped only; the Real slots of its
 * BLOCK_STATE_COUNT (variables.h) continuous states and of their derivatives, in the model
 * description's order. */
extern const ContinuousHooks *const block_hooks;
extern const int block_state_slots[], block_derivative_slots[];

/* -- for the blocks' files (native.c) ------------------------------------------------------ */

/* BlockSlave.non_finite_input and discard: STATUS_DISCARD, logged naming the first non-finite
 * input, its value and the time; STATUS_OK when every input is finite (looked at only when a
 * set since the last look brought a non-finite value, or the state was restored). */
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
/* A direct-feedthrough block's outputs from its inputs; in model exchange every block's outputs
 * and state derivatives from its time, states and inputs (never called otherwise). */
void block_refresh_outputs(Instance *c);
/* One communication step: STATUS_OK, STATUS_DISCARD with the reason logged (nothing changed), or
 * STATUS_ERROR with *why (a new text) saying why the step cannot be taken (nothing changed). */
Status block_do_step(Instance *c, double time, double step, char **why);

#endif
