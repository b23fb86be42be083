/* Runs an FMU with the FMI 2.0 memory callbacks counting every allocation and free (FMI 2.0
 * section 2.1.5: the FMU shall allocate through allocateMemory and free through freeMemory):
 * steps, saves, serializes and restores states, has a call refused, leaves two states unfreed
 * and frees the instance, which must free them. Prints the counts; exit 0 when the calls ran.
 *
 * usage: counted_memory BINARY GUID RESOURCE_URI */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

enum { CAPACITY = 1 << 16 };
static void *live[CAPACITY];
static size_t live_count, allocations, frees, foreign_frees;

static void *counted_calloc(size_t count, size_t size) {
    void *pointer = calloc(count, size);
    if (pointer == NULL || live_count == CAPACITY) return pointer;
    live[live_count++] = pointer;
    ++allocations;
    return pointer;
}

static void counted_free(void *pointer) {
    for (size_t i = 0; i < live_count; ++i) {
        if (live[i] == pointer) {
            live[i] = live[--live_count];
            ++frees;
            free(pointer);
            return;
        }
    }
    ++foreign_frees; /* not one of ours: not freed, to leave the C library's heap intact */
}

static void logger(fmi2ComponentEnvironment environment, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    (void)environment, (void)category;
    fprintf(stderr, "[%d] %s: %s\n", (int)status, name, message);
}

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(library, #name); if (!name) return 3;

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: counted_memory BINARY GUID RESOURCE_URI\n");
        return 2;
    }
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "%s\n", dlerror());
        return 3;
    }
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment) LOAD(fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationMode) LOAD(fmi2DoStep) LOAD(fmi2GetReal) LOAD(fmi2Reset) LOAD(fmi2GetFMUstate)
    LOAD(fmi2SetFMUstate) LOAD(fmi2FreeFMUstate) LOAD(fmi2SerializedFMUstateSize) LOAD(fmi2SerializeFMUstate)
    LOAD(fmi2DeSerializeFMUstate)
    fmi2CallbackFunctions callbacks = {logger, counted_calloc, counted_free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("counted", fmi2CoSimulation, argv[2], argv[3], &callbacks, fmi2False, fmi2True);
    if (!c) return 4;
    if (fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) != fmi2OK ||
        fmi2EnterInitializationMode(c) != fmi2OK || fmi2ExitInitializationMode(c) != fmi2OK)
        return 5;
    fmi2FMUstate kept = NULL, freed = NULL, restored = NULL;
    for (int i = 0; i < 10; ++i)
        if (fmi2DoStep(c, i * 1e-3, 1e-3, fmi2True) != fmi2OK || fmi2GetFMUstate(c, &kept) != fmi2OK) return 6;
    size_t size = 0;
    if (fmi2GetFMUstate(c, &freed) != fmi2OK || fmi2SerializedFMUstateSize(c, freed, &size) != fmi2OK) return 7;
    char *serialized = malloc(size);
    if (serialized == NULL || fmi2SerializeFMUstate(c, freed, serialized, size) != fmi2OK ||
        fmi2DeSerializeFMUstate(c, serialized, size, &restored) != fmi2OK || fmi2SetFMUstate(c, restored) != fmi2OK ||
        fmi2FreeFMUstate(c, &freed) != fmi2OK)
        return 8;
    free(serialized);
    const fmi2ValueReference no_variable = 100000;
    fmi2Real value;
    printf("refused read %d\n", (int)fmi2GetReal(c, &no_variable, 1, &value));
    if (fmi2Reset(c) != fmi2OK) return 9;
    size_t before_free = allocations;
    fmi2FreeInstance(c); /* with `kept` and `restored` not freed by the host */
    printf("allocated before the free %s\n", before_free > 0 ? "some" : "none");
    printf("outstanding %zu\n", live_count);
    printf("foreign frees %zu\n", foreign_frees);
    return 0;
}
