/*
 * FMI 2.0 wrapper (Model Exchange, and Co-Simulation when MODEL_CS is defined) around one
 * model header. Functions not implemented here are generated as stubs returning fmi2Error
 * by cosim/testing/mefmu.py, so every symbol fmpy looks up exists.
 */
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "me_common.h"

typedef struct {
    Core c;
    fmi2CallbackFunctions cb;
    fmi2String name;
    int cs;
} Inst;

static void logerr(Inst *inst, const char *msg)
{
    if (inst && inst->cb.logger) inst->cb.logger(inst->cb.componentEnvironment, inst->name, fmi2Error, "logStatusError", msg);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { (void)c; (void)on; (void)n; (void)cats; return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID, fmi2String res,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Inst *inst;
    (void)res; (void)visible; (void)loggingOn;
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) return NULL;
#ifndef MODEL_CS
    if (fmuType == fmi2CoSimulation) return NULL;
#endif
    inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    if (functions) inst->cb = *functions;
    inst->name = instanceName;
    inst->cs = fmuType == fmi2CoSimulation;
    model_defaults(inst->c.r);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start, fmi2Boolean stopDef, fmi2Real stop)
{
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Inst *)c)->c.time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Inst *inst = c;
    model_eval(inst->c.time, inst->c.r);
    if (inst->cs) {   /* Co-Simulation: the initial event is handled here */
        int changed, defined, term; double next;
        model_event(inst->c.time, inst->c.r, &changed, &defined, &next, &term);
    } else {
        inst->c.in_event_mode = 1;
    }
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { Inst *i = c; model_defaults(i->c.r); i->c.time = 0; return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    size_t i;
    for (i = 0; i < nvr; i++)
        if (core_get(&((Inst *)c)->c, vr[i], &value[i])) { logerr(c, "fmi2GetReal: unknown value reference"); return fmi2Error; }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    size_t i;
    for (i = 0; i < nvr; i++)
        if (core_set(&((Inst *)c)->c, vr[i], value[i])) { logerr(c, "fmi2SetReal: unknown value reference"); return fmi2Error; }
    return fmi2OK;
}

fmi2Status fmi2EnterEventMode(fmi2Component c) { ((Inst *)c)->c.in_event_mode = 1; return fmi2OK; }

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info)
{
    Inst *inst = c;
    int changed, defined, term; double next = 0.0;
    if (!inst->c.in_event_mode) { logerr(inst, "fmi2NewDiscreteStates outside event mode"); return fmi2Error; }
    model_eval(inst->c.time, inst->c.r);
    model_event(inst->c.time, inst->c.r, &changed, &defined, &next, &term);
    model_eval(inst->c.time, inst->c.r);
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = term ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = changed ? fmi2True : fmi2False;
    info->nextEventTimeDefined = defined ? fmi2True : fmi2False;
    info->nextEventTime = next;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { ((Inst *)c)->c.in_event_mode = 0; return fmi2OK; }

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enterEventMode, fmi2Boolean *terminate)
{
    (void)c; (void)noSet;
    *enterEventMode = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time) { ((Inst *)c)->c.time = time; return fmi2OK; }

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{ core_set_states(&((Inst *)c)->c, x, nx); return fmi2OK; }

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx)
{ core_get_derivatives(&((Inst *)c)->c, dx, nx); return fmi2OK; }

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t nz)
{ core_get_indicators(&((Inst *)c)->c, z, nz); return fmi2OK; }

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{ core_get_states(&((Inst *)c)->c, x, nx); return fmi2OK; }

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{ (void)c; core_get_nominals(x, nx); return fmi2OK; }

#ifdef MODEL_CS
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet)
{
    (void)noSet;
    core_do_step(&((Inst *)c)->c, t, h);
    return fmi2OK;
}
#endif
