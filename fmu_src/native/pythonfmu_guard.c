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
 *   - instances are only used while they are live: a pointer that this guard did not hand
 *     out, or one already freed, is refused with fmi2Error (fmi2FreeInstance ignores it),
 *     like stale FMU-state pointers. Freed instances stay allocated in a quarantine of the
 *     last GUARD_QUARANTINE so that their address cannot come back as a new instance; the
 *     host's callbacks of a freed instance are never called again;
 *   - after an fmi2Instantiate that failed fatally in pythonfmu's own constructor (which
 *     leaves its Python references unbalanced: the third such attempt crashed the host),
 *     later ones in the process, of any copy of any pythonfmu FMU, are refused with a
 *     message;
 *   - the wrapper destroys its interpreter handle twice at exit (a static shared_ptr reset
 *     again by its library destructor), which corrupts the heap, and finalises Python from
 *     that destructor: the guard opens the wrapper with RTLD_NODELETE, releases the handle
 *     first (release_python_state) and, in a host not running Python, starts the interpreter
 *     itself (start_python), so that pythonfmu never finalises it;
 *   - serialised FMU states are framed by the guard (tag, GUID, payload length, time, phase,
 *     FNV-1a checksum): truncated, extended, corrupted or foreign bytes are refused before
 *     the Python state is decoded; FMU-state pointers are only used if this instance handed
 *     them out;
 *   - the FMI 2.0 co-simulation state machine (FMI 2.0.4, section 4.2.4) and the continuity
 *     of communication points are enforced as in the native FMUs (semisub_fmi2.c).
 *
 * Messages: fmi2Error, fmi2Discard and fmi2Fatal messages are always delivered, others only
 * with logging on. The model-specific tables (GUID, value references, types, causalities,
 * file names) are in "guard_model.h", written by harness/build.py from the FMU's
 * modelDescription.xml.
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

#include "fmi2Functions.h"
#include "guard_model.h"

#define TYPE_REAL 0
#define TYPE_INTEGER 1
#define TYPE_BOOLEAN 2
#define TYPE_STRING 3

#define CAUS_FIXED 0   /* fixed parameter */
#define CAUS_TUNABLE 1 /* tunable parameter */
#define CAUS_INPUT 2
#define CAUS_OUTPUT 3
#define CAUS_OTHER 4 /* local, calculated parameter, constant: never settable */

#define PHASE_INSTANTIATED 0
#define PHASE_INIT 1
#define PHASE_STEPPING 2
#define PHASE_TERMINATED 3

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
typedef struct GState {
    struct GState *next;
    fmi2FMUstate inner; /* the wrapper's state (a Python object) */
    double time;
    int phase;
} GState;

typedef struct G {
    struct G *next_live;            /* the registry of live instances */
    fmi2CallbackFunctions host;
    fmi2CallbackFunctions inner_cb; /* handed to the wrapper; its environment is this struct */
    char name[128];
    fmi2Component inner;
    int logging_on;
    int phase;
    double time;  /* end of the last successful step, or the start time */
    int dead;     /* the wrapper failed fatally: never call it again */
    int worst;    /* worst status the slave logged during the current call */
    int ctor_failed; /* pythonfmu reported a fatal failure of its own constructor */
    GState *states;
} G;

/* ------------------------------------------------------------------ the live instances */
#define GUARD_QUARANTINE 64

static pthread_mutex_t registry_lock = PTHREAD_MUTEX_INITIALIZER;
static G *live_instances;
static G *quarantine[GUARD_QUARANTINE]; /* freed instances, oldest overwritten first */
static size_t quarantine_next;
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

static void register_instance(G *g)
{
    pthread_mutex_lock(&registry_lock);
    g->next_live = live_instances;
    live_instances = g;
    pthread_mutex_unlock(&registry_lock);
}

/* 1 if g was handed out by fmi2Instantiate and not freed since. */
static int is_live(const G *g)
{
    const G *it;
    pthread_mutex_lock(&registry_lock);
    for (it = live_instances; it != NULL && it != g; it = it->next_live) {
    }
    pthread_mutex_unlock(&registry_lock);
    return it != NULL;
}

/* Take g out of the live instances (0 if it was not live: a double or foreign free). */
static int unregister_instance(G *g)
{
    G **link;
    int found = 0;
    pthread_mutex_lock(&registry_lock);
    for (link = &live_instances; *link != NULL; link = &(*link)->next_live) {
        if (*link == g) {
            *link = g->next_live;
            found = 1;
            break;
        }
    }
    pthread_mutex_unlock(&registry_lock);
    return found;
}

