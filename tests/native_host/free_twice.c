/* Uses an FMU state after freeing it (restores, sizes and serializes it, frees it again) and
 * frees an instance twice, as a careless host would (FMI forbids using either once freed): the
 * FMU must refuse or ignore each call without reading freed memory (run under valgrind). Prints
 * each call's status; exit 0 when the calls ran.
 *
 * usage: free_twice BINARY GUID RESOURCE_URI */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment environment, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)environment, (void)category;
    fprintf(stderr, "[%d] %s: %s\n", (int)status, name, message);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(library, #name); if (!name) return 3;

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: free_twice BINARY GUID RESOURCE_URI\n");
        return 2;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "%s\n", dlerror());
        return 3;
    }
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2GetFMUstate) LOAD(fmi2FreeFMUstate) LOAD(fmi2SetFMUstate)
    LOAD(fmi2SerializedFMUstateSize) LOAD(fmi2SerializeFMUstate)
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("twice", fmi2CoSimulation, argv[2], argv[3], &callbacks, fmi2False, fmi2True);
    if (!c) return 4;
    if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK ||
        fmi2EnterInitializationMode(c) != fmi2OK || fmi2ExitInitializationMode(c) != fmi2OK)
        return 5;
    fmi2FMUstate state = NULL;
    printf("get %d\n", (int)fmi2GetFMUstate(c, &state));
    fmi2FMUstate copy = state;
    printf("free state %d\n", (int)fmi2FreeFMUstate(c, &state));
    printf("set freed state %d\n", (int)fmi2SetFMUstate(c, copy));
    size_t size = 0;
    printf("size of freed state %d\n", (int)fmi2SerializedFMUstateSize(c, copy, &size));
    char buffer[64];
    printf("serialize freed state %d\n", (int)fmi2SerializeFMUstate(c, copy, buffer, sizeof buffer));
    printf("free state again %d\n", (int)fmi2FreeFMUstate(c, &copy));
    fmi2FreeInstance(c);
    fmi2FreeInstance(c);
    printf("freed twice\n");
    return 0;
}
