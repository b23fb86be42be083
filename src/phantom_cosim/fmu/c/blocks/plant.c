/* The block of FMU PhantomPlant (fmus/plant/phantom_plant.py, the Python FMU it stands beside):
 * the arm integrated over each communication step under the torque held over it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "native.h"
#include "arm.h"
#include "text.h"
#include "variables.h"

typedef struct {
    PhantomArm arm;
    int outside_joint_limits; /* warned once per excursion */
    int over_torque[3];
} Plant;

const size_t block_data_size = sizeof(Plant);

#define V(name) (c->reals + R_##name)

static void continuous_outputs(Instance *c);

char *block_initial_outputs(Instance *c) {
    memcpy(V(q), V(q_start), 3 * sizeof(double));
    memcpy(V(qd), V(qd_start), 3 * sizeof(double));
    /* As the Python FMU: the tip from l1 and l2 before the other parameters are checked. */
    PhantomArm arm;
    phantom_arm_defaults(&arm);
    arm.l1 = *V(l1);
    arm.l2 = *V(l2);
    phantom_fkine(&arm, V(q), V(p));
    if (c->model_exchange) { /* the state derivatives are initial unknowns too */
        char *why = arm_from_parameters(c, &((Plant *)c->block)->arm);
        if (why != NULL) return why;
        continuous_outputs(c);
    }
    return NULL;
}

/* JointLimits.violation: why q breaks a limit (new text), or NULL. */
static char *joint_limit_violation(Instance *c) {
    const double *q = V(q), *q_min = V(q_min), *q_max = V(q_max);
    for (int i = 0; i < 3; ++i)
        if (!(q_min[i] <= q[i] && q[i] <= q_max[i]))
            return text_format("joint q[%d] = %.4f rad is outside its limits [%g, %g] rad", i + 1, q[i], q_min[i],
                               q_max[i]);
    double coupling = q[2] - q[1];
    if (!(*V(q3_minus_q2_min) <= coupling && coupling <= *V(q3_minus_q2_max)))
        return text_format("parallelogram angle q[3] - q[2] = %.4f rad is outside [%g, %g] rad", coupling,
                           *V(q3_minus_q2_min), *V(q3_minus_q2_max));
    return NULL;
}

/* Whether q keeps every limit joint_limit_violation checks (the step's usual case: no text made). */
static int within_joint_limits(Instance *c) {
    const double *q = V(q), *q_min = V(q_min), *q_max = V(q_max);
    double coupling = q[2] - q[1];
    return q_min[0] <= q[0] && q[0] <= q_max[0] && q_min[1] <= q[1] && q[1] <= q_max[1] && q_min[2] <= q[2] &&
           q[2] <= q_max[2] && *V(q3_minus_q2_min) <= coupling && coupling <= *V(q3_minus_q2_max);
}

static void check_joint_limits(Instance *c, double time) {
    Plant *plant = c->block;
    if (!plant->outside_joint_limits && within_joint_limits(c)) return;
    char *violation = joint_limit_violation(c);
    if (violation != NULL && !plant->outside_joint_limits)
        warn(c, "at t = %.6g s the arm leaves its joint limits: %s", time, violation);
    plant->outside_joint_limits = violation != NULL;
    free(violation);
}

/* PhantomRobot.check_positive_definite. */
static char *indefinite(const Instance *c, const PhantomArm *k) {
    /* Products compared, not subtracted: the same decision (IEEE subtraction is exact in sign) with
     * nothing a compiler could fuse into a multiply-add, as with the integer grid angles below. */
    if (!(k->M22 > 0.0 && k->M22 * k->M33 > k->E * k->E / 4))
        return text_format("%s: these parameters make the mass matrix indefinite: M22 = %.4g, M33 = %.4g, coupling "
                           "E/2 = %.4g kg.m2 (need M22 > 0 and M22 M33 > E^2/4)", c->name, k->M22, k->M33, k->E / 2);
    enum { GRID = 72 }; /* -180 to 175 degrees in steps of 5 */
    const double degree = 3.141592653589793 / 180.0;
    /* One angle grid serves q2 and q3: its sines and cosines once, not per point (a fresh instance's
     * initialization spent 0.23 ms in 20,736 sin/cos calls). */
    double angle[GRID], sine[GRID], cosine[GRID];
    for (int i = 0; i < GRID; ++i) {
        angle[i] = (double)(5 * i - 180) * degree;
        sine[i] = sin(angle[i]);
        cosine[i] = cos(angle[i]);
    }
    double worst = INFINITY, worst_q2 = 0.0, worst_q3 = 0.0;
    /* The Python grid is meshgrid(grid, grid) searched row by row: q3 outer, q2 inner. */
    for (int j = 0; j < GRID; ++j) {
        for (int i = 0; i < GRID; ++i) {
            double m11;
            phantom_m11(k, sine[i], cosine[i], sine[j], cosine[j], &m11);
            if (m11 < worst) worst = m11, worst_q2 = angle[i], worst_q3 = angle[j];
        }
    }
    if (worst <= 0.0)
        return text_format("%s: these parameters make the mass matrix indefinite: M11 = %.4g kg.m2 at q2 = %.3f, "
                           "q3 = %.3f rad", c->name, worst, worst_q2, worst_q3);
    return NULL;
}

