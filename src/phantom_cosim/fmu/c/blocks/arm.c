#include "arm.h"

char *arm_from_parameters(const Instance *c, PhantomArm *arm) {
    phantom_arm_defaults(arm);
    for (size_t i = 0; i < PHANTOM_PARAMETER_COUNT; ++i) {
        const PhantomParameter *parameter = &PHANTOM_PARAMETERS[i];
        double *field = (double *)((char *)arm + parameter->offset);
        int slot = real_slot(parameter->name);
        if (slot >= 0) *field = c->reals[slot];
        char *why = value_refusal(c, parameter->name, *field, parameter->lower, parameter->upper,
                                  parameter->lower_inclusive, parameter->unit);
        if (why != NULL) return why;
    }
    phantom_arm_derive(arm);
    return NULL;
}
