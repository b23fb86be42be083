/* A native FMI 2.0 co-simulation host (not a Python process) for the PhantomPlant FMU:
 * loads the binary, steps it under a constant torque and prints the joint angles.
 * usage: host <binary.so> <resources-uri> <guid> <steps> <h> <vr q1> <vr q2> <vr q3> <vr tau1> */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void *Component;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*release)(void *);
    void (*step_finished)(void *, int);
    void *environment;
} Callbacks;

static void log_message(void *env, const char *name, int status, const char *category, const char *text, ...) {
    (void)env; (void)category;
    fprintf(stderr, "[%s status %d] %s\n", name, status, text);
}

typedef Component (*InstantiateFn)(const char *, int, const char *, const char *, const Callbacks *, int, int);
typedef int (*SetupFn)(Component, int, double, double, int, double);
typedef int (*ModeFn)(Component);
typedef int (*SetRealFn)(Component, const unsigned *, size_t, const double *);
typedef int (*GetRealFn)(Component, const unsigned *, size_t, double *);
typedef int (*DoStepFn)(Component, double, double, int);
typedef void (*FreeFn)(Component);

#define LOAD(type, name) type name = (type)dlsym(library, #name); if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

int main(int argc, char **argv) {
    if (argc != 10) { fprintf(stderr, "usage: see the comment in host.c\n"); return 2; }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 3; }
    LOAD(InstantiateFn, fmi2Instantiate)
    LOAD(SetupFn, fmi2SetupExperiment)
    LOAD(ModeFn, fmi2EnterInitializationMode)
    LOAD(ModeFn, fmi2ExitInitializationMode)
    LOAD(SetRealFn, fmi2SetReal)
    LOAD(GetRealFn, fmi2GetReal)
    LOAD(DoStepFn, fmi2DoStep)
    LOAD(ModeFn, fmi2Terminate)
    LOAD(FreeFn, fmi2FreeInstance)
    Callbacks callbacks = {log_message, calloc, free, NULL, NULL};
    Component c = fmi2Instantiate("plant", 1, argv[3], argv[2], &callbacks, 0, 1);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 4; }
    if (fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0) || fmi2EnterInitializationMode(c) || fmi2ExitInitializationMode(c)) return 5;
    int steps = atoi(argv[4]);
    double h = atof(argv[5]);
    unsigned q_refs[3] = {(unsigned)atoi(argv[6]), (unsigned)atoi(argv[7]), (unsigned)atoi(argv[8])};
    unsigned tau_ref = (unsigned)atoi(argv[9]);
    double tau = 0.01, q[3];
    for (int k = 0; k < steps; ++k) {
        if (fmi2SetReal(c, &tau_ref, 1, &tau) || fmi2DoStep(c, k * h, h, 1)) { fprintf(stderr, "step %d failed\n", k); return 6; }
    }
    if (fmi2GetReal(c, q_refs, 3, q)) return 7;
    printf("%.17g %.17g %.17g\n", q[0], q[1], q[2]);
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    return 0;
}