char *block_start(Instance *c) {
    Plant *plant = c->block;
    char *why = arm_from_parameters(c, &plant->arm);
    if (why == NULL) why = value_refusal(c, "max_substep", *V(max_substep), PHANTOM_MIN_SUBSTEP, INFINITY, 1, "s");
    static const char *vectors[] = {"q_start", "qd_start", "q_min", "q_max"};
    const int vector_slots[] = {R_q_start, R_qd_start, R_q_min, R_q_max};
    for (int v = 0; why == NULL && v < 4; ++v) {
        for (int i = 0; why == NULL && i < 3; ++i) {
            char name[32];
            snprintf(name, sizeof name, "%s[%d]", vectors[v], i + 1);
            why = value_refusal(c, name, c->reals[vector_slots[v] + i], -INFINITY, INFINITY, 1, "");
        }
    }
    for (int i = 0; why == NULL && i < 3; ++i) {
        char name[32];
        snprintf(name, sizeof name, "tau_max[%d]", i + 1);
        why = value_refusal(c, name, V(tau_max)[i], 0.0, INFINITY, 0, "N.m");
        snprintf(name, sizeof name, "q_max[%d]", i + 1);
        if (why == NULL) why = value_refusal(c, name, V(q_max)[i], V(q_min)[i], INFINITY, 0, "rad");
    }
    if (why == NULL)
        why = value_refusal(c, "q3_minus_q2_max", *V(q3_minus_q2_max), *V(q3_minus_q2_min), INFINITY, 0, "rad");
    if (why != NULL) return why;
    why = indefinite(c, &plant->arm);
    if (why != NULL) return why;
    block_initial_outputs(c);
    check_joint_limits(c, 0.0);
    return NULL;
}


/* "the step ... needs ... sub-steps" when step / max_substep passes PHANTOM_MAX_SUBSTEPS (as
 * integrator.substep_count's TooManySubsteps), or NULL; *count the sub-steps. */
/* The RK4 sub-steps of a step into *count (1 when it is refused), and whether it may take them:
 * a refusal says why in *why (NULL only if the message could not be allocated). */
static int substeps_allowed(const Instance *c, double step, long *count, char **why) {
    double max_substep = *V(max_substep), ratio = step / max_substep * (1.0 - PHANTOM_SUBSTEP_SLACK);
    *count = 1;
    if (ratio > PHANTOM_MAX_SUBSTEPS) {
        *why = text_format("the step h = %g s needs %.3g RK4 sub-steps of at most max_substep = %g s, more than the "
                           "%d one step may take: take steps of at most %g s or a longer max_substep", step, ratio,
                           max_substep, PHANTOM_MAX_SUBSTEPS, PHANTOM_MAX_SUBSTEPS * max_substep);
        return 0;
    }
    if (ratio > 1.0) *count = (long)ceil(ratio);
    return 1;
}

/* Whether the integrated (q, qd) is finite (as BlockSlave.refuse_non_finite_state); if not, *why says
 * which element is not ("q[2] = nan ..."): the step is refused and the state at its start kept. */
static int finite_state(const Instance *c, const double state[6], double time, double step, char **why) {
    double probe = 0.0; /* x - x is 0 for a finite x, NaN for an infinity or a NaN */
    for (int i = 0; i < 6; ++i) probe += state[i] - state[i];
    if (probe == 0.0) return 1;
    char number[FLOAT_TEXT];
    for (int i = 0; i < 6; ++i)
        if (!isfinite(state[i])) {
            *why = text_format("the step from t = %.6g s over %g s makes %s[%d] = %s, not a finite number: q and qd "
                               "keep their values at t = %.6g s and the FMU is now in %s", time, step,
                               i < 3 ? "q" : "qd", i % 3 + 1, float_repr(state[i], number), time, c->error_state);
            return 0;
        }
    return 1;
}

