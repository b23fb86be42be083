/* The block of FMU CartesianPid (fmus/controller/cartesian_pid.py, the Python FMU it stands
 * beside): the PID force and tau = J^T F [+ N(q)] follow the inputs within the instant; the
 * integral advances in doStep by the error held over the step. */
#include <math.h>
#include <string.h>

#include "native.h"
#include "arm.h"
#include "text.h"
#include "variables.h"

typedef struct {
    PhantomArm arm;
    double integral[3];
} Controller;

const size_t block_data_size = sizeof(Controller);

#define V(name) (c->reals + R_##name)

char *block_initial_outputs(Instance *c) {
    Controller *controller = c->block;
    char *why = arm_from_parameters(c, &controller->arm);
    if (why != NULL) return why;
    memset(controller->integral, 0, sizeof controller->integral); /* a new law, as the Python FMU's */
    c->outputs_stale = 1;
    return NULL;
}

char *block_start(Instance *c) { return block_initial_outputs(c); }

void block_refresh_outputs(Instance *c) {
    Controller *controller = c->block;
    phantom_pid_outputs(&controller->arm, c->integers[I_gravity_compensation], V(q), V(qd), V(p), V(p_ref), V(v_ref),
                        V(Kp), V(Ki), V(Kd), controller->integral, V(F), V(tau));
}

/* A step whose integral is not finite (finite errors held long enough overflow) is refused, the
 * integral kept: as BlockSlave.refuse_non_finite_state in the Python FMU. */
Status block_do_step(Instance *c, double time, double step, char **why) {
    Controller *controller = c->block;
    if (discard_non_finite_input(c, time) != STATUS_OK) return STATUS_DISCARD;
    double integral[3];
    memcpy(integral, controller->integral, sizeof integral);
    phantom_advance_integral(integral, V(p_ref), V(p), step);
    /* x - x is 0 for a finite x, NaN for an infinity or a NaN */
    double probe = (integral[0] - integral[0]) + (integral[1] - integral[1]) + (integral[2] - integral[2]);
    for (int i = 0; probe != 0.0 && i < 3; ++i)
        if (!isfinite(integral[i])) {
            char number[FLOAT_TEXT];
            *why = text_format("the step from t = %.6g s over %g s makes integral[%d] = %s, not a finite number: the "
                               "integral keeps its value at t = %.6g s and the FMU is now in %s", time, step, i + 1,
                               float_repr(integral[i], number), time, c->error_state);
            return STATUS_ERROR;
        }
    memcpy(controller->integral, integral, sizeof integral);
    return STATUS_OK;
}
