#include "time_rules.h"

#include <math.h>
#include <stddef.h>

#include "text.h"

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

/* Whether two times differ by more than round-off. */
static int apart(double a, double b) { return fabs(a - b) > 1e-12 * fmax(1.0, fmax(fabs(a), fabs(b))); }

char *step_refusal_checked(double expected, double point, double step, int stop_time_defined, double stop_time) {
    if (!(isfinite(step) && step > 0)) return text_format("the step size %g s is not a positive finite number", step);
    if (!isfinite(point)) return text_format("the communication point %g s is not a finite number", point);
    if (apart(point, expected))
        return text_format("the communication point %.17g s does not follow the last one, %.17g s (the FMU goes "
                           "back in time only by restoring a state saved earlier)", point, expected);
    double end = point + step;
    int stays = end == point, overflows = !isfinite(end);
    int past_stop = stop_time_defined && end > stop_time && apart(end, stop_time);
    if (!(stays || overflows || past_stop)) return NULL; /* the times are formatted only for a refusal */
    char from[FLOAT_TEXT], to[FLOAT_TEXT], stop[FLOAT_TEXT];
    float_repr(point, from);
    if (stays)
        return text_format("the step size %g s does not advance the time from %s s (t + h rounds to t)", step, from);
    if (overflows) return text_format("the step of %g s from %s s ends past the largest time", step, from);
    return text_format("the step from %s s over %g s ends at %s s, past the stop time %s s of the experiment", from,
                       step, float_repr(end, to), float_repr(stop_time, stop));
}
