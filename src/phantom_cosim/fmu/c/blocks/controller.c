/* The block of FMU CartesianPid (fmus/controller/cartesian_pid.py, the Python FMU it stands
 * beside): the PID force and tau = J^T F [+ N(q)] follow the inputs within the instant; the
 * integral advances in doStep by the error held over the step. */
#include <string.h>

#include "arm.h"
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

Status block_do_step(Instance *c, double time, double step, char **why) {
    (void)why; /* never refused */
    Controller *controller = c->block;
    if (discard_non_finite_input(c, time) != STATUS_OK) return STATUS_DISCARD;
    phantom_advance_integral(controller->integral, V(p_ref), V(p), step);
    return STATUS_OK;
}
