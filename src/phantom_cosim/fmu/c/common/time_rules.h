/* FMI's rules on time, the same in FMI 2.0 and 3.0: the experiment a host sets up, and the
 * step it asks for (time_rules.c). */
#ifndef PHANTOM_TIME_RULES_H
#define PHANTOM_TIME_RULES_H

/* Why the setup of an experiment cannot be used, as a new text, or NULL. */
char *experiment_refusal(int tolerance_defined, double tolerance, double start_time, int stop_time_defined,
                         double stop_time);
/* Why a doStep from `point` over `step` cannot follow the last communication point `expected`,
 * as a new text, or NULL: also a step that does not advance the time (t + h == t) and one that
 * ends past the stop time the host defined. The point may differ from `expected`, and the end
 * from the stop time, by the round-off of a host that adds t += h or computes t = k h (a few
 * units in the last place; far below any step). */
char *step_refusal(double expected, double point, double step, int stop_time_defined, double stop_time);

#endif
