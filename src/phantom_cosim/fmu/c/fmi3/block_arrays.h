/* The FMI 3.0 variables of a block over its scalar ones (arrays.c, written by the build from the
 * Python FMU): a scalar or an array of `count` consecutive scalar variables from value reference
 * `first`; its FMI 3.0 value reference is its index + 1 (0 is time). */
#ifndef PHANTOM_BLOCK_ARRAYS_H
#define PHANTOM_BLOCK_ARRAYS_H

#include <stddef.h>

#include "block.h"

typedef struct {
    const char *name;
    Kind kind;
    size_t first, count;
} ArrayVariable;

extern const ArrayVariable block_arrays[];
extern const size_t block_array_count;
/* 0, 1, 2 ... through every array's scalars: an array's scalar value references, in order, are
 * block_scalar_references + first (a call of one array passes them as they are). */
extern const unsigned block_scalar_references[];

#endif