/* Keep a freed instance's memory for a while, so that a stale pointer to it is never taken
 * for a newer instance at the same address; the oldest one is released. */
static void quarantine_instance(G *g)
{
    G *oldest;
    memset(g, 0, sizeof *g);
    pthread_mutex_lock(&registry_lock);
    oldest = quarantine[quarantine_next];
    quarantine[quarantine_next] = g;
    quarantine_next = (quarantine_next + 1) % GUARD_QUARANTINE;
    pthread_mutex_unlock(&registry_lock);
    free(oldest);
}

static const char *category_for(fmi2Status status)
{
    switch (status) {
    case fmi2Warning:
        return "logStatusWarning";
    case fmi2Discard:
        return "logStatusDiscard";
    case fmi2Error:
        return "logStatusError";
    case fmi2Fatal:
        return "logStatusFatal";
    default:
        return "logAll";
    }
}

static int always_delivered(fmi2Status status)
{
    return status == fmi2Discard || status == fmi2Error || status == fmi2Fatal;
}

static void glog(G *g, fmi2Status status, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    if (g->host.logger == NULL || (!always_delivered(status) && !g->logging_on)) {
        return;
    }
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    g->host.logger(g->host.componentEnvironment, g->name, status, category_for(status), "%s",
                   msg);
}

static fmi2Status gfail(G *g, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    glog(g, fmi2Error, "%s", msg);
    return fmi2Error;
}

/* The wrapper's logger: record the worst status of the call and pass the message on. The
 * wrapper hands messages over as printf formats without arguments; the slave writes "%%"
 * for "%", so only that sequence is undone (no format is ever interpreted). */
