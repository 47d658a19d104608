/* A plain C FMI 2.0 co-simulation host, the way Simulink, OMSimulator or FMI Library load an FMU:
 * dlopen the binary, dlsym the fmi2 functions, instantiate with the resource URI, run.
 *
 *   fmi2_host UNZIPPED_FMU_DIR MODEL_IDENTIFIER GUID STEPS [name=value ...]
 *
 * To stay independent of an XML parser the host takes `rVR=value` (Real), `bVR=0|1` (Boolean),
 * `iVR=n` (Integer), `sVR=text` (String) start values and prints, after the run, the Real outputs `oVR` it is asked
 * for, e.g. `o8 o9`; the argument `each` reads those outputs after every step (one fmi2GetReal
 * call), as an orchestrator does. The wall and CPU time of the stepping loop go to stderr as
 * `wall SECONDS` and `cpu SECONDS`. Exit code 0 when every call returned fmi2OK. Uses only libc + libdl. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
  (void)env;
  va_list ap;
  va_start(ap, message);
  fprintf(stderr, "[%s] %s (%d): ", name ? name : "?", category ? category : "", (int)status);
  vfprintf(stderr, message, ap);
  fprintf(stderr, "\n");
  va_end(ap);
}

#define LOAD(T, name)                                                      \
  T name = (T)dlsym(h, #name);                                             \
  if (!name) {                                                             \
    fprintf(stderr, "missing symbol %s: %s\n", #name, dlerror());          \
    return 2;                                                              \
  }

#define CHECK(call)                                                        \
  do {                                                                     \
    fmi2Status st_ = (call);                                               \
    if (st_ != fmi2OK) {                                                   \
      fprintf(stderr, "%s returned %d\n", #call, (int)st_);                \
      return 3;                                                            \
    }                                                                      \
  } while (0)

int main(int argc, char** argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: %s DIR MODEL_IDENTIFIER GUID STEPS [rVR=x bVR=0|1 iVR=n sVR=text oVR ... each]\n", argv[0]);
    return 1;
  }
  const char* dir = argv[1];
  char lib[4096], uri[4200];
  snprintf(lib, sizeof lib, "%s/binaries/linux64/%s.so", dir, argv[2]);
  snprintf(uri, sizeof uri, "file://%s/resources", dir);
  void* h = dlopen(lib, RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    fprintf(stderr, "dlopen failed: %s\n", dlerror());
    return 2;
  }
  LOAD(fmi2InstantiateTYPE*, fmi2Instantiate);
  LOAD(fmi2FreeInstanceTYPE*, fmi2FreeInstance);
  LOAD(fmi2SetupExperimentTYPE*, fmi2SetupExperiment);
  LOAD(fmi2EnterInitializationModeTYPE*, fmi2EnterInitializationMode);
  LOAD(fmi2ExitInitializationModeTYPE*, fmi2ExitInitializationMode);
  LOAD(fmi2SetRealTYPE*, fmi2SetReal);
  LOAD(fmi2GetRealTYPE*, fmi2GetReal);
  LOAD(fmi2SetBooleanTYPE*, fmi2SetBoolean);
  LOAD(fmi2SetStringTYPE*, fmi2SetString);
  LOAD(fmi2SetIntegerTYPE*, fmi2SetInteger);
  LOAD(fmi2DoStepTYPE*, fmi2DoStep);
  LOAD(fmi2TerminateTYPE*, fmi2Terminate);
  LOAD(fmi2GetVersionTYPE*, fmi2GetVersion);

  fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
  fmi2Component c = fmi2Instantiate("host", fmi2CoSimulation, argv[3], uri, &cb, fmi2False, fmi2False);
  if (!c) {
    fprintf(stderr, "fmi2Instantiate failed\n");
    return 3;
  }
  long steps = atol(argv[4]);
  const double dt = 1e-3;
  CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
  CHECK(fmi2EnterInitializationMode(c));
  for (int i = 5; i < argc; i++) {
    const char* a = argv[i];
    const char* eq = strchr(a, '=');
    if (a[0] == 'o' || !eq) continue;   /* outputs and `each` */
    fmi2ValueReference vr = (fmi2ValueReference)atol(a + 1);
    if (a[0] == 'r') {
      fmi2Real x = atof(eq + 1);
      CHECK(fmi2SetReal(c, &vr, 1, &x));
    } else if (a[0] == 'b') {
      fmi2Boolean b = atoi(eq + 1) ? fmi2True : fmi2False;
      CHECK(fmi2SetBoolean(c, &vr, 1, &b));
    } else if (a[0] == 'i') {
      fmi2Integer x = atoi(eq + 1);
      CHECK(fmi2SetInteger(c, &vr, 1, &x));
    } else if (a[0] == 's') {
      fmi2String s = eq + 1;
      CHECK(fmi2SetString(c, &vr, 1, &s));
    }
  }
  CHECK(fmi2ExitInitializationMode(c));
  fmi2ValueReference outs[512];
  fmi2Real vals[512];
  size_t nout = 0;
  int each = 0;
  for (int i = 5; i < argc; i++) {
    if (strcmp(argv[i], "each") == 0) each = 1;
    else if (argv[i][0] == 'o' && nout < 512) outs[nout++] = (fmi2ValueReference)atol(argv[i] + 1);
  }
  struct timespec t0, t1, c0, c1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
  for (long k = 0; k < steps; k++) {
    CHECK(fmi2DoStep(c, k * dt, dt, fmi2True));
    if (each && nout) CHECK(fmi2GetReal(c, outs, nout, vals));
  }
  clock_gettime(CLOCK_MONOTONIC, &t1);
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
  fprintf(stderr, "wall %.9f\n", (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec));
  fprintf(stderr, "cpu %.9f\n", (c1.tv_sec - c0.tv_sec) + 1e-9 * (c1.tv_nsec - c0.tv_nsec));
  printf("fmi %s steps %ld\n", fmi2GetVersion(), steps);
  for (int i = 5; i < argc; i++) {
    if (argv[i][0] != 'o' || strcmp(argv[i], "each") == 0) continue;
    fmi2ValueReference vr = (fmi2ValueReference)atol(argv[i] + 1);
    fmi2Real x;
    CHECK(fmi2GetReal(c, &vr, 1, &x));
    printf("%u %.17g\n", (unsigned)vr, x);
  }
  CHECK(fmi2Terminate(c));
  fmi2FreeInstance(c);
  dlclose(h);
  return 0;
}
