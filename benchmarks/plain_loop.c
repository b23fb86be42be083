/* The default loop of the three FMUs as one plain C program: the functions the Python-free FMUs
 * generate (phantom_equations.c of their sources/) called as plant.c, controller.c and planner.c
 * call them, the planner inline, no FMI layer. Built and run by bench_instructions.py.
 *
 * usage: plain_loop PARAMETERS STEPS REPEATS
 *   PARAMETERS: lines "COMPONENT NAME VALUE" (plant, controller, planner; the FMI 2.0 variable
 *     names: l1, Kp[2], waypoints[3,1], saturate_torque ...), every parameter of the task
 *   runs the loop of STEPS macro steps of 1 ms REPEATS times from the start; prints the final q
 *   (17 digits) and the seconds spent in the loops (CLOCK_MONOTONIC). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "phantom_equations.h"

#define STEP 1e-3

typedef struct {
    PhantomArm plant_arm, controller_arm;
    double Kp[3], Ki[3], Kd[3];
    int gravity_compensation, saturate_torque, n_waypoints;
    double max_substep, q_start[3], qd_start[3], tau_max[3], speed;
    double waypoints[PHANTOM_WAYPOINT_CAPACITY][3];
    /* planner.c's path: switch times and each segment's velocity */
    double switch_times[PHANTOM_WAYPOINT_CAPACITY], velocities[PHANTOM_WAYPOINT_CAPACITY - 1][3];
} Task;

static int set_arm(PhantomArm *arm, const char *name, double value) {
    for (size_t i = 0; i < PHANTOM_PARAMETER_COUNT; ++i)
        if (strcmp(PHANTOM_PARAMETERS[i].name, name) == 0) {
            *(double *)((char *)arm + PHANTOM_PARAMETERS[i].offset) = value;
            return 1;
        }
    return 0;
}

/* name "v[i]" -> i - 1 into *index if the name starts with vector "v". */
static int element(const char *name, const char *vector, int *index) {
    size_t n = strlen(vector);
    return strncmp(name, vector, n) == 0 && name[n] == '[' && sscanf(name + n, "[%d]", index) == 1 && --*index >= 0
           && *index < 3;
}

static int set_parameter(Task *task, const char *component, const char *name, double value) {
    int i, row, column;
    if (strcmp(component, "plant") == 0) {
        if (set_arm(&task->plant_arm, name, value)) return 1;
        if (strcmp(name, "max_substep") == 0) return task->max_substep = value, 1;
        if (strcmp(name, "saturate_torque") == 0) return task->saturate_torque = value != 0.0, 1;
        if (element(name, "q_start", &i)) return task->q_start[i] = value, 1;
        if (element(name, "qd_start", &i)) return task->qd_start[i] = value, 1;
        if (element(name, "tau_max", &i)) return task->tau_max[i] = value, 1;
        /* the joint limits only warn: they change no value */
        return strncmp(name, "q_min", 5) == 0 || strncmp(name, "q_max", 5) == 0 || strncmp(name, "q3_minus_q2", 11) == 0;
    }
    if (strcmp(component, "controller") == 0) {
        if (set_arm(&task->controller_arm, name, value)) return 1;
        if (strcmp(name, "gravity_compensation") == 0) return task->gravity_compensation = value != 0.0, 1;
        if (element(name, "Kp", &i)) return task->Kp[i] = value, 1;
        if (element(name, "Ki", &i)) return task->Ki[i] = value, 1;
        if (element(name, "Kd", &i)) return task->Kd[i] = value, 1;
        return 0;
    }
    if (strcmp(component, "planner") == 0) {
        if (strcmp(name, "n_waypoints") == 0) return task->n_waypoints = (int)value, 1;
        if (strcmp(name, "speed") == 0) return task->speed = value, 1;
        if (sscanf(name, "waypoints[%d,%d]", &row, &column) == 2 && row >= 1 && row <= PHANTOM_WAYPOINT_CAPACITY
            && column >= 1 && column <= 3)
            return task->waypoints[row - 1][column - 1] = value, 1;
    }
    return 0;
}

