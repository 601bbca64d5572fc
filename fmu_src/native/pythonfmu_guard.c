/*
 * FMI 2.0 co-simulation guard in front of pythonfmu 0.7's export wrapper (floatdamp).
 *
 * A pythonfmu FMU's binary is a C++ wrapper (libpythonfmu-export.so, shipped prebuilt in the
 * pythonfmu wheel and sdist, whose sources are not in the sdist) that forwards each FMI call
 * to the Python slave. Measured problems of that wrapper, and what this guard does instead:
 *
 *   - any Python exception becomes fmi2Fatal, after which the wrapper holds dangling Python
 *     pointers (the next call or fmi2FreeInstance can crash the host); it never returns
 *     fmi2Error for a refused value, and does not check value references, types, NULL
 *     pointers, FMU states, the GUID or the FMU type. The guard validates all of these
 *     before Python sees the call, returns fmi2Error when the slave logged an error during
 *     the call, and after a genuine fmi2Fatal never calls that instance again (its memory is
 *     leaked rather than freed, which would crash);
 *   - the binary does not link libpython: in a non-Python host the guard loads the libpython
 *     the FMU was built with (RTLD_GLOBAL) before the wrapper, and starts that interpreter
 *     as the Python the FMU records (GUARD_PYTHON_EXECUTABLE): Python otherwise looks for
 *     "python3" on the host's PATH and, finding the system's, runs our libpython on another
 *     standard library ("No module named 'math'"). A recorded Python that is missing is
 *     refused at fmi2Instantiate with a message, before Python could abort the host;
 *   - pythonfmu strips "file://" from fmuResourceLocation without decoding it, so a folder
 *     with '%', '#', ' ' or non-ASCII characters (which hosts percent-encode) was not found
 *     and the host crashed: the guard decodes the URI, checks the folder and hands pythonfmu
 *     the plain path;
 *   - instances are only used while they are live (the frame refuses a pointer it did not
 *     hand out, or one already freed, like stale FMU-state pointers, and keeps freed
 *     instances in a quarantine so that their address cannot come back as a new instance);
 *   - after an fmi2Instantiate that failed fatally in pythonfmu's own constructor (which
 *     leaves its Python references unbalanced: the third such attempt crashed the host),
 *     later ones in the process, of any copy of any pythonfmu FMU, are refused with a
 *     message;
 *   - the wrapper destroys its interpreter handle twice at exit (a static shared_ptr reset
 *     again by its library destructor), which corrupts the heap, and finalises Python from
 *     that destructor: the guard opens the wrapper with RTLD_NODELETE, releases the handle
 *     first (release_python_state) and, in a host not running Python, starts the interpreter
 *     itself (start_python), so that pythonfmu never finalises it;
 *   - serialised FMU states are framed (tag, GUID, payload length, time, phase, FNV-1a
 *     checksum): truncated, extended, corrupted or foreign bytes are refused before the
 *     Python state is decoded;
 *   - the FMI 2.0 co-simulation state machine (FMI 2.0.4, section 4.2.4) and the continuity
 *     of communication points are enforced as in the native FMUs.
 * The last three, and the checks of every value reference, type and causality, are the FMI
 * frame that every floatdamp FMU shares (frame.c, fmi2_frame.c); this file is the guard's
 * model behind it (the contract of frame.h), which forwards each call to the wrapper.
 *
 * Messages: fmi2Error, fmi2Discard and fmi2Fatal messages are always delivered, others only
 * with logging on. The model-specific tables (GUID, value references, types, causalities,
 * log categories, file names) are in "guard_model.h", written by harness/fmus/build.py from the
 * FMU's modelDescription.xml.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <wchar.h>

#include "frame.h"
#include "guard_model.h"

/* ------------------------------------------------------------------ the wrapped library */
typedef void release_t(void);

