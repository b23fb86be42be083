/* The instances and FMU states an FMU binary has handed out and not yet freed (registry.c): a
 * free of a pointer it does not hold (freed already, or never ours) is refused without reading
 * what the pointer points to. Shared by the pythonfmu binary and the Python-free FMUs. */
#ifndef PHANTOM_REGISTRY_H
#define PHANTOM_REGISTRY_H

#include <stddef.h>

typedef struct {
    void **items;
    size_t count, capacity;
} Registry;

/* Each is safe from any thread. registry_add: 0, or -1 when memory is exhausted. */
int registry_add(Registry *registry, void *item);
/* Whether `item` was held (and is not any more). */
int registry_remove(Registry *registry, const void *item);

extern Registry live_instances, live_states;

#endif
