/*
 * Shared core of cosim's Model Exchange test FMUs (FMI 2.0 and 3.0 wrappers in me2.c / me3.c).
 *
 * A model header (vdp.h, ball.h, stair.h) provides the equations through a few static
 * functions; all variables are Float64 and live in r[], indexed by value reference.
 * Value reference 0 is the independent variable time; event indicators are exposed
 * (for FMI 3.0) as VR ZVR_BASE + i.
 */
#include <math.h>
#include <string.h>

#include MODEL_H

#define ZVR_BASE 100

typedef struct {
    double r[MODEL_NR];
    double time;
    int in_event_mode;
} Core;

/* One classical RK4 step of the model's continuous states (for the Co-Simulation interface). */
static void core_rk4(Core *c, double h)
{
    double x0[MODEL_NX], k[4][MODEL_NX];
    const double a[4] = {0.0, 0.5, 0.5, 1.0};
    int i, s;
    double t0 = c->time;
    for (i = 0; i < MODEL_NX; i++) x0[i] = c->r[model_states[i]];
    for (s = 0; s < 4; s++) {
        for (i = 0; i < MODEL_NX; i++)
            c->r[model_states[i]] = x0[i] + (s ? a[s] * h * k[s - 1][i] : 0.0);
        model_eval(t0 + a[s] * h, c->r);
        for (i = 0; i < MODEL_NX; i++) k[s][i] = c->r[model_derivs[i]];
    }
    for (i = 0; i < MODEL_NX; i++)
        c->r[model_states[i]] = x0[i] + h / 6.0 * (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]);
    c->time = t0 + h;
    model_eval(c->time, c->r);
}

/* Co-Simulation: fixed RK4 sub-steps of at most 1e-3 s; events handled at sub-step ends. */
static int core_do_step(Core *c, double t, double dt)
{
    int n = (int)ceil(dt / 1e-3 - 1e-9), j, i;
    double z0[MODEL_NZ > 0 ? MODEL_NZ : 1], z1[MODEL_NZ > 0 ? MODEL_NZ : 1];
    int changed = 0, defined = 0, term = 0;
    double next = 0.0;
    if (n < 1) n = 1;
    c->time = t;
    for (j = 0; j < n; j++) {
        model_eval(c->time, c->r);
        model_indicators(c->time, c->r, z0);
        core_rk4(c, dt / n);
        model_indicators(c->time, c->r, z1);
        for (i = 0; i < MODEL_NZ; i++)
            if ((z0[i] > 0) != (z1[i] > 0)) break;
        if (i < MODEL_NZ || model_time_event_due(c->time, c->r)) {
            model_event(c->time, c->r, &changed, &defined, &next, &term);
            model_eval(c->time, c->r);
        }
    }
    c->time = t + dt;
    return term;
}

static int core_get(Core *c, unsigned vr, double *value)
{
    if (vr == 0) { *value = c->time; return 0; }
    if (vr >= ZVR_BASE && vr < ZVR_BASE + MODEL_NZ) {
        double z[MODEL_NZ > 0 ? MODEL_NZ : 1];
        model_eval(c->time, c->r);
        model_indicators(c->time, c->r, z);
        *value = z[vr - ZVR_BASE];
        return 0;
    }
    if (vr >= MODEL_NR) return 1;
    model_eval(c->time, c->r);
    *value = c->r[vr];
    return 0;
}

static int core_set(Core *c, unsigned vr, double value)
{
    if (vr == 0 || vr >= MODEL_NR) return 1;
    c->r[vr] = value;
    return 0;
}

/* The Model Exchange state functions, shared by both wrappers (n: the caller's array size). */
static void core_set_states(Core *c, const double x[], size_t n)
{
    size_t i;
    for (i = 0; i < n && i < MODEL_NX; i++) c->r[model_states[i]] = x[i];
}

static void core_get_states(const Core *c, double x[], size_t n)
{
    size_t i;
    for (i = 0; i < n && i < MODEL_NX; i++) x[i] = c->r[model_states[i]];
}

static void core_get_derivatives(Core *c, double dx[], size_t n)
{
    size_t i;
    model_eval(c->time, c->r);
    for (i = 0; i < n && i < MODEL_NX; i++) dx[i] = c->r[model_derivs[i]];
}

static void core_get_indicators(Core *c, double z[], size_t n)
{
    double zz[MODEL_NZ > 0 ? MODEL_NZ : 1];
    size_t i;
    model_eval(c->time, c->r);
    model_indicators(c->time, c->r, zz);
    for (i = 0; i < n && i < MODEL_NZ; i++) z[i] = zz[i];
}

static void core_get_nominals(double x[], size_t n)
{
    size_t i;
    for (i = 0; i < n && i < MODEL_NX; i++) x[i] = model_nominals[i];
}