typedef struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup_experiment;
    fmi2EnterInitializationModeTYPE *enter_initialization;
    fmi2ExitInitializationModeTYPE *exit_initialization;
    fmi2TerminateTYPE *terminate;
    fmi2ResetTYPE *reset;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2SetRealTYPE *set_real;
    fmi2SetIntegerTYPE *set_integer;
    fmi2SetBooleanTYPE *set_boolean;
    fmi2DoStepTYPE *do_step;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *state_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
    release_t *release;
} Inner;

static Inner F;

/* pythonfmu keeps its interpreter handle in a static std::shared_ptr and resets it again in
 * an ELF destructor (finalizePythonInterpreter) after the C++ runtime has destroyed it: a
 * double destruction at exit that corrupts the heap (valgrind: invalid read in
 * finalizePythonInterpreter of a block freed by the exit handlers; later aborts in other
 * libraries' destructors). Resetting it first, from an exit handler registered after the
 * wrapper is loaded (so it runs before the wrapper's own), leaves an empty pointer for both
 * destructions. The interpreter is not finalised (start_python). */
static void release_python_state(void)
{
    if (F.release != NULL) {
        F.release();
    }
}
static int loaded;
static char load_error[1024];
static pthread_once_t load_once = PTHREAD_ONCE_INIT;

static void *symbol(void *lib, const char *name)
{
    void *p = dlsym(lib, name);
    if (p == NULL && load_error[0] == '\0') {
        snprintf(load_error, sizeof load_error, "%s: no symbol %s", GUARD_INNER_FILE, name);
    }
    return p;
}

/* In a host that is not running Python, start the interpreter here, without signal
 * handlers, and release the GIL. pythonfmu then finds Python initialised and never finalises
 * it: its finalisation from a library destructor at process exit races with numpy's and
 * OpenBLAS' own teardown (measured: segfaults and heap corruption at exit in C hosts). The
 * interpreter's memory is reclaimed with the process.
 *
 * The interpreter starts as the executable the FMU records: Python derives its prefix, its
 * standard library and a venv's site-packages from its program name, which otherwise is
 * "python3" looked up on the host's PATH (on a standard PATH: the system's Python, whose
 * standard library does not fit our libpython). */
static void start_python(void)
{
    typedef int is_initialized_t(void);
    typedef void initialize_ex_t(int);
    typedef void *save_thread_t(void);
    typedef void set_program_name_t(const wchar_t *);
    typedef wchar_t *decode_locale_t(const char *, size_t *);
    is_initialized_t *is_initialized = (is_initialized_t *)dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    initialize_ex_t *initialize_ex = (initialize_ex_t *)dlsym(RTLD_DEFAULT, "Py_InitializeEx");
    save_thread_t *save_thread = (save_thread_t *)dlsym(RTLD_DEFAULT, "PyEval_SaveThread");
    set_program_name_t *set_program_name =
        (set_program_name_t *)dlsym(RTLD_DEFAULT, "Py_SetProgramName");
    decode_locale_t *decode_locale = (decode_locale_t *)dlsym(RTLD_DEFAULT, "Py_DecodeLocale");
    if (is_initialized == NULL || initialize_ex == NULL || save_thread == NULL ||
        is_initialized()) {
        return; /* a Python host: its interpreter serves the FMU */
    }
    if (set_program_name != NULL && decode_locale != NULL && GUARD_PYTHON_EXECUTABLE[0] != '\0') {
        /* Python keeps the pointer for the life of the process: never freed */
        wchar_t *program = decode_locale(GUARD_PYTHON_EXECUTABLE, NULL);
        if (program != NULL) {
            set_program_name(program);
        }
    }
    initialize_ex(0);
    (void)save_thread(); /* the thread state is kept by Python; the GIL is free */
}

/* 1 if the recorded Python's standard library is there: Python aborts the process when it
 * cannot find it, so a missing one must be refused before starting it. */
static int python_present(void)
{
    struct stat st;
    return stat(GUARD_PYTHON_STDLIB "/os.py", &st) == 0 && S_ISREG(st.st_mode) &&
           stat(GUARD_PYTHON_DYNLOAD, &st) == 0 && S_ISDIR(st.st_mode);
}

