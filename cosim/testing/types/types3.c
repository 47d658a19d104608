/*
 * FMI 3.0 Co-Simulation and Model Exchange wrapper around types_core.h ("AllTypes3"): every
 * FMI 3 variable type, arrays with fixed dimensions and one sized by a structural parameter, a
 * guarded input. Model Exchange: no continuous state, no event indicator (k stays 0).
 * Every function declared in fmi3Functions.h is exported; unsupported ones log and return
 * fmi3Error. TYPES_TOKEN comes from the build script.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "types_core.h"

#ifndef TYPES_TOKEN
#error "compile with -DTYPES_TOKEN=\"{...}\""
#endif

typedef struct {
    Model m;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int logging_on;
} Instance;

static void logmsg(Instance *inst, fmi3Status status, const char *category, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static void logmsg(Instance *inst, fmi3Status status, const char *category, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    if (!inst || !inst->log) return;
    if (status == fmi3OK && !inst->logging_on) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    inst->log(inst->env, status, category, buf);
}

#define LOG_ERROR(inst, ...) logmsg((inst), fmi3Error, "logStatusError", __VA_ARGS__)

static fmi3Status unsupported(fmi3Instance instance, const char *fn)
{
    LOG_ERROR((Instance *)instance, "%s is not supported by this FMU", fn);
    return fmi3Error;
}

#define FMU_HAS_MODEL_EXCHANGE
#include "fmi3_unsupported.h"

static int type_ok(int have, int want)
{
    return have == want || (want == T_I64 && have == T_ENUM);
}

static fmi3Status bad_vr(Instance *inst, const char *fn, fmi3ValueReference vr)
{
    LOG_ERROR(inst, "%s: unknown value reference %u for this type", fn, (unsigned)vr);
    return fmi3Error;
}

static fmi3Status bad_n(Instance *inst, const char *fn, size_t nValues)
{
    LOG_ERROR(inst, "%s: nValues (%zu) does not match the variables' sizes", fn, nValues);
    return fmi3Error;
}

static fmi3Status check_set(Instance *inst, const char *fn, const VarInfo *var)
{
    switch (model_settable(var)) {
    case 0: return fmi3OK;
    case 2:
        logmsg(inst, fmi3Fatal, "logStatusError", "%s: input %u must never be set directly", fn, var->vr);
        return fmi3Fatal;
    default:
        LOG_ERROR(inst, "%s: variable %u cannot be set", fn, var->vr);
        return fmi3Error;
    }
}

/* Validate value references and the total number of values; returns the status. */
static fmi3Status check_vrs(Instance *inst, const char *fn, int want, const fmi3ValueReference vr[], size_t nvr,
                            size_t nValues, int setting)
{
    size_t i, total = 0;
    for (i = 0; i < nvr; i++) {
        const VarInfo *var = find_var(vr[i]);
        if (!var || !type_ok(var->type, want)) return bad_vr(inst, fn, vr[i]);
        if (setting) {
            fmi3Status s = check_set(inst, fn, var);
            if (s != fmi3OK) return s;
        }
        total += (size_t)var->n;
    }
    if (total != nValues) return bad_n(inst, fn, nValues);
    return fmi3OK;
}

