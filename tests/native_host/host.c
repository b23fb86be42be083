/* A native FMI 2.0 co-simulation master (not a Python process): loads FMUs with dlopen and
 * steps them in a fixed-step Gauss-Seidel loop over Real connections, as the project's master
 * does: FMUs in the listed order; an input whose source comes earlier in the order is set
 * before the FMU's outputs are read, any other input just before the steps.
 *
 * usage: host CONFIG STEPS H TIME FREE
 *   TIME: "integer" (t = k h) or "accumulate" (t += h, as many Java and C++ masters do)
 *   FREE: "in-order", "reverse" (fmi2FreeInstance, then dlclose) or "never"
 * CONFIG lines, fields separated by tabs:
 *   fmu NAME BINARY RESOURCE-URI GUID
 *   param NAME VR VALUE      (a Real set before Initialization Mode)
 *   initparam NAME VR VALUE  (a Real set in Initialization Mode)
 *   connect FROM VR TO VR
 *   record NAME VR
 * In Initialization Mode it exchanges the outputs once, as libcosim does, and prints the
 * recorded values ("init ..."); then one row per communication point ("t ..."), all with
 * 17 significant digits. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define MAX_FMUS 8
#define MAX_ITEMS 256

typedef struct {
    char name[64];
    void *library;
    fmi2Component instance;
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
} Fmu;

typedef struct { int from, from_vr, to, to_vr; double value; } Link; /* value: last read */
typedef struct { int fmu, vr; double value; } Item;

static Fmu fmus[MAX_FMUS];
static int n_fmus;
static Link links[MAX_ITEMS];
static int n_links;
static Item records[MAX_ITEMS], params[MAX_ITEMS], init_params[MAX_ITEMS];
static int n_records, n_params, n_init_params;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s %s status %d] ", name, category, (int)status);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static int find(const char *name) {
    for (int i = 0; i < n_fmus; ++i)
        if (strcmp(fmus[i].name, name) == 0) return i;
    fprintf(stderr, "unknown FMU %s\n", name);
    exit(2);
}

