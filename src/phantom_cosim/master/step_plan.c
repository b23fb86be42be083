/* The master's per-step FMI calls in one native call: the exchange at a communication point
 * (outputs into the signal vector, unchanged inputs from it), the doSteps to the next, and a
 * run of many grid steps with every point recorded into the caller's rows.
 *
 * phantom_cosim.step_plan builds the actions from the Exchange's own plan and compiles this
 * file into the user's cache; the Python exchange stays the one that handles transformations,
 * mappings, held overrides and timing. Every argument is checked there: nothing here
 * allocates or fails except through an FMU's status. */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>

/* FMI 2.0's calls, and FMI 3.0's with nValues (arrays) */
typedef int (*RealCall)(void *component, const unsigned *vrs, size_t n, double *values);
typedef int (*IntegerCall)(void *component, const unsigned *vrs, size_t n, int *values);
typedef int (*DoStepCall)(void *component, double t, double h, int no_prior_state);
typedef int (*Float64Call)(void *component, const unsigned *vrs, size_t n, double *values, size_t n_values);
typedef int (*Int32Call)(void *component, const unsigned *vrs, size_t n, int *values, size_t n_values);
typedef int (*BooleanCall)(void *component, const unsigned *vrs, size_t n, bool *values, size_t n_values);
typedef int (*DoStep3Call)(void *component, double t, double h, bool no_prior_state, bool *event_handling_needed,
                           bool *terminate, bool *early_return, double *last_successful_time);

enum { READ_REAL, READ_INTEGER, WRITE_REAL, READ_BOOLEAN };

typedef struct {
    int op;
    void *function;
    void *component;
    const unsigned *vrs;
    size_t n;
    size_t column;  /* first column of the values in the signal vector */
    void *buffer;   /* READ_INTEGER, READ_BOOLEAN: the FMU's values, before they become doubles */
    size_t n_values;  /* FMI 3.0: the values of the n arrays; 0 for an FMI 2.0 call */
} Action;

#define EXPORT __attribute__((visibility("default")))

/* fmi2Status and fmi3Status values above this are failures. */
#define FMI2_WARNING 1
/* The status reported for an FMI 3.0 doStep that asks to terminate the simulation. */
#define TERMINATE_REQUESTED (-2)

static int call_real(const Action *a, double *values) {
    if (a->n_values == 0)
        return ((RealCall)a->function)(a->component, a->vrs, a->n, values);
    return ((Float64Call)a->function)(a->component, a->vrs, a->n, values, a->n_values);
}

/* Runs the actions in order. Returns -1 when all succeeded; otherwise the index of the action
 * that failed, with *status its fmi2Status, or -1 and *position the element when a value to be
 * set was not finite (nothing is set then). */
EXPORT int phantom_run_actions(const Action *actions, int count, double *signals, int *status, int *position) {
    for (int i = 0; i < count; ++i) {
        const Action *a = &actions[i];
        double *values = signals + a->column;
        size_t count = a->n_values ? a->n_values : a->n;
        int result;
        if (a->op == WRITE_REAL) {
            for (size_t k = 0; k < count; ++k) {
                if (!isfinite(values[k])) {
                    *status = -1;
                    *position = (int)k;
                    return i;
                }
            }
            result = call_real(a, values);
        } else if (a->op == READ_REAL) {
            result = call_real(a, values);
        } else if (a->op == READ_INTEGER) {
            int *integers = a->buffer;
            result = a->n_values == 0 ? ((IntegerCall)a->function)(a->component, a->vrs, a->n, integers)
                                      : ((Int32Call)a->function)(a->component, a->vrs, a->n, integers, a->n_values);
            if (result <= FMI2_WARNING)
                for (size_t k = 0; k < count; ++k) values[k] = (double)integers[k];
        } else {
            const bool *booleans = a->buffer;
            result = ((BooleanCall)a->function)(a->component, a->vrs, a->n, a->buffer, a->n_values);
            if (result <= FMI2_WARNING)
                for (size_t k = 0; k < count; ++k) values[k] = booleans[k] ? 1.0 : 0.0;
        }
        if (result > FMI2_WARNING) {
            *status = result;
            return i;
        }
    }
    return -1;
}

/* doStep of every component from t over h, in order (fmi3[i]: FMI 3.0's); -1, or the index
 * of the one that failed with *status its status, or TERMINATE_REQUESTED. */
EXPORT int phantom_do_steps(void *const *functions, void *const *components, const int *fmi3, int count, double t,
                            double h, int *status) {
    for (int i = 0; i < count; ++i) {
        int result;
        if (fmi3[i]) {
            bool event_handling_needed = false, terminate = false, early_return = false;
            double last_successful_time = t;
            result = ((DoStep3Call)functions[i])(components[i], t, h, true, &event_handling_needed, &terminate,
                                                 &early_return, &last_successful_time);
            if (result <= FMI2_WARNING && terminate)
                result = TERMINATE_REQUESTED;
        } else {
            result = ((DoStepCall)functions[i])(components[i], t, h, 1);
        }
        if (result > FMI2_WARNING || result == TERMINATE_REQUESTED) {
            *status = result;
            return i;
        }
    }
    return -1;
}

enum { GRID_COMPLETE, GRID_STEP_FAILED, GRID_EXCHANGE_FAILED };

/* `n` steps along the grid t_k = start + k h from k = first (the current point), each followed
 * by the exchange at its end and that point recorded as a row of `rows` ([t, signals...],
 * width + 1 values). The times are computed as the Python master computes them (same
 * operations, no contraction), so they carry the same bits. Returns the points recorded; when
 * one fails, *phase says which call (the step from the last recorded point, or the exchange
 * at the next point, whose time is then reached), and *failed, *status, *position are those
 * of phantom_do_steps or phantom_run_actions. */
EXPORT long phantom_run_grid(const Action *actions, int count, void *const *functions, void *const *components,
                             const int *fmi3, int n_components, double start, double step, long first, long n,
                             double *signals, size_t width, double *rows, int *phase, int *failed, int *status,
                             int *position) {
    *phase = GRID_COMPLETE;
    for (long k = 0; k < n; ++k) {
        double t = start + step * (double)(first + k);
        double next = start + step * (double)(first + k + 1);
        int index = phantom_do_steps(functions, components, fmi3, n_components, t, next - t, status);
        if (index >= 0) {
            *phase = GRID_STEP_FAILED;
            *failed = index;
            return k;
        }
        index = phantom_run_actions(actions, count, signals, status, position);
        if (index >= 0) {
            *phase = GRID_EXCHANGE_FAILED;
            *failed = index;
            return k;
        }
        double *row = rows + (size_t)k * (width + 1);
        row[0] = next;
        for (size_t i = 0; i < width; ++i) row[i + 1] = signals[i];
    }
    return n;
}
