/*
 * FMI 3.0 wrapper (Model Exchange, and Co-Simulation when MODEL_CS is defined) around one
 * model header. Functions not implemented here are generated as stubs returning fmi3Error
 * by cosim/testing/mefmu.py.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "me_common.h"

typedef struct {
    Core c;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int cs;
} Inst;

static void logerr(Inst *inst, const char *msg)
{
    if (inst && inst->log) inst->log(inst->env, fmi3Error, "logStatusError", msg);
}

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cats[]) { (void)c; (void)on; (void)n; (void)cats; return fmi3OK; }

static Inst *make(fmi3String token, fmi3InstanceEnvironment env, fmi3LogMessageCallback log, int cs)
{
    Inst *inst;
    if (!token || strcmp(token, MODEL_GUID) != 0) {
        if (log) log(env, fmi3Error, "logStatusError", "instantiationToken mismatch");
        return NULL;
    }
    inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->env = env; inst->log = log; inst->cs = cs;
    model_defaults(inst->c.r);
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible,
                                          fmi3Boolean loggingOn, fmi3InstanceEnvironment env, fmi3LogMessageCallback log)
{
    (void)name; (void)res; (void)visible; (void)loggingOn;
    return make(token, env, log, 0);
}

#ifdef MODEL_CS
fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference req[], size_t nreq, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback upd)
{
    (void)name; (void)res; (void)visible; (void)loggingOn; (void)eventModeUsed; (void)earlyReturnAllowed;
    (void)req; (void)nreq; (void)upd;
    return make(token, env, log, 1);
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSet, fmi3Boolean *eventNeeded,
                      fmi3Boolean *terminate, fmi3Boolean *earlyReturn, fmi3Float64 *lastTime)
{
    (void)noSet;
    *terminate = core_do_step(&((Inst *)c)->c, t, h) ? fmi3True : fmi3False;
    *eventNeeded = fmi3False; *earlyReturn = fmi3False; *lastTime = t + h;
    return fmi3OK;
}
#endif

void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDef, fmi3Float64 tol, fmi3Float64 start,
                                       fmi3Boolean stopDef, fmi3Float64 stop)
{
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Inst *)c)->c.time = start;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    Inst *inst = c;
    model_eval(inst->c.time, inst->c.r);
    if (inst->cs) {
        int changed, defined, term; double next;
        model_event(inst->c.time, inst->c.r, &changed, &defined, &next, &term);
    } else {
        inst->c.in_event_mode = 1;
    }
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) { ((Inst *)c)->c.in_event_mode = 1; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c) { Inst *i = c; model_defaults(i->c.r); i->c.time = 0; return fmi3OK; }

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 v[], size_t nv)
{
    size_t i;
    (void)nv;
    for (i = 0; i < nvr; i++)
        if (core_get(&((Inst *)c)->c, vr[i], &v[i])) { logerr(c, "fmi3GetFloat64: unknown value reference"); return fmi3Error; }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 v[], size_t nv)
{
    size_t i;
    (void)nv;
    for (i = 0; i < nvr; i++)
        if (core_set(&((Inst *)c)->c, vr[i], v[i])) { logerr(c, "fmi3SetFloat64: unknown value reference"); return fmi3Error; }
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate, fmi3Boolean *terminate,
                                    fmi3Boolean *nominalsChanged, fmi3Boolean *valuesChanged,
                                    fmi3Boolean *nextDefined, fmi3Float64 *nextTime)
{
    Inst *inst = c;
    int changed, defined, term; double next = 0.0;
    if (!inst->c.in_event_mode) { logerr(inst, "fmi3UpdateDiscreteStates outside event mode"); return fmi3Error; }
    model_eval(inst->c.time, inst->c.r);
    model_event(inst->c.time, inst->c.r, &changed, &defined, &next, &term);
    model_eval(inst->c.time, inst->c.r);
    *needUpdate = fmi3False;
    *terminate = term ? fmi3True : fmi3False;
    *nominalsChanged = fmi3False;
    *valuesChanged = changed ? fmi3True : fmi3False;
    *nextDefined = defined ? fmi3True : fmi3False;
    *nextTime = next;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { ((Inst *)c)->c.in_event_mode = 0; return fmi3OK; }

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean noSet, fmi3Boolean *enterEventMode, fmi3Boolean *terminate)
{
    (void)c; (void)noSet;
    *enterEventMode = fmi3False;
    *terminate = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 time) { ((Inst *)c)->c.time = time; return fmi3OK; }

fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t nx)
{ core_set_states(&((Inst *)c)->c, x, nx); return fmi3OK; }

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 dx[], size_t nx)
{ core_get_derivatives(&((Inst *)c)->c, dx, nx); return fmi3OK; }

fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 z[], size_t nz)
{ core_get_indicators(&((Inst *)c)->c, z, nz); return fmi3OK; }

fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx)
{ core_get_states(&((Inst *)c)->c, x, nx); return fmi3OK; }

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t nx)
{ (void)c; core_get_nominals(x, nx); return fmi3OK; }

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t *n) { (void)c; *n = MODEL_NZ; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t *n) { (void)c; *n = MODEL_NX; return fmi3OK; }