#define LOAD(field, symbol) \
    if (!(fmu->field = (void *)dlsym(fmu->library, #symbol))) { fprintf(stderr, "missing %s\n", #symbol); exit(3); }

static void load(const char *name, const char *binary, const char *uri, const char *guid,
                 const fmi2CallbackFunctions *callbacks) {
    Fmu *fmu = &fmus[n_fmus++];
    snprintf(fmu->name, sizeof fmu->name, "%.63s", name);
    if (!(fmu->library = dlopen(binary, RTLD_NOW | RTLD_LOCAL))) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        exit(3);
    }
    LOAD(instantiate, fmi2Instantiate)
    LOAD(setup, fmi2SetupExperiment)
    LOAD(enter, fmi2EnterInitializationMode)
    LOAD(exit_init, fmi2ExitInitializationMode)
    LOAD(set_real, fmi2SetReal)
    LOAD(get_real, fmi2GetReal)
    LOAD(do_step, fmi2DoStep)
    LOAD(terminate, fmi2Terminate)
    LOAD(free_instance, fmi2FreeInstance)
    if (!(fmu->instance = fmu->instantiate(name, fmi2CoSimulation, guid, uri, callbacks, fmi2False, fmi2True))) {
        fprintf(stderr, "fmi2Instantiate of %s failed\n", name);
        exit(4);
    }
}

static void check(fmi2Status status, const char *what, const Fmu *fmu) {
    if (status > fmi2Warning) {
        fprintf(stderr, "%s of %s returned status %d\n", what, fmu->name, (int)status);
        exit(5);
    }
}

static void get(int fmu, int vr, double *value) {
    fmi2ValueReference ref = (fmi2ValueReference)vr;
    check(fmus[fmu].get_real(fmus[fmu].instance, &ref, 1, value), "fmi2GetReal", &fmus[fmu]);
}

static void set(int fmu, int vr, double value) {
    fmi2ValueReference ref = (fmi2ValueReference)vr;
    check(fmus[fmu].set_real(fmus[fmu].instance, &ref, 1, &value), "fmi2SetReal", &fmus[fmu]);
}

static void print_records(const char *label) {
    printf("%s", label);
    for (int r = 0; r < n_records; ++r) {
        get(records[r].fmu, records[r].vr, &records[r].value);
        printf(" %.17g", records[r].value);
    }
    printf("\n");
}

/* One Gauss-Seidel pass over the connections at the current communication point. */
static void exchange(void) {
    for (int i = 0; i < n_fmus; ++i) {
        for (int l = 0; l < n_links; ++l)
            if (links[l].to == i && links[l].from < i) set(i, links[l].to_vr, links[l].value);
        for (int l = 0; l < n_links; ++l)
            if (links[l].from == i) get(i, links[l].from_vr, &links[l].value);
    }
    for (int l = 0; l < n_links; ++l)
        if (links[l].from >= links[l].to) set(links[l].to, links[l].to_vr, links[l].value);
}

int main(int argc, char **argv) {
    if (argc != 6) {
        fprintf(stderr, "usage: host CONFIG STEPS H integer|accumulate in-order|reverse|never\n");
        return 2;
    }
    int steps = atoi(argv[2]);
    double h = atof(argv[3]);
    int accumulate = strcmp(argv[4], "accumulate") == 0;
    const char *free_order = argv[5];
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

    FILE *config = fopen(argv[1], "r");
    if (!config) { perror(argv[1]); return 2; }
    char line[8192];
    while (fgets(line, sizeof line, config)) {
        char *field[6] = {0}, *save = NULL;
        int n = 0;
        line[strcspn(line, "\r\n")] = '\0';
        for (char *f = strtok_r(line, "\t", &save); f && n < 6; f = strtok_r(NULL, "\t", &save)) field[n++] = f;
        if (n == 5 && strcmp(field[0], "fmu") == 0) {
            load(field[1], field[2], field[3], field[4], &callbacks);
        } else if (n == 4 && strcmp(field[0], "param") == 0) {
            params[n_params++] = (Item){find(field[1]), atoi(field[2]), atof(field[3])};
        } else if (n == 4 && strcmp(field[0], "initparam") == 0) {
            init_params[n_init_params++] = (Item){find(field[1]), atoi(field[2]), atof(field[3])};
        } else if (n == 5 && strcmp(field[0], "connect") == 0) {
            links[n_links++] = (Link){find(field[1]), atoi(field[2]), find(field[3]), atoi(field[4]), 0.0};
        } else if (n == 3 && strcmp(field[0], "record") == 0) {
            records[n_records++] = (Item){find(field[1]), atoi(field[2]), 0.0};
        } else if (n > 0) {
            fprintf(stderr, "bad configuration line: %s\n", field[0]);
            return 2;
        }
    }
    fclose(config);

    for (int i = 0; i < n_fmus; ++i) check(fmus[i].setup(fmus[i].instance, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                                           "fmi2SetupExperiment", &fmus[i]);
    for (int p = 0; p < n_params; ++p) set(params[p].fmu, params[p].vr, params[p].value);
    for (int i = 0; i < n_fmus; ++i) check(fmus[i].enter(fmus[i].instance), "fmi2EnterInitializationMode", &fmus[i]);
    for (int p = 0; p < n_init_params; ++p) set(init_params[p].fmu, init_params[p].vr, init_params[p].value);
    exchange();
    print_records("init");
    for (int i = 0; i < n_fmus; ++i) check(fmus[i].exit_init(fmus[i].instance), "fmi2ExitInitializationMode", &fmus[i]);

    double t = 0.0;
    for (int k = 0; k <= steps; ++k) {
        if (!accumulate) t = k * h;
        exchange();
        char label[64];
        snprintf(label, sizeof label, "%.17g", t);
        print_records(label);
        if (k == steps) break;
        for (int i = 0; i < n_fmus; ++i) check(fmus[i].do_step(fmus[i].instance, t, h, fmi2True), "fmi2DoStep", &fmus[i]);
        if (accumulate) t += h;
    }

    if (strcmp(free_order, "never") != 0) {
        int reverse = strcmp(free_order, "reverse") == 0;
        for (int j = 0; j < n_fmus; ++j) {
            Fmu *fmu = &fmus[reverse ? n_fmus - 1 - j : j];
            check(fmu->terminate(fmu->instance), "fmi2Terminate", fmu);
            fmu->free_instance(fmu->instance);
            dlclose(fmu->library);
        }
    }
    return 0;
}
