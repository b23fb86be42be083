/* The block interface: what an FMU's computation offers the FMI shell it is linked with
 * (fmi2/fmi2_shell.c or fmi3/fmi3_shell.c), in no FMI version's terms. The shell owns the state
 * machine, the instance name, logging, the time rules, the GUID check and the FMU-state
 * record; a block keeps its variables and computes. Implemented by blocks/native.c (the
 * Python-free blocks) and python_bridge/python_block.c (a Python slave); a new block means
 * writing these functions, nothing of FMI.
 *
 * Every call that can fail returns STATUS_OK, or STATUS_ERROR with *why filled in: nothing was
 * done, and the shell logs the reason and puts its instance in its error state (FMI 3.0: Terminated). */
#ifndef PHANTOM_BLOCK_H
#define PHANTOM_BLOCK_H

#include <stddef.h>

/* The statuses FMI 2.0 and 3.0 share, with their values. */
typedef enum { STATUS_OK = 0, STATUS_WARNING = 1, STATUS_DISCARD = 2, STATUS_ERROR = 3 } Status;

/* The kinds of scalar value the interface carries (and a block's variables have). */
typedef enum { KIND_REAL, KIND_INTEGER, KIND_BOOLEAN } Kind;

/* Why a call was not done: a new text (NULL meaning out of memory), and whether the block's own
 * code failed (a Python exception: "<function> failed: <text>") rather than refused the call. */
typedef struct {
    char *text;
    int failed;
} Reason;

/* The host's memory and logger, as the shell hands them to its block. `allocate` is calloc's
 * contract (zeroed), `release` free's; both are safe to call from any thread. */
typedef struct {
    void *(*allocate)(void *context, size_t count, size_t size);
    void (*release)(void *context, void *pointer);
    void (*log)(void *context, Status status, const char *text); /* a message to the host */
    void *context;
} BlockHost;

typedef struct {
    const char *instance_name;
    const char *resource_location; /* as the host gave it (a file URI), or NULL */
    int visible;
    const char *exit_initialization; /* the shell's name of the call ending initialization, for messages */
    const char *error_state;         /* the shell's name of the state an error leaves, for messages */
    BlockHost host;
    int model_exchange; /* the host integrates the continuous states (block_continuous); else block_step */
} BlockSetup;

typedef struct Block Block;

/* The model's name (the instance's when the host gives none) and the build's GUID, which the
 * shell checks at instantiation. */
extern const char block_model[], fmu_guid[];

/* A new block at its start values; NULL with *why filled in when it cannot be made. */
Block *block_new(const BlockSetup *setup, Reason *why);
void block_free(Block *b);
/* Back to the start values, as new. */
Status block_reset(Block *b, Reason *why);
Status block_setup_experiment(Block *b, double start_time, int stop_time_defined, double stop_time,
                              int tolerance_defined, double tolerance, Reason *why);
Status block_enter_initialization(Block *b, Reason *why);
/* Checks the parameters and enters step mode. */
Status block_exit_initialization(Block *b, Reason *why);
Status block_terminate(Block *b, Reason *why);

/* Values by (FMI 2.0-style scalar) value reference, one call per vector: a set checks every
 * value before it sets any. Booleans are ints (0 or 1). */
Status block_get_reals(Block *b, const unsigned vr[], size_t n, double values[], Reason *why);
Status block_get_integers(Block *b, const unsigned vr[], size_t n, int values[], Reason *why);
Status block_get_booleans(Block *b, const unsigned vr[], size_t n, int values[], Reason *why);
/* The texts stay valid until the next call of the block. */
Status block_get_strings(Block *b, const unsigned vr[], size_t n, const char *values[], Reason *why);
Status block_set_reals(Block *b, const unsigned vr[], size_t n, const double values[], Reason *why);
Status block_set_integers(Block *b, const unsigned vr[], size_t n, const int values[], Reason *why);
Status block_set_booleans(Block *b, const unsigned vr[], size_t n, const int values[], Reason *why);
Status block_set_strings(Block *b, const unsigned vr[], size_t n, const char *const values[], Reason *why);

/* A simulation's calls carry a value or a few: the loops over them go one value at a time
 * (unrolled, a call of one value paid for the set-up of four). */
#define ONE_AT_A_TIME _Pragma("GCC unroll 1")

/* The usual get and set of one Real (an FMI 2.0 host's call per connection) or of one array (an
 * FMI 3.0 host's), done by the shell without calling the block but to compute stale outputs: for
 * each value reference below `count`, the slot in `reals` a get may copy while
 * block_outputs_ready (or once block_outputs_current), and the slot of a Real input a set may
 * write with block_set_inputs; -1, and every other call, goes to the block. The pointers stay
 * valid until block_free. A block without such values (the Python bridge) gives count 0. */
