/*
 * "Faulty": an FMI 2.0 Co-Simulation FMU that fails the ways real ones do, for cosim's tests.
 *
 * y' = u + 1 (so y = t when u = 0); from the first doStep whose end reaches `fault_at` it does
 * what `fault` says:
 *   0 nothing        1 segfault (write through NULL)   2 abort()        3 exit(3)
 *   4 hang (sleeps forever, ignoring signals' return) 5 return fmi2Error (with a log message)
 *   6 output y = NaN 7 leak `leak_mb` MB per step (touched)  8 busy hang (spins)
 *   9 return fmi2Fatal  10 return fmi2Discard (without ending the simulation)
 * `fault_in` = 1 moves the fault into fmi2GetReal, 2 into fmi2ExitInitializationMode,
 * 3 into fmi2SetReal (of the input u, from `fault_at` on), 4 into fmi2Terminate, 5 into
 * fmi2FreeInstance (both at the end of the run, whatever `fault_at`).
 */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"

#ifndef FAULTY_GUID
#error "compile with -DFAULTY_GUID=\"{...}\""
#endif

enum { VR_U = 1, VR_Y = 2, VR_FAULT = 3, VR_FAULT_AT = 4, VR_LEAK_MB = 5, VR_FAULT_IN = 6, VR_STEPS = 7 };

typedef struct {
    double time, u, y, fault_at, leak_mb;
    int fault, fault_in, steps, faulted;
    fmi2CallbackFunctions cb;
    char name[128];
} Inst;

static void logerr(Inst *s, const char *msg)
{
    if (s->cb.logger) s->cb.logger(s->cb.componentEnvironment, s->name, fmi2Error, "logStatusError", "%s", msg);
}

static volatile int *null_ptr = NULL;
static char *volatile leak_head = NULL;

static fmi2Status do_fault(Inst *s)
{
    s->faulted = 1;
    switch (s->fault) {
    case 1: *null_ptr = 42; break;
    case 2: abort();
    case 3: exit(3);
    case 4: for (;;) sleep(1);
    case 5: logerr(s, "fault=5: the model failed on purpose"); return fmi2Error;
    case 6: s->y = NAN; break;
    case 7: {   /* chained through a volatile global so the compiler cannot drop it */
        size_t n = (size_t)(s->leak_mb * 1024 * 1024);
        char *p = n >= sizeof(char *) ? malloc(n) : NULL;
        if (p) { memset(p, 1, n); *(char **)p = leak_head; leak_head = p; }
        break;
    }
    case 8: for (volatile unsigned long i = 0;; i++) {}
    case 9: logerr(s, "fault=9: the model failed fatally on purpose"); return fmi2Fatal;
    case 10: return fmi2Discard;
    }
    return fmi2OK;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[]) { (void)c; (void)on; (void)n; (void)cats; return fmi2OK; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *f, fmi2Boolean vis, fmi2Boolean log)
{
    Inst *s;
    (void)res; (void)vis; (void)log;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, FAULTY_GUID)) return NULL;
    s = calloc(1, sizeof *s);
    if (!s) return NULL;
    if (f) s->cb = *f;
    snprintf(s->name, sizeof s->name, "%s", name ? name : "faulty");
    s->fault_at = 0.5; s->leak_mb = 10.0;
    return s;
}

void fmi2FreeInstance(fmi2Component c)
{
    Inst *s = c;
    if (s && s->fault_in == 5 && s->fault) do_fault(s);
    free(c);
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real t1)
{ (void)td; (void)tol; (void)sd; (void)t1; ((Inst *)c)->time = t0; return fmi2OK; }
fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Inst *s = c;
    if (s->fault_in == 2 && s->fault) return do_fault(s);
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c)
{
    Inst *s = c;
    if (s->fault_in == 4 && s->fault) return do_fault(s);
    return fmi2OK;
}
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Inst *s = c;
    size_t i;
    if (s->fault_in == 1 && s->fault && s->steps > 0 && s->time >= s->fault_at - 1e-12) {
        fmi2Status st = do_fault(s);
        if (st != fmi2OK) return st;
    }
    for (i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_U: v[i] = s->u; break;
        case VR_Y: v[i] = s->y; break;
        case VR_FAULT_AT: v[i] = s->fault_at; break;
        case VR_LEAK_MB: v[i] = s->leak_mb; break;
        default: logerr(s, "fmi2GetReal: bad value reference"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    Inst *s = c;
    size_t i;
    for (i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_FAULT: v[i] = s->fault; break;
        case VR_FAULT_IN: v[i] = s->fault_in; break;
        case VR_STEPS: v[i] = s->steps; break;
        default: logerr(s, "fmi2GetInteger: bad value reference"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    Inst *s = c;
    size_t i;
    if (s->fault_in == 3 && s->fault && s->steps > 0 && s->time >= s->fault_at - 1e-12) {
        for (i = 0; i < n; i++) {
            if (vr[i] == VR_U) {
                fmi2Status st = do_fault(s);
                if (st != fmi2OK) return st;
                break;
            }
        }
    }
    for (i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_U: s->u = v[i]; break;
        case VR_FAULT_AT: s->fault_at = v[i]; break;
        case VR_LEAK_MB: s->leak_mb = v[i]; break;
        default: logerr(s, "fmi2SetReal: bad value reference"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{
    Inst *s = c;
    size_t i;
    for (i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_FAULT: s->fault = v[i]; break;
        case VR_FAULT_IN: s->fault_in = v[i]; break;
        default: logerr(s, "fmi2SetInteger: bad value reference"); return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    Inst *s = c;
    (void)noSetPrior;
    if (s->fault && s->fault_in == 0 && t + h >= s->fault_at - 1e-12) {
        fmi2Status st = do_fault(s);
        if (st != fmi2OK) return st;
    }
    if (!(s->fault == 6 && s->faulted)) s->y += (s->u + 1.0) * h;
    s->time = t + h;
    s->steps++;
    return fmi2OK;
}

/* everything else: not supported */
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st) { (void)c; (void)st; return fmi2Error; }
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st) { (void)c; (void)st; return fmi2Error; }
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st) { (void)c; (void)st; return fmi2Error; }
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *sz) { (void)c; (void)st; (void)sz; return fmi2Error; }
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte b[], size_t sz) { (void)c; (void)st; (void)b; (void)sz; return fmi2Error; }
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t sz, fmi2FMUstate *st) { (void)c; (void)b; (void)sz; (void)st; return fmi2Error; }
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na, const fmi2ValueReference b[], size_t nb, const fmi2Real dv[], fmi2Real d[]) { (void)c; (void)a; (void)na; (void)b; (void)nb; (void)dv; (void)d; return fmi2Error; }
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error; }
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error; }
fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) { (void)c; (void)k; (void)v; return fmi2Error; }
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { (void)c; (void)k; (void)v; return fmi2Error; }
