#include "fmi_states.h"

#include <math.h>
#include <stddef.h>

#include "text.h"

#define AS_RULE(name, mask) {#name, mask},
static const struct { const char *name; unsigned states; } RULES[] = {FMI_FUNCTIONS(AS_RULE)};

const char *function_name(int function) { return RULES[function].name; }

int allowed_in(int function, Phase phase) { return (RULES[function].states & phase) != 0; }

const char *phase_name(Phase phase) {
    switch (phase) {
    case INSTANTIATED: return "the instantiated state";
    case INITIALIZATION: return "Initialization Mode";
    case STEP_COMPLETE: return "step mode (stepComplete)";
    case STEP_FAILED: return "stepFailed (after a discarded step)";
    case TERMINATED: return "the terminated state";
    case IN_ERROR: return "the error state (only fmi2Reset, fmi2FreeInstance and fmi2SetFMUstate remain)";
    }
    return "an unknown state";
}

char *experiment_refusal(int tolerance_defined, double tolerance, double start_time, int stop_time_defined,
                         double stop_time) {
    if (!isfinite(start_time)) return text_format("the start time %g s is not a finite number", start_time);
    if (stop_time_defined && !(isfinite(stop_time) && stop_time >= start_time))
        return text_format("the stop time %g s is not a finite number at or after the start time %.17g s", stop_time,
                           start_time);
    if (tolerance_defined && !(isfinite(tolerance) && tolerance > 0))
        return text_format("the tolerance %g is not a positive finite number", tolerance);
    return NULL;
}

char *step_refusal(double expected, double point, double step) {
    if (!(isfinite(step) && step > 0)) return text_format("the step size %g s is not a positive finite number", step);
    if (!isfinite(point)) return text_format("the communication point %g s is not a finite number", point);
    if (fabs(point - expected) > 1e-12 * fmax(1.0, fmax(fabs(point), fabs(expected))))
        return text_format("the communication point %.17g s does not follow the last one, %.17g s (the FMU goes "
                           "back only by fmi2SetFMUstate to a state saved earlier)", point, expected);
    return NULL;
}
