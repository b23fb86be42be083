/* A minimal FMI 3.0 co-simulation host for bench_instructions.py: the Gauss-Seidel loop of
 * tests/native_host/host.c (FMUs in the listed order; an input whose source comes earlier is set
 * before the FMU's outputs are read, any other input just before the steps), over Float64
 * arrays, each read or set whole in one call per connection of arrays.
 *
 * usage: fmi3_host CONFIG STEPS H
 * CONFIG lines, fields separated by tabs:
 *   fmu NAME BINARY RESOURCE-PATH INSTANTIATION-TOKEN
 *   param NAME VR N V1 ... VN   (Float64 values set before Initialization Mode)
 *   connect FROM VR TO VR N     (an array of N Float64 values)
 *   record NAME VR N
 * Prints the recorded values after the last step ("end ..."), 17 significant digits. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#define MAX_FMUS 8
#define MAX_ITEMS 256
#define MAX_VALUES 64

typedef struct {
    char name[64], resources[4096], token[128];
    fmi3Instance instance;
    fmi3InstantiateCoSimulationTYPE *instantiate;
    fmi3EnterInitializationModeTYPE *enter;
    fmi3ExitInitializationModeTYPE *exit_init;
    fmi3SetFloat64TYPE *set_float64;
    fmi3GetFloat64TYPE *get_float64;
    fmi3DoStepTYPE *do_step;
    fmi3TerminateTYPE *terminate;
    fmi3FreeInstanceTYPE *free_instance;
} Fmu;

typedef struct { int from, from_vr, to, to_vr, n; double values[MAX_VALUES]; } Link;
typedef struct { int fmu, vr, n; double values[MAX_VALUES]; } Item;

static Fmu fmus[MAX_FMUS];
static Link links[MAX_ITEMS];
static Item params[MAX_ITEMS], records[MAX_ITEMS];
static int n_fmus, n_links, n_params, n_records;

static void log_message(fmi3InstanceEnvironment environment, fmi3Status status, fmi3String category,
                        fmi3String message) {
    (void)environment;
    fprintf(stderr, "[%d %s] %s\n", (int)status, category, message);
}

static void check(fmi3Status status, const char *what, const Fmu *fmu) {
    if (status > fmi3Warning) {
        fprintf(stderr, "%s of %s returned status %d\n", what, fmu->name, (int)status);
        exit(5);
    }
}

static int find(const char *name) {
    for (int i = 0; i < n_fmus; ++i)
        if (strcmp(fmus[i].name, name) == 0) return i;
    fprintf(stderr, "unknown FMU %s\n", name);
    exit(2);
}

#define LOAD(field, symbol) \
    if (!(fmu->field = (void *)dlsym(library, #symbol))) { fprintf(stderr, "missing %s\n", #symbol); exit(3); }

static void load(const char *name, const char *binary, const char *resources, const char *token) {
    Fmu *fmu = &fmus[n_fmus++];
    snprintf(fmu->name, sizeof fmu->name, "%.63s", name);
    snprintf(fmu->resources, sizeof fmu->resources, "%s", resources);
    snprintf(fmu->token, sizeof fmu->token, "%s", token);
    void *library = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "dlopen: %s\n", dlerror()); exit(3); }
    LOAD(instantiate, fmi3InstantiateCoSimulation)
    LOAD(enter, fmi3EnterInitializationMode)
    LOAD(exit_init, fmi3ExitInitializationMode)
    LOAD(set_float64, fmi3SetFloat64)
    LOAD(get_float64, fmi3GetFloat64)
    LOAD(do_step, fmi3DoStep)
    LOAD(terminate, fmi3Terminate)
    LOAD(free_instance, fmi3FreeInstance)
}

static void get(int fmu, int vr, int n, double *values) {
    fmi3ValueReference ref = (fmi3ValueReference)vr;
    check(fmus[fmu].get_float64(fmus[fmu].instance, &ref, 1, values, (size_t)n), "fmi3GetFloat64", &fmus[fmu]);
}

static void set(int fmu, int vr, int n, const double *values) {
    fmi3ValueReference ref = (fmi3ValueReference)vr;
    check(fmus[fmu].set_float64(fmus[fmu].instance, &ref, 1, values, (size_t)n), "fmi3SetFloat64", &fmus[fmu]);
}

static void exchange(void) {
    for (int i = 0; i < n_fmus; ++i) {
        for (int l = 0; l < n_links; ++l)
            if (links[l].to == i && links[l].from < i) set(i, links[l].to_vr, links[l].n, links[l].values);
        for (int l = 0; l < n_links; ++l)
            if (links[l].from == i) get(i, links[l].from_vr, links[l].n, links[l].values);
    }
    for (int l = 0; l < n_links; ++l)
        if (links[l].from >= links[l].to) set(links[l].to, links[l].to_vr, links[l].n, links[l].values);
}

static int count(const char *text) {
    int n = atoi(text);
    if (n < 1 || n > MAX_VALUES) { fprintf(stderr, "bad value count %s\n", text); exit(2); }
    return n;
}

int main(int argc, char **argv) {
    if (argc != 4) { fprintf(stderr, "usage: fmi3_host CONFIG STEPS H\n"); return 2; }
    int steps = atoi(argv[2]);
    double h = atof(argv[3]);
    FILE *config = fopen(argv[1], "r");
    if (!config) { perror(argv[1]); return 2; }
    char line[16384];
    while (fgets(line, sizeof line, config)) {
        char *field[MAX_VALUES + 8] = {0}, *save = NULL;
        int n = 0;
        line[strcspn(line, "\r\n")] = '\0';
        for (char *f = strtok_r(line, "\t", &save); f && n < MAX_VALUES + 8; f = strtok_r(NULL, "\t", &save))
            field[n++] = f;
        if (n == 5 && strcmp(field[0], "fmu") == 0) {
            load(field[1], field[2], field[3], field[4]);
        } else if (n >= 5 && strcmp(field[0], "param") == 0 && n == 4 + count(field[3])) {
            Item *item = &params[n_params++];
            *item = (Item){find(field[1]), atoi(field[2]), count(field[3]), {0}};
            for (int v = 0; v < item->n; ++v) item->values[v] = atof(field[4 + v]);
        } else if (n == 6 && strcmp(field[0], "connect") == 0) {
            links[n_links++] = (Link){find(field[1]), atoi(field[2]), find(field[3]), atoi(field[4]), count(field[5]),
                                      {0}};
        } else if (n == 4 && strcmp(field[0], "record") == 0) {
            records[n_records++] = (Item){find(field[1]), atoi(field[2]), count(field[3]), {0}};
        } else if (n > 0) {
            fprintf(stderr, "bad configuration line: %s\n", field[0]);
            return 2;
        }
    }
    fclose(config);

    for (int i = 0; i < n_fmus; ++i) {
        Fmu *fmu = &fmus[i];
        fmu->instance = fmu->instantiate(fmu->name, fmu->token, fmu->resources, fmi3False, fmi3False, fmi3False,
                                         fmi3False, NULL, 0, NULL, log_message, NULL);
        if (!fmu->instance) { fprintf(stderr, "fmi3InstantiateCoSimulation of %s failed\n", fmu->name); return 4; }
    }
    for (int p = 0; p < n_params; ++p) set(params[p].fmu, params[p].vr, params[p].n, params[p].values);
    for (int i = 0; i < n_fmus; ++i)
        check(fmus[i].enter(fmus[i].instance, fmi3False, 0.0, 0.0, fmi3False, 0.0), "fmi3EnterInitializationMode",
              &fmus[i]);
    exchange();
    for (int i = 0; i < n_fmus; ++i) check(fmus[i].exit_init(fmus[i].instance), "fmi3ExitInitializationMode", &fmus[i]);

    for (int k = 0; k <= steps; ++k) {
        double t = k * h;
        exchange();
        if (k == steps) break;
        for (int i = 0; i < n_fmus; ++i) {
            fmi3Boolean event, terminate, early;
            fmi3Float64 reached;
            check(fmus[i].do_step(fmus[i].instance, t, h, fmi3True, &event, &terminate, &early, &reached), "fmi3DoStep",
                  &fmus[i]);
        }
    }
    printf("end");
    for (int r = 0; r < n_records; ++r) {
        get(records[r].fmu, records[r].vr, records[r].n, records[r].values);
        for (int v = 0; v < records[r].n; ++v) printf(" %.17g", records[r].values[v]);
    }
    printf("\n");
    for (int i = 0; i < n_fmus; ++i) {
        check(fmus[i].terminate(fmus[i].instance), "fmi3Terminate", &fmus[i]);
        fmus[i].free_instance(fmus[i].instance);
    }
    return 0;
}
