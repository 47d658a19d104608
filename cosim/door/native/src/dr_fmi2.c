/* FMI 2.0 co-simulation entry points of the native door-and-robot plant (DoorRobotNative.fmu).
 * A thin layer over dr_core.c; every function of fmi2Functions.h is exported (the ones that do
 * not apply to a co-simulation FMU without state saving log and return fmi2Error). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "dr_core.h"

#ifndef DR_GUID
#error "compile with -DDR_GUID=\"{...}\""
#endif

typedef struct {
  dr_plant* p;
  char* name;
  fmi2CallbackFunctions cb;
  int terminated;
} Inst;

static void log_cb(void* env, int status, const char* category, const char* msg) {
  Inst* in = (Inst*)env;
  if (in && in->cb.logger)
    in->cb.logger(in->cb.componentEnvironment, in->name, (fmi2Status)status, category, "%s", msg);
}

static fmi2Status unsupported(fmi2Component c, const char* fn) {
  Inst* in = (Inst*)c;
  if (in) dr_logf(in->p, DR_ERROR, "%s is not supported by this FMU", fn);
  return fmi2Error;
}

/* "file:///a/b%20c/resources" -> "/a/b c/resources" */
static int uri_to_path(const char* uri, char* out, size_t n) {
  const char* s = uri;
  if (!s) return -1;
  if (strncmp(s, "file://", 7) == 0) {
    s += 7;
    if (strncmp(s, "localhost/", 10) == 0) s += 9;
  } else if (strncmp(s, "file:", 5) == 0) {
    s += 5;
  }
  size_t k = 0;
  for (; *s && k + 1 < n; s++) {
    if (*s == '%' && s[1] && s[2]) {
      char hex[3] = {s[1], s[2], 0};
      out[k++] = (char)strtol(hex, NULL, 16);
      s += 2;
    } else {
      out[k++] = *s;
    }
  }
  out[k] = 0;
  return 0;
}

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
  (void)nCategories;
  (void)categories;
  if (!c) return fmi2Error;
  ((Inst*)c)->p->debug = loggingOn ? 1 : 0;
  return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
  (void)visible;
  if (!functions) return NULL;
  Inst tmp = {0};
  tmp.cb = *functions;
  tmp.name = (char*)(instanceName ? instanceName : "DoorRobotNative");
  if (fmuType != fmi2CoSimulation) {
    if (functions->logger)
      functions->logger(functions->componentEnvironment, tmp.name, fmi2Error, "logStatusError",
                        "DoorRobotNative supports co-simulation only");
    return NULL;
  }
  if (!fmuGUID || strcmp(fmuGUID, DR_GUID) != 0) {
    if (functions->logger)
      functions->logger(functions->componentEnvironment, tmp.name, fmi2Error, "logStatusError",
                        "GUID mismatch: %s (expected %s)", fmuGUID ? fmuGUID : "(null)", DR_GUID);
    return NULL;
  }
  char path[4096];
  if (!fmuResourceLocation || uri_to_path(fmuResourceLocation, path, sizeof path) != 0) {
    if (functions->logger)
      functions->logger(functions->componentEnvironment, tmp.name, fmi2Error, "logStatusError",
                        "no resource location: the MJCF model is in the FMU's resources/");
    return NULL;
  }
  Inst* in = (Inst*)calloc(1, sizeof(Inst));
  if (!in) return NULL;
  in->cb = *functions;
  in->name = strdup(tmp.name);
  in->p = dr_new(path, log_cb, in);
  if (!in->p) {
    free(in->name);
    free(in);
    return NULL;
  }
  in->p->debug = loggingOn ? 1 : 0;
  return in;
}

