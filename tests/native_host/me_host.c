/* A native FMI 2.0 Model Exchange host (not a Python process): loads one FMU with dlopen,
 * instantiates it for Model Exchange and integrates its continuous states with the classic
 * fixed-step RK4 over fmi2GetDerivatives, the Real inputs held, fmi2CompletedIntegratorStep after
 * each step. An FMU with time events (nextEventTime) or step events is refused: this host
 * integrates between events only.
 *
 * usage: me_host BINARY RESOURCE-URI GUID STATES STEPS H [VR=VALUE ...]
 *   STATES: the number of continuous states (the model description's <Derivatives>)
 *   VR=VALUE: a Real input set before Initialization Mode
 * Prints the states at each step's end ("t x1 x2 ..."), 17 significant digits. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX_STATES 16

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env, (void)category;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%d] %s: ", (int)status, name);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void *symbol(void *library, const char *name) {
    void *found = dlsym(library, name);
    if (found == NULL) {
        fprintf(stderr, "the FMU exports no %s\n", name);
        exit(2);
    }
    return found;
}

static void check(fmi2Status status, const char *what) {
    if (status > fmi2Warning) {
        fprintf(stderr, "%s returned %d\n", what, (int)status);
        exit(1);
    }
}

#define FUNCTION(name) name##TYPE *name = (name##TYPE *)symbol(library, #name)

int main(int argc, char **argv) {
    if (argc < 7) {
        fprintf(stderr, "usage: me_host BINARY RESOURCE-URI GUID STATES STEPS H [VR=VALUE ...]\n");
        return 2;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (library == NULL) {
        fprintf(stderr, "%s\n", dlerror());
        return 2;
    }
    FUNCTION(fmi2Instantiate);
    FUNCTION(fmi2FreeInstance);
    FUNCTION(fmi2SetupExperiment);
    FUNCTION(fmi2EnterInitializationMode);
    FUNCTION(fmi2ExitInitializationMode);
    FUNCTION(fmi2SetReal);
    FUNCTION(fmi2NewDiscreteStates);
    FUNCTION(fmi2EnterContinuousTimeMode);
    FUNCTION(fmi2SetTime);
    FUNCTION(fmi2SetContinuousStates);
    FUNCTION(fmi2GetContinuousStates);
    FUNCTION(fmi2GetDerivatives);
    FUNCTION(fmi2CompletedIntegratorStep);
    FUNCTION(fmi2Terminate);
    size_t n = (size_t)atoi(argv[4]);
    int steps = atoi(argv[5]);
    double h = atof(argv[6]);
    if (n > MAX_STATES) return 2;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("me_host", fmi2ModelExchange, argv[3], argv[2], &callbacks, fmi2False,
                                      fmi2False);
    if (c == NULL) return 1;
    check(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    for (int i = 7; i < argc; ++i) {
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[i], NULL, 10);
        fmi2Real value = atof(strchr(argv[i], '=') + 1);
        check(fmi2SetReal(c, &vr, 1, &value), "fmi2SetReal");
    }
    check(fmi2EnterInitializationMode(c), "fmi2EnterInitializationMode");
    check(fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode");
    fmi2EventInfo events = {fmi2True, fmi2False, fmi2False, fmi2False, fmi2False, 0.0};
    while (events.newDiscreteStatesNeeded) check(fmi2NewDiscreteStates(c, &events), "fmi2NewDiscreteStates");
    if (events.nextEventTimeDefined) {
        fprintf(stderr, "the FMU has a time event at t = %g s: this host integrates between events only\n",
                events.nextEventTime);
        return 1;
    }
    check(fmi2EnterContinuousTimeMode(c), "fmi2EnterContinuousTimeMode");
    double x[MAX_STATES], k[4][MAX_STATES], stage[MAX_STATES];
    check(fmi2GetContinuousStates(c, x, n), "fmi2GetContinuousStates");
    double t = 0.0;
    for (int step = 0; step < steps; ++step) {
        const double dt = h;
        /* integrator.rk4_substep's stages and sums, in its order. */
        double half = 0.5 * dt, sixth = dt / 6.0;
        const double offsets[4] = {0.0, half, half, dt};
        for (int s = 0; s < 4; ++s) {
            for (size_t i = 0; i < n; ++i) stage[i] = s == 0 ? x[i] : x[i] + offsets[s] * k[s - 1][i];
            check(fmi2SetTime(c, t + offsets[s]), "fmi2SetTime");
            check(fmi2SetContinuousStates(c, stage, n), "fmi2SetContinuousStates");
            check(fmi2GetDerivatives(c, k[s], n), "fmi2GetDerivatives");
        }
        for (size_t i = 0; i < n; ++i) x[i] = x[i] + sixth * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
        t = (step + 1) * h;
        check(fmi2SetTime(c, t), "fmi2SetTime");
        check(fmi2SetContinuousStates(c, x, n), "fmi2SetContinuousStates");
        fmi2Boolean enter_event_mode = fmi2False, terminate = fmi2False;
        check(fmi2CompletedIntegratorStep(c, fmi2True, &enter_event_mode, &terminate), "fmi2CompletedIntegratorStep");
        if (enter_event_mode || terminate) {
            fprintf(stderr, "at t = %g s the FMU asks for %s: this host integrates between events only\n", t,
                    terminate ? "the end" : "a step event");
            return 1;
        }
        printf("%.17g", t);
        for (size_t i = 0; i < n; ++i) printf(" %.17g", x[i]);
        printf("\n");
    }
    check(fmi2Terminate(c), "fmi2Terminate");
    fmi2FreeInstance(c);
    dlclose(library);
    return 0;
}