static void read_task(const char *path, Task *task) {
    memset(task, 0, sizeof *task);
    phantom_arm_defaults(&task->plant_arm);
    phantom_arm_defaults(&task->controller_arm);
    FILE *file = fopen(path, "r");
    if (!file) { perror(path); exit(2); }
    char component[64], name[64];
    double value;
    while (fscanf(file, "%63s %63s %lf", component, name, &value) == 3)
        if (!set_parameter(task, component, name, value)) {
            fprintf(stderr, "%s: unknown parameter %s.%s\n", path, component, name);
            exit(2);
        }
    fclose(file);
    phantom_arm_derive(&task->plant_arm);
    phantom_arm_derive(&task->controller_arm);
    task->switch_times[0] = 0.0;
    for (int i = 0; i + 1 < task->n_waypoints; ++i) {
        double length, duration;
        phantom_segment_motion(task->waypoints[i], task->waypoints[i + 1], task->speed, &length, &duration,
                               task->velocities[i]);
        task->switch_times[i + 1] = task->switch_times[i] + duration;
    }
}

/* planner.c's sample (snapped, bisect), the reference at t into p_ref, v_ref. */
static void sample(const Task *task, double t, double p_ref[3], double v_ref[3]) {
    int n = task->n_waypoints - 1, count = n + 1, i = 0;
    while (i < count && task->switch_times[i] < t) ++i;
    double tolerance = PHANTOM_SWITCH_TIME_TOLERANCE * fmax(1.0, fabs(t));
    for (int j = i - 1; j <= i; ++j)
        if (j >= 0 && j < count && fabs(t - task->switch_times[j]) <= tolerance) { t = task->switch_times[j]; break; }
    if (n == 0 || t >= task->switch_times[n]) {
        memcpy(p_ref, task->waypoints[n], 3 * sizeof(double));
        memset(v_ref, 0, 3 * sizeof(double));
        return;
    }
    if (t < 0.0) {
        memcpy(p_ref, task->waypoints[0], 3 * sizeof(double));
        memset(v_ref, 0, 3 * sizeof(double));
        return;
    }
    int segment = 0;
    while (segment + 1 <= n && task->switch_times[segment + 1] <= t) ++segment;
    phantom_position_on_segment(task->waypoints[segment], task->velocities[segment], t - task->switch_times[segment],
                                p_ref);
    memcpy(v_ref, task->velocities[segment], 3 * sizeof(double));
}

/* STEPS macro steps from the start as the three FMUs take them in the Gauss-Seidel order planner,
 * plant, controller: the controller's outputs from the inputs at t, then every FMU steps from t.
 * Not inlined: callgrind counts from its entry (--toggle-collect=run_steps). */
__attribute__((noinline)) void run_steps(const Task *task, long steps, double q_out[3]) {
    double state[6] = {task->q_start[0], task->q_start[1], task->q_start[2],
                       task->qd_start[0], task->qd_start[1], task->qd_start[2]};
    double p[3], p_ref[3], v_ref[3], integral[3] = {0.0, 0.0, 0.0}, F[3], tau[3];
    phantom_fkine(&task->plant_arm, state, p);
    sample(task, 0.0, p_ref, v_ref);
    /* plant.c's substeps_allowed */
    double ratio = STEP / task->max_substep * (1.0 - PHANTOM_SUBSTEP_SLACK);
    long substeps = ratio > 1.0 ? (long)ceil(ratio) : 1;
    double dt = STEP / (double)substeps;
    for (long k = 0; k < steps; ++k) {
        double t = (double)k * STEP;
        phantom_pid_outputs(&task->controller_arm, task->gravity_compensation, state, state + 3, p, p_ref, v_ref,
                            task->Kp, task->Ki, task->Kd, integral, F, tau);
        for (int i = 0; i < 3; ++i)
            if (task->saturate_torque) tau[i] = fmin(fmax(tau[i], -task->tau_max[i]), task->tau_max[i]);
        phantom_advance_integral(integral, p_ref, p, STEP);
        sample(task, t + STEP, p_ref, v_ref);
        for (long i = 0; i < substeps; ++i) phantom_rk4_substep(&task->plant_arm, state, tau, dt);
        phantom_fkine(&task->plant_arm, state, p);
    }
    memcpy(q_out, state, 3 * sizeof(double));
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: plain_loop PARAMETERS STEPS REPEATS\n");
        return 2;
    }
    Task task;
    read_task(argv[1], &task);
    long steps = atol(argv[2]), repeats = atol(argv[3]);
    double q[3] = {0.0, 0.0, 0.0};
    struct timespec start, end;
    clock_gettime(CLOCK_MONOTONIC, &start);
    for (long r = 0; r < repeats; ++r) run_steps(&task, steps, q);
    clock_gettime(CLOCK_MONOTONIC, &end);
    printf("q %.17g %.17g %.17g\n", q[0], q[1], q[2]);
    printf("seconds %.9f\n", (double)(end.tv_sec - start.tv_sec) + 1e-9 * (double)(end.tv_nsec - start.tv_nsec));
    return 0;
}
