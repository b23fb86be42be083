/* FMI's rules on time, the same in FMI 2.0 and 3.0: the experiment a host sets up, and the
 * step it asks for (time_rules.c). */
#ifndef PHANTOM_TIME_RULES_H
#define PHANTOM_TIME_RULES_H

#include <float.h>
#include <stddef.h>

/* Why the setup of an experiment cannot be used, as a new text, or NULL. */
char *experiment_refusal(int tolerance_defined, double tolerance, double start_time, int stop_time_defined,
                         double stop_time);
/* Why a doStep from `point` over `step` cannot follow the last communication point `expected`,
 * as a new text, or NULL: also a step that does not advance the time (t + h == t) and one that
 * ends past the stop time the host defined. The point may differ from `expected`, and the end
 * from the stop time, by the round-off of a host that adds t += h or computes t = k h (a few
 * units in the last place; far below any step).
 * The usual step, from the last point exactly, forward to a finite end not past the stop time,
 * passes every check: it is let through with four comparisons, any other step goes to
 * step_refusal_checked (time_rules.c). */
char *step_refusal_checked(double expected, double point, double step, int stop_time_defined, double stop_time);
static inline char *step_refusal(double expected, double point, double step, int stop_time_defined,
                                 double stop_time) {
    double end = point + step;
    if (point == expected && end > point && end <= DBL_MAX && (!stop_time_defined || end <= stop_time)) return NULL;
    return step_refusal_checked(expected, point, step, stop_time_defined, stop_time);
}

#endif
