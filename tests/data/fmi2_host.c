/*
 * A minimal FMI 2.0 co-simulation host for tests/test_win64.py: the same C source is
 * cross-built with mingw-w64 (run under wine64 against binaries/win64/<model>.dll) and
 * built with gcc (against binaries/linux64/<model>.so), so both binaries of one FMU are
 * driven by the same calls.
 *
 *   fmi2_host LIBRARY GUID RESOURCE_URI STOP_S DT_S OUTPUT_VR [r|i|b VR VALUE]...
 *
 * Instantiates LIBRARY's FMU, sets up the experiment from 0 (no stop time, as
 * floatdamp.harness.evaluation.fmu_runner does), sets each r (Real), i (Integer) or b (Boolean, 0/1) variable
 * in initialisation mode, then takes steps of DT_S (communication points i DT_S, as
 * floatdamp.harness.evaluation.fmu_runner) until STOP_S and prints, one per line,
 * "y <value>" of the Real OUTPUT_VR after every step and finally "rms <value>" (%.17g,
 * exact round trip). The FMU's log messages are printed as "log <status> <category>:
 * <message>". A call that does not return fmi2OK prints "error <call> <status>" and the
 * host exits with status 1 (2 for a usage error).
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifdef _WIN32
#include <windows.h>
typedef HMODULE Library;
#else
#include <dlfcn.h>
typedef void *Library;
#endif

typedef void (*AnyFunction)(void);

static Library lib;

/* One function of the library (exits when it is missing). */
static AnyFunction sym(const char *name)
{
    AnyFunction f = NULL;
#ifdef _WIN32
    FARPROC p = GetProcAddress(lib, name);
#else
    void *p = dlsym(lib, name);
#endif
    if (p != NULL) {
        memcpy(&f, &p, sizeof f);
    }
    if (f == NULL) {
        printf("error missing %s\n", name);
        exit(1);
    }
    return f;
}

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    char text[4096];
    va_list ap;
    (void)env;
    (void)instance;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    printf("log %d %s: %s\n", (int)status, category != NULL ? category : "", text);
}

static void check(fmi2Status status, const char *call)
{
    if (status != fmi2OK) {
        printf("error %s %d\n", call, (int)status);
        fflush(stdout);
        exit(1);
    }
}

int main(int argc, char **argv)
{
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2InstantiateTYPE *instantiate;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *leave;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2TerminateTYPE *terminate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2Component c;
    fmi2ValueReference out_vr;
    double stop, dt, y, sum = 0.0;
    long i, n;
    int a;
    if (argc < 7 || (argc - 7) % 3 != 0) {
        fprintf(stderr, "usage: %s LIBRARY GUID RESOURCE_URI STOP_S DT_S OUTPUT_VR "
                        "[r|i|b VR VALUE]...\n", argv[0]);
        return 2;
    }
    stop = strtod(argv[4], NULL);
    dt = strtod(argv[5], NULL);
    out_vr = (fmi2ValueReference)strtoul(argv[6], NULL, 10);
    if (!(dt > 0.0) || !(stop >= dt)) {
        fprintf(stderr, "STOP_S must be >= DT_S > 0\n");
        return 2;
    }
#ifdef _WIN32
    lib = LoadLibraryA(argv[1]);
    if (lib == NULL) {
        printf("error LoadLibrary %lu\n", (unsigned long)GetLastError());
        return 1;
    }
#else
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (lib == NULL) {
        printf("error dlopen %s\n", dlerror());
        return 1;
    }
#endif
    instantiate = (fmi2InstantiateTYPE *)sym("fmi2Instantiate");
    setup = (fmi2SetupExperimentTYPE *)sym("fmi2SetupExperiment");
    enter = (fmi2EnterInitializationModeTYPE *)sym("fmi2EnterInitializationMode");
    leave = (fmi2ExitInitializationModeTYPE *)sym("fmi2ExitInitializationMode");
    set_real = (fmi2SetRealTYPE *)sym("fmi2SetReal");
    set_integer = (fmi2SetIntegerTYPE *)sym("fmi2SetInteger");
    set_boolean = (fmi2SetBooleanTYPE *)sym("fmi2SetBoolean");
    get_real = (fmi2GetRealTYPE *)sym("fmi2GetReal");
    do_step = (fmi2DoStepTYPE *)sym("fmi2DoStep");
    terminate = (fmi2TerminateTYPE *)sym("fmi2Terminate");
    free_instance = (fmi2FreeInstanceTYPE *)sym("fmi2FreeInstance");

    c = instantiate("host", fmi2CoSimulation, argv[2], argv[3], &cb, fmi2False, fmi2False);
    if (c == NULL) {
        printf("error fmi2Instantiate NULL\n");
        return 1;
    }
    check(setup(c, fmi2False, 0.0, 0.0, fmi2False, stop), "fmi2SetupExperiment");
    check(enter(c), "fmi2EnterInitializationMode");
    for (a = 7; a < argc; a += 3) {
        fmi2ValueReference vr = (fmi2ValueReference)strtoul(argv[a + 1], NULL, 10);
        if (strcmp(argv[a], "r") == 0) {
            fmi2Real v = strtod(argv[a + 2], NULL);
            check(set_real(c, &vr, 1, &v), "fmi2SetReal");
        } else if (strcmp(argv[a], "i") == 0) {
            fmi2Integer v = (fmi2Integer)strtol(argv[a + 2], NULL, 10);
            check(set_integer(c, &vr, 1, &v), "fmi2SetInteger");
        } else if (strcmp(argv[a], "b") == 0) {
            fmi2Boolean v = strtol(argv[a + 2], NULL, 10) != 0 ? fmi2True : fmi2False;
            check(set_boolean(c, &vr, 1, &v), "fmi2SetBoolean");
        } else {
            fprintf(stderr, "unknown variable type %s (r, i or b)\n", argv[a]);
            return 2;
        }
    }
    check(leave(c), "fmi2ExitInitializationMode");
    n = (long)floor(stop / dt + 0.5);
    for (i = 0; i < n; i++) {
        check(do_step(c, (double)i * dt, dt, fmi2True), "fmi2DoStep");
        check(get_real(c, &out_vr, 1, &y), "fmi2GetReal");
        printf("y %.17g\n", y);
        sum += y * y;
    }
    printf("rms %.17g\n", sqrt(sum / (double)n));
    check(terminate(c), "fmi2Terminate");
    free_instance(c);
    fflush(stdout);
    return 0;
}
