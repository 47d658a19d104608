/* Bouncing ball: h' = v, v' = -g; state event at h = 0 reverses v with restitution e.
 * Below v_min the ball comes to rest (avoids the Zeno accumulation of bounces). */
#define MODEL_NR 9
#define MODEL_NX 2
#define MODEL_NZ 1
enum { VR_H = 1, VR_DH = 2, VR_V = 3, VR_DV = 4, VR_G = 5, VR_E = 6, VR_BOUNCES = 7, VR_VMIN = 8 };
static const unsigned model_states[MODEL_NX] = {VR_H, VR_V};
static const unsigned model_derivs[MODEL_NX] = {VR_DH, VR_DV};
static const double model_nominals[MODEL_NX] = {1.0, 1.0};

static void model_defaults(double *r)
{
    r[VR_H] = 1.0; r[VR_V] = 0.0; r[VR_G] = 9.81; r[VR_E] = 0.7; r[VR_BOUNCES] = 0.0; r[VR_VMIN] = 0.1;
}

static int resting(const double *r) { return r[VR_BOUNCES] < 0; }

static void model_eval(double t, double *r)
{
    (void)t;
    r[VR_DH] = resting(r) ? 0.0 : r[VR_V];
    r[VR_DV] = resting(r) ? 0.0 : -r[VR_G];
}

static void model_indicators(double t, const double *r, double *z) { (void)t; z[0] = resting(r) ? 1.0 : r[VR_H]; }
static int model_time_event_due(double t, const double *r) { (void)t; (void)r; return 0; }

static void model_event(double t, double *r, int *changed, int *next_defined, double *next_time, int *terminate)
{
    (void)t; (void)next_time;
    *changed = 0; *next_defined = 0; *terminate = 0;
    if (!resting(r) && r[VR_H] <= 0.0 && r[VR_V] < 0.0) {
        r[VR_H] = 0.0;
        r[VR_V] = -r[VR_E] * r[VR_V];
        r[VR_BOUNCES] += 1.0;
        if (r[VR_V] < r[VR_VMIN]) { r[VR_V] = 0.0; r[VR_BOUNCES] = -r[VR_BOUNCES]; }
        *changed = 1;
    }
}
