/* FMI 3.0 co-simulation entry points of the native door-and-robot plant (DoorRobotNative3.fmu).
 * The same core as the FMI 2.0 build (dr_core.c); the independent variable `time` has the value
 * reference DR_NVARS. Functions that do not apply (model exchange, scheduled execution, clocks,
 * state saving, derivatives) log and return fmi3Error. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "dr_core.h"

#ifndef DR_TOKEN
#error "compile with -DDR_TOKEN=\"{...}\""
#endif

typedef struct {
  dr_plant* p;
  fmi3InstanceEnvironment env;
  fmi3LogMessageCallback log;
} Inst;

static void log_cb(void* env, int status, const char* category, const char* msg) {
  Inst* in = (Inst*)env;
  if (in && in->log) in->log(in->env, (fmi3Status)status, category, msg);
}

static fmi3Status unsupported(fmi3Instance c, const char* fn) {
  if (c) dr_logf(((Inst*)c)->p, DR_ERROR, "%s is not supported by this FMU", fn);
  return fmi3Error;
}

static int sizes_ok(Inst* in, size_t nvr, size_t nValues, const char* fn) {
  if (nvr == nValues) return 1;
  dr_logf(in->p, DR_ERROR, "%s: nValues (%zu) != nValueReferences (%zu): every variable is a scalar", fn, nValues, nvr);
  return 0;
}

const char* fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t n, const fmi3String cats[]) {
  (void)n; (void)cats;
  if (!c) return fmi3Error;
  ((Inst*)c)->p->debug = loggingOn ? 1 : 0;
  return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible,
                                          fmi3Boolean loggingOn, fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
  (void)name; (void)token; (void)res; (void)visible; (void)loggingOn;
  if (log) log(env, fmi3Error, "logStatusError", "DoorRobotNative3 supports co-simulation only");
  return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference req[], size_t nreq, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback upd) {
  (void)name; (void)visible; (void)earlyReturnAllowed; (void)req; (void)nreq; (void)upd;
  if (!token || strcmp(token, DR_TOKEN) != 0) {
    if (log) log(env, fmi3Error, "logStatusError", "instantiationToken mismatch: expected " DR_TOKEN);
    return NULL;
  }
  if (eventModeUsed) {
    if (log) log(env, fmi3Error, "logStatusError", "event mode is not supported (hasEventMode=false)");
    return NULL;
  }
  if (!resourcePath || !*resourcePath) {
    if (log) log(env, fmi3Error, "logStatusError", "no resourcePath: the MJCF model is in the FMU's resources/");
    return NULL;
  }
  Inst* in = (Inst*)calloc(1, sizeof(Inst));
  if (!in) return NULL;
  in->env = env;
  in->log = log;
  in->p = dr_new(resourcePath, log_cb, in);
  if (!in->p) {
    free(in);
    return NULL;
  }
  in->p->debug = loggingOn ? 1 : 0;
  return in;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                               fmi3ClockUpdateCallback cu, fmi3LockPreemptionCallback lp,
                                               fmi3UnlockPreemptionCallback up) {
  (void)name; (void)token; (void)res; (void)visible; (void)loggingOn; (void)cu; (void)lp; (void)up;
  if (log) log(env, fmi3Error, "logStatusError", "DoorRobotNative3 supports co-simulation only");
  return NULL;
}

void fmi3FreeInstance(fmi3Instance c) {
  if (!c) return;
  dr_free(((Inst*)c)->p);
  free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDef, fmi3Float64 tol, fmi3Float64 startTime,
                                       fmi3Boolean stopDef, fmi3Float64 stopTime) {
  (void)tolDef; (void)tol; (void)stopDef; (void)stopTime;
  if (!c) return fmi3Error;
  ((Inst*)c)->p->time = startTime;
  return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
  if (!c) return fmi3Error;
  dr_plant* p = ((Inst*)c)->p;
  return dr_initialize(p, p->time) == DR_OK ? fmi3OK : fmi3Error;
}

fmi3Status fmi3EnterEventMode(fmi3Instance c) { return unsupported(c, "fmi3EnterEventMode"); }
fmi3Status fmi3Terminate(fmi3Instance c) { return c ? fmi3OK : fmi3Error; }
fmi3Status fmi3Reset(fmi3Instance c) {
  if (!c) return fmi3Error;
  return dr_reset(((Inst*)c)->p) == DR_OK ? fmi3OK : fmi3Error;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nValues) {
  if (!c) return fmi3Error;
  Inst* in = (Inst*)c;
  if (!sizes_ok(in, nvr, nValues, "fmi3GetFloat64")) return fmi3Error;
  for (size_t i = 0; i < nvr; i++) {
    if (vr[i] == DR_NVARS) {
      values[i] = in->p->time;
      continue;
    }
    if (dr_get_real(in->p, vr[i], &values[i]) != DR_OK) return fmi3Error;
  }
  return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[], size_t nValues) {
  if (!c) return fmi3Error;
  Inst* in = (Inst*)c;
  if (!sizes_ok(in, nvr, nValues, "fmi3SetFloat64")) return fmi3Error;
  for (size_t i = 0; i < nvr; i++)
    if (dr_set_real(in->p, vr[i], values[i]) != DR_OK) return fmi3Error;
  return fmi3OK;
}

fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[], size_t nValues) {
  if (!c) return fmi3Error;
  Inst* in = (Inst*)c;
  if (!sizes_ok(in, nvr, nValues, "fmi3GetBoolean")) return fmi3Error;
  for (size_t i = 0; i < nvr; i++) {
    int b;
    if (dr_get_bool(in->p, vr[i], &b) != DR_OK) return fmi3Error;
    values[i] = b ? fmi3True : fmi3False;
  }
  return fmi3OK;
}

fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[], size_t nValues) {
  if (!c) return fmi3Error;
  Inst* in = (Inst*)c;
  if (!sizes_ok(in, nvr, nValues, "fmi3SetBoolean")) return fmi3Error;
  for (size_t i = 0; i < nvr; i++)
    if (dr_set_bool(in->p, vr[i], values[i] ? 1 : 0) != DR_OK) return fmi3Error;
  return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[], size_t nValues) {
  if (!c) return fmi3Error;
  Inst* in = (Inst*)c;
  if (!sizes_ok(in, nvr, nValues, "fmi3GetInt32")) return fmi3Error;
  for (size_t i = 0; i < nvr; i++) {
    int x;
    if (dr_get_int(in->p, vr[i], &x) != DR_OK) return fmi3Error;
    values[i] = x;
  }
  return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[], size_t nValues) {
  if (!c) return fmi3Error;
  Inst* in = (Inst*)c;
  if (!sizes_ok(in, nvr, nValues, "fmi3SetInt32")) return fmi3Error;
  for (size_t i = 0; i < nvr; i++)
    if (dr_set_int(in->p, vr[i], values[i]) != DR_OK) return fmi3Error;
  return fmi3OK;
}

static fmi3Status none_of_type(fmi3Instance c, const char* fn, size_t nvr) {
  if (nvr == 0) return fmi3OK;
  if (c) dr_logf(((Inst*)c)->p, DR_ERROR, "%s: the FMU has no variables of this type", fn);
  return fmi3Error;
}

#define NONE_OF(Name, T)                                                                                    \
  fmi3Status fmi3Get##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, T values[], size_t n) { \
    (void)vr; (void)values; (void)n;                                                                        \
    return none_of_type(c, "fmi3Get" #Name, nvr);                                                           \
  }                                                                                                         \
  fmi3Status fmi3Set##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const T values[],     \
                           size_t n) {                                                                      \
    (void)vr; (void)values; (void)n;                                                                        \
    return none_of_type(c, "fmi3Set" #Name, nvr);                                                           \
  }

NONE_OF(Float32, fmi3Float32)
NONE_OF(Int8, fmi3Int8)
NONE_OF(UInt8, fmi3UInt8)
NONE_OF(Int16, fmi3Int16)
NONE_OF(UInt16, fmi3UInt16)
NONE_OF(UInt32, fmi3UInt32)
NONE_OF(Int64, fmi3Int64)
NONE_OF(UInt64, fmi3UInt64)
NONE_OF(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t sz[], fmi3Binary v[], size_t n) {
  (void)vr; (void)sz; (void)v; (void)n;
  return none_of_type(c, "fmi3GetBinary", nvr);
}
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t sz[], const fmi3Binary v[],
                         size_t n) {
  (void)vr; (void)sz; (void)v; (void)n;
  return none_of_type(c, "fmi3SetBinary", nvr);
}
fmi3Status fmi3GetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Clock v[]) {
  (void)vr; (void)v;
  return none_of_type(c, "fmi3GetClock", nvr);
}
fmi3Status fmi3SetClock(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock v[]) {
  (void)vr; (void)v;
  return none_of_type(c, "fmi3SetClock", nvr);
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance c, fmi3ValueReference vr, size_t* n) {
  (void)vr; (void)n;
  return unsupported(c, "fmi3GetNumberOfVariableDependencies");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance c, fmi3ValueReference dep, size_t a[], fmi3ValueReference b[],
                                       size_t e[], fmi3DependencyKind k[], size_t n) {
  (void)dep; (void)a; (void)b; (void)e; (void)k; (void)n;
  return unsupported(c, "fmi3GetVariableDependencies");
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[],
                                        size_t nk, const fmi3Float64 s[], size_t ns, fmi3Float64 r[], size_t nr) {
  (void)u; (void)nu; (void)k; (void)nk; (void)s; (void)ns; (void)r; (void)nr;
  return unsupported(c, "fmi3GetDirectionalDerivative");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance c, const fmi3ValueReference u[], size_t nu, const fmi3ValueReference k[],
                                    size_t nk, const fmi3Float64 s[], size_t ns, fmi3Float64 r[], size_t nr) {
  (void)u; (void)nu; (void)k; (void)nk; (void)s; (void)ns; (void)r; (void)nr;
  return unsupported(c, "fmi3GetAdjointDerivative");
}
fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState* s) { (void)s; return unsupported(c, "fmi3GetFMUState"); }
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState s) { (void)s; return unsupported(c, "fmi3SetFMUState"); }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState* s) { (void)s; return unsupported(c, "fmi3FreeFMUState"); }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState s, size_t* n) {
  (void)s; (void)n;
  return unsupported(c, "fmi3SerializedFMUStateSize");
}
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState s, fmi3Byte b[], size_t n) {
  (void)s; (void)b; (void)n;
  return unsupported(c, "fmi3SerializeFMUState");
}
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte b[], size_t n, fmi3FMUState* s) {
  (void)s; (void)b; (void)n;
  return unsupported(c, "fmi3DeserializeFMUState");
}
fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { return unsupported(c, "fmi3EnterConfigurationMode"); }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { return unsupported(c, "fmi3ExitConfigurationMode"); }
fmi3Status fmi3GetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 iv[],
                                  fmi3IntervalQualifier q[]) {
  (void)vr; (void)nvr; (void)iv; (void)q;
  return unsupported(c, "fmi3GetIntervalDecimal");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 a[], fmi3UInt64 b[],
                                   fmi3IntervalQualifier q[]) {
  (void)vr; (void)nvr; (void)a; (void)b; (void)q;
  return unsupported(c, "fmi3GetIntervalFraction");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 s[]) {
  (void)vr; (void)nvr; (void)s;
  return unsupported(c, "fmi3GetShiftDecimal");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 a[], fmi3UInt64 b[]) {
  (void)vr; (void)nvr; (void)a; (void)b;
  return unsupported(c, "fmi3GetShiftFraction");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 iv[]) {
  (void)vr; (void)nvr; (void)iv;
  return unsupported(c, "fmi3SetIntervalDecimal");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 a[],
                                   const fmi3UInt64 b[]) {
  (void)vr; (void)nvr; (void)a; (void)b;
  return unsupported(c, "fmi3SetIntervalFraction");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 s[]) {
  (void)vr; (void)nvr; (void)s;
  return unsupported(c, "fmi3SetShiftDecimal");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 a[],
                                const fmi3UInt64 b[]) {
  (void)vr; (void)nvr; (void)a; (void)b;
  return unsupported(c, "fmi3SetShiftFraction");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance c) { return unsupported(c, "fmi3EvaluateDiscreteStates"); }
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean* a, fmi3Boolean* b, fmi3Boolean* d, fmi3Boolean* e,
                                    fmi3Boolean* f, fmi3Float64* g) {
  (void)a; (void)b; (void)d; (void)e; (void)f; (void)g;
  return unsupported(c, "fmi3UpdateDiscreteStates");
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance c) { return unsupported(c, "fmi3EnterContinuousTimeMode"); }
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance c, fmi3Boolean n, fmi3Boolean* e, fmi3Boolean* t) {
  (void)n; (void)e; (void)t;
  return unsupported(c, "fmi3CompletedIntegratorStep");
}
fmi3Status fmi3SetTime(fmi3Instance c, fmi3Float64 t) { (void)t; return unsupported(c, "fmi3SetTime"); }
fmi3Status fmi3SetContinuousStates(fmi3Instance c, const fmi3Float64 x[], size_t n) {
  (void)x; (void)n;
  return unsupported(c, "fmi3SetContinuousStates");
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance c, fmi3Float64 x[], size_t n) {
  (void)x; (void)n;
  return unsupported(c, "fmi3GetContinuousStateDerivatives");
}
fmi3Status fmi3GetEventIndicators(fmi3Instance c, fmi3Float64 x[], size_t n) {
  (void)x; (void)n;
  return unsupported(c, "fmi3GetEventIndicators");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
  (void)x; (void)n;
  return unsupported(c, "fmi3GetContinuousStates");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance c, fmi3Float64 x[], size_t n) {
  (void)x; (void)n;
  return unsupported(c, "fmi3GetNominalsOfContinuousStates");
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance c, size_t* n) { (void)n; return unsupported(c, "fmi3GetNumberOfEventIndicators"); }
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance c, size_t* n) { (void)n; return unsupported(c, "fmi3GetNumberOfContinuousStates"); }
fmi3Status fmi3EnterStepMode(fmi3Instance c) { return c ? fmi3OK : fmi3Error; }
fmi3Status fmi3GetOutputDerivatives(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 o[],
                                    fmi3Float64 v[], size_t n) {
  (void)vr; (void)nvr; (void)o; (void)v; (void)n;
  return unsupported(c, "fmi3GetOutputDerivatives");
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior, fmi3Boolean* eventHandlingNeeded,
                      fmi3Boolean* terminateSimulation, fmi3Boolean* earlyReturn, fmi3Float64* lastSuccessfulTime) {
  (void)noSetPrior;
  if (!c) return fmi3Error;
  dr_plant* p = ((Inst*)c)->p;
  int rc = dr_do_step(p, t, h);
  if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
  if (terminateSimulation) *terminateSimulation = fmi3False;
  if (earlyReturn) *earlyReturn = fmi3False;
  if (lastSuccessfulTime) *lastSuccessfulTime = p->time;
  return rc == DR_OK ? fmi3OK : fmi3Error;
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance c, fmi3ValueReference clk, fmi3Float64 t) {
  (void)clk; (void)t;
  return unsupported(c, "fmi3ActivateModelPartition");
}
