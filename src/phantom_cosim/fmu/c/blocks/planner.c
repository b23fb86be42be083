/* The block of FMU LinePlanner (fmus/planner/line_planner.py, the Python FMU it stands beside):
 * model.planner.LinePath, straight segments through the waypoints at a constant speed. In model
 * exchange the segment switches are time events: segment and done change at them only. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "native.h"
#include "phantom_equations.h"
#include "text.h"
#include "variables.h"

enum { CAPACITY = PHANTOM_WAYPOINT_CAPACITY };

typedef struct {
    int n_segments;
    double switch_times[CAPACITY];     /* n_segments + 1 of them, from 0 */
    double velocities[CAPACITY - 1][3];
    int segment; /* of the last sample (model exchange: of the last event), as segment_at gives it */
} Planner;

const size_t block_data_size = sizeof(Planner);

#define V(name) (c->reals + R_##name)
#define WAYPOINT(i) (c->reals + R_waypoints + 3 * (i))

/* LinePath.snapped: t, or the switch time (or end time) within the tolerance of it. */
static double snapped(const Planner *path, double t) {
    const double *switches = path->switch_times;
    int count = path->n_segments + 1, i = 0;
    while (i < count && switches[i] < t) ++i; /* bisect_left */
    double tolerance = PHANTOM_SWITCH_TIME_TOLERANCE * fmax(1.0, fabs(t));
    for (int j = i - 1; j <= i; ++j)
        if (j >= 0 && j < count && fabs(t - switches[j]) <= tolerance) return switches[j];
    return t;
}

/* The segment the path is on at t (s since the start, snapped), from 0: -1 before the start,
 * n_segments at and after the end. */
static int segment_at(const Planner *path, double t) {
    int n = path->n_segments;
    if (n == 0 || t >= path->switch_times[n]) return n;
    if (t < 0.0) return -1;
    int i = 0;
    while (i + 1 <= n && path->switch_times[i + 1] <= t) ++i; /* bisect_right - 1 */
    return i;
}

/* The reference at t on segment i (as segment_at numbers them). */
static void reference_on(Instance *c, int i, double t) {
    const Planner *path = c->block;
    int n = path->n_segments;
    if (i >= n || i < 0) { /* at rest on the last waypoint, or on the first before the start */
        memcpy(V(p_ref), WAYPOINT(i < 0 ? 0 : n), 3 * sizeof(double));
        memset(V(v_ref), 0, 3 * sizeof(double));
        c->integers[I_segment] = i < 0 ? 1 : n;
        c->integers[I_done] = i >= n;
        return;
    }
    phantom_position_on_segment(WAYPOINT(i), path->velocities[i], t - path->switch_times[i], V(p_ref));
    memcpy(V(v_ref), path->velocities[i], 3 * sizeof(double));
    c->integers[I_segment] = i + 1;
    c->integers[I_done] = 0;
}

/* The time since the start of the experiment, snapped to a switch time near it. */
static double path_time(const Instance *c, double time) { return snapped(c->block, time - c->start_time); }

/* LinePlanner._sample: the reference at `time` (s) of the experiment. */
static void sample(Instance *c, double time) {
    Planner *path = c->block;
    double t = path_time(c, time);
    path->segment = segment_at(path, t);
    reference_on(c, path->segment, t);
}

static char *point_text(const double *point) {
    char x[FLOAT_TEXT], y[FLOAT_TEXT], z[FLOAT_TEXT];
    return text_format("[%s, %s, %s]", float_repr(point[0], x), float_repr(point[1], y), float_repr(point[2], z));
}

char *block_initial_outputs(Instance *c) {
    Planner *path = c->block;
    int n = c->integers[I_n_waypoints];
    char *why = value_refusal(c, "n_waypoints", (double)n, 1.0, CAPACITY, 1, "");
    if (why == NULL) why = value_refusal(c, "speed", *V(speed), 0.0, INFINITY, 0, "m/s");
    if (why != NULL) return why;
    for (int row = 0; row < n; ++row) {
        const double *point = WAYPOINT(row);
        if (!(isfinite(point[0]) && isfinite(point[1]) && isfinite(point[2]))) {
            char *text = point_text(point);
            why = text_format("waypoint %d %s has a non-finite coordinate", row + 1, text ? text : "");
            free(text);
            return why;
        }
    }
    path->n_segments = n - 1;
    path->switch_times[0] = 0.0;
    for (int i = 0; i + 1 < n; ++i) {
        double length, duration;
        phantom_segment_motion(WAYPOINT(i), WAYPOINT(i + 1), *V(speed), &length, &duration, path->velocities[i]);
        if (length == 0.0) {
            char *text = point_text(WAYPOINT(i));
            why = text_format("waypoints %d and %d coincide at %s m", i + 1, i + 2, text ? text : "");
            free(text);
            return why;
        }
        path->switch_times[i + 1] = path->switch_times[i] + duration;
    }
    sample(c, c->start_time);
    return NULL;
}

char *block_start(Instance *c) { return block_initial_outputs(c); }

/* Model exchange: the reference at the host's time on the segment of the last event. */
void block_refresh_outputs(Instance *c) {
    const Planner *path = c->block;
    reference_on(c, path->segment, path_time(c, c->time));
}

Status block_do_step(Instance *c, double time, double step, char **why) {
    (void)why; /* never refused */
    sample(c, time + step);
    return STATUS_OK;
}

/* An event: the segment at the host's time, and the next switch after it. */
static char *at_event(Instance *c, int *next_event_defined, double *next_event_time) {
    const Planner *path = c->block;
    sample(c, c->time);
    if (path->segment < path->n_segments) {
        *next_event_defined = 1;
        *next_event_time = c->start_time + path->switch_times[path->segment + 1];
    }
    return NULL;
}

const ContinuousHooks continuous_hooks = {at_event, NULL, NULL};
