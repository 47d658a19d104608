/* Van der Pol oscillator with a forcing input: x0' = x1, x1' = mu (1 - x0^2) x1 - x0 + u. */
#define MODEL_NR 8
#define MODEL_NX 2
#define MODEL_NZ 0
enum { VR_X0 = 1, VR_DX0 = 2, VR_X1 = 3, VR_DX1 = 4, VR_MU = 5, VR_U = 6, VR_Y = 7 };
static const unsigned model_states[MODEL_NX] = {VR_X0, VR_X1};
static const unsigned model_derivs[MODEL_NX] = {VR_DX0, VR_DX1};
static const double model_nominals[MODEL_NX] = {1.0, 1.0};

static void model_defaults(double *r)
{
    r[VR_X0] = 2.0; r[VR_X1] = 0.0; r[VR_MU] = 1.0; r[VR_U] = 0.0;
}

static void model_eval(double t, double *r)
{
    (void)t;
    r[VR_DX0] = r[VR_X1];
    r[VR_DX1] = r[VR_MU] * (1.0 - r[VR_X0] * r[VR_X0]) * r[VR_X1] - r[VR_X0] + r[VR_U];
    r[VR_Y] = r[VR_X0];
}

static void model_indicators(double t, const double *r, double *z) { (void)t; (void)r; (void)z; }
static int model_time_event_due(double t, const double *r) { (void)t; (void)r; return 0; }

static void model_event(double t, double *r, int *changed, int *next_defined, double *next_time, int *terminate)
{
    (void)t; (void)r; (void)next_time;
    *changed = 0; *next_defined = 0; *terminate = 0;
}