void fmi2FreeInstance(fmi2Component c) {
  Inst* in = (Inst*)c;
  if (!in) return;
  dr_free(in->p);
  free(in->name);
  free(in);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
  (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
  if (!c) return fmi2Error;
  ((Inst*)c)->p->time = startTime;
  return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { return c ? fmi2OK : fmi2Error; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
  if (!c) return fmi2Error;
  dr_plant* p = ((Inst*)c)->p;
  return dr_initialize(p, p->time) == DR_OK ? fmi2OK : fmi2Error;
}

fmi2Status fmi2Terminate(fmi2Component c) {
  if (!c) return fmi2Error;
  ((Inst*)c)->terminated = 1;
  return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
  if (!c) return fmi2Error;
  ((Inst*)c)->terminated = 0;
  return dr_reset(((Inst*)c)->p) == DR_OK ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
  if (!c) return fmi2Error;
  dr_plant* p = ((Inst*)c)->p;
  for (size_t i = 0; i < nvr; i++)
    if (dr_get_real(p, vr[i], &value[i]) != DR_OK) return fmi2Error;
  return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
  if (!c) return fmi2Error;
  dr_plant* p = ((Inst*)c)->p;
  for (size_t i = 0; i < nvr; i++) {
    int x;
    if (dr_get_int(p, vr[i], &x) != DR_OK) return fmi2Error;
    value[i] = x;
  }
  return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
  if (!c) return fmi2Error;
  dr_plant* p = ((Inst*)c)->p;
  for (size_t i = 0; i < nvr; i++) {
    int b;
    if (dr_get_bool(p, vr[i], &b) != DR_OK) return fmi2Error;
    value[i] = b ? fmi2True : fmi2False;
  }
  return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
  (void)vr; (void)value;
  if (nvr == 0) return fmi2OK;
  return unsupported(c, "fmi2GetString (the FMU has no String variables)");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
  if (!c) return fmi2Error;
  dr_plant* p = ((Inst*)c)->p;
  for (size_t i = 0; i < nvr; i++)
    if (dr_set_real(p, vr[i], value[i]) != DR_OK) return fmi2Error;
  return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
  if (!c) return fmi2Error;
  dr_plant* p = ((Inst*)c)->p;
  for (size_t i = 0; i < nvr; i++)
    if (dr_set_int(p, vr[i], value[i]) != DR_OK) return fmi2Error;
  return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
  if (!c) return fmi2Error;
  dr_plant* p = ((Inst*)c)->p;
  for (size_t i = 0; i < nvr; i++)
    if (dr_set_bool(p, vr[i], value[i] != fmi2False) != DR_OK) return fmi2Error;
  return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
  (void)vr; (void)value;
  if (nvr == 0) return fmi2OK;
  return unsupported(c, "fmi2SetString (the FMU has no String variables)");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* s) { (void)s; return unsupported(c, "fmi2GetFMUstate"); }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; return unsupported(c, "fmi2SetFMUstate"); }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* s) { (void)s; return unsupported(c, "fmi2FreeFMUstate"); }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t* n) {
  (void)s; (void)n;
  return unsupported(c, "fmi2SerializedFMUstateSize");
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
  (void)s; (void)b; (void)n;
  return unsupported(c, "fmi2SerializeFMUstate");
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate* s) {
  (void)s; (void)b; (void)n;
  return unsupported(c, "fmi2DeSerializeFMUstate");
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference k[], size_t nk, const fmi2Real dk[], fmi2Real du[]) {
  (void)u; (void)nu; (void)k; (void)nk; (void)dk; (void)du;
  return unsupported(c, "fmi2GetDirectionalDerivative");
}
fmi2Status fmi2EnterEventMode(fmi2Component c) { return unsupported(c, "fmi2EnterEventMode"); }
fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo* e) { (void)e; return unsupported(c, "fmi2NewDiscreteStates"); }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) { return unsupported(c, "fmi2EnterContinuousTimeMode"); }
fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean n, fmi2Boolean* e, fmi2Boolean* t) {
  (void)n; (void)e; (void)t;
  return unsupported(c, "fmi2CompletedIntegratorStep");
}
fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) { (void)t; return unsupported(c, "fmi2SetTime"); }
fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t n) { (void)x; (void)n; return unsupported(c, "fmi2SetContinuousStates"); }
fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real x[], size_t n) { (void)x; (void)n; return unsupported(c, "fmi2GetDerivatives"); }
fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real x[], size_t n) { (void)x; (void)n; return unsupported(c, "fmi2GetEventIndicators"); }
fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t n) { (void)x; (void)n; return unsupported(c, "fmi2GetContinuousStates"); }
fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t n) { (void)x; (void)n; return unsupported(c, "fmi2GetNominalsOfContinuousStates"); }

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
  (void)vr; (void)nvr; (void)order; (void)value;
  return unsupported(c, "fmi2SetRealInputDerivatives");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
  (void)vr; (void)nvr; (void)order; (void)value;
  return unsupported(c, "fmi2GetRealOutputDerivatives");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
  (void)noSetFMUStatePriorToCurrentPoint;
  if (!c) return fmi2Error;
  return dr_do_step(((Inst*)c)->p, currentCommunicationPoint, communicationStepSize) == DR_OK ? fmi2OK : fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return unsupported(c, "fmi2CancelStep"); }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status* value) {
  (void)s; (void)value;
  return unsupported(c, "fmi2GetStatus");
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real* value) {
  if (c && s == fmi2LastSuccessfulTime) {
    *value = ((Inst*)c)->p->time;
    return fmi2OK;
  }
  return unsupported(c, "fmi2GetRealStatus");
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer* value) {
  (void)s; (void)value;
  return unsupported(c, "fmi2GetIntegerStatus");
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value) {
  if (c && s == fmi2Terminated) {
    *value = fmi2False;
    return fmi2OK;
  }
  (void)value;
  return unsupported(c, "fmi2GetBooleanStatus");
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String* value) {
  (void)s; (void)value;
  return unsupported(c, "fmi2GetStringStatus");
}
