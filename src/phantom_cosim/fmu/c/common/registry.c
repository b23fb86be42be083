/* Live pointers by value, under one spin lock (C11 atomics: no thread library to link). */
#include "registry.h"

#include <stdatomic.h>
#include <stdlib.h>

Registry live_instances;
static atomic_flag busy = ATOMIC_FLAG_INIT;

static void lock(void) {
    while (atomic_flag_test_and_set_explicit(&busy, memory_order_acquire)) {
    }
}

static void unlock(void) { atomic_flag_clear_explicit(&busy, memory_order_release); }

int registry_add(Registry *registry, void *item) {
    lock();
    if (registry->count == registry->capacity) {
        size_t capacity = registry->capacity ? 2 * registry->capacity : 16;
        void **items = realloc(registry->items, capacity * sizeof *items);
        if (items == NULL) {
            unlock();
            return -1;
        }
        registry->items = items;
        registry->capacity = capacity;
    }
    registry->items[registry->count++] = item;
    unlock();
    return 0;
}

int registry_remove(Registry *registry, const void *item) {
    lock();
    int held = 0;
    for (size_t i = registry->count; i-- > 0 && !held;) {
        if (registry->items[i] == item) {
            registry->items[i] = registry->items[--registry->count];
            held = 1;
        }
    }
    unlock();
    return held;
}

int registry_holds(Registry *registry, const void *item) {
    lock();
    int held = 0;
    for (size_t i = 0; i < registry->count && !held; ++i) held = registry->items[i] == item;
    unlock();
    return held;
}

void *registry_take(Registry *registry) {
    lock();
    void *item = registry->count > 0 ? registry->items[--registry->count] : NULL;
    unlock();
    return item;
}

void registry_clear(Registry *registry) {
    lock();
    free(registry->items);
    registry->items = NULL;
    registry->count = registry->capacity = 0;
    unlock();
}
