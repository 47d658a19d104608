/*
 * FMI 2.0 Co-Simulation wrapper around msd_model.h ("MassSpringDamper"),
 * or the model header named by MODEL_HEADER (../conf/ft2.c: "FeedThrough").
 *
 * Written for cosim's test-suite: small, strict about value references and
 * modes that matter to an orchestrator, and every function declared in
 * fmi2Functions.h is exported (the unsupported ones log and return
 * fmi2Error).  MSD_GUID is passed by the build script so the binary and
 * modelDescription.xml cannot drift apart.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#ifndef MODEL_HEADER
#define MODEL_HEADER "msd_model.h"
#endif
#include MODEL_HEADER

/* A model header may act in fmi2SetupExperiment (../conf/sr_model.h resets its parameters
 * there, as 20-sim exports do). */
#ifndef MSD_ON_SETUP
#define MSD_ON_SETUP(s) ((void)(s))
#endif

#ifndef MSD_GUID
#error "compile with -DMSD_GUID=\"{...}\""
#endif

typedef struct {
    MsdState s;
    char *name;
    fmi2CallbackFunctions cb;   /* copied: the importer's struct may go away */
    int logging_on;
} Instance;

static void logmsg(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

static void logmsg(Instance *inst, fmi2Status status, const char *category, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    if (!inst || !inst->cb.logger) return;
    /* Errors and warnings are always reported; everything else only with debug logging. */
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

#include "fmi2_unsupported.h"

static fmi2Status map_result(Instance *inst, MsdResult r, fmi2ValueReference vr, const char *what)
{
    switch (r) {
    case MSD_OK: return fmi2OK;
    case MSD_BAD_VR: LOG_ERROR(inst, "%s: unknown value reference %u", what, (unsigned)vr); break;
    case MSD_NOT_SETTABLE: LOG_ERROR(inst, "%s: variable %u cannot be set now", what, (unsigned)vr); break;
    case MSD_BAD_VALUE: LOG_ERROR(inst, "%s: illegal value for variable %u (m must be > 0)", what, (unsigned)vr); break;
    }
    return fmi2Error;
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
    if (!functions || !instanceName) return NULL;
    inst = calloc(1, sizeof *inst);
    if (!inst) return NULL;
    inst->cb = *functions;
    inst->logging_on = loggingOn ? 1 : 0;
    inst->name = malloc(strlen(instanceName) + 1);
    if (!inst->name) { free(inst); return NULL; }
    strcpy(inst->name, instanceName);
    if (fmuType != fmi2CoSimulation) {
        LOG_ERROR(inst, "only Co-Simulation is supported");
        free(inst->name); free(inst); return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MSD_GUID) != 0) {
        LOG_ERROR(inst, "GUID mismatch: expected " MSD_GUID);
        free(inst->name); free(inst); return NULL;
    }
    msd_defaults(&inst->s);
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
    ((Instance *)c)->s.time = startTime;
    MSD_ON_SETUP(&((Instance *)c)->s);
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    ((Instance *)c)->s.initialized = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c)
{
    msd_defaults(&((Instance *)c)->s);
    return fmi2OK;
}

/* ---- getters and setters --------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *inst = c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        /* FMI2 has no `time` variable, so VR_TIME is unknown here. */
        MsdResult r = vr[i] == VR_TIME ? MSD_BAD_VR : msd_get_real(&inst->s, vr[i], &value[i]);
        if (r != MSD_OK) return map_result(inst, r, vr[i], "fmi2GetReal");
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    Instance *inst = c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_STEPS) return map_result(inst, MSD_BAD_VR, vr[i], "fmi2GetInteger");
        value[i] = inst->s.steps;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    Instance *inst = c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_MOVING) return map_result(inst, MSD_BAD_VR, vr[i], "fmi2GetBoolean");
        value[i] = msd_moving(&inst->s) ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)value;
    return nvr ? map_result(c, MSD_BAD_VR, vr[0], "fmi2GetString") : fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *inst = c;
    size_t i;
    for (i = 0; i < nvr; i++) {
        MsdResult r = vr[i] == VR_TIME ? MSD_BAD_VR : msd_set_real(&inst->s, vr[i], value[i]);
        if (r != MSD_OK) return map_result(inst, r, vr[i], "fmi2SetReal");
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)value;
    if (!nvr) return fmi2OK;
    return map_result(c, vr[0] == VR_STEPS ? MSD_NOT_SETTABLE : MSD_BAD_VR, vr[0], "fmi2SetInteger");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    (void)value;
    if (!nvr) return fmi2OK;
    return map_result(c, vr[0] == VR_MOVING ? MSD_NOT_SETTABLE : MSD_BAD_VR, vr[0], "fmi2SetBoolean");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)value;
    return nvr ? map_result(c, MSD_BAD_VR, vr[0], "fmi2SetString") : fmi2OK;
}

/* ---- FMU state: a heap copy of MsdState ------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *inst = c;
    if (!*FMUstate) *FMUstate = malloc(sizeof(MsdState));
    if (!*FMUstate) { LOG_ERROR(inst, "out of memory"); return fmi2Error; }
    memcpy(*FMUstate, &inst->s, sizeof(MsdState));
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    if (!FMUstate) { LOG_ERROR((Instance *)c, "fmi2SetFMUstate: NULL state"); return fmi2Error; }
    memcpy(&((Instance *)c)->s, FMUstate, sizeof(MsdState));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)c;
    if (FMUstate) { free(*FMUstate); *FMUstate = NULL; }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)c; (void)FMUstate;
    *size = sizeof(MsdState);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    if (size != sizeof(MsdState)) { LOG_ERROR((Instance *)c, "fmi2SerializeFMUstate: wrong size"); return fmi2Error; }
    memcpy(serializedState, FMUstate, sizeof(MsdState));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate)
{
    if (size != sizeof(MsdState)) { LOG_ERROR((Instance *)c, "fmi2DeSerializeFMUstate: wrong size"); return fmi2Error; }
    if (!*FMUstate) *FMUstate = malloc(sizeof(MsdState));
    if (!*FMUstate) { LOG_ERROR((Instance *)c, "out of memory"); return fmi2Error; }
    memcpy(*FMUstate, serializedState, sizeof(MsdState));
    return fmi2OK;
}

/* ---- Co-Simulation ------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *inst = c;
    const char *msg = NULL;
    (void)noSetFMUStatePriorToCurrentPoint;
    switch (msd_do_step(&inst->s, currentCommunicationPoint, communicationStepSize, &msg)) {
    case MSD_STEP_OK: return fmi2OK;
    case MSD_STEP_TERMINATE:   /* FMI 2.0 section 4.2.2: Discard, then fmi2Terminated = true */
        logmsg(inst, fmi2Discard, "logStatusWarning", "t=%g: %s", inst->s.time, msg);
        return fmi2Discard;
    case MSD_STEP_WARNING:
        logmsg(inst, fmi2Warning, "logStatusWarning", "t=%g: %s", inst->s.time, msg);
        return fmi2Warning;
    default:
        LOG_ERROR(inst, "t=%g: %s", currentCommunicationPoint + communicationStepSize, msg);
        return fmi2Error;
    }
}

/* doStep is synchronous, so only the "last successful time" and "terminated" queries make sense. */
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = ((Instance *)c)->s.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s != fmi2Terminated) return fmi2Discard;
    *value = msd_terminated(&((Instance *)c)->s) ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)c; (void)s; (void)value;
    return fmi2Discard;
}