typedef struct {
    size_t count;
    const int *readable_slots, *input_slots;
    double *reals;
    const int *step_mode;   /* initialization ended */
    int direct_feedthrough; /* its outputs follow what is set within the instant (Model Exchange: always) */
    int *outputs_stale;     /* an input or parameter changed since the outputs were computed */
    double *non_finite_seen; /* 0 while the Reals set since the step last looked are finite, else NaN */
    Block *block;
    void (*refresh_outputs)(Block *b); /* the outputs computed from the inputs: no longer stale */
} BlockValues;

void block_values(Block *b, BlockValues *values);

/* Whether the outputs are to be computed again before a get in step mode. */
static inline int block_outputs_stale(const BlockValues *v) { return v->direct_feedthrough && *v->outputs_stale; }

/* Whether a get needs nothing computed first. */
static inline int block_outputs_ready(const BlockValues *v) { return *v->step_mode && !block_outputs_stale(v); }

/* Stale outputs computed again (of use in step mode, and before it after the block's initial outputs). */
static inline void block_refresh_stale(const BlockValues *v) {
    if (block_outputs_stale(v)) v->refresh_outputs(v->block);
}

/* Whether a get may copy the outputs (initialization ended), after computing them if stale. */
static inline int block_outputs_current(const BlockValues *v) {
    if (!*v->step_mode) return 0;
    block_refresh_stale(v);
    return 1;
}

/* A set of n Reals into `slots` (the block's own sets of Reals go through it too): the outputs to
 * compute again, a non-finite value noted for the next step to discard. */
static inline void block_set_inputs(const BlockValues *v, const int slots[], size_t n, const double values[]) {
    ONE_AT_A_TIME
    for (size_t i = 0; i < n; ++i) {
        v->reals[slots[i]] = values[i];
        *v->outputs_stale = 1;
        *v->non_finite_seen += values[i] - values[i]; /* x - x: 0 for a finite x, NaN for an infinity or a NaN */
    }
}

/* One communication step from `time` over `step` (the shell checked both): STATUS_OK,
 * STATUS_DISCARD with the reason logged and nothing changed, or STATUS_ERROR. */
Status block_step(Block *b, double time, double step, Reason *why);

/* The block's complete state as a byte blob of *size bytes, allocated with the host's memory
 * (the shell releases it), and the block put back in one; the shell seals and checks it. */
Status block_save(Block *b, unsigned char **blob, size_t *size, Reason *why);
Status block_restore(Block *b, const unsigned char blob[], size_t size, Reason *why);

/* -- a block whose continuous states the host integrates with its own solver -------------- */

/* What such a block offers, after block_exit_initialization of a block made with model_exchange
 * set. The state and derivative vectors have state_count elements, in the order the model
 * description lists the states; the indicators event_indicator_count. */
typedef struct {
    size_t state_count, event_indicator_count;
    /* The independent variable, the time of everything computed next. */
    Status (*set_time)(Block *b, double time, Reason *why);
    Status (*get_states)(Block *b, double x[], Reason *why);
    /* Refuses a non-finite element, naming it. */
    Status (*set_states)(Block *b, const double x[], Reason *why);
    /* STATUS_DISCARD (logged) when they cannot be computed here, as for a non-finite input. */
    Status (*get_derivatives)(Block *b, double dx[], Reason *why);
    Status (*get_nominals)(Block *b, double nominal[], Reason *why);
    Status (*get_event_indicators)(Block *b, double z[], Reason *why);
    /* At an event (and after initialization): the discrete variables updated; *next_event_defined
     * and *next_event_time say when the next time event is. */
    Status (*update_discrete_states)(Block *b, int *next_event_defined, double *next_event_time, Reason *why);
    /* The host accepted its step up to the time set last. */
    Status (*completed_integrator_step)(Block *b, Reason *why);
    /* sensitivity[i] = sum_j d unknowns[i] / d knowns[j] seed[j], by value reference: the unknowns
     * derivatives or outputs, the knowns states or inputs. NULL: not provided. */
    Status (*directional_derivative)(Block *b, const unsigned unknowns[], size_t n_unknowns, const unsigned knowns[],
                                     size_t n_knowns, const double seed[], double sensitivity[], Reason *why);
} BlockContinuous;

/* The block's continuous-time interface, or NULL when it is stepped only (block_step). */
const BlockContinuous *block_continuous(void);

#endif