static void load_inner(void)
{
    Dl_info info;
    char path[4096];
    const char *slash;
    void *lib;
    if (dladdr((void *)&load_inner, &info) == 0 || info.dli_fname == NULL ||
        (slash = strrchr(info.dli_fname, '/')) == NULL ||
        (size_t)(slash - info.dli_fname) + sizeof(GUARD_INNER_FILE) + 1 > sizeof path) {
        snprintf(load_error, sizeof load_error, "%s", "cannot locate the FMU's binaries folder");
        return;
    }
    snprintf(path, sizeof path, "%.*s/%s", (int)(slash - info.dli_fname), info.dli_fname,
             GUARD_INNER_FILE);
    if (dlsym(RTLD_DEFAULT, "Py_IsInitialized") == NULL) {
        /* not a Python process: bring in the Python the FMU was built with */
        if (!python_present()) {
            snprintf(load_error, sizeof load_error, "this Python FMU needs the Python it was "
                     "built with, %s, whose standard library %s is missing on this machine: "
                     "install that Python or rebuild the FMU (floatdamp build) with a Python "
                     "that is installed here", GUARD_PYTHON_EXECUTABLE, GUARD_PYTHON_STDLIB);
            return;
        }
        if (GUARD_PYTHONPATH[0] != '\0') {
            setenv("PYTHONPATH", GUARD_PYTHONPATH, 0); /* only if the host has none */
        }
        if (dlopen(GUARD_LIBPYTHON, RTLD_NOW | RTLD_GLOBAL) == NULL &&
            dlopen(GUARD_LIBPYTHON_SONAME, RTLD_NOW | RTLD_GLOBAL) == NULL) {
            snprintf(load_error, sizeof load_error, "this Python FMU needs %s (built with %s): "
                     "%s", GUARD_LIBPYTHON_SONAME, GUARD_LIBPYTHON, dlerror());
            return;
        }
    }
    start_python();
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (lib == NULL) {
        snprintf(load_error, sizeof load_error, "cannot load the pythonfmu wrapper: %s",
                 dlerror());
        return;
    }
    F.instantiate = (fmi2InstantiateTYPE *)symbol(lib, "fmi2Instantiate");
    F.free_instance = (fmi2FreeInstanceTYPE *)symbol(lib, "fmi2FreeInstance");
    F.setup_experiment = (fmi2SetupExperimentTYPE *)symbol(lib, "fmi2SetupExperiment");
    F.enter_initialization =
        (fmi2EnterInitializationModeTYPE *)symbol(lib, "fmi2EnterInitializationMode");
    F.exit_initialization =
        (fmi2ExitInitializationModeTYPE *)symbol(lib, "fmi2ExitInitializationMode");
    F.terminate = (fmi2TerminateTYPE *)symbol(lib, "fmi2Terminate");
    F.reset = (fmi2ResetTYPE *)symbol(lib, "fmi2Reset");
    F.get_real = (fmi2GetRealTYPE *)symbol(lib, "fmi2GetReal");
    F.get_integer = (fmi2GetIntegerTYPE *)symbol(lib, "fmi2GetInteger");
    F.get_boolean = (fmi2GetBooleanTYPE *)symbol(lib, "fmi2GetBoolean");
    F.set_real = (fmi2SetRealTYPE *)symbol(lib, "fmi2SetReal");
    F.set_integer = (fmi2SetIntegerTYPE *)symbol(lib, "fmi2SetInteger");
    F.set_boolean = (fmi2SetBooleanTYPE *)symbol(lib, "fmi2SetBoolean");
    F.do_step = (fmi2DoStepTYPE *)symbol(lib, "fmi2DoStep");
    F.get_state = (fmi2GetFMUstateTYPE *)symbol(lib, "fmi2GetFMUstate");
    F.set_state = (fmi2SetFMUstateTYPE *)symbol(lib, "fmi2SetFMUstate");
    F.free_state = (fmi2FreeFMUstateTYPE *)symbol(lib, "fmi2FreeFMUstate");
    F.state_size = (fmi2SerializedFMUstateSizeTYPE *)symbol(lib, "fmi2SerializedFMUstateSize");
    F.serialize = (fmi2SerializeFMUstateTYPE *)symbol(lib, "fmi2SerializeFMUstate");
    F.deserialize = (fmi2DeSerializeFMUstateTYPE *)symbol(lib, "fmi2DeSerializeFMUstate");
    F.release = (release_t *)dlsym(lib, "finalizePythonInterpreter"); /* pythonfmu 0.7 */
    loaded = load_error[0] == '\0';
    if (loaded) {
        atexit(release_python_state);
    }
}

