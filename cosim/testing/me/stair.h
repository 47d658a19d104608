/* First-order lag towards a square wave s(t) that toggles every `period` seconds, first at
 * `phase`: x' = (s + u - x) / tau. The toggles are time events (nextEventTime). */
#define MODEL_NR 10
#define MODEL_NX 1
#define MODEL_NZ 0
enum { VR_X = 1, VR_DX = 2, VR_S = 3, VR_TAU = 4, VR_PERIOD = 5, VR_PHASE = 6, VR_U = 7, VR_NEXT = 8, VR_TOGGLES = 9 };
static const unsigned model_states[MODEL_NX] = {VR_X};
static const unsigned model_derivs[MODEL_NX] = {VR_DX};
static const double model_nominals[MODEL_NX] = {1.0};

static void model_defaults(double *r)
{
    r[VR_X] = 0.0; r[VR_S] = 0.0; r[VR_TAU] = 0.2; r[VR_PERIOD] = 0.37; r[VR_PHASE] = 0.123;
    r[VR_U] = 0.0; r[VR_NEXT] = -1.0; r[VR_TOGGLES] = 0.0;
}

static void model_eval(double t, double *r)
{
    (void)t;
    r[VR_DX] = (r[VR_S] + r[VR_U] - r[VR_X]) / r[VR_TAU];
}

static void model_indicators(double t, const double *r, double *z) { (void)t; (void)r; (void)z; }
static int model_time_event_due(double t, const double *r) { return r[VR_NEXT] >= 0 && t >= r[VR_NEXT] - 1e-12; }

static void model_event(double t, double *r, int *changed, int *next_defined, double *next_time, int *terminate)
{
    *changed = 0; *terminate = 0;
    if (r[VR_NEXT] < 0) r[VR_NEXT] = r[VR_PHASE];                 /* initial event */
    else if (t >= r[VR_NEXT] - 1e-12) {
        r[VR_S] = 1.0 - r[VR_S];
        r[VR_TOGGLES] += 1.0;
        r[VR_NEXT] += r[VR_PERIOD];
    }
    *next_defined = 1;
    *next_time = r[VR_NEXT];
}
