/* The block of FMU CartesianPid (fmus/controller/cartesian_pid.py, the Python FMU it stands
 * beside): the PID force and tau = J^T F [+ N(q)] follow the inputs within the instant; the
 * integral advances in doStep by the error held over the step, or is a continuous state that
 * the host integrates (model exchange). The integral is the variable integral[1..3] (a local
 * the Python FMU keeps to itself). */
#include <math.h>
#include <string.h>

#include "native.h"
#include "arm.h"
#include "text.h"
#include "variables.h"

typedef struct {
    PhantomArm arm;
} Controller;

const size_t block_data_size = sizeof(Controller);

#define V(name) (c->reals + R_##name)

char *block_initial_outputs(Instance *c) {
    Controller *controller = c->block;
    char *why = arm_from_parameters(c, &controller->arm);
    if (why != NULL) return why;
    memset(V(integral), 0, 3 * sizeof(double)); /* a new law, as the Python FMU's */
    c->outputs_stale = 1;
    return NULL;
}

char *block_start(Instance *c) { return block_initial_outputs(c); }

void block_refresh_outputs(Instance *c) {
    Controller *controller = c->block;
    phantom_pid_outputs(&controller->arm, c->integers[I_gravity_compensation], V(q), V(qd), V(p), V(p_ref), V(v_ref),
                        V(Kp), V(Ki), V(Kd), V(integral), V(F), V(tau));
    if (c->model_exchange) phantom_integral_rate(V(p_ref), V(p), V(der_integral));
}

/* A step whose integral is not finite (finite errors held long enough overflow) is refused, the
 * integral kept: as BlockSlave.refuse_non_finite_state in the Python FMU. */
Status block_do_step(Instance *c, double time, double step, char **why) {
    if (discard_non_finite_input(c, time) != STATUS_OK) return STATUS_DISCARD;
    double integral[3];
    memcpy(integral, V(integral), sizeof integral);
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
    memcpy(V(integral), integral, sizeof integral);
    return STATUS_OK;
}

/* Model exchange: no event of its own, nothing to warn of, no directional derivatives. */
const ContinuousHooks continuous_hooks = {NULL, NULL, NULL};
