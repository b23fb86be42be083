/* The ball of ball2 (FMI 2.0) and ball3 (FMI 3.0), whatever the FMI version: a ball falls from height h,
   der(h) = v, der(v) = a - g; event indicator h: when it reaches the floor falling, it bounces (v := -e v,
   bounces := bounces + 1). At kick_time its velocity jumps by kick: a time event, announced as the next one, or
   with the parameter announced = 0 a step event, asked for by the first completed integrator step at or after
   kick_time.
   The input a is an acceleration added to gravity's; while the discrete input frozen is not 0 the ball stands
   still (der(h) = der(v) = 0; an importer may set it in Event Mode only). The whole state, physics and phase, is one struct, so an
   FMU state is a plain copy of it. A header of definitions, included by each fixture's one source file. */
#include <stdbool.h>
#include <stddef.h>

enum { V_TIME, V_H, V_DER_H, V_V, V_DER_V, V_G, V_E, V_A, V_KICK_TIME, V_KICK, V_BOUNCES, V_FROZEN, V_ANNOUNCED };
enum { N_STATES = 2, N_EVENT_INDICATORS = 1 };

typedef enum { INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED } Phase;

typedef struct {
    Phase phase;
    double time, h, v, g, e, a, kick_time, kick;
    int bounces, frozen, announced;
    bool kicked;
} Ball;

static void ball_start(Ball *b)
{
    *b = (Ball){.phase = INSTANTIATED, .h = 1, .g = 9.81, .e = 0.7, .kick_time = 0.8125, .kick = 2, .announced = 1};
}

static double *ball_variable(Ball *b, unsigned vr)
{
    switch (vr) {
    case V_TIME: return &b->time;
    case V_H: return &b->h;
    case V_V: return &b->v;
    case V_G: return &b->g;
    case V_E: return &b->e;
    case V_A: return &b->a;
    case V_KICK_TIME: return &b->kick_time;
    case V_KICK: return &b->kick;
    default: return NULL;
    }
}

static void ball_derivatives(const Ball *b, double dx[])
{
    dx[0] = b->frozen ? 0 : b->v;
    dx[1] = b->frozen ? 0 : b->a - b->g;
}

/* A real's value into *value; false if no real has value reference vr. */
static bool ball_get(Ball *b, unsigned vr, double *value)
{
    double *variable = ball_variable(b, vr);
    double dx[N_STATES];
    ball_derivatives(b, dx);
    if (vr == V_DER_H || vr == V_DER_V)
        *value = dx[vr == V_DER_V];
    else if (variable)
        *value = *variable;
    else
        return false;
    return true;
}

/* What may be set when (FMI 2.0 section 3.2.3, FMI 3.0 section 3.2): h, v, g, kick_time and kick (initial exact,
   fixed) before the end of initialization; the tunable e and the input a also in Event Mode; the continuous input a
   in Continuous-Time Mode too. False if vr cannot be set now. */
static bool ball_set(Ball *b, unsigned vr, double value)
{
    double *variable = ball_variable(b, vr);
    bool initializing = b->phase == INSTANTIATED || b->phase == INITIALIZATION;
    bool allowed = variable && vr != V_TIME &&
                   (initializing || (vr == V_E && b->phase == EVENT) ||
                    (vr == V_A && (b->phase == EVENT || b->phase == CONTINUOUS)));
    if (allowed)
        *variable = value;
    return allowed;
}

/* An integer's value into *value; false if no integer has value reference vr. */
static bool ball_get_integer(const Ball *b, unsigned vr, int *value)
{
    switch (vr) {
    case V_BOUNCES: *value = b->bounces; return true;
    case V_FROZEN: *value = b->frozen; return true;
    case V_ANNOUNCED: *value = b->announced; return true;
    default: return false;
    }
}

/* The discrete input frozen may be set before the end of initialization and in Event Mode, the fixed parameter
   announced before the end of initialization; false otherwise. */
static bool ball_set_integer(Ball *b, unsigned vr, int value)
{
    bool initializing = b->phase == INSTANTIATED || b->phase == INITIALIZATION;
    if (vr == V_FROZEN && (initializing || b->phase == EVENT))
        b->frozen = value;
    else if (vr == V_ANNOUNCED && initializing)
        b->announced = value;
    else
        return false;
    return true;
}

/* Whether a completed integrator step asks for an event: the kick's time has come and it was not announced. */
static bool ball_step_event(const Ball *b) { return !b->kicked && !b->announced && b->time >= b->kick_time; }

/* The event: a bounce if the ball is at or below the floor and falling, the kick if its time has come. One update
   settles it. Returns whether the states jumped; *next_event_time is the next time event, if *defined. */
static bool ball_event(Ball *b, bool *defined, double *next_event_time)
{
    bool jumped = false;
    if (b->h <= 0 && b->v < 0) {
        b->v = -b->e * b->v;
        b->bounces++;
        jumped = true;
    }
    if (!b->kicked && b->time >= b->kick_time) {
        b->v += b->kick;
        b->kicked = true;
        jumped = true;
    }
    *defined = !b->kicked && b->announced;
    *next_event_time = b->kick_time;
    return jumped;
}