static void inner_logger(fmi2ComponentEnvironment env, fmi2String instanceName,
                         fmi2Status status, fmi2String category, fmi2String message, ...)
{
    G *g = (G *)env;
    char msg[2048];
    size_t i = 0, j = 0;
    (void)instanceName;
    if (g == NULL) {
        return;
    }
    if ((int)status > g->worst && (int)status <= (int)fmi2Fatal) {
        g->worst = (int)status;
    }
    if (status == fmi2Fatal && message != NULL && strstr(message, "[ctor]") != NULL) {
        g->ctor_failed = 1; /* before the slave's __init__: importing it, finding its class */
    }
    if (g->host.logger == NULL || (!always_delivered(status) && !g->logging_on)) {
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
    g->host.logger(g->host.componentEnvironment, g->name, status,
                   category != NULL && category[0] != '\0' ? category : category_for(status),
                   "%s", msg);
}

/* The status of a forwarded call: fmi2Error if the slave logged an error; a fatal wrapper
 * marks the instance dead and becomes fmi2Error (other instances are unaffected). */
static fmi2Status outcome(G *g, fmi2Status status, const char *function)
{
    if ((int)status < (int)fmi2OK || (int)status > (int)fmi2Pending || status == fmi2Fatal) {
        g->dead = 1;
        glog(g, fmi2Error, "%s: the Python slave failed (pythonfmu reported status %d); this "
             "instance cannot be used any more: free it and instantiate a new one", function,
             (int)status);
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

/* A NULL, foreign or freed instance is refused without a message: its callbacks may be
 * gone with it. */
#define LIVE(g, function)                                                                      \
    do {                                                                                       \
        if ((g) == NULL || !is_live(g)) {                                                      \
            return fmi2Error;                                                                  \
        }                                                                                      \
        if ((g)->dead) {                                                                       \
            return gfail((g), "%s: this instance failed fatally earlier: free it", function);  \
        }                                                                                      \
        (g)->worst = fmi2OK;                                                                   \
    } while (0)

static const char *PHASE_NAMES[4] = {"instantiated", "initialisation mode", "stepping",
                                     "terminated"};
static const char *TYPE_NAMES[4] = {"Real", "Integer", "Boolean", "String"};

static fmi2Status wrong_phase(G *g, const char *function, const char *expected)
{
    return gfail(g, "%s is not allowed now: the instance is %s (%s)", function,
                 PHASE_NAMES[g->phase], expected);
}

/* ------------------------------------------------------------------ FMI functions */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

static int known_category(const char *name)
{
    static const char *const names[] = {"logStatusWarning", "logStatusDiscard", "logStatusError",
                                        "logStatusFatal", "logAll"};
    size_t i;
    for (i = 0; name != NULL && i < sizeof names / sizeof names[0]; i++) {
        if (strcmp(name, names[i]) == 0) {
            return 1;
        }
    }
    return 0;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    G *g = (G *)c;
    size_t i;
    LIVE(g, "fmi2SetDebugLogging");
    if (nCategories > 0 && categories == NULL) {
        return gfail(g, "fmi2SetDebugLogging: %u categories but no array", (unsigned)nCategories);
    }
    for (i = 0; i < nCategories; i++) {
        if (!known_category(categories[i])) {
            return gfail(g, "fmi2SetDebugLogging: unknown log category \"%s\"",
                         categories[i] != NULL ? categories[i] : "(null)");
        }
    }
    g->logging_on = loggingOn ? 1 : 0; /* the wrapper always logs to the guard */
    return fmi2OK;
}

static int hex_digit(char h)
{
    if (h >= '0' && h <= '9') {
        return h - '0';
    }
    if ((h | 32) >= 'a' && (h | 32) <= 'f') {
        return (h | 32) - 'a' + 10;
    }
    return -1;
}

/* The folder of a file: URI (file:///p, file://localhost/p or file:/p) with its percent
 * escapes decoded, into out; 0, or -1 if it is not such a URI or does not fit. */
static int uri_to_path(const char *uri, char *out, size_t len)
{
    const char *p = uri + 5; /* after "file:" */
    size_t j = 0;
    if (strncmp(p, "//", 2) == 0) {
        p += 2;
        if (strncmp(p, "localhost/", 10) == 0) {
            p += 9;
        } else if (*p != '/') {
            return -1; /* another host: not a local folder */
        }
    }
    if (*p != '/') {
        return -1;
    }
    for (; *p != '\0' && *p != '?' && *p != '#'; p++) {
        int c = (unsigned char)*p;
        if (c == '%') {
            int hi = hex_digit(p[1]), lo = hi >= 0 ? hex_digit(p[2]) : -1;
            if (lo < 0 || (hi == 0 && lo == 0)) {
                return -1; /* a malformed escape, or an encoded NUL */
            }
            c = hi * 16 + lo;
            p += 2;
        }
        if (j + 1 >= len) {
            return -1;
        }
        out[j++] = (char)c;
    }
    out[j] = '\0';
    return 0;
}

static void host_error(const fmi2CallbackFunctions *f, const char *name, const char *msg)
{
    if (f->logger != NULL) {
        f->logger(f->componentEnvironment, name, fmi2Error, "logStatusError", "%s", msg);
    }
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    const char *name = instanceName != NULL ? instanceName : GUARD_IDENTIFIER;
    char folder[4096], plain[4096 + 8], msg[1024];
    struct stat st;
    int broken;
    G *g;
    if (functions == NULL) {
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        host_error(functions, name, GUARD_IDENTIFIER " is a co-simulation FMU only: model "
                                    "exchange is not provided");
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, GUARD_GUID) != 0) {
        host_error(functions, name, "wrong GUID for " GUARD_IDENTIFIER ": expected " GUARD_GUID);
        return NULL;
    }
    if (fmuResourceLocation == NULL || strncmp(fmuResourceLocation, "file:", 5) != 0) {
        host_error(functions, name, GUARD_IDENTIFIER " needs its resources: fmuResourceLocation "
                                    "must be a file: URI");
        return NULL;
    }
    /* pythonfmu takes the text after "file://" as the path, undecoded: hand it the decoded
     * folder (a percent-encoded '%', '#' or non-ASCII character was a crash) */
    if (uri_to_path(fmuResourceLocation, folder, sizeof folder) != 0 ||
        stat(folder, &st) != 0 || !S_ISDIR(st.st_mode)) {
        snprintf(msg, sizeof msg, GUARD_IDENTIFIER " needs its resources folder: "
                 "fmuResourceLocation = %.900s is not a file: URI of an existing folder",
                 fmuResourceLocation);
        host_error(functions, name, msg);
        return NULL;
    }
    snprintf(plain, sizeof plain, "file://%s", folder);
    pthread_once(&load_once, load_inner);
    if (!loaded) {
        host_error(functions, name, load_error);
        return NULL;
    }
    g = (G *)calloc(1, sizeof(G));
    if (g == NULL) {
        host_error(functions, name, "fmi2Instantiate: out of memory");
        return NULL;
    }
    g->host = *functions;
    g->inner_cb.logger = inner_logger;
    g->inner_cb.allocateMemory = calloc;
    g->inner_cb.freeMemory = free;
    g->inner_cb.componentEnvironment = g;
    snprintf(g->name, sizeof g->name, "%s", name);
    g->logging_on = loggingOn ? 1 : 0;
    g->phase = PHASE_INSTANTIATED;
    pthread_mutex_lock(&registry_lock);
    broken = wrapper_broken;
    pthread_mutex_unlock(&registry_lock);
    if (broken || interpreter_mark(0)) {
        host_error(functions, name, "an earlier fmi2Instantiate of a Python FMU failed "
                   "fatally inside pythonfmu, which cannot create another instance in this "
                   "process (it crashed the host): see that call's messages, fix the cause and "
                   "start a new process");
        free(g);
        return NULL;
    }
    g->inner = F.instantiate(name, fmuType, fmuGUID, plain, &g->inner_cb, visible, fmi2True);
    if (g->inner == NULL) {
        if (g->ctor_failed) {
            pthread_mutex_lock(&registry_lock);
            wrapper_broken = 1;
            pthread_mutex_unlock(&registry_lock);
            interpreter_mark(1);
        }
        host_error(functions, name, "the Python slave could not be created (see the messages "
                                    "above)");
        free(g);
        return NULL;
    }
    register_instance(g);
    return g;
}

static void free_states(G *g)
{
    GState *it, *next;
    for (it = g->states; it != NULL; it = next) {
        next = it->next;
        if (!g->dead) {
            F.free_state(g->inner, &it->inner);
        }
        free(it);
    }
    g->states = NULL;
}

void fmi2FreeInstance(fmi2Component c)
{
    G *g = (G *)c;
    if (g == NULL || !unregister_instance(g)) {
        return; /* freed already, or not an instance of this FMU: nothing to do */
    }
    free_states(g);
    if (!g->dead) {
        F.free_instance(g->inner); /* a dead wrapper instance is leaked: freeing it crashes */
    }
    quarantine_instance(g);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    G *g = (G *)c;
    fmi2Status st;
    LIVE(g, "fmi2SetupExperiment");
    if (g->phase != PHASE_INSTANTIATED) {
        return wrong_phase(g, "fmi2SetupExperiment", "it must come right after fmi2Instantiate "
                           "or fmi2Reset");
    }
    if (!isfinite(startTime)) {
        return gfail(g, "fmi2SetupExperiment: startTime = %g s is not finite", startTime);
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        return gfail(g, "fmi2SetupExperiment: stopTime = %g s is before startTime = %g s",
                     stopTime, startTime);
    }
    if (toleranceDefined && !(tolerance > 0.0)) {
        return gfail(g, "fmi2SetupExperiment: tolerance = %g is not positive", tolerance);
    }
    st = outcome(g, F.setup_experiment(g->inner, toleranceDefined, tolerance, startTime,
                                       stopTimeDefined, stopTime), "fmi2SetupExperiment");
    if (st <= fmi2Warning) {
        g->time = startTime;
    }
    return st;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    G *g = (G *)c;
    fmi2Status st;
    LIVE(g, "fmi2EnterInitializationMode");
    if (g->phase != PHASE_INSTANTIATED) {
        return wrong_phase(g, "fmi2EnterInitializationMode", "expected once after "
                           "fmi2Instantiate or fmi2Reset");
    }
    st = outcome(g, F.enter_initialization(g->inner), "fmi2EnterInitializationMode");
    if (st <= fmi2Warning) {
        g->phase = PHASE_INIT;
    }
    return st;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    G *g = (G *)c;
    fmi2Status st;
    LIVE(g, "fmi2ExitInitializationMode");
    if (g->phase != PHASE_INIT) {
        return wrong_phase(g, "fmi2ExitInitializationMode",
                           "expected after fmi2EnterInitializationMode");
    }
    st = outcome(g, F.exit_initialization(g->inner), "fmi2ExitInitializationMode");
    if (st <= fmi2Warning) {
        g->phase = PHASE_STEPPING;
    }
    return st;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    G *g = (G *)c;
    fmi2Status st;
    LIVE(g, "fmi2Terminate");
    if (g->phase != PHASE_STEPPING) {
        return wrong_phase(g, "fmi2Terminate", g->phase == PHASE_TERMINATED
                                                   ? "it was already terminated"
                                                   : "expected after fmi2ExitInitializationMode");
    }
    st = outcome(g, F.terminate(g->inner), "fmi2Terminate");
    if (st <= fmi2Warning) {
        g->phase = PHASE_TERMINATED;
    }
    return st;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    G *g = (G *)c;
    fmi2Status st;
    LIVE(g, "fmi2Reset");
    st = outcome(g, F.reset(g->inner), "fmi2Reset"); /* a new Python slave */
    if (st <= fmi2Warning) {
        g->phase = PHASE_INSTANTIATED;
        g->time = 0.0;
    }
    return st;
}

/* 1 if the arrays are usable and every vr names a variable of the wanted type. */
static int valid_refs(G *g, const fmi2ValueReference vr[], size_t nvr, const void *value,
                      int type, const char *function)
{
    size_t i;
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        gfail(g, "%s: NULL value-reference or value array", function);
        return 0;
    }
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= G_N_VARS || G_TYPE[vr[i]] != type) {
            gfail(g, "%s: no %s variable with value reference %u", function, TYPE_NAMES[type],
                  (unsigned)vr[i]);
            return 0;
        }
    }
    return 1;
}

