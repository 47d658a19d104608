/*
 * Mass-spring-damper physics shared by the FMI 2.0 and FMI 3.0 wrappers.
 *
 *     m x'' = -k x - c x' + F
 *
 * The state is advanced with the exact solution for an input F held
 * constant over the step (matrix exponential of the affine system), so the
 * FMU is exact for piecewise-constant inputs and coupled-system tests are
 * limited only by the co-simulation scheme, never by this model.
 *
 * Everything the FMU knows lives in one plain struct (no pointers), so
 * get/set/serialize FMU state is a memcpy.
 */
#ifndef MSD_MODEL_H
#define MSD_MODEL_H

#include <math.h>
#include <string.h>

/* Value references; identical in both FMI versions (FMI2 has no `time`). */
enum {
    VR_TIME = 0, VR_F, VR_X, VR_V, VR_A, VR_M, VR_K, VR_C, VR_X0, VR_V0,
    VR_FAIL_AT, VR_NAN_AT, VR_WARN_AT, VR_STEPS, VR_MOVING
};

#define MSD_MOVING_THRESHOLD 1e-3

typedef struct {
    double time;
    double F, x, v;               /* input and states */
    double m, k, c;               /* tunable parameters */
    double x0, v0;                /* fixed start values */
    double fail_at, nan_at, warn_at; /* fault injection, < 0 = never */
    int steps;                    /* successful doStep calls */
    int warned;                   /* warn_at fires only once */
    int initialized;              /* fixed parameters are frozen */
} MsdState;

/* Result of set/get helpers; the wrappers map these to FMI statuses. */
typedef enum { MSD_OK = 0, MSD_BAD_VR, MSD_NOT_SETTABLE, MSD_BAD_VALUE } MsdResult;

static void msd_defaults(MsdState *s)
{
    memset(s, 0, sizeof *s);
    s->m = 1.0; s->k = 1.0; s->c = 0.1;
    s->x0 = 1.0; s->v0 = 0.0;
    s->x = s->x0; s->v = s->v0;
    s->fail_at = s->nan_at = s->warn_at = -1.0;
}

/* True once time t has reached a (non-negative) trigger time. */
static int msd_reached(double t, double trigger)
{
    return trigger >= 0.0 && t >= trigger - 1e-10 * (1.0 + fabs(trigger));
}

static double msd_accel(const MsdState *s)
{
    return (s->F - s->k * s->x - s->c * s->v) / s->m;
}

static int msd_moving(const MsdState *s) { return fabs(s->v) > MSD_MOVING_THRESHOLD; }

static MsdResult msd_get_real(const MsdState *s, unsigned vr, double *out)
{
    switch (vr) {
    case VR_TIME:    *out = s->time; break;
    case VR_F:       *out = s->F; break;
    case VR_X:       *out = msd_reached(s->time, s->nan_at) ? NAN : s->x; break;
    case VR_V:       *out = s->v; break;
    case VR_A:       *out = msd_accel(s); break;
    case VR_M:       *out = s->m; break;
    case VR_K:       *out = s->k; break;
    case VR_C:       *out = s->c; break;
    case VR_X0:      *out = s->x0; break;
    case VR_V0:      *out = s->v0; break;
    case VR_FAIL_AT: *out = s->fail_at; break;
    case VR_NAN_AT:  *out = s->nan_at; break;
    case VR_WARN_AT: *out = s->warn_at; break;
    default: return MSD_BAD_VR;
    }
    return MSD_OK;
}

