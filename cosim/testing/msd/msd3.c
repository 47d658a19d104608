/*
 * FMI 3.0 Co-Simulation wrapper around msd_model.h ("MassSpringDamper3"),
 * or the model header named by MODEL_HEADER (../conf/ft3.c: "FeedThrough3").
 *
 * Same physics and value references as the FMI 2.0 variant, plus the
 * mandatory independent variable `time` (VR 0).  Every function declared
 * in fmi3Functions.h is exported; the unsupported ones log and return
 * fmi3Error.  MSD_TOKEN (the instantiationToken) comes from the build
 * script so binary and modelDescription.xml cannot drift apart.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#ifndef MODEL_HEADER
#define MODEL_HEADER "msd_model.h"
#endif
#include MODEL_HEADER

#ifndef MSD_TOKEN
#error "compile with -DMSD_TOKEN=\"{...}\""
#endif

typedef struct {
    MsdState s;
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
    /* Errors and warnings are always reported; everything else only with debug logging. */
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

#include "fmi3_unsupported.h"

static fmi3Status map_result(Instance *inst, MsdResult r, fmi3ValueReference vr, const char *what)
{
    switch (r) {
    case MSD_OK: return fmi3OK;
    case MSD_BAD_VR: LOG_ERROR(inst, "%s: unknown value reference %u", what, (unsigned)vr); break;
    case MSD_NOT_SETTABLE: LOG_ERROR(inst, "%s: variable %u cannot be set now", what, (unsigned)vr); break;
    case MSD_BAD_VALUE: LOG_ERROR(inst, "%s: illegal value for variable %u (m must be > 0)", what, (unsigned)vr); break;
    }
    return fmi3Error;
}

/* All variables are scalars, so nValues must equal nValueReferences. */
static int bad_sizes(Instance *inst, size_t nvr, size_t nValues, const char *what)
{
    if (nvr == nValues) return 0;
    LOG_ERROR(inst, "%s: nValues (%zu) != nValueReferences (%zu)", what, nValues, nvr);
    return 1;
}

/* ---- common functions ------------------------------------------------ */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[])
{
    (void)nCategories; (void)categories;
    ((Instance *)instance)->logging_on = loggingOn ? 1 : 0;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "only Co-Simulation is supported");
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Instance *inst;
    (void)instanceName; (void)resourcePath; (void)visible; (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables; (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (!instantiationToken || strcmp(instantiationToken, MSD_TOKEN) != 0) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "instantiationToken mismatch: expected " MSD_TOKEN);
        return NULL;
    }
    if (eventModeUsed) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "event mode is not supported (hasEventMode=false)");
        return NULL;
    }
    inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->env = instanceEnvironment;
    inst->log = logMessage;
    inst->logging_on = loggingOn ? 1 : 0;
    msd_defaults(&inst->s);
    return inst;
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
    ((Instance *)instance)->s.time = startTime;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    ((Instance *)instance)->s.initialized = 1;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3Reset(fmi3Instance instance)
{
    msd_defaults(&((Instance *)instance)->s);
    return fmi3OK;
}

/* ---- getters and setters of the variables that exist ------------------ */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nValues)
{
    Instance *inst = instance;
    size_t i;
    if (bad_sizes(inst, nvr, nValues, "fmi3GetFloat64")) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        MsdResult r = msd_get_real(&inst->s, vr[i], &values[i]);
        if (r != MSD_OK) return map_result(inst, r, vr[i], "fmi3GetFloat64");
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[], size_t nValues)
{
    Instance *inst = instance;
    size_t i;
    if (bad_sizes(inst, nvr, nValues, "fmi3SetFloat64")) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        MsdResult r = msd_set_real(&inst->s, vr[i], values[i]);
        if (r != MSD_OK) return map_result(inst, r, vr[i], "fmi3SetFloat64");
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[], size_t nValues)
{
    Instance *inst = instance;
    size_t i;
    if (bad_sizes(inst, nvr, nValues, "fmi3GetInt32")) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_STEPS) return map_result(inst, MSD_BAD_VR, vr[i], "fmi3GetInt32");
        values[i] = inst->s.steps;
    }
    return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[], size_t nValues)
{
    Instance *inst = instance;
    size_t i;
    if (bad_sizes(inst, nvr, nValues, "fmi3GetBoolean")) return fmi3Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_MOVING) return map_result(inst, MSD_BAD_VR, vr[i], "fmi3GetBoolean");
        values[i] = msd_moving(&inst->s) ? fmi3True : fmi3False;
    }
    return fmi3OK;
}