/* ------------------------------------------------------------------ instances */
/* The guard's data of one instance (Frame.model). */
typedef struct {
    fmi2CallbackFunctions inner_cb; /* handed to the wrapper; its environment is the Frame */
    fmi2Component inner;
    int dead;        /* the wrapper failed fatally: never call it again */
    int worst;       /* worst status the slave logged during the current call */
    int ctor_failed; /* pythonfmu reported a fatal failure of its own constructor */
} Guard;

#define GUARD(f) ((Guard *)(f)->model)

static pthread_mutex_t registry_lock = PTHREAD_MUTEX_INITIALIZER;
/* pythonfmu's wrapper after a fatal failure of its own constructor (the slave's module
 * imported, its class not found: "[ctor] findClass") leaves Python references released
 * once too often: the third attempt in a process crashed the host (measured, with or
 * without this guard), also through another unpacked copy of the FMU (one interpreter
 * serves them all). An exception in the slave's __init__ does not. The mark is kept in
 * this binary and in the interpreter itself (sys.FAILED_MARK), so every copy sees it. */
#define FAILED_MARK "_floatdamp_pythonfmu_instantiate_failed"
static int wrapper_broken;

typedef int gil_ensure_t(void);
typedef void gil_release_t(int);
typedef void *sys_get_t(const char *);
typedef int sys_set_t(const char *, void *);

/* Read (set = 0) or set (set = 1) the mark in the interpreter; 1 if it is set. */
static int interpreter_mark(int set)
{
    gil_ensure_t *ensure = (gil_ensure_t *)dlsym(RTLD_DEFAULT, "PyGILState_Ensure");
    gil_release_t *release = (gil_release_t *)dlsym(RTLD_DEFAULT, "PyGILState_Release");
    sys_get_t *get = (sys_get_t *)dlsym(RTLD_DEFAULT, "PySys_GetObject");
    sys_set_t *put = (sys_set_t *)dlsym(RTLD_DEFAULT, "PySys_SetObject");
    void *true_object = dlsym(RTLD_DEFAULT, "_Py_TrueStruct");
    int gil, marked;
    if (ensure == NULL || release == NULL || get == NULL || put == NULL || true_object == NULL) {
        return 0;
    }
    gil = ensure();
    if (set) {
        put(FAILED_MARK, true_object);
    }
    marked = get(FAILED_MARK) != NULL;
    release(gil);
    return marked;
}

static int always_delivered(fmi2Status status)
{
    return status == fmi2Discard || status == fmi2Error || status == fmi2Fatal;
}

/* The wrapper's logger: record the worst status of the call and pass the message on. The
 * wrapper hands messages over as printf formats without arguments; the slave writes "%%"
 * for "%", so only that sequence is undone (no format is ever interpreted). */
static void inner_logger(fmi2ComponentEnvironment env, fmi2String instanceName,
                         fmi2Status status, fmi2String category, fmi2String message, ...)
{
    Frame *f = (Frame *)env;
    Guard *g;
    char msg[2048];
    size_t i = 0, j = 0;
    (void)instanceName;
    if (f == NULL || (g = GUARD(f)) == NULL) {
        return;
    }
    if ((int)status > g->worst && (int)status <= (int)fmi2Fatal) {
        g->worst = (int)status;
    }
    if (status == fmi2Fatal && message != NULL && strstr(message, "[ctor]") != NULL) {
        g->ctor_failed = 1; /* before the slave's __init__: importing it, finding its class */
    }
    if (!always_delivered(status) && !f->logging_on) {
        return;
    }
    if (message == NULL) {
        message = "(no message)";
    }
    while (message[i] != '\0' && j + 1 < sizeof msg) {
        if (message[i] == '%' && message[i + 1] == '%') {
            i++;
        }
        msg[j++] = message[i++];
    }
    msg[j] = '\0';
    frame_deliver(f, status,
                  category != NULL && category[0] != '\0' ? category : frame_category(status), msg);
}

