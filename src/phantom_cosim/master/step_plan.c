/* The master's per-step FMI calls in one native call: the exchange at a communication point
 * (outputs into the signal vector, unchanged inputs from it) and the doSteps to the next.
 *
 * phantom_cosim.step_plan builds the actions from the Exchange's own plan and compiles this
 * file into the user's cache; the Python exchange stays the one that handles transformations,
 * mappings, held overrides and timing. Every argument is checked there: nothing here
 * allocates or fails except through an FMU's status. */
#include <math.h>
#include <stddef.h>

typedef int (*RealCall)(void *component, const unsigned *vrs, size_t n, double *values);
typedef int (*IntegerCall)(void *component, const unsigned *vrs, size_t n, int *values);
typedef int (*DoStepCall)(void *component, double t, double h, int no_prior_state);

enum { READ_REAL, READ_INTEGER, WRITE_REAL };

typedef struct {
    int op;
    void *function;
    void *component;
    const unsigned *vrs;
    size_t n;
    size_t column;  /* first column of the values in the signal vector */
    int *integers;  /* READ_INTEGER: the FMU's values, before they become doubles */
} Action;

#define EXPORT __attribute__((visibility("default")))

/* fmi2Status values above this are failures. */
#define FMI2_WARNING 1

/* Runs the actions in order. Returns -1 when all succeeded; otherwise the index of the action
 * that failed, with *status its fmi2Status, or -1 and *position the element when a value to be
 * set was not finite (nothing is set then). */
EXPORT int phantom_run_actions(const Action *actions, int count, double *signals, int *status, int *position) {
    for (int i = 0; i < count; ++i) {
        const Action *a = &actions[i];
        double *values = signals + a->column;
        int result;
        if (a->op == WRITE_REAL) {
            for (size_t k = 0; k < a->n; ++k) {
                if (!isfinite(values[k])) {
                    *status = -1;
                    *position = (int)k;
                    return i;
                }
            }
            result = ((RealCall)a->function)(a->component, a->vrs, a->n, values);
        } else if (a->op == READ_REAL) {
            result = ((RealCall)a->function)(a->component, a->vrs, a->n, values);
        } else {
            result = ((IntegerCall)a->function)(a->component, a->vrs, a->n, a->integers);
            if (result <= FMI2_WARNING)
                for (size_t k = 0; k < a->n; ++k) values[k] = (double)a->integers[k];
        }
        if (result > FMI2_WARNING) {
            *status = result;
            return i;
        }
    }
    return -1;
}

/* doStep of every component from t over h, in order; -1, or the index of the one that failed
 * with *status its fmi2Status. */
EXPORT int phantom_do_steps(void *const *functions, void *const *components, int count, double t, double h,
                     int *status) {
    for (int i = 0; i < count; ++i) {
        int result = ((DoStepCall)functions[i])(components[i], t, h, 1);
        if (result > FMI2_WARNING) {
            *status = result;
            return i;
        }
    }
    return -1;
}