/* Outputs exist for these types but can never be set. */
fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[], size_t nValues)
{
    (void)values; (void)nValues;
    if (!nvr) return fmi3OK;
    return map_result(instance, vr[0] == VR_STEPS ? MSD_NOT_SETTABLE : MSD_BAD_VR, vr[0], "fmi3SetInt32");
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[], size_t nValues)
{
    (void)values; (void)nValues;
    if (!nvr) return fmi3OK;
    return map_result(instance, vr[0] == VR_MOVING ? MSD_NOT_SETTABLE : MSD_BAD_VR, vr[0], "fmi3SetBoolean");
}

/* ---- types without variables: any value reference is unknown --------- */

static fmi3Status no_variables(fmi3Instance instance, const char *fn, const fmi3ValueReference vr[], size_t nvr)
{
    return nvr ? map_result(instance, MSD_BAD_VR, vr[0], fn) : fmi3OK;
}

#define NO_VARIABLES(Name, T)                                                                            \
    fmi3Status fmi3Get##Name(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,          \
                             T values[], size_t nValues)                                                 \
    { (void)values; (void)nValues; return no_variables(instance, "fmi3Get" #Name, vr, nvr); }            \
    fmi3Status fmi3Set##Name(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,          \
                             const T values[], size_t nValues)                                           \
    { (void)values; (void)nValues; return no_variables(instance, "fmi3Set" #Name, vr, nvr); }

NO_VARIABLES(Float32, fmi3Float32)
NO_VARIABLES(Int8, fmi3Int8)
NO_VARIABLES(UInt8, fmi3UInt8)
NO_VARIABLES(Int16, fmi3Int16)
NO_VARIABLES(UInt16, fmi3UInt16)
NO_VARIABLES(UInt32, fmi3UInt32)
NO_VARIABLES(Int64, fmi3Int64)
NO_VARIABLES(UInt64, fmi3UInt64)
NO_VARIABLES(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return no_variables(instance, "fmi3GetBinary", vr, nvr);
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes; (void)values; (void)nValues;
    return no_variables(instance, "fmi3SetBinary", vr, nvr);
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    (void)values;
    return no_variables(instance, "fmi3GetClock", vr, nvr);
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    (void)values;
    return no_variables(instance, "fmi3SetClock", vr, nvr);
}

/* ---- FMU state: a heap copy of MsdState ------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance *inst = instance;
    if (!*FMUState) *FMUState = malloc(sizeof(MsdState));
    if (!*FMUState) { LOG_ERROR(inst, "out of memory"); return fmi3Error; }
    memcpy(*FMUState, &inst->s, sizeof(MsdState));
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    if (!FMUState) { LOG_ERROR((Instance *)instance, "fmi3SetFMUState: NULL state"); return fmi3Error; }
    memcpy(&((Instance *)instance)->s, FMUState, sizeof(MsdState));
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    (void)instance;
    if (FMUState) { free(*FMUState); *FMUState = NULL; }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    (void)instance; (void)FMUState;
    *size = sizeof(MsdState);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size)
{
    if (size != sizeof(MsdState)) { LOG_ERROR((Instance *)instance, "fmi3SerializeFMUState: wrong size"); return fmi3Error; }
    memcpy(serializedState, FMUState, sizeof(MsdState));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size, fmi3FMUState *FMUState)
{
    if (size != sizeof(MsdState)) { LOG_ERROR((Instance *)instance, "fmi3DeserializeFMUState: wrong size"); return fmi3Error; }
    if (!*FMUState) *FMUState = malloc(sizeof(MsdState));   /* reuse a given state */
    if (!*FMUState) { LOG_ERROR((Instance *)instance, "out of memory"); return fmi3Error; }
    memcpy(*FMUState, serializedState, sizeof(MsdState));
    return fmi3OK;
}

/* ---- Co-Simulation ------------------------------------------------------ */

fmi3Status fmi3EnterStepMode(fmi3Instance instance) { (void)instance; return fmi3OK; }

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Instance *inst = instance;
    const char *msg = NULL;
    MsdStep result;
    (void)noSetFMUStatePriorToCurrentPoint;
    result = msd_do_step(&inst->s, currentCommunicationPoint, communicationStepSize, &msg);
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    if (lastSuccessfulTime) *lastSuccessfulTime = inst->s.time;
    switch (result) {
    case MSD_STEP_OK: return fmi3OK;
    case MSD_STEP_TERMINATE:   /* the step is complete; the FMU asks to end the simulation */
        if (terminateSimulation) *terminateSimulation = fmi3True;
        logmsg(inst, fmi3OK, "logStatusWarning", "t=%g: %s", inst->s.time, msg);
        return fmi3OK;
    case MSD_STEP_WARNING:
        logmsg(inst, fmi3Warning, "logStatusWarning", "t=%g: %s", inst->s.time, msg);
        return fmi3Warning;
    default:
        LOG_ERROR(inst, "t=%g: %s", currentCommunicationPoint + communicationStepSize, msg);
        return fmi3Error;
    }
}