/* The status of a forwarded call: fmi2Error if the slave logged an error; a fatal wrapper
 * marks the instance dead and becomes fmi2Error (other instances are unaffected). */
static fmi2Status outcome(Frame *f, fmi2Status status, const char *function)
{
    Guard *g = GUARD(f);
    if ((int)status < (int)fmi2OK || (int)status > (int)fmi2Pending || status == fmi2Fatal) {
        g->dead = 1;
        frame_fail(f, "%s: the Python slave failed (pythonfmu reported status %d); this "
                   "instance cannot be used any more: free it and instantiate a new one",
                   function, (int)status);
        return fmi2Error;
    }
    if (g->worst >= (int)fmi2Error && (int)status < (int)fmi2Error) {
        return fmi2Error;
    }
    if (g->worst == (int)fmi2Warning && status == fmi2OK) {
        return fmi2Warning;
    }
    return status;
}

/* ------------------------------------------------------------------ the model contract */
static fmi2Status guard_begin_call(Frame *f, const char *function);
static fmi2Status guard_setup_experiment(Frame *f, fmi2Boolean tolerance_defined,
                                         double tolerance, double start,
                                         fmi2Boolean stop_defined, double stop);
static fmi2Status guard_enter_initialization(Frame *f);

const FrameModel FRAME_MODEL = {
    GUARD_IDENTIFIER, GUARD_GUID, "floatdamp-pyfs1", G_N_VARS, G_TYPE, G_CAUS, G_NAME,
    GUARD_CAN_STATE, G_N_CATEGORIES, G_CATEGORIES,
    {guard_begin_call, guard_setup_experiment, guard_enter_initialization, NULL}};

void *model_instantiate(Frame *f, const char *uri, fmi2Boolean visible, fmi2Boolean logging_on)
{
    char plain[8192];
    struct stat st;
    int broken;
    Guard *g;
    (void)logging_on; /* the wrapper always logs to the guard, which filters */
    if (uri == NULL || strncmp(uri, "file:", 5) != 0) {
        frame_fail(f, "%s", GUARD_IDENTIFIER " needs its resources: fmuResourceLocation must be "
                            "a file: URI");
        return NULL;
    }
    /* pythonfmu takes the text after "file://" as the path, undecoded: hand it the decoded
     * folder (a percent-encoded '%', '#' or non-ASCII character was a crash) */
    if (f->resource_dir == NULL || strlen(f->resource_dir) + 8 > sizeof plain ||
        stat(f->resource_dir, &st) != 0 || !S_ISDIR(st.st_mode)) {
        frame_fail(f, GUARD_IDENTIFIER " needs its resources folder: fmuResourceLocation = "
                   "%.900s is not a file: URI of an existing folder", uri);
        return NULL;
    }
    snprintf(plain, sizeof plain, "file://%s", f->resource_dir);
    pthread_once(&load_once, load_inner);
    if (!loaded) {
        frame_fail(f, "%s", load_error);
        return NULL;
    }
    pthread_mutex_lock(&registry_lock);
    broken = wrapper_broken;
    pthread_mutex_unlock(&registry_lock);
    if (broken || interpreter_mark(0)) {
        frame_fail(f, "%s", "an earlier fmi2Instantiate of a Python FMU failed fatally inside "
                   "pythonfmu, which cannot create another instance in this process (it "
                   "crashed the host): see that call's messages, fix the cause and start a new "
                   "process");
        return NULL;
    }
    g = (Guard *)calloc(1, sizeof(Guard));
    if (g == NULL) {
        frame_fail(f, "%s", "fmi2Instantiate: out of memory");
        return NULL;
    }
    g->inner_cb.logger = inner_logger;
    g->inner_cb.allocateMemory = calloc;
    g->inner_cb.freeMemory = free;
    g->inner_cb.componentEnvironment = f;
    f->model = g; /* the wrapper logs during its constructor */
    g->inner = F.instantiate(f->name, fmi2CoSimulation, GUARD_GUID, plain, &g->inner_cb,
                             visible, fmi2True);
    f->model = NULL;
    if (g->inner == NULL) {
        if (g->ctor_failed) {
            pthread_mutex_lock(&registry_lock);
            wrapper_broken = 1;
            pthread_mutex_unlock(&registry_lock);
            interpreter_mark(1);
        }
        frame_fail(f, "%s", "the Python slave could not be created (see the messages above)");
        free(g);
        return NULL;
    }
    return g;
}

