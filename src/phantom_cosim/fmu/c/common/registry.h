/* Pointers an FMU binary has handed out and not yet freed (registry.c): its instances (one
 * registry for the process) and each instance's FMU states (one per instance). A pointer it does
 * not hold (freed already, or never ours) is refused without reading what it points to. */
#ifndef PHANTOM_REGISTRY_H
#define PHANTOM_REGISTRY_H

#include <stddef.h>

typedef struct {
    void **items;
    size_t count, capacity;
} Registry;

/* Each is safe from any thread. registry_add: 0, or -1 when memory is exhausted. */
int registry_add(Registry *registry, void *item);
/* Whether `item` is held. */
int registry_holds(Registry *registry, const void *item);
/* Whether `item` was held (and is not any more). */
int registry_remove(Registry *registry, const void *item);
/* One item taken out (the last added), or NULL when none is left. */
void *registry_take(Registry *registry);
/* The registry's own memory freed (the items are the caller's). */
void registry_clear(Registry *registry);

extern Registry live_instances;

#endif
