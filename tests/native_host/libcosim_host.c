/* libcosim, the Open Simulation Platform's C++ co-simulation library, running the .ssp as it is
 * in a native process (no Python): loads its C API (libcosimc) with dlopen, runs the system at
 * a fixed step, prints the time and one FMU's tip position after every step, then destroys the
 * execution (which frees the FMU instances) or leaves it to the process exit.
 *
 * usage: libcosim_host LIBCOSIMC SSP STEP_NS STEPS SLAVE VR1 VR2 VR3 destroy|keep
 * The declarations follow libcosimc's C API as libcosimpy binds it. */
#include <dlfcn.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct { char name[1024]; int index; } SlaveInfo;
typedef void Execution;
typedef void Observer;

static void *library;

static void *symbol(const char *name) {
    void *address = dlsym(library, name);
    if (address == NULL) {
        fprintf(stderr, "libcosimc has no %s\n", name);
        exit(3);
    }
    return address;
}

int main(int argc, char **argv) {
    if (argc != 10) {
        fprintf(stderr, "usage: libcosim_host LIBCOSIMC SSP STEP_NS STEPS SLAVE VR1 VR2 VR3 destroy|keep\n");
        return 2;
    }
    if ((library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL)) == NULL) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 3;
    }
    void (*set_log_level)(int) = symbol("cosim_log_set_output_level");
    Execution *(*create)(const char *, bool, int64_t, int64_t) = symbol("cosim_ssp_fixed_step_execution_create");
    Observer *(*last_value_observer)(void) = symbol("cosim_last_value_observer_create");
    int (*add_observer)(Execution *, Observer *) = symbol("cosim_execution_add_observer");
    int (*slave_count)(Execution *) = symbol("cosim_execution_get_num_slaves");
    int (*slave_infos)(Execution *, SlaveInfo *, size_t) = symbol("cosim_execution_get_slave_infos");
    int (*step)(Execution *, int64_t) = symbol("cosim_execution_step");
    int (*get_real)(Observer *, int, const uint32_t *, size_t, double *) = symbol("cosim_observer_slave_get_real");
    int (*destroy)(Execution *) = symbol("cosim_execution_destroy");
    int (*destroy_observer)(Observer *) = symbol("cosim_observer_destroy");
    const char *(*last_error)(void) = symbol("cosim_last_error_message");

    set_log_level(4); /* errors only */
    int64_t step_ns = atoll(argv[3]);
    int steps = atoi(argv[4]);
    Execution *execution = create(argv[2], false, 0, step_ns);
    if (execution == NULL) {
        fprintf(stderr, "cosim_ssp_fixed_step_execution_create: %s\n", last_error());
        return 4;
    }
    Observer *observer = last_value_observer();
    if (add_observer(execution, observer) != 0) {
        fprintf(stderr, "cosim_execution_add_observer: %s\n", last_error());
        return 5;
    }
    int n = slave_count(execution), slave = -1;
    SlaveInfo *infos = calloc((size_t)n, sizeof *infos);
    slave_infos(execution, infos, (size_t)n);
    for (int i = 0; i < n; ++i)
        if (strcmp(infos[i].name, argv[5]) == 0) slave = infos[i].index;
    free(infos);
    if (slave < 0) {
        fprintf(stderr, "no slave %s\n", argv[5]);
        return 5;
    }
    uint32_t refs[3] = {(uint32_t)atol(argv[6]), (uint32_t)atol(argv[7]), (uint32_t)atol(argv[8])};
    for (int k = 1; k <= steps; ++k) {
        double tip[3];
        if (step(execution, 1) != 0 || get_real(observer, slave, refs, 3, tip) != 0) {
            fprintf(stderr, "step %d: %s\n", k, last_error());
            return 6;
        }
        printf("%.17g %.17g %.17g %.17g\n", k * (step_ns * 1e-9), tip[0], tip[1], tip[2]);
    }
    if (strcmp(argv[9], "destroy") == 0) {
        destroy(execution);
        destroy_observer(observer);
    }
    return 0;
}
