/* fmi2GetFMUstate and its companions, called with the GIL held (fmu_state.c). */
#ifndef PHANTOM_FMU_STATE_H
#define PHANTOM_FMU_STATE_H

#include "instance.h"

fmi2Status save_state(Instance *c, fmi2FMUstate *state);
fmi2Status restore_state(Instance *c, fmi2FMUstate state);
fmi2Status free_state(Instance *c, fmi2FMUstate *state);
fmi2Status serialized_size(Instance *c, fmi2FMUstate state, size_t *size);
fmi2Status serialize_state(Instance *c, fmi2FMUstate state, fmi2Byte serialized[], size_t size);
fmi2Status deserialize_state(Instance *c, const fmi2Byte serialized[], size_t size, fmi2FMUstate *state);

#endif