static MsdResult msd_set_real(MsdState *s, unsigned vr, double value)
{
    switch (vr) {
    case VR_F: s->F = value; return MSD_OK;
    case VR_M:
        if (!(value > 0.0)) return MSD_BAD_VALUE;
        s->m = value; return MSD_OK;
    case VR_K: s->k = value; return MSD_OK;
    case VR_C: s->c = value; return MSD_OK;
    case VR_X0: case VR_V0: case VR_FAIL_AT: case VR_NAN_AT: case VR_WARN_AT:
        if (s->initialized) return MSD_NOT_SETTABLE;
        switch (vr) {
        case VR_X0: s->x0 = s->x = value; break;   /* x follows x0 until init */
        case VR_V0: s->v0 = s->v = value; break;
        case VR_FAIL_AT: s->fail_at = value; break;
        case VR_NAN_AT: s->nan_at = value; break;
        default: s->warn_at = value; break;
        }
        return MSD_OK;
    case VR_TIME: case VR_X: case VR_V: case VR_A:
        return MSD_NOT_SETTABLE;
    default:
        return MSD_BAD_VR;
    }
}

/* E = expm(M) for a 3x3 matrix: scaling and squaring with a Taylor series,
 * accurate to rounding for the step sizes used in co-simulation. */
static void msd_expm3(double M[3][3], double E[3][3])   /* M is not modified */
{
    double norm = 0.0, A[3][3], T[3][3], R[3][3];
    int i, j, l, n, squarings = 0;
    for (i = 0; i < 3; i++) {
        double row = 0.0;
        for (j = 0; j < 3; j++) row += fabs(M[i][j]);
        if (row > norm) norm = row;
    }
    while (norm > 0.5 && squarings < 60) { norm *= 0.5; squarings++; }
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++) {
            A[i][j] = ldexp(M[i][j], -squarings);
            T[i][j] = E[i][j] = (i == j);   /* T: current Taylor term */
        }
    for (n = 1; n <= 20; n++) {          /* 0.5^20/20! is far below eps */
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) {
                R[i][j] = 0.0;
                for (l = 0; l < 3; l++) R[i][j] += T[i][l] * A[l][j];
                R[i][j] /= n;
            }
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) { T[i][j] = R[i][j]; E[i][j] += T[i][j]; }
    }
    while (squarings-- > 0) {
        for (i = 0; i < 3; i++)
            for (j = 0; j < 3; j++) {
                R[i][j] = 0.0;
                for (l = 0; l < 3; l++) R[i][j] += E[i][l] * E[l][j];
            }
        memcpy(E, R, sizeof R);
    }
}

/* Advance x, v by h with F held constant: z = [x, v, 1], z' = A z. */
static void msd_advance(MsdState *s, double h)
{
    double M[3][3] = {
        { 0.0,              h,                0.0 },
        { -s->k / s->m * h, -s->c / s->m * h, s->F / s->m * h },
        { 0.0,              0.0,              0.0 },
    };
    double E[3][3], x, v;
    msd_expm3(M, E);
    x = E[0][0] * s->x + E[0][1] * s->v + E[0][2];
    v = E[1][0] * s->x + E[1][1] * s->v + E[1][2];
    s->x = x; s->v = v;
    s->time += h;
}

/* Outcome of one communication step, decided before any state changes. */
typedef enum { MSD_STEP_OK, MSD_STEP_WARNING, MSD_STEP_ERROR, MSD_STEP_TERMINATE } MsdStep;

/* the mass-spring-damper never ends the simulation itself (ft_model.h does) */
static int msd_terminated(const MsdState *s) { (void)s; return 0; }

/* Shared doStep logic. *msg is set to a log message for warnings/errors. */
static MsdStep msd_do_step(MsdState *s, double t, double h, const char **msg)
{
    if (!(h >= 0.0)) { *msg = "communication step size must be >= 0"; return MSD_STEP_ERROR; }
    if (msd_reached(t + h, s->fail_at)) {
        *msg = "fail_at reached: doStep fails on purpose (fault injection)";
        return MSD_STEP_ERROR;
    }
    s->time = t;                  /* the importer owns the time axis */
    msd_advance(s, h);
    s->steps++;
    if (!s->warned && msd_reached(s->time, s->warn_at)) {
        s->warned = 1;
        *msg = "warn_at reached: doStep returns Warning on purpose (fault injection)";
        return MSD_STEP_WARNING;
    }
    return MSD_STEP_OK;
}

#endif /* MSD_MODEL_H */