/* 1 if the variables may be set in the current phase (FMI 2.0.4, table of section 4.2.4). */
static int settable(G *g, const fmi2ValueReference vr[], size_t nvr, const char *function)
{
    size_t i;
    for (i = 0; i < nvr; i++) {
        int caus = G_CAUS[vr[i]];
        if (caus == CAUS_OUTPUT || caus == CAUS_OTHER) {
            gfail(g, "%s: %s cannot be set (it is not a parameter or input)", function,
                  G_NAME[vr[i]]);
            return 0;
        }
        if (g->phase == PHASE_TERMINATED) {
            gfail(g, "%s: %s cannot be set after fmi2Terminate (call fmi2Reset first)",
                  function, G_NAME[vr[i]]);
            return 0;
        }
    }
    return 1; /* fixed parameters after initialisation: the slave refuses a changed value */
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    G *g = (G *)c;
    fmi2Status st;
    size_t i;
    LIVE(g, "fmi2GetReal");
    if (!valid_refs(g, vr, nvr, value, TYPE_REAL, "fmi2GetReal")) {
        return fmi2Error;
    }
    if (nvr == 0) {
        return fmi2OK;
    }
    st = outcome(g, F.get_real(g->inner, vr, nvr, value), "fmi2GetReal");
    for (i = 0; st <= fmi2Warning && i < nvr; i++) {
        if (!isfinite(value[i])) {
            return gfail(g, "fmi2GetReal: %s = %g is not finite (internal error)",
                         G_NAME[vr[i]], value[i]);
        }
    }
    return st;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    G *g = (G *)c;
    LIVE(g, "fmi2GetInteger");
    if (!valid_refs(g, vr, nvr, value, TYPE_INTEGER, "fmi2GetInteger")) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : outcome(g, F.get_integer(g->inner, vr, nvr, value),
                                       "fmi2GetInteger");
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    G *g = (G *)c;
    LIVE(g, "fmi2GetBoolean");
    if (!valid_refs(g, vr, nvr, value, TYPE_BOOLEAN, "fmi2GetBoolean")) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : outcome(g, F.get_boolean(g->inner, vr, nvr, value),
                                       "fmi2GetBoolean");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    G *g = (G *)c;
    LIVE(g, "fmi2GetString");
    if (!valid_refs(g, vr, nvr, value, TYPE_STRING, "fmi2GetString")) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : gfail(g, "%s", "fmi2GetString is not supported");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    G *g = (G *)c;
    LIVE(g, "fmi2SetReal");
    if (!valid_refs(g, vr, nvr, value, TYPE_REAL, "fmi2SetReal") ||
        !settable(g, vr, nvr, "fmi2SetReal")) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : outcome(g, F.set_real(g->inner, vr, nvr, value), "fmi2SetReal");
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    G *g = (G *)c;
    LIVE(g, "fmi2SetInteger");
    if (!valid_refs(g, vr, nvr, value, TYPE_INTEGER, "fmi2SetInteger") ||
        !settable(g, vr, nvr, "fmi2SetInteger")) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : outcome(g, F.set_integer(g->inner, vr, nvr, value),
                                       "fmi2SetInteger");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    G *g = (G *)c;
    LIVE(g, "fmi2SetBoolean");
    if (!valid_refs(g, vr, nvr, value, TYPE_BOOLEAN, "fmi2SetBoolean") ||
        !settable(g, vr, nvr, "fmi2SetBoolean")) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : outcome(g, F.set_boolean(g->inner, vr, nvr, value),
                                       "fmi2SetBoolean");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    G *g = (G *)c;
    LIVE(g, "fmi2SetString");
    if (!valid_refs(g, vr, nvr, value, TYPE_STRING, "fmi2SetString")) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : gfail(g, "%s", "fmi2SetString is not supported");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    G *g = (G *)c;
    double t = currentCommunicationPoint, dt = communicationStepSize;
    fmi2Status st;
    LIVE(g, "fmi2DoStep");
    if (g->phase != PHASE_STEPPING) {
        return wrong_phase(g, "fmi2DoStep", g->phase == PHASE_TERMINATED
                                                ? "no step after fmi2Terminate"
                                                : "expected after fmi2ExitInitializationMode");
    }
    if (!isfinite(t)) {
        return gfail(g, "doStep: currentCommunicationPoint = %g s is not finite", t);
    }
    if (!(fabs(t - g->time) <= 1e-9 * (fabs(g->time) > 1.0 ? fabs(g->time) : 1.0))) {
        return gfail(g, "doStep: currentCommunicationPoint = %.17g s does not continue the last "
                     "communication point %.17g s (restore an FMU state to go back)", t,
                     g->time);
    }
    if (!(dt > 0.0) || !isfinite(dt) || !isfinite(t + dt)) {
        return gfail(g, "doStep: communication step size = %g s is not allowed: expected a "
                     "finite value > 0 s", dt);
    }
    st = F.do_step(g->inner, t, dt, noSetFMUStatePriorToCurrentPoint);
    if (st == fmi2Discard && g->worst < (int)fmi2Error) {
        g->worst = fmi2Error; /* a refused step is an error here, as in the native FMUs */
        glog(g, fmi2Error, "doStep: the step from t = %g s was rejected", t);
    }
    st = outcome(g, st, "fmi2DoStep");
    if (st <= fmi2Warning) {
        g->time = t + dt;
    }
    return st;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    G *g = (G *)c;
    LIVE(g, "fmi2CancelStep");
    return gfail(g, "%s", "fmi2CancelStep: doStep runs synchronously, there is no step to cancel");
}

