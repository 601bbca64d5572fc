/*
 * A minimal FMI 3.0 co-simulation host for tests/test_win64.py, the FMI 3.0 twin of
 * fmi2_host.c: the same C source is cross-built with mingw-w64 (run under wine64 against
 * binaries/x86_64-windows/<model>.dll) and built with gcc (against
 * binaries/x86_64-linux/<model>.so), so both binaries of one FMU are driven by the same calls.
 *
 *   fmi3_host LIBRARY TOKEN RESOURCE_PATH STOP_S DT_S OUTPUT_VR [r|i|b VR VALUE]...
 *
 * Instantiates LIBRARY's FMU for co-simulation (RESOURCE_PATH: the resources folder as a
 * local path with a trailing separator, FMI 3.0 section 2.3.1; no event mode, no early
 * return), enters initialisation mode from 0 (no tolerance, no stop time, as
 * floatdamp.harness.evaluation.fmu_runner does), sets each r (Float64), i (Int32) or b (Boolean, 0/1) variable
 * there, then takes steps of DT_S (communication points i DT_S) until STOP_S and prints,
 * one per line, "y <value>" of the Float64 OUTPUT_VR after every step and finally
 * "rms <value>" (%.17g, exact round trip). The FMU's log messages are printed as
 * "log <status> <category>: <message>". A call that does not return fmi3OK prints
 * "error <call> <status>" and the host exits with status 1 (2 for a usage error); so does a
 * step that ends anywhere but at i DT_S + DT_S or asks for an event, an early return or the
 * end of the simulation (this FMU never does).
 */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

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

/* FMI 3.0 hands over the message formatted: no format string, no varargs */
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message)
{
    (void)env;
    printf("log %d %s: %s\n", (int)status, category != NULL ? category : "",
           message != NULL ? message : "");
}

static void check(fmi3Status status, const char *call)
{
    if (status != fmi3OK) {
        printf("error %s %d\n", call, (int)status);
        fflush(stdout);
        exit(1);
    }
}

int main(int argc, char **argv)
{
    fmi3InstantiateCoSimulationTYPE *instantiate;
    fmi3EnterInitializationModeTYPE *enter;
    fmi3ExitInitializationModeTYPE *leave;
    fmi3SetFloat64TYPE *set_float64;
    fmi3SetInt32TYPE *set_int32;
    fmi3SetBooleanTYPE *set_boolean;
    fmi3GetFloat64TYPE *get_float64;
    fmi3DoStepTYPE *do_step;
    fmi3TerminateTYPE *terminate;
    fmi3FreeInstanceTYPE *free_instance;
    fmi3Instance c;
    fmi3ValueReference out_vr;
    double stop, dt, y, sum = 0.0;
    long i, n;
    int a;
    if (argc < 7 || (argc - 7) % 3 != 0) {
        fprintf(stderr, "usage: %s LIBRARY TOKEN RESOURCE_PATH STOP_S DT_S OUTPUT_VR "
                        "[r|i|b VR VALUE]...\n", argv[0]);
        return 2;
    }
    stop = strtod(argv[4], NULL);
    dt = strtod(argv[5], NULL);
    out_vr = (fmi3ValueReference)strtoul(argv[6], NULL, 10);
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
    instantiate = (fmi3InstantiateCoSimulationTYPE *)sym("fmi3InstantiateCoSimulation");
    enter = (fmi3EnterInitializationModeTYPE *)sym("fmi3EnterInitializationMode");
    leave = (fmi3ExitInitializationModeTYPE *)sym("fmi3ExitInitializationMode");
    set_float64 = (fmi3SetFloat64TYPE *)sym("fmi3SetFloat64");
    set_int32 = (fmi3SetInt32TYPE *)sym("fmi3SetInt32");
    set_boolean = (fmi3SetBooleanTYPE *)sym("fmi3SetBoolean");
    get_float64 = (fmi3GetFloat64TYPE *)sym("fmi3GetFloat64");
    do_step = (fmi3DoStepTYPE *)sym("fmi3DoStep");
    terminate = (fmi3TerminateTYPE *)sym("fmi3Terminate");
    free_instance = (fmi3FreeInstanceTYPE *)sym("fmi3FreeInstance");

    c = instantiate("host", argv[2], argv[3], fmi3False, fmi3False, fmi3False, fmi3False,
                    NULL, 0, NULL, logger, NULL);
    if (c == NULL) {
        printf("error fmi3InstantiateCoSimulation NULL\n");
        return 1;
    }
    check(enter(c, fmi3False, 0.0, 0.0, fmi3False, 0.0), "fmi3EnterInitializationMode");
    for (a = 7; a < argc; a += 3) {
        fmi3ValueReference vr = (fmi3ValueReference)strtoul(argv[a + 1], NULL, 10);
        if (strcmp(argv[a], "r") == 0) {
            fmi3Float64 v = strtod(argv[a + 2], NULL);
            check(set_float64(c, &vr, 1, &v, 1), "fmi3SetFloat64");
        } else if (strcmp(argv[a], "i") == 0) {
            fmi3Int32 v = (fmi3Int32)strtol(argv[a + 2], NULL, 10);
            check(set_int32(c, &vr, 1, &v, 1), "fmi3SetInt32");
        } else if (strcmp(argv[a], "b") == 0) {
            fmi3Boolean v = strtol(argv[a + 2], NULL, 10) != 0; /* C bool */
            check(set_boolean(c, &vr, 1, &v, 1), "fmi3SetBoolean");
        } else {
            fprintf(stderr, "unknown variable type %s (r, i or b)\n", argv[a]);
            return 2;
        }
    }
    check(leave(c), "fmi3ExitInitializationMode");
    n = (long)floor(stop / dt + 0.5);
    for (i = 0; i < n; i++) {
        double t = (double)i * dt;
        /* set to the opposite of what the FMU must answer: an unwritten flag shows */
        fmi3Boolean event = true, terminate_now = true, early = true;
        fmi3Float64 last = -1.0;
        check(do_step(c, t, dt, fmi3True, &event, &terminate_now, &early, &last), "fmi3DoStep");
        if (event || terminate_now || early || last != t + dt) {
            printf("error fmi3DoStep at %.17g: eventHandlingNeeded %d terminateSimulation %d "
                   "earlyReturn %d lastSuccessfulTime %.17g\n", t, (int)event,
                   (int)terminate_now, (int)early, last);
            fflush(stdout);
            return 1;
        }
        check(get_float64(c, &out_vr, 1, &y, 1), "fmi3GetFloat64");
        printf("y %.17g\n", y);
        sum += y * y;
    }
    printf("rms %.17g\n", sqrt(sum / (double)n));
    check(terminate(c), "fmi3Terminate");
    free_instance(c);
    fflush(stdout);
    return 0;
}