void model_free(Frame *f)
{
    Guard *g = GUARD(f);
    if (!g->dead) {
        F.free_instance(g->inner);
        free(g);
    } /* a dead wrapper instance is leaked, with what it may still point to: freeing it
       * crashes */
    f->model = NULL;
}

static fmi2Status guard_begin_call(Frame *f, const char *function)
{
    Guard *g = GUARD(f);
    if (g->dead) {
        return frame_fail(f, "%s: this instance failed fatally earlier: free it", function);
    }
    g->worst = fmi2OK;
    return fmi2OK;
}

static fmi2Status guard_setup_experiment(Frame *f, fmi2Boolean tolerance_defined,
                                         double tolerance, double start,
                                         fmi2Boolean stop_defined, double stop)
{
    if (tolerance_defined && !(tolerance > 0.0)) {
        return frame_fail(f, "fmi2SetupExperiment: tolerance = %g is not positive", tolerance);
    }
    return outcome(f, F.setup_experiment(GUARD(f)->inner, tolerance_defined, tolerance, start,
                                         stop_defined, stop), "fmi2SetupExperiment");
}

static fmi2Status guard_enter_initialization(Frame *f)
{
    return outcome(f, F.enter_initialization(GUARD(f)->inner), "fmi2EnterInitializationMode");
}

fmi2Status model_exit_initialization(Frame *f)
{
    return outcome(f, F.exit_initialization(GUARD(f)->inner), "fmi2ExitInitializationMode");
}

fmi2Status model_terminate(Frame *f)
{
    return outcome(f, F.terminate(GUARD(f)->inner), "fmi2Terminate");
}

fmi2Status model_reset(Frame *f)
{
    return outcome(f, F.reset(GUARD(f)->inner), "fmi2Reset"); /* a new Python slave */
}

fmi2Status model_get(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr, void *value)
{
    fmi2Component inner = GUARD(f)->inner;
    fmi2Status st;
    size_t i;
    switch (type) {
    case TYPE_REAL:
        st = outcome(f, F.get_real(inner, vr, nvr, (fmi2Real *)value), "fmi2GetReal");
        for (i = 0; st <= fmi2Warning && i < nvr; i++) {
            double v = ((const fmi2Real *)value)[i];
            if (!isfinite(v)) {
                return frame_fail(f, "fmi2GetReal: %s = %g is not finite (internal error)",
                                  G_NAME[vr[i]], v);
            }
        }
        return st;
    case TYPE_INTEGER:
        return outcome(f, F.get_integer(inner, vr, nvr, (fmi2Integer *)value), "fmi2GetInteger");
    case TYPE_BOOLEAN:
        return outcome(f, F.get_boolean(inner, vr, nvr, (fmi2Boolean *)value), "fmi2GetBoolean");
    default:
        return frame_fail(f, "%s", "fmi2GetString is not supported");
    }
}