/* ------------------------------------------------------------------ FMU states */
static int own_state(const G *g, const void *p)
{
    const GState *it;
    for (it = g->states; it != NULL; it = it->next) {
        if ((const void *)it == p) {
            return 1;
        }
    }
    return 0;
}

static int states_supported(G *g, const char *function)
{
    if (!GUARD_CAN_STATE) {
        gfail(g, "%s: %s does not support FMU states (canGetAndSetFMUstate = false)", function,
              GUARD_IDENTIFIER);
        return 0;
    }
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    G *g = (G *)c;
    GState *gs;
    fmi2FMUstate fresh = NULL;
    fmi2Status st;
    LIVE(g, "fmi2GetFMUstate");
    if (!states_supported(g, "fmi2GetFMUstate")) {
        return fmi2Error;
    }
    if (state == NULL) {
        return gfail(g, "%s", "fmi2GetFMUstate: NULL state pointer");
    }
    if (*state != NULL && !own_state(g, *state)) {
        return gfail(g, "%s", "fmi2GetFMUstate: *state is neither NULL nor an FMU state of this "
                              "instance");
    }
    st = outcome(g, F.get_state(g->inner, &fresh), "fmi2GetFMUstate");
    if (st > fmi2Warning || fresh == NULL) {
        if (fresh != NULL && !g->dead) {
            F.free_state(g->inner, &fresh);
        }
        return st > fmi2Warning ? st : gfail(g, "%s", "fmi2GetFMUstate: no state returned");
    }
    if (*state != NULL) { /* reuse: replace its content */
        gs = (GState *)*state;
        F.free_state(g->inner, &gs->inner);
    } else {
        gs = (GState *)calloc(1, sizeof(GState));
        if (gs == NULL) {
            F.free_state(g->inner, &fresh);
            return gfail(g, "%s", "fmi2GetFMUstate: out of memory");
        }
        gs->next = g->states;
        g->states = gs;
        *state = gs;
    }
    gs->inner = fresh;
    gs->time = g->time;
    gs->phase = g->phase;
    return st;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
{
    G *g = (G *)c;
    GState *gs;
    fmi2Status st;
    LIVE(g, "fmi2SetFMUstate");
    if (!states_supported(g, "fmi2SetFMUstate")) {
        return fmi2Error;
    }
    if (state == NULL) {
        return gfail(g, "%s", "fmi2SetFMUstate: NULL state");
    }
    if (!own_state(g, state)) {
        return gfail(g, "%s", "fmi2SetFMUstate: not an FMU state of this instance (or already "
                              "freed)");
    }
    gs = (GState *)state;
    st = outcome(g, F.set_state(g->inner, gs->inner), "fmi2SetFMUstate");
    if (st <= fmi2Warning) {
        g->time = gs->time;
        g->phase = gs->phase;
    }
    return st;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state)
{
    G *g = (G *)c;
    GState **link;
    LIVE(g, "fmi2FreeFMUstate");
    if (state == NULL) {
        return gfail(g, "%s", "fmi2FreeFMUstate: NULL state pointer");
    }
    if (*state == NULL) {
        return fmi2OK;
    }
    for (link = &g->states; *link != NULL; link = &(*link)->next) {
        if ((void *)*link == *state) {
            GState *dead = *link;
            *link = dead->next;
            F.free_state(g->inner, &dead->inner);
            free(dead);
            *state = NULL;
            return fmi2OK;
        }
    }
    return gfail(g, "%s", "fmi2FreeFMUstate: not an FMU state of this instance (or already "
                          "freed)");
}

/* Serialised frame (native byte order): tag[16] "floatdamp-pyfs1", GUID (sizeof GUARD_GUID),
 * uint64 payload length, double time, int32 phase, int32 reserved (0), payload (the Python
 * state as JSON), uint64 FNV-1a hash of everything before it. */
static const char SER_TAG[16] = "floatdamp-pyfs1";
#define SER_OFF_GUID 16
#define SER_OFF_LEN (SER_OFF_GUID + sizeof(GUARD_GUID))
#define SER_OFF_TIME (SER_OFF_LEN + 8)
#define SER_OFF_PHASE (SER_OFF_TIME + 8)
#define SER_HEADER (SER_OFF_PHASE + 8)
#define SER_OVERHEAD (SER_HEADER + 8)

static uint64_t fnv1a(const unsigned char *p, size_t n)
{
    uint64_t h = 1469598103934665603ULL;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h *= 1099511628211ULL;
    }
    return h;
}

