/*
 * FMI 2.0 Co-Simulation and Model Exchange wrapper around types_core.h ("AllTypes"): Real,
 * Integer, Boolean, String and Enumeration inputs echoed to outputs, array-style scalars
 * x[1]..x[3], a guarded input (any fmi2SetReal on it returns fmi2Fatal). Model Exchange: no
 * continuous state, no event indicator, no doStep (k stays 0: the outputs echo the inputs).
 * TYPES_GUID comes from the build script.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "types_core.h"

#ifndef TYPES_GUID
#error "compile with -DTYPES_GUID=\"{...}\""
#endif

typedef struct {
    Model m;
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on;
} Instance;

static void logmsg(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static void logmsg(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    if (!inst || !inst->cb.logger) return;
    if (status == fmi2OK && !inst->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    inst->cb.logger(inst->cb.componentEnvironment, inst->name, status, category, buf);
}

#define LOG_ERROR(inst, ...) logmsg((inst), fmi2Error, "logStatusError", __VA_ARGS__)

static fmi2Status unsupported(fmi2Component c, const char *fn)
{
    LOG_ERROR((Instance *)c, "%s is not supported by this FMU", fn);
    return fmi2Error;
}

#define FMU_HAS_MODEL_EXCHANGE
#include "fmi2_unsupported.h"

static int type_ok(int have, int want) { return have == want || (want == T_I32 && have == T_ENUM); }

static fmi2Status check_vrs(Instance *inst, const char *fn, int want, const fmi2ValueReference vr[], size_t nvr, int setting)
{
    size_t i;
    for (i = 0; i < nvr; i++) {
        const VarInfo *var = find_var(vr[i]);
        if (!var || !type_ok(var->type, want)) {
            LOG_ERROR(inst, "%s: unknown value reference %u for this type", fn, (unsigned)vr[i]);
            return fmi2Error;
        }
        if (setting) {
            int r = model_settable(var);
            if (r == 2) {
                logmsg(inst, fmi2Fatal, "logStatusError", "%s: input %u must never be set directly", fn, var->vr);
                return fmi2Fatal;
            }
            if (r) { LOG_ERROR(inst, "%s: variable %u cannot be set", fn, var->vr); return fmi2Error; }
        }
    }
    return fmi2OK;
}

#define NUM_ACCESS(Name, CT, T, GETEXPR, SETSTMT)                                                           \
    fmi2Status fmi2Get##Name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, CT value[])        \
    {                                                                                                       \
        Instance *inst = c;                                                                                 \
        size_t i;                                                                                           \
        fmi2Status s = check_vrs(inst, "fmi2Get" #Name, T, vr, nvr, 0);                                     \
        if (s != fmi2OK) return s;                                                                          \
        for (i = 0; i < nvr; i++) {                                                                         \
            const Value *x = model_get(&inst->m, find_var(vr[i]), 0, NULL, NULL, NULL);                      \
            value[i] = (CT)(GETEXPR);                                                                       \
        }                                                                                                   \
        return fmi2OK;                                                                                      \
    }                                                                                                       \
    fmi2Status fmi2Set##Name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const CT value[])  \
    {                                                                                                       \
        Instance *inst = c;                                                                                 \
        size_t i;                                                                                           \
        fmi2Status s = check_vrs(inst, "fmi2Set" #Name, T, vr, nvr, 1);                                     \
        if (s != fmi2OK) return s;                                                                          \
        for (i = 0; i < nvr; i++) {                                                                         \
            Value *x = &inst->m.v[find_var(vr[i])->first];                                                  \
            SETSTMT;                                                                                        \
        }                                                                                                   \
        return fmi2OK;                                                                                      \
    }

NUM_ACCESS(Real, fmi2Real, T_F64, x->f, x->f = value[i])
NUM_ACCESS(Integer, fmi2Integer, T_I32, x->i, x->i = value[i])
NUM_ACCESS(Boolean, fmi2Boolean, T_BOOL, x->i != 0, x->i = value[i] ? 1 : 0)

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    Instance *inst = c;
    size_t i;
    fmi2Status s = check_vrs(inst, "fmi2GetString", T_STR, vr, nvr, 0);
    if (s != fmi2OK) return s;
    for (i = 0; i < nvr; i++) {
        const char *str = NULL;
        model_get(&inst->m, find_var(vr[i]), 0, &str, NULL, NULL);
        value[i] = str;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    Instance *inst = c;
    size_t i;
    fmi2Status s = check_vrs(inst, "fmi2SetString", T_STR, vr, nvr, 1);
    if (s != fmi2OK) return s;
    for (i = 0; i < nvr; i++)
        snprintf(inst->m.v[find_var(vr[i])->first].s, STR_MAX, "%s", value[i] ? value[i] : "");
    return fmi2OK;
}

/* ---- common functions ------------------------------------------------ */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[])
{
    (void)nCategories; (void)categories;
    ((Instance *)c)->logging_on = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance *inst;
    (void)fmuResourceLocation; (void)visible;
    if (fmuType != fmi2CoSimulation && fmuType != fmi2ModelExchange) return NULL;
    if (!fmuGUID || strcmp(fmuGUID, TYPES_GUID) != 0) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              "GUID mismatch: expected " TYPES_GUID);
        return NULL;
    }
    inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    if (functions) inst->cb = *functions;
    inst->name = strdup(instanceName ? instanceName : "");
    inst->logging_on = loggingOn ? 1 : 0;
    model_reset(&inst->m);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = c;
    if (!inst) return;
    free(inst->name);
    free(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((Instance *)c)->m.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { model_reset(&((Instance *)c)->m); return fmi2OK; }

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return unsupported(c, "fmi2GetFMUstate"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; return unsupported(c, "fmi2SetFMUstate"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; return unsupported(c, "fmi2FreeFMUstate"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *size)
{ (void)s; (void)size; return unsupported(c, "fmi2SerializedFMUstateSize"); }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size)
{ (void)s; (void)b; (void)size; return unsupported(c, "fmi2SerializeFMUstate"); }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate *s)
{ (void)s; (void)b; (void)size; return unsupported(c, "fmi2DeSerializeFMUstate"); }

/* ---- Co-Simulation ------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    inst->m.time = currentCommunicationPoint + communicationStepSize;
    inst->m.steps++;
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{ (void)c; (void)s; (void)value; return fmi2Discard; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = ((Instance *)c)->m.time;
    return fmi2OK;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{ (void)c; (void)s; (void)value; return fmi2Discard; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s != fmi2Terminated) return fmi2Discard;
    (void)c;
    *value = fmi2False;
    return fmi2OK;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{ (void)c; (void)s; (void)value; return fmi2Discard; }

/* ---- Model Exchange (no states, no event indicators) -------------------- */

fmi2Status fmi2EnterEventMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *e)
{
    (void)c;
    memset(e, 0, sizeof *e);
    return fmi2OK;
}
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSet, fmi2Boolean *enterEventMode, fmi2Boolean *terminate)
{
    (void)c; (void)noSet;
    *enterEventMode = fmi2False;
    *terminate = fmi2False;
    return fmi2OK;
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { ((Instance *)c)->m.time = t; return fmi2OK; }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) { (void)c; (void)x; (void)nx; return fmi2OK; }
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real d[], size_t nx) { (void)c; (void)d; (void)nx; return fmi2OK; }
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real e[], size_t ni) { (void)c; (void)e; (void)ni; return fmi2OK; }
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) { (void)c; (void)x; (void)nx; return fmi2OK; }
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) { (void)c; (void)x; (void)nx; return fmi2OK; }
