/*
 * "FeedThrough" conformance test model, shared by the FMI 2.0 and 3.0 wrappers
 * (ft2.c, ft3.c; same wrapper API as ../msd/msd_model.h, so the names keep the
 * MSD_ prefix).
 *
 *     y        = k u + b          direct feedthrough (ModelStructure: y depends on u)
 *     integral = integral of u dt (not feedthrough: depends on u only through the step)
 *
 * stop_at >= 0: the doStep whose end reaches stop_at completes, then the FMU
 * asks to end the simulation (FMI 2: returns Discard, fmi2Terminated = true;
 * FMI 3: terminateSimulation = true).  `stopped` (Boolean output) tells.
 */
#ifndef MSD_MODEL_H
#define MSD_MODEL_H

#include <math.h>
#include <string.h>

enum {
    VR_TIME = 0, VR_U, VR_Y, VR_INTEGRAL, VR_K, VR_B, VR_STOP_AT, VR_STEPS, VR_STOPPED
};
#define VR_MOVING VR_STOPPED   /* the wrappers' Boolean output */

typedef struct {
    double time;
    double u, integral;
    double k, b;
    double stop_at;
    int steps;
    int stopped;
    int initialized;
} MsdState;

typedef enum { MSD_OK = 0, MSD_BAD_VR, MSD_NOT_SETTABLE, MSD_BAD_VALUE } MsdResult;

static void msd_defaults(MsdState *s)
{
    memset(s, 0, sizeof *s);
    s->k = 2.0; s->b = 0.0; s->stop_at = -1.0;
}

static int msd_reached(double t, double trigger)
{
    return trigger >= 0.0 && t >= trigger - 1e-10 * (1.0 + fabs(trigger));
}

static int msd_moving(const MsdState *s) { return s->stopped; }
static int msd_terminated(const MsdState *s) { return s->stopped; }

static MsdResult msd_get_real(const MsdState *s, unsigned vr, double *out)
{
    switch (vr) {
    case VR_TIME:     *out = s->time; break;
    case VR_U:        *out = s->u; break;
    case VR_Y:        *out = s->k * s->u + s->b; break;
    case VR_INTEGRAL: *out = s->integral; break;
    case VR_K:        *out = s->k; break;
    case VR_B:        *out = s->b; break;
    case VR_STOP_AT:  *out = s->stop_at; break;
    default: return MSD_BAD_VR;
    }
    return MSD_OK;
}

static MsdResult msd_set_real(MsdState *s, unsigned vr, double value)
{
    switch (vr) {
    case VR_U: s->u = value; return MSD_OK;
    case VR_K: s->k = value; return MSD_OK;
    case VR_B: s->b = value; return MSD_OK;
    case VR_STOP_AT:
        if (s->initialized) return MSD_NOT_SETTABLE;
        s->stop_at = value; return MSD_OK;
    case VR_TIME: case VR_Y: case VR_INTEGRAL: return MSD_NOT_SETTABLE;
    default: return MSD_BAD_VR;
    }
}

typedef enum { MSD_STEP_OK, MSD_STEP_WARNING, MSD_STEP_ERROR, MSD_STEP_TERMINATE } MsdStep;

static MsdStep msd_do_step(MsdState *s, double t, double h, const char **msg)
{
    if (!(h >= 0.0)) { *msg = "communication step size must be >= 0"; return MSD_STEP_ERROR; }
    if (s->stopped) { *msg = "doStep after the FMU ended the simulation"; return MSD_STEP_ERROR; }
    s->time = t + h;
    s->integral += s->u * h;
    s->steps++;
    if (msd_reached(s->time, s->stop_at)) {
        s->stopped = 1;
        *msg = "stop_at reached: the model ends the simulation";
        return MSD_STEP_TERMINATE;
    }
    return MSD_STEP_OK;
}

#endif /* MSD_MODEL_H */