static fmi2Status payload_size(G *g, GState *gs, size_t *n, const char *function)
{
    fmi2Status st = outcome(g, F.state_size(g->inner, gs->inner, n), function);
    if (st <= fmi2Warning && (*n == 0 || *n > ((size_t)1 << 40))) {
        return gfail(g, "%s: the Python state could not be serialised", function);
    }
    return st;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size)
{
    G *g = (G *)c;
    size_t n = 0;
    fmi2Status st;
    LIVE(g, "fmi2SerializedFMUstateSize");
    if (!states_supported(g, "fmi2SerializedFMUstateSize")) {
        return fmi2Error;
    }
    if (size == NULL || !own_state(g, state)) {
        return gfail(g, "%s", "fmi2SerializedFMUstateSize: NULL size or not an FMU state of "
                              "this instance");
    }
    st = payload_size(g, (GState *)state, &n, "fmi2SerializedFMUstateSize");
    if (st <= fmi2Warning) {
        *size = SER_OVERHEAD + n;
    }
    return st;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size)
{
    G *g = (G *)c;
    GState *gs;
    size_t n = 0;
    uint64_t len, hash;
    int32_t phase[2];
    fmi2Status st;
    LIVE(g, "fmi2SerializeFMUstate");
    if (!states_supported(g, "fmi2SerializeFMUstate")) {
        return fmi2Error;
    }
    if (!own_state(g, state) || bytes == NULL) {
        return gfail(g, "%s", "fmi2SerializeFMUstate: NULL buffer or not an FMU state of this "
                              "instance");
    }
    gs = (GState *)state;
    st = payload_size(g, gs, &n, "fmi2SerializeFMUstate");
    if (st > fmi2Warning) {
        return st;
    }
    if (size != SER_OVERHEAD + n) {
        return gfail(g, "fmi2SerializeFMUstate: the buffer must hold exactly %lu bytes (got %lu)",
                     (unsigned long)(SER_OVERHEAD + n), (unsigned long)size);
    }
    st = outcome(g, F.serialize(g->inner, gs->inner, bytes + SER_HEADER, n),
                 "fmi2SerializeFMUstate");
    if (st > fmi2Warning) {
        return st;
    }
    len = (uint64_t)n;
    phase[0] = gs->phase;
    phase[1] = 0;
    memcpy(bytes, SER_TAG, sizeof SER_TAG);
    memcpy(bytes + SER_OFF_GUID, GUARD_GUID, sizeof(GUARD_GUID));
    memcpy(bytes + SER_OFF_LEN, &len, 8);
    memcpy(bytes + SER_OFF_TIME, &gs->time, 8);
    memcpy(bytes + SER_OFF_PHASE, phase, 8);
    hash = fnv1a((const unsigned char *)bytes, SER_HEADER + n);
    memcpy(bytes + SER_HEADER + n, &hash, 8);
    return st;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state)
{
    G *g = (G *)c;
    GState *gs;
    fmi2FMUstate fresh = NULL;
    uint64_t len, hash;
    double time;
    int32_t phase[2];
    fmi2Status st;
    LIVE(g, "fmi2DeSerializeFMUstate");
    if (!states_supported(g, "fmi2DeSerializeFMUstate")) {
        return fmi2Error;
    }
    if (bytes == NULL || state == NULL) {
        return gfail(g, "%s", "fmi2DeSerializeFMUstate: NULL bytes or state pointer");
    }
    if (size < SER_OVERHEAD || memcmp(bytes, SER_TAG, sizeof SER_TAG) != 0 ||
        memcmp(bytes + SER_OFF_GUID, GUARD_GUID, sizeof(GUARD_GUID)) != 0) {
        return gfail(g, "fmi2DeSerializeFMUstate: the %lu bytes are not a serialised state of "
                     "this FMU (tag or GUID differ; expected %s)", (unsigned long)size,
                     GUARD_GUID);
    }
    memcpy(&len, bytes + SER_OFF_LEN, 8);
    memcpy(&time, bytes + SER_OFF_TIME, 8);
    memcpy(phase, bytes + SER_OFF_PHASE, 8);
    if (len != (uint64_t)(size - SER_OVERHEAD)) {
        return gfail(g, "fmi2DeSerializeFMUstate: %lu bytes where the state's header announces "
                     "%lu (truncated or extended)", (unsigned long)size,
                     (unsigned long)(len + SER_OVERHEAD));
    }
    memcpy(&hash, bytes + size - 8, 8);
    if (hash != fnv1a((const unsigned char *)bytes, size - 8)) {
        return gfail(g, "%s", "fmi2DeSerializeFMUstate: checksum mismatch (corrupted bytes)");
    }
    if (!isfinite(time) || phase[0] < PHASE_INSTANTIATED || phase[0] > PHASE_TERMINATED ||
        phase[1] != 0) {
        return gfail(g, "%s", "fmi2DeSerializeFMUstate: the time or phase in the header is not "
                              "valid");
    }
    st = outcome(g, F.deserialize(g->inner, bytes + SER_HEADER, (size_t)len, &fresh),
                 "fmi2DeSerializeFMUstate");
    if (st > fmi2Warning || fresh == NULL) {
        if (fresh != NULL && !g->dead) {
            F.free_state(g->inner, &fresh);
        }
        return st > fmi2Warning ? st : gfail(g, "%s", "fmi2DeSerializeFMUstate: no state");
    }
    gs = (GState *)calloc(1, sizeof(GState));
    if (gs == NULL) {
        F.free_state(g->inner, &fresh);
        return gfail(g, "%s", "fmi2DeSerializeFMUstate: out of memory");
    }
    gs->inner = fresh;
    gs->time = time;
    gs->phase = phase[0];
    gs->next = g->states;
    g->states = gs;
    *state = gs;
    return st; /* the content is validated by the slave at fmi2SetFMUstate */
}