/* Fixed parameters after initialisation: the slave refuses a changed value. */
fmi2Status model_set(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     const void *value)
{
    fmi2Component inner = GUARD(f)->inner;
    switch (type) {
    case TYPE_REAL:
        return outcome(f, F.set_real(inner, vr, nvr, (const fmi2Real *)value), "fmi2SetReal");
    case TYPE_INTEGER:
        return outcome(f, F.set_integer(inner, vr, nvr, (const fmi2Integer *)value),
                       "fmi2SetInteger");
    case TYPE_BOOLEAN:
        return outcome(f, F.set_boolean(inner, vr, nvr, (const fmi2Boolean *)value),
                       "fmi2SetBoolean");
    default:
        return frame_fail(f, "%s", "fmi2SetString is not supported");
    }
}

fmi2Status model_do_step(Frame *f, double t, double dt, fmi2Boolean no_prior_state)
{
    Guard *g = GUARD(f);
    fmi2Status st = F.do_step(g->inner, t, dt, no_prior_state);
    if (st == fmi2Discard && g->worst < (int)fmi2Error) {
        g->worst = fmi2Error; /* a refused step is an error here, as in the native FMUs */
        frame_log(f, fmi2Error, "doStep: the step from t = %g s was rejected", t);
    }
    return outcome(f, st, "fmi2DoStep");
}

/* ------------------------------------------------------------------ FMU states */
/* The model's part of an FMU state is the wrapper's own (a Python object). */
fmi2Status model_get_state(Frame *f, void **data)
{
    Guard *g = GUARD(f);
    fmi2FMUstate fresh = NULL;
    fmi2Status st = outcome(f, F.get_state(g->inner, &fresh), "fmi2GetFMUstate");
    if (st > fmi2Warning || fresh == NULL) {
        if (fresh != NULL && !g->dead) {
            F.free_state(g->inner, &fresh);
        }
        return st > fmi2Warning ? st : frame_fail(f, "%s", "fmi2GetFMUstate: no state returned");
    }
    if (*data != NULL) { /* reuse: replace its content */
        fmi2FMUstate old = (fmi2FMUstate)*data;
        F.free_state(g->inner, &old);
    }
    *data = fresh;
    return st;
}

fmi2Status model_set_state(Frame *f, void *data, int phase, double time)
{
    (void)phase;
    (void)time;
    return outcome(f, F.set_state(GUARD(f)->inner, (fmi2FMUstate)data), "fmi2SetFMUstate");
}

void model_free_state(Frame *f, void *data)
{
    Guard *g = GUARD(f);
    fmi2FMUstate state = (fmi2FMUstate)data;
    if (g != NULL && !g->dead && state != NULL) {
        F.free_state(g->inner, &state);
    }
}

fmi2Status model_state_size(Frame *f, void *data, int phase, size_t *size)
{
    (void)phase;
    return outcome(f, F.state_size(GUARD(f)->inner, (fmi2FMUstate)data, size),
                   "fmi2SerializedFMUstateSize");
}

fmi2Status model_serialize(Frame *f, void *data, int phase, unsigned char *out, size_t size)
{
    (void)phase;
    return outcome(f, F.serialize(GUARD(f)->inner, (fmi2FMUstate)data, (fmi2Byte *)out, size),
                   "fmi2SerializeFMUstate");
}

/* The content is validated by the slave at fmi2SetFMUstate. */
fmi2Status model_deserialize(Frame *f, const unsigned char *in, size_t size, int phase,
                             double time, void **data)
{
    Guard *g = GUARD(f);
    fmi2FMUstate fresh = NULL;
    fmi2Status st;
    (void)phase;
    (void)time;
    st = outcome(f, F.deserialize(g->inner, (const fmi2Byte *)in, size, &fresh),
                 "fmi2DeSerializeFMUstate");
    if (st > fmi2Warning || fresh == NULL) {
        if (fresh != NULL && !g->dead) {
            F.free_state(g->inner, &fresh);
        }
        return st > fmi2Warning ? st : frame_fail(f, "%s", "fmi2DeSerializeFMUstate: no state");
    }
    *data = fresh;
    return st;
}