#define NUM_ACCESS(Name, CT, T, GETEXPR, SETSTMT)                                                           \
    fmi3Status fmi3Get##Name(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,             \
                             CT values[], size_t nValues)                                                   \
    {                                                                                                       \
        Instance *inst = instance;                                                                          \
        size_t i, pos = 0;                                                                                  \
        int k;                                                                                              \
        fmi3Status s = check_vrs(inst, "fmi3Get" #Name, T, vr, nvr, nValues, 0);                            \
        if (s != fmi3OK) return s;                                                                          \
        for (i = 0; i < nvr; i++) {                                                                         \
            const VarInfo *var = find_var(vr[i]);                                                           \
            for (k = 0; k < var->n; k++) {                                                                  \
                const Value *x = model_get(&inst->m, var, k, NULL, NULL, NULL);                              \
                values[pos++] = (CT)(GETEXPR);                                                              \
            }                                                                                               \
        }                                                                                                   \
        return fmi3OK;                                                                                      \
    }                                                                                                       \
    fmi3Status fmi3Set##Name(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,             \
                             const CT values[], size_t nValues)                                             \
    {                                                                                                       \
        Instance *inst = instance;                                                                          \
        size_t i, pos = 0;                                                                                  \
        int k;                                                                                              \
        fmi3Status s = check_vrs(inst, "fmi3Set" #Name, T, vr, nvr, nValues, 1);                            \
        if (s != fmi3OK) return s;                                                                          \
        for (i = 0; i < nvr; i++) {                                                                         \
            const VarInfo *var = find_var(vr[i]);                                                           \
            for (k = 0; k < var->n; k++) {                                                                  \
                Value *x = &inst->m.v[var->first + k];                                                      \
                SETSTMT;                                                                                    \
                pos++;                                                                                      \
            }                                                                                               \
        }                                                                                                   \
        return fmi3OK;                                                                                      \
    }

NUM_ACCESS(Float64, fmi3Float64, T_F64, x->f, x->f = values[pos])
NUM_ACCESS(Float32, fmi3Float32, T_F32, x->f, x->f = values[pos])
NUM_ACCESS(Int8, fmi3Int8, T_I8, x->i, x->i = values[pos])
NUM_ACCESS(UInt8, fmi3UInt8, T_U8, x->i, x->i = values[pos])
NUM_ACCESS(Int16, fmi3Int16, T_I16, x->i, x->i = values[pos])
NUM_ACCESS(UInt16, fmi3UInt16, T_U16, x->i, x->i = values[pos])
NUM_ACCESS(Int32, fmi3Int32, T_I32, x->i, x->i = values[pos])
NUM_ACCESS(UInt32, fmi3UInt32, T_U32, x->i, x->i = values[pos])
NUM_ACCESS(Int64, fmi3Int64, T_I64, x->i, x->i = values[pos])
NUM_ACCESS(UInt64, fmi3UInt64, T_U64, (uint64_t)x->i, x->i = (int64_t)values[pos])
NUM_ACCESS(Boolean, fmi3Boolean, T_BOOL, x->i != 0, x->i = values[pos] ? 1 : 0)

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String values[], size_t nValues)
{
    Instance *inst = instance;
    size_t i, pos = 0;
    int k;
    fmi3Status s = check_vrs(inst, "fmi3GetString", T_STR, vr, nvr, nValues, 0);
    if (s != fmi3OK) return s;
    for (i = 0; i < nvr; i++) {
        const VarInfo *var = find_var(vr[i]);
        for (k = 0; k < var->n; k++) {
            const char *str = NULL;
            model_get(&inst->m, var, k, &str, NULL, NULL);
            values[pos++] = str;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[], size_t nValues)
{
    Instance *inst = instance;
    size_t i, pos = 0;
    int k;
    fmi3Status s = check_vrs(inst, "fmi3SetString", T_STR, vr, nvr, nValues, 1);
    if (s != fmi3OK) return s;
    for (i = 0; i < nvr; i++) {
        const VarInfo *var = find_var(vr[i]);
        for (k = 0; k < var->n; k++) {
            Value *x = &inst->m.v[var->first + k];
            snprintf(x->s, STR_MAX, "%s", values[pos] ? values[pos] : "");
            pos++;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    Instance *inst = instance;
    size_t i, pos = 0;
    int k;
    fmi3Status s = check_vrs(inst, "fmi3GetBinary", T_BIN, vr, nvr, nValues, 0);
    if (s != fmi3OK) return s;
    for (i = 0; i < nvr; i++) {
        const VarInfo *var = find_var(vr[i]);
        for (k = 0; k < var->n; k++) {
            const unsigned char *bin = NULL;
            size_t blen = 0;
            model_get(&inst->m, var, k, NULL, &bin, &blen);
            values[pos] = bin;
            valueSizes[pos] = blen;
            pos++;
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    Instance *inst = instance;
    size_t i, pos = 0;
    int k;
    fmi3Status s = check_vrs(inst, "fmi3SetBinary", T_BIN, vr, nvr, nValues, 1);
    if (s != fmi3OK) return s;
    for (i = 0; i < nvr; i++) {
        const VarInfo *var = find_var(vr[i]);
        for (k = 0; k < var->n; k++) {
            Value *x = &inst->m.v[var->first + k];
            size_t n = valueSizes[pos] < BIN_MAX ? valueSizes[pos] : BIN_MAX;
            if (n) memcpy(x->b, values[pos], n);
            x->blen = n;
            pos++;
        }
    }
    return fmi3OK;
}

/* ---- common functions ------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[])
{
    (void)nCategories; (void)categories;
    ((Instance *)instance)->logging_on = loggingOn ? 1 : 0;
    return fmi3OK;
}

static Instance *new_instance(fmi3String instantiationToken, fmi3Boolean loggingOn,
                              fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage)
{
    Instance *inst;
    if (!instantiationToken || strcmp(instantiationToken, TYPES_TOKEN) != 0) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "instantiationToken mismatch: expected " TYPES_TOKEN);
        return NULL;
    }
    inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->env = instanceEnvironment;
    inst->log = logMessage;
    inst->logging_on = loggingOn ? 1 : 0;
    model_reset(&inst->m);
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)resourcePath; (void)visible;
    return new_instance(instantiationToken, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)instanceName; (void)resourcePath; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (eventModeUsed) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "event mode is not supported (hasEventMode=false)");
        return NULL;
    }
    return new_instance(instantiationToken, loggingOn, instanceEnvironment, logMessage);
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption, fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "only Co-Simulation is supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((Instance *)instance)->m.time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance) { (void)instance; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance instance) { (void)instance; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance instance) { model_reset(&((Instance *)instance)->m); return fmi3OK; }

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{ (void)vr; (void)nvr; (void)values; return unsupported(instance, "fmi3GetClock"); }
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{ (void)vr; (void)nvr; (void)values; return unsupported(instance, "fmi3SetClock"); }

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState) { (void)FMUState; return unsupported(instance, "fmi3GetFMUState"); }
fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState) { (void)FMUState; return unsupported(instance, "fmi3SetFMUState"); }
fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState) { (void)FMUState; return unsupported(instance, "fmi3FreeFMUState"); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{ (void)FMUState; (void)size; return unsupported(instance, "fmi3SerializedFMUStateSize"); }
fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size)
{ (void)FMUState; (void)serializedState; (void)size; return unsupported(instance, "fmi3SerializeFMUState"); }
fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size, fmi3FMUState *FMUState)
{ (void)FMUState; (void)serializedState; (void)size; return unsupported(instance, "fmi3DeserializeFMUState"); }

/* ---- Co-Simulation ------------------------------------------------------ */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Instance *inst = instance;
    (void)noSetFMUStatePriorToCurrentPoint;
    inst->m.time = currentCommunicationPoint + communicationStepSize;
    inst->m.steps++;
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->m.time;
    return fmi3OK;
}


/* ---- Model Exchange (no states, no event indicators) -------------------- */

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged, fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    (void)instance;
    *discreteStatesNeedUpdate = fmi3False;
    *terminateSimulation = fmi3False;
    *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = fmi3False;
    *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)instance; (void)noSetFMUStatePriorToCurrentPoint;
    *enterEventMode = fmi3False;
    *terminateSimulation = fmi3False;
    return fmi3OK;
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { ((Instance *)instance)->m.time = time; return fmi3OK; }

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 x[], size_t n)
{ (void)instance; (void)x; (void)n; return fmi3OK; }
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 d[], size_t n)
{ (void)instance; (void)d; (void)n; return fmi3OK; }
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 e[], size_t n)
{ (void)instance; (void)e; (void)n; return fmi3OK; }
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t n)
{ (void)instance; (void)x; (void)n; return fmi3OK; }
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 x[], size_t n)
{ (void)instance; (void)x; (void)n; return fmi3OK; }
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *n) { (void)instance; *n = 0; return fmi3OK; }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *n) { (void)instance; *n = 0; return fmi3OK; }