/* ------------------------------------------------------------------ not provided */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    G *g = (G *)c;
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    LIVE(g, "fmi2GetDirectionalDerivative");
    return gfail(g, "%s", "fmi2GetDirectionalDerivative is not provided");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    G *g = (G *)c;
    (void)vr; (void)nvr; (void)order; (void)value;
    LIVE(g, "fmi2SetRealInputDerivatives");
    return gfail(g, "%s", "fmi2SetRealInputDerivatives is not provided (canInterpolateInputs "
                          "= false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    G *g = (G *)c;
    (void)vr; (void)nvr; (void)order; (void)value;
    LIVE(g, "fmi2GetRealOutputDerivatives");
    return gfail(g, "%s", "fmi2GetRealOutputDerivatives is not provided");
}

static fmi2Status no_status(G *g, const char *function)
{
    glog(g, fmi2Discard, "%s: no such status (doStep runs synchronously)", function);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    G *g = (G *)c;
    (void)s;
    (void)value;
    LIVE(g, "fmi2GetStatus");
    return no_status(g, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    G *g = (G *)c;
    LIVE(g, "fmi2GetRealStatus");
    if (value == NULL) {
        return gfail(g, "%s", "fmi2GetRealStatus: NULL value pointer");
    }
    if (s == fmi2LastSuccessfulTime) {
        *value = g->time;
        return fmi2OK;
    }
    return no_status(g, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    G *g = (G *)c;
    (void)s;
    (void)value;
    LIVE(g, "fmi2GetIntegerStatus");
    return no_status(g, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    G *g = (G *)c;
    LIVE(g, "fmi2GetBooleanStatus");
    if (value == NULL) {
        return gfail(g, "%s", "fmi2GetBooleanStatus: NULL value pointer");
    }
    if (s == fmi2Terminated) {
        *value = fmi2False;
        return fmi2OK;
    }
    return no_status(g, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    G *g = (G *)c;
    (void)s;
    (void)value;
    LIVE(g, "fmi2GetStringStatus");
    return no_status(g, "fmi2GetStringStatus");
}