/* Warns of each torque that passes its limit at `time` (once per excursion). */
static void check_torques(Instance *c, double time) {
    Plant *plant = c->block;
    for (int i = 0; i < 3; ++i) {
        double value = V(tau)[i], limit = V(tau_max)[i];
        int over = fabs(value) > limit;
        if (over && !plant->over_torque[i])
            warn(c, "torque tau[%d] = %.4g N.m at t = %.6g s exceeds the actuator limit %.4g N.m%s", i + 1, value, time,
                 limit, c->integers[I_saturate_torque] ? " (clipped)" : "");
        plant->over_torque[i] = over;
    }
}

/* Whether the joint gets tau[i] clipped to +-tau_max[i] (saturate_torque, and over the limit). */
static int clipped(const Instance *c, int i) {
    return c->integers[I_saturate_torque] && fabs(V(tau)[i]) > V(tau_max)[i];
}

/* The torque the joints get. */
static void applied_torques(const Instance *c, double tau[3]) {
    for (int i = 0; i < 3; ++i) {
        double value = V(tau)[i], limit = V(tau_max)[i];
        tau[i] = c->integers[I_saturate_torque] ? fmin(fmax(value, -limit), limit) : value;
    }
}

Status block_do_step(Instance *c, double time, double step, char **why) {
    Plant *plant = c->block;
    if (discard_non_finite_input(c, time) != STATUS_OK) return STATUS_DISCARD;
    double tau[3];
    check_torques(c, time);
    applied_torques(c, tau);
    /* integrate_held_torque's loop. */
    long n;
    if (!substeps_allowed(c, step, &n, why)) return STATUS_ERROR;
    double dt = step / (double)n;
    double state[6] = {V(q)[0], V(q)[1], V(q)[2], V(qd)[0], V(qd)[1], V(qd)[2]};
    for (long i = 0; i < n; ++i) phantom_rk4_substep(&plant->arm, state, tau, dt);
    if (!finite_state(c, state, time, step, why)) return STATUS_ERROR;
    memcpy(V(q), state, 3 * sizeof(double));
    memcpy(V(qd), state + 3, 3 * sizeof(double));
    phantom_fkine(&plant->arm, V(q), V(p));
    check_joint_limits(c, time + step);
    return STATUS_OK;
}

/* -- model exchange: the host integrates (q, qd) ------------------------------------------- */

/* The tip and d(qd)/dt from the states and the applied torque. */
static void continuous_outputs(Instance *c) {
    Plant *plant = c->block;
    double state[6], tau[3], derivative[6];
    memcpy(state, V(q), 3 * sizeof(double));
    memcpy(state + 3, V(qd), 3 * sizeof(double));
    applied_torques(c, tau);
    phantom_state_derivatives(&plant->arm, state, tau, derivative);
    memcpy(V(der_qd), derivative + 3, 3 * sizeof(double));
    phantom_fkine(&plant->arm, V(q), V(p));
}

void block_refresh_outputs(Instance *c) { continuous_outputs(c); }

/* The warnings of a step: the torque and joint limits at the host's time. */
static void check_limits(Instance *c) {
    check_torques(c, c->time);
    check_joint_limits(c, c->time);
}

static char *at_event(Instance *c, int *next_event_defined, double *next_event_time) {
    (void)next_event_defined, (void)next_event_time; /* no time events */
    check_limits(c);
    return NULL;
}

/* A clipped torque does not move with its input. */
static void tangent(Instance *c, const double seed[], double tangent[]) {
    Plant *plant = c->block;
    double state[6], dstate[6], tau[3], dtau[3], dderivative[6];
    memcpy(state, V(q), 3 * sizeof(double));
    memcpy(state + 3, V(qd), 3 * sizeof(double));
    memcpy(dstate, seed + R_q, 3 * sizeof(double));
    memcpy(dstate + 3, seed + R_qd, 3 * sizeof(double));
    applied_torques(c, tau);
    for (int i = 0; i < 3; ++i) dtau[i] = clipped(c, i) ? 0.0 : seed[R_tau + i];
    memcpy(tangent + R_q, dstate, 3 * sizeof(double));
    memcpy(tangent + R_qd, dstate + 3, 3 * sizeof(double));
    phantom_state_tangents(&plant->arm, state, tau, dstate, dtau, dderivative, tangent + R_p);
    memcpy(tangent + R_der_qd, dderivative + 3, 3 * sizeof(double));
}

const ContinuousHooks continuous_hooks = {at_event, check_limits, tangent};
