/* A native FMI 2.0 co-simulation master (not a Python process): loads FMUs with dlopen (or
 * LoadLibrary, built for Windows) and steps them in a fixed-step Gauss-Seidel loop over Real
 * connections, as the project's master does: FMUs in the listed order; an input whose source comes earlier in the order is set
 * before the FMU's outputs are read, any other input just before the steps.
 *
 * usage: host CONFIG STEPS H TIME FREE [threads]
 *   TIME: "integer" (t = k h) or "accumulate" (t += h, as many Java and C++ masters do)
 *   FREE: "in-order", "reverse" (fmi2FreeInstance, then dlclose) or "never"
 *   threads: every FMU instance gets a thread of its own; all are instantiated at the same
 *     moment (behind a barrier), and every later call of an instance runs on its thread, as
 *     threaded masters (libcosim, FMI4j hosts) do
 * CONFIG lines, fields separated by tabs:
 *   fmu NAME BINARY RESOURCE-URI GUID
 *   param NAME VR VALUE      (a Real set before Initialization Mode)
 *   initparam NAME VR VALUE  (a Real set in Initialization Mode)
 *   connect FROM VR TO VR
 *   record NAME VR
 * In Initialization Mode it exchanges the outputs once, as libcosim does, and prints the
 * recorded values ("init ..."); then one row per communication point ("t ..."), all with
 * 17 significant digits. */
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifdef _WIN32
/* Windows: the binaries are DLLs, their paths UTF-8 (binaries/win64/X.dll). */
#include <windows.h>
static void *dlopen_utf8(const char *path) {
    wchar_t wide[4096];
    return MultiByteToWideChar(CP_UTF8, 0, path, -1, wide, 4096) ? (void *)LoadLibraryW(wide) : NULL;
}
static const char *dlerror(void) {
    static char text[64];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
#define dlopen(path, flags) dlopen_utf8(path)
#define dlsym(library, name) ((void *)GetProcAddress((HMODULE)(library), name))
#define dlclose(library) FreeLibrary((HMODULE)(library))
#else
#include <dlfcn.h>
#endif

#define MAX_FMUS 8
#define MAX_ITEMS 256

/* One FMI call, run on its instance's thread (or on the main thread without threads). */
typedef enum { GET, SET, SETUP, ENTER, EXIT_INIT, DO_STEP, TERMINATE, FREE } Action;
typedef struct { Action action; int vr; double value, t, h; fmi2Status status; } Call;

typedef struct {
    pthread_t thread;
    pthread_mutex_t lock;
    pthread_cond_t changed;
    Call *call; /* the pending call, NULL when done */
} Worker;

typedef struct {
    char name[64];
    char uri[4096];
    char guid[128];
    void *library;
    fmi2Component instance;
    Worker worker;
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
static int threaded;
static pthread_barrier_t start_together, all_instantiated;
static fmi2CallbackFunctions callbacks;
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

static void load(const char *name, const char *binary, const char *uri, const char *guid) {
    Fmu *fmu = &fmus[n_fmus++];
    snprintf(fmu->name, sizeof fmu->name, "%.63s", name);
    snprintf(fmu->uri, sizeof fmu->uri, "%s", uri);
    snprintf(fmu->guid, sizeof fmu->guid, "%s", guid);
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
}

static void instantiate(Fmu *fmu) {
    fmu->instance = fmu->instantiate(fmu->name, fmi2CoSimulation, fmu->guid, fmu->uri, &callbacks, fmi2False, fmi2True);
    if (!fmu->instance) {
        fprintf(stderr, "fmi2Instantiate of %s failed\n", fmu->name);
        exit(4);
    }
}

static void perform(Fmu *fmu, Call *call) {
    fmi2ValueReference ref = (fmi2ValueReference)call->vr;
    switch (call->action) {
    case GET: call->status = fmu->get_real(fmu->instance, &ref, 1, &call->value); break;
    case SET: call->status = fmu->set_real(fmu->instance, &ref, 1, &call->value); break;
    case SETUP: call->status = fmu->setup(fmu->instance, fmi2False, 0.0, 0.0, fmi2False, 0.0); break;
    case ENTER: call->status = fmu->enter(fmu->instance); break;
    case EXIT_INIT: call->status = fmu->exit_init(fmu->instance); break;
    case DO_STEP: call->status = fmu->do_step(fmu->instance, call->t, call->h, fmi2True); break;
    case TERMINATE: call->status = fmu->terminate(fmu->instance); break;
    case FREE: fmu->free_instance(fmu->instance); call->status = fmi2OK; break;
    }
}

/* A worker: instantiates its FMU together with the others, then performs its calls. */
static void *work(void *argument) {
    Fmu *fmu = argument;
    pthread_barrier_wait(&start_together);
    instantiate(fmu);
    pthread_barrier_wait(&all_instantiated);
    pthread_mutex_lock(&fmu->worker.lock);
    for (;;) {
        while (fmu->worker.call == NULL) pthread_cond_wait(&fmu->worker.changed, &fmu->worker.lock);
        Call *call = fmu->worker.call;
        perform(fmu, call);
        fmu->worker.call = NULL;
        pthread_cond_broadcast(&fmu->worker.changed);
        if (call->action == FREE) break;
    }
    pthread_mutex_unlock(&fmu->worker.lock);
    return NULL;
}

static void start_workers(void) {
    pthread_barrier_init(&start_together, NULL, (unsigned)n_fmus);
    pthread_barrier_init(&all_instantiated, NULL, (unsigned)n_fmus + 1);
    for (int i = 0; i < n_fmus; ++i) {
        pthread_mutex_init(&fmus[i].worker.lock, NULL);
        pthread_cond_init(&fmus[i].worker.changed, NULL);
        pthread_create(&fmus[i].worker.thread, NULL, work, &fmus[i]);
    }
    pthread_barrier_wait(&all_instantiated);
}

/* Runs `call` on the FMU's own thread (threads) or here. */
static fmi2Status run(int index, Call call_value, double *value) {
    Fmu *fmu = &fmus[index];
    Call call = call_value;
    if (!threaded) {
        perform(fmu, &call);
    } else {
        pthread_mutex_lock(&fmu->worker.lock);
        fmu->worker.call = &call;
        pthread_cond_broadcast(&fmu->worker.changed);
        while (fmu->worker.call != NULL) pthread_cond_wait(&fmu->worker.changed, &fmu->worker.lock);
        pthread_mutex_unlock(&fmu->worker.lock);
        if (call.action == FREE) pthread_join(fmu->worker.thread, NULL);
    }
    if (value) *value = call.value;
    return call.status;
}

static void check(fmi2Status status, const char *what, const Fmu *fmu) {
    if (status > fmi2Warning) {
        fprintf(stderr, "%s of %s returned status %d\n", what, fmu->name, (int)status);
        exit(5);
    }
}

static void get(int fmu, int vr, double *value) {
    check(run(fmu, (Call){GET, vr, 0.0, 0.0, 0.0, fmi2OK}, value), "fmi2GetReal", &fmus[fmu]);
}

static void set(int fmu, int vr, double value) {
    check(run(fmu, (Call){SET, vr, value, 0.0, 0.0, fmi2OK}, NULL), "fmi2SetReal", &fmus[fmu]);
}

static void each(Action action, const char *what) {
    for (int i = 0; i < n_fmus; ++i) check(run(i, (Call){action, 0, 0.0, 0.0, 0.0, fmi2OK}, NULL), what, &fmus[i]);
}

/* The rows go to standard output, or to the file HOST_ROWS names (under wine, a Python started
 * in a process whose standard streams are redirected to files fails to start). */
static FILE *rows;

static void print_records(const char *label) {
    fprintf(rows, "%s", label);
    for (int r = 0; r < n_records; ++r) {
        get(records[r].fmu, records[r].vr, &records[r].value);
        fprintf(rows, " %.17g", records[r].value);
    }
    fprintf(rows, "\n");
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
    if (argc != 6 && !(argc == 7 && strcmp(argv[6], "threads") == 0)) {
        fprintf(stderr, "usage: host CONFIG STEPS H integer|accumulate in-order|reverse|never [threads]\n");
        return 2;
    }
    threaded = argc == 7;
    int steps = atoi(argv[2]);
    double h = atof(argv[3]);
    int accumulate = strcmp(argv[4], "accumulate") == 0;
    const char *free_order = argv[5];
    callbacks = (fmi2CallbackFunctions){logger, calloc, free, NULL, NULL};
    const char *rows_file = getenv("HOST_ROWS");
    rows = rows_file ? fopen(rows_file, "w") : stdout;
    if (!rows) { perror(rows_file); return 2; }

    FILE *config = fopen(argv[1], "r");
    if (!config) { perror(argv[1]); return 2; }
    char line[8192];
    while (fgets(line, sizeof line, config)) {
        char *field[6] = {0}, *save = NULL;
        int n = 0;
        line[strcspn(line, "\r\n")] = '\0';
        for (char *f = strtok_r(line, "\t", &save); f && n < 6; f = strtok_r(NULL, "\t", &save)) field[n++] = f;
        if (n == 5 && strcmp(field[0], "fmu") == 0) {
            load(field[1], field[2], field[3], field[4]);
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

    if (threaded) start_workers();
    else for (int i = 0; i < n_fmus; ++i) instantiate(&fmus[i]);
    each(SETUP, "fmi2SetupExperiment");
    for (int p = 0; p < n_params; ++p) set(params[p].fmu, params[p].vr, params[p].value);
    each(ENTER, "fmi2EnterInitializationMode");
    for (int p = 0; p < n_init_params; ++p) set(init_params[p].fmu, init_params[p].vr, init_params[p].value);
    exchange();
    print_records("init");
    each(EXIT_INIT, "fmi2ExitInitializationMode");

    double t = 0.0;
    for (int k = 0; k <= steps; ++k) {
        if (!accumulate) t = k * h;
        exchange();
        char label[64];
        snprintf(label, sizeof label, "%.17g", t);
        print_records(label);
        if (k == steps) break;
        for (int i = 0; i < n_fmus; ++i) check(run(i, (Call){DO_STEP, 0, 0.0, t, h, fmi2OK}, NULL), "fmi2DoStep", &fmus[i]);
        if (accumulate) t += h;
    }

    if (strcmp(free_order, "never") != 0) {
        int reverse = strcmp(free_order, "reverse") == 0;
        for (int j = 0; j < n_fmus; ++j) {
            int i = reverse ? n_fmus - 1 - j : j;
            check(run(i, (Call){TERMINATE, 0, 0.0, 0.0, 0.0, fmi2OK}, NULL), "fmi2Terminate", &fmus[i]);
            run(i, (Call){FREE, 0, 0.0, 0.0, 0.0, fmi2OK}, NULL);
            dlclose(fmus[i].library);
        }
    }
    if (rows != stdout) fclose(rows);
    return 0;
}
