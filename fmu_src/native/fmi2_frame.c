/*
 * The FMI 2.0 co-simulation frame shared by every FMU floatdamp compiles (see fmi2_frame.h
 * for what it owns and what a model provides). Only the fmi2* functions are exported (the
 * FMUs are compiled with -fvisibility=hidden; the FMI headers mark those functions default).
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_frame.h"

#define FRAME_QUARANTINE 64 /* freed instances kept before their memory is released */

struct FrameState {
    FrameState *next;
    int phase;
    double time;
    void *data; /* the model's part */
};

static const char *const PHASE_NAMES[4] = {"instantiated", "initialisation mode", "stepping",
                                           "terminated"};
static const char *const TYPE_NAMES[4] = {"Real", "Integer", "Boolean", "String"};

/* ------------------------------------------------------------------ logging */
static const char *category_of(fmi2Status status)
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

static void deliver(Frame *f, fmi2Status status, const char *msg)
{
    if (f == NULL || f->cb.logger == NULL) {
        return;
    }
    if (!always_delivered(status) && !(f->logging_on && f->categories != 0)) {
        return;
    }
    f->cb.logger(f->cb.componentEnvironment, f->name, status, category_of(status), "%s", msg);
}

void frame_log(Frame *f, fmi2Status status, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    deliver(f, status, msg);
}

fmi2Status frame_fail(Frame *f, const char *fmt, ...)
{
    char msg[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    deliver(f, fmi2Error, msg);
    return fmi2Error;
}

static fmi2Status wrong_phase(Frame *f, const char *function, const char *expected)
{
    return frame_fail(f, "%s is not allowed now: the instance is %s (%s)", function,
                      PHASE_NAMES[f->phase], expected);
}

/* ------------------------------------------------------------------ live instances */
/* Every instance handed out by fmi2Instantiate and not yet freed: a call with any other
 * pointer (freed, made up, NULL) returns fmi2Error without touching it (it cannot be
 * logged: the logger was the freed instance's), and a second fmi2FreeInstance does nothing.
 * A freed instance's memory is kept until FRAME_QUARANTINE later frees, so a stale pointer
 * is not taken for a newer instance at once. Hosts may instantiate and free from several
 * threads: a spin lock (GCC's atomic builtins; C99 has no threads) guards the lists. */
static Frame **live = NULL;
static size_t n_live = 0, cap_live = 0;
static Frame *quarantine[FRAME_QUARANTINE];
static size_t quarantine_next = 0;
static volatile int live_busy = 0;

static void live_lock(void)
{
    while (__sync_lock_test_and_set(&live_busy, 1)) {
    }
}

static void live_unlock(void)
{
    __sync_lock_release(&live_busy);
}

static int live_add(Frame *f)
{
    int rc = 0;
    live_lock();
    if (n_live == cap_live) {
        size_t cap = cap_live ? 2 * cap_live : 16;
        Frame **grown = (Frame **)realloc(live, cap * sizeof *grown);
        if (grown == NULL) {
            rc = -1;
        } else {
            live = grown;
            cap_live = cap;
        }
    }
    if (rc == 0) {
        live[n_live++] = f;
    }
    live_unlock();
    return rc;
}

/* 1 if f is a live instance; with remove, it is no longer one afterwards. */
static int live_find(const Frame *f, int remove)
{
    size_t i;
    int found = 0;
    if (f == NULL) {
        return 0;
    }
    live_lock();
    for (i = n_live; i-- > 0;) {
        if (live[i] == f) {
            found = 1;
            if (remove) {
                live[i] = live[--n_live];
            }
            break;
        }
    }
    if (remove && n_live == 0) { /* the last one gone: nothing left behind */
        free(live);
        live = NULL;
        cap_live = 0;
    }
    live_unlock();
    return found;
}

static void quarantine_add(Frame *f)
{
    Frame *oldest;
    memset(f, 0, sizeof *f);
    live_lock();
    oldest = quarantine[quarantine_next];
    quarantine[quarantine_next] = f;
    quarantine_next = (quarantine_next + 1) % FRAME_QUARANTINE;
    live_unlock();
    free(oldest);
}

/* A live instance that the model lets go on, or return fmi2Error. */
#define ENTER(f, comp, function)                                                               \
    Frame *f = (Frame *)(comp);                                                                \
    do {                                                                                       \
        fmi2Status entered_;                                                                   \
        if (!live_find(f, 0)) {                                                                \
            return fmi2Error;                                                                  \
        }                                                                                      \
        entered_ = model_begin_call(f, function);                                              \
        if (entered_ != fmi2OK) {                                                              \
            return entered_;                                                                   \
        }                                                                                      \
    } while (0)

/* ------------------------------------------------------------------ life cycle */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

static unsigned category_bits(const char *name)
{
    int i;
    for (i = 0; name != NULL && i < FRAME_MODEL.n_categories; i++) {
        if (strcmp(name, FRAME_MODEL.categories[i]) == 0) {
            return strcmp(name, "logAll") == 0 ? ~0u : 1u << i;
        }
    }
    return 0;
}

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    unsigned mask = 0;
    size_t i;
    ENTER(f, comp, "fmi2SetDebugLogging");
    if (nCategories > 0 && categories == NULL) {
        return frame_fail(f, "fmi2SetDebugLogging: %u categories but no array",
                          (unsigned)nCategories);
    }
    for (i = 0; i < nCategories; i++) {
        unsigned bits = category_bits(categories[i]);
        if (bits == 0) {
            char known[512] = "";
            int k;
            for (k = 0; k < FRAME_MODEL.n_categories; k++) {
                size_t used = strlen(known);
                snprintf(known + used, sizeof known - used, "%s%s", k ? ", " : "",
                         FRAME_MODEL.categories[k]);
            }
            return frame_fail(f, "fmi2SetDebugLogging: unknown log category \"%s\" (expected "
                              "one of %s)", categories[i] != NULL ? categories[i] : "(null)",
                              known);
        }
        mask |= bits;
    }
    f->logging_on = loggingOn ? 1 : 0;
    f->categories = nCategories > 0 ? mask : ~0u;
    return fmi2OK;
}

static int hex_digit(char ch)
{
    return ch >= '0' && ch <= '9' ? ch - '0' : ch >= 'a' && ch <= 'f' ? ch - 'a' + 10
         : ch >= 'A' && ch <= 'F' ? ch - 'A' + 10 : -1;
}

/* fmuResourceLocation (a file URI, RFC 8089: file:///path, file://localhost/path or
 * file:/path, percent-encoded; a query or fragment ends it) as a local folder without a
 * trailing slash; NULL if it is not one (another host, a malformed escape, an encoded NUL). */
static char *resource_folder(const char *uri)
{
    const char *p;
    char *out, *o;
    if (uri == NULL || strncmp(uri, "file:", 5) != 0) {
        return NULL;
    }
    p = uri + 5;
    if (strncmp(p, "//", 2) == 0) {
        p += 2;
        if (strncmp(p, "localhost", 9) == 0) {
            p += 9;
        }
    }
    if (*p != '/') {
        return NULL; /* another host, or not an absolute path */
    }
    out = o = (char *)malloc(strlen(p) + 1);
    if (out == NULL) {
        return NULL;
    }
    for (; *p != '\0' && *p != '?' && *p != '#'; p++) {
        int ch = (unsigned char)*p;
        if (ch == '%') {
            int hi = hex_digit(p[1]), lo = hi >= 0 ? hex_digit(p[2]) : -1;
            if (lo < 0 || (hi == 0 && lo == 0)) {
                free(out);
                return NULL;
            }
            ch = 16 * hi + lo;
            p += 2;
        }
        *o++ = (char)ch;
    }
    *o = '\0';
    while (o > out + 1 && o[-1] == '/') {
        *--o = '\0';
    }
    return out;
}

static void tell_host(const fmi2CallbackFunctions *cb, const char *name, const char *msg)
{
    if (cb->logger != NULL) {
        cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError", "%s", msg);
    }
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    const char *name = instanceName != NULL ? instanceName : FRAME_MODEL.identifier;
    char msg[512];
    Frame *f;
    if (functions == NULL) {
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        snprintf(msg, sizeof msg, "%s is a co-simulation FMU only: model exchange is not "
                 "provided", FRAME_MODEL.identifier);
        tell_host(functions, name, msg);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, FRAME_MODEL.guid) != 0) {
        snprintf(msg, sizeof msg, "wrong GUID for %s: expected %s", FRAME_MODEL.identifier,
                 FRAME_MODEL.guid);
        tell_host(functions, name, msg);
        return NULL;
    }
    f = (Frame *)calloc(1, sizeof(Frame));
    if (f == NULL) {
        tell_host(functions, name, "fmi2Instantiate: out of memory");
        return NULL;
    }
    f->cb = *functions;
    snprintf(f->name, sizeof f->name, "%s", name);
    f->logging_on = loggingOn ? 1 : 0;
    f->categories = ~0u;
    f->phase = PHASE_INSTANTIATED;
    f->resource_dir = resource_folder(fmuResourceLocation);
    f->model = model_instantiate(f, fmuResourceLocation, visible, loggingOn);
    if (f->model == NULL) {
        free(f->resource_dir);
        free(f);
        return NULL;
    }
    if (live_add(f) != 0) {
        model_free(f);
        free(f->resource_dir);
        free(f);
        tell_host(functions, name, "fmi2Instantiate: out of memory");
        return NULL;
    }
    return f;
}

static void free_states(Frame *f)
{
    FrameState *it, *next;
    for (it = f->states; it != NULL; it = next) { /* states the host did not free */
        next = it->next;
        model_free_state(f, it->data);
        free(it);
    }
    f->states = NULL;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Frame *f = (Frame *)comp;
    if (!live_find(f, 1)) { /* NULL, made up or already freed: nothing to free */
        return;
    }
    free_states(f);
    model_free(f);
    free(f->resource_dir);
    quarantine_add(f);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    fmi2Status st;
    ENTER(f, comp, "fmi2SetupExperiment");
    if (f->phase != PHASE_INSTANTIATED) {
        return wrong_phase(f, "fmi2SetupExperiment", "it must come right after fmi2Instantiate "
                           "or fmi2Reset");
    }
    if (!isfinite(startTime)) {
        return frame_fail(f, "fmi2SetupExperiment: startTime = %g s is not finite", startTime);
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        return frame_fail(f, "fmi2SetupExperiment: stopTime = %g s is before startTime = %g s",
                          stopTime, startTime);
    }
    st = model_setup_experiment(f, toleranceDefined, tolerance, startTime, stopTimeDefined,
                                stopTime);
    if (st <= fmi2Warning) {
        f->time = startTime;
    }
    return st;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    fmi2Status st;
    ENTER(f, comp, "fmi2EnterInitializationMode");
    if (f->phase != PHASE_INSTANTIATED) {
        return wrong_phase(f, "fmi2EnterInitializationMode", "expected once after "
                           "fmi2Instantiate or fmi2Reset");
    }
    st = model_enter_initialization(f);
    if (st <= fmi2Warning) {
        f->phase = PHASE_INIT;
    }
    return st;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    fmi2Status st;
    ENTER(f, comp, "fmi2ExitInitializationMode");
    if (f->phase != PHASE_INIT) {
        return wrong_phase(f, "fmi2ExitInitializationMode",
                           "expected after fmi2EnterInitializationMode");
    }
    st = model_exit_initialization(f);
    if (st <= fmi2Warning) {
        f->phase = PHASE_STEPPING;
    }
    return st;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    fmi2Status st;
    ENTER(f, comp, "fmi2Terminate");
    if (f->phase != PHASE_STEPPING) {
        return wrong_phase(f, "fmi2Terminate", f->phase == PHASE_TERMINATED
                                                   ? "it was already terminated"
                                                   : "expected after fmi2ExitInitializationMode");
    }
    st = model_terminate(f);
    if (st <= fmi2Warning) {
        f->phase = PHASE_TERMINATED;
    }
    return st;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    fmi2Status st;
    ENTER(f, comp, "fmi2Reset");
    st = model_reset(f); /* FMU states of this instance stay valid */
    if (st <= fmi2Warning) {
        f->phase = PHASE_INSTANTIATED;
        f->time = 0.0;
    }
    return st;
}

/* ------------------------------------------------------------------ values */
/* 1 if the arrays are usable and every vr names a variable of the wanted type; logs if not. */
static int valid_refs(Frame *f, const fmi2ValueReference vr[], size_t nvr, const void *value,
                      int type, const char *function)
{
    size_t i;
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        frame_fail(f, "%s: NULL value-reference or value array", function);
        return 0;
    }
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= (fmi2ValueReference)FRAME_MODEL.n_vars || FRAME_MODEL.type[vr[i]] != type) {
            frame_fail(f, "%s: no %s variable with value reference %u", function,
                       TYPE_NAMES[type], (unsigned)vr[i]);
            return 0;
        }
    }
    return 1;
}

/* 1 if the variables may be set in this phase (FMI 2.0.4, the table of section 4.2.4); a
 * fixed parameter after initialisation is the model's to refuse (re-setting its value is
 * allowed). */
static int settable(Frame *f, const fmi2ValueReference vr[], size_t nvr, const char *function)
{
    size_t i;
    for (i = 0; i < nvr; i++) {
        int caus = FRAME_MODEL.causality[vr[i]];
        const char *name = FRAME_MODEL.name[vr[i]];
        if (caus == CAUSALITY_OUTPUT) {
            frame_fail(f, "%s: %s is an output: it cannot be set", function, name);
            return 0;
        }
        if (caus == CAUSALITY_OTHER) {
            frame_fail(f, "%s: %s cannot be set (it is not a parameter or input)", function,
                       name);
            return 0;
        }
        if (f->phase == PHASE_TERMINATED) {
            frame_fail(f, "%s: %s cannot be set after fmi2Terminate (call fmi2Reset first)",
                       function, name);
            return 0;
        }
    }
    return 1;
}

static fmi2Status get_values(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                             void *value, int type, const char *function)
{
    ENTER(f, comp, function);
    if (!valid_refs(f, vr, nvr, value, type, function)) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : model_get(f, type, vr, nvr, value);
}

static fmi2Status set_values(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                             const void *value, int type, const char *function)
{
    ENTER(f, comp, function);
    if (!valid_refs(f, vr, nvr, value, type, function) || !settable(f, vr, nvr, function)) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : model_set(f, type, vr, nvr, value);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    return get_values(c, vr, nvr, value, TYPE_REAL, "fmi2GetReal");
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    return get_values(c, vr, nvr, value, TYPE_INTEGER, "fmi2GetInteger");
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    return get_values(c, vr, nvr, value, TYPE_BOOLEAN, "fmi2GetBoolean");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    return get_values(c, vr, nvr, value, TYPE_STRING, "fmi2GetString");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    return set_values(c, vr, nvr, value, TYPE_REAL, "fmi2SetReal");
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    return set_values(c, vr, nvr, value, TYPE_INTEGER, "fmi2SetInteger");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    return set_values(c, vr, nvr, value, TYPE_BOOLEAN, "fmi2SetBoolean");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    return set_values(c, vr, nvr, value, TYPE_STRING, "fmi2SetString");
}

/* ------------------------------------------------------------------ stepping */
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    double t = currentCommunicationPoint, dt = communicationStepSize;
    fmi2Status st;
    ENTER(f, comp, "fmi2DoStep");
    if (f->phase != PHASE_STEPPING) {
        return wrong_phase(f, "fmi2DoStep", f->phase == PHASE_TERMINATED
                                                ? "no step after fmi2Terminate"
                                                : "expected after fmi2ExitInitializationMode");
    }
    if (!isfinite(t)) {
        return frame_fail(f, "doStep: currentCommunicationPoint = %g s is not finite", t);
    }
    if (!(fabs(t - f->time) <= 1e-9 * (fabs(f->time) > 1.0 ? fabs(f->time) : 1.0))) {
        return frame_fail(f, "doStep: currentCommunicationPoint = %.17g s does not continue the "
                          "last communication point %.17g s (restore an FMU state to go back)",
                          t, f->time);
    }
    if (!(dt > 0.0) || !isfinite(dt) || !isfinite(t + dt)) {
        return frame_fail(f, "doStep: communication step size = %g s is not allowed: expected "
                          "a finite value > 0 s", dt);
    }
    st = model_do_step(f, t, dt, noSetFMUStatePriorToCurrentPoint);
    if (st <= fmi2Warning) {
        f->time = t + dt;
    }
    return st;
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    ENTER(f, comp, "fmi2CancelStep");
    return frame_fail(f, "%s", "fmi2CancelStep: doStep runs synchronously, there is no step to "
                      "cancel");
}

/* ------------------------------------------------------------------ FMU states */
static FrameState *own_state(const Frame *f, const void *p)
{
    FrameState *it;
    for (it = f->states; it != NULL; it = it->next) {
        if ((const void *)it == p) {
            return it;
        }
    }
    return NULL;
}

static int states_supported(Frame *f, const char *function)
{
    if (!FRAME_MODEL.can_state) {
        frame_fail(f, "%s: %s does not support FMU states (canGetAndSetFMUstate = false)",
                   function, FRAME_MODEL.identifier);
        return 0;
    }
    return 1;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    FrameState *fs;
    void *data;
    fmi2Status st;
    ENTER(f, comp, "fmi2GetFMUstate");
    if (!states_supported(f, "fmi2GetFMUstate")) {
        return fmi2Error;
    }
    if (state == NULL) {
        return frame_fail(f, "%s", "fmi2GetFMUstate: NULL state pointer");
    }
    if (*state != NULL) { /* reuse a state this instance handed out */
        fs = own_state(f, *state);
        if (fs == NULL) {
            return frame_fail(f, "%s", "fmi2GetFMUstate: *state is neither NULL nor an FMU "
                              "state of this instance");
        }
        data = fs->data;
        st = model_get_state(f, &data);
        if (st <= fmi2Warning) {
            fs->data = data;
            fs->phase = f->phase;
            fs->time = f->time;
        }
        return st;
    }
    fs = (FrameState *)calloc(1, sizeof(FrameState));
    if (fs == NULL) {
        return frame_fail(f, "%s", "fmi2GetFMUstate: out of memory");
    }
    data = NULL;
    st = model_get_state(f, &data);
    if (st > fmi2Warning) {
        free(fs);
        return st;
    }
    fs->data = data;
    fs->phase = f->phase;
    fs->time = f->time;
    fs->next = f->states;
    f->states = fs;
    *state = fs;
    return st;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    FrameState *fs;
    fmi2Status st;
    ENTER(f, comp, "fmi2SetFMUstate");
    if (!states_supported(f, "fmi2SetFMUstate")) {
        return fmi2Error;
    }
    if (state == NULL) {
        return frame_fail(f, "%s", "fmi2SetFMUstate: NULL state");
    }
    fs = own_state(f, state);
    if (fs == NULL) {
        return frame_fail(f, "%s", "fmi2SetFMUstate: not an FMU state of this instance (or "
                          "already freed)");
    }
    st = model_set_state(f, fs->data, fs->phase, fs->time);
    if (st <= fmi2Warning) {
        f->phase = fs->phase;
        f->time = fs->time;
    }
    return st;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    FrameState **link;
    ENTER(f, comp, "fmi2FreeFMUstate");
    if (state == NULL) {
        return frame_fail(f, "%s", "fmi2FreeFMUstate: NULL state pointer");
    }
    if (*state == NULL) {
        return fmi2OK;
    }
    for (link = &f->states; *link != NULL; link = &(*link)->next) {
        if ((void *)*link == *state) {
            FrameState *dead = *link;
            *link = dead->next;
            model_free_state(f, dead->data);
            free(dead);
            *state = NULL;
            return fmi2OK;
        }
    }
    return frame_fail(f, "%s", "fmi2FreeFMUstate: not an FMU state of this instance (or "
                      "already freed)");
}

#define SER_OFF_GUID 16
#define SER_OFF_LEN (SER_OFF_GUID + strlen(FRAME_MODEL.guid) + 1)
#define SER_OFF_TIME (SER_OFF_LEN + 8)
#define SER_OFF_PHASE (SER_OFF_TIME + 8)
#define SER_HEADER (SER_OFF_PHASE + 8)
#define SER_OVERHEAD (SER_HEADER + 8)
#define SER_MAX_PAYLOAD ((size_t)1 << 40)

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

static fmi2Status payload_size(Frame *f, FrameState *fs, size_t *n, const char *function)
{
    fmi2Status st = model_state_size(f, fs->data, fs->phase, n);
    if (st <= fmi2Warning && (*n == 0 || *n > SER_MAX_PAYLOAD)) {
        return frame_fail(f, "%s: the state could not be serialised", function);
    }
    return st;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size)
{
    FrameState *fs;
    size_t n = 0;
    fmi2Status st;
    ENTER(f, comp, "fmi2SerializedFMUstateSize");
    if (!states_supported(f, "fmi2SerializedFMUstateSize")) {
        return fmi2Error;
    }
    fs = own_state(f, state);
    if (size == NULL || fs == NULL) {
        return frame_fail(f, "%s", "fmi2SerializedFMUstateSize: NULL size or not an FMU state "
                          "of this instance");
    }
    st = payload_size(f, fs, &n, "fmi2SerializedFMUstateSize");
    if (st <= fmi2Warning) {
        *size = SER_OVERHEAD + n;
    }
    return st;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size)
{
    FrameState *fs;
    unsigned char *out = (unsigned char *)bytes;
    size_t n = 0;
    uint64_t len, hash;
    int32_t phase[2];
    fmi2Status st;
    ENTER(f, comp, "fmi2SerializeFMUstate");
    if (!states_supported(f, "fmi2SerializeFMUstate")) {
        return fmi2Error;
    }
    fs = own_state(f, state);
    if (fs == NULL || bytes == NULL) {
        return frame_fail(f, "%s", "fmi2SerializeFMUstate: NULL buffer or not an FMU state of "
                          "this instance");
    }
    st = payload_size(f, fs, &n, "fmi2SerializeFMUstate");
    if (st > fmi2Warning) {
        return st;
    }
    if (size != SER_OVERHEAD + n) {
        return frame_fail(f, "fmi2SerializeFMUstate: the buffer must hold exactly %lu bytes "
                          "(got %lu)", (unsigned long)(SER_OVERHEAD + n), (unsigned long)size);
    }
    st = model_serialize(f, fs->data, fs->phase, out + SER_HEADER, n);
    if (st > fmi2Warning) {
        return st;
    }
    len = (uint64_t)n;
    phase[0] = fs->phase;
    phase[1] = 0;
    memset(out, 0, SER_OFF_GUID);
    memcpy(out, FRAME_MODEL.state_tag, strlen(FRAME_MODEL.state_tag));
    memcpy(out + SER_OFF_GUID, FRAME_MODEL.guid, strlen(FRAME_MODEL.guid) + 1);
    memcpy(out + SER_OFF_LEN, &len, 8);
    memcpy(out + SER_OFF_TIME, &fs->time, 8);
    memcpy(out + SER_OFF_PHASE, phase, 8);
    hash = fnv1a(out, SER_HEADER + n);
    memcpy(out + SER_HEADER + n, &hash, 8);
    return st;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state)
{
    const unsigned char *in = (const unsigned char *)bytes;
    char tag[16];
    FrameState *fs;
    void *data = NULL;
    uint64_t len, hash;
    double time;
    int32_t phase[2];
    fmi2Status st;
    ENTER(f, comp, "fmi2DeSerializeFMUstate");
    if (!states_supported(f, "fmi2DeSerializeFMUstate")) {
        return fmi2Error;
    }
    if (bytes == NULL || state == NULL) {
        return frame_fail(f, "%s", "fmi2DeSerializeFMUstate: NULL bytes or state pointer");
    }
    memset(tag, 0, sizeof tag);
    memcpy(tag, FRAME_MODEL.state_tag, strlen(FRAME_MODEL.state_tag));
    if (size < SER_OVERHEAD || memcmp(in, tag, sizeof tag) != 0 ||
        memcmp(in + SER_OFF_GUID, FRAME_MODEL.guid, strlen(FRAME_MODEL.guid) + 1) != 0) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: the %lu bytes are not a serialised "
                          "state of this FMU (tag or GUID differ; expected %s)",
                          (unsigned long)size, FRAME_MODEL.guid);
    }
    memcpy(&len, in + SER_OFF_LEN, 8);
    memcpy(&time, in + SER_OFF_TIME, 8);
    memcpy(phase, in + SER_OFF_PHASE, 8);
    if (len != (uint64_t)(size - SER_OVERHEAD)) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: %lu bytes where the state's header "
                          "announces %lu (truncated or extended)", (unsigned long)size,
                          (unsigned long)(len + SER_OVERHEAD));
    }
    memcpy(&hash, in + size - 8, 8);
    if (hash != fnv1a(in, size - 8)) {
        return frame_fail(f, "%s", "fmi2DeSerializeFMUstate: checksum mismatch (corrupted "
                          "bytes)");
    }
    if (!isfinite(time) || phase[0] < PHASE_INSTANTIATED || phase[0] > PHASE_TERMINATED ||
        phase[1] != 0) {
        return frame_fail(f, "%s", "fmi2DeSerializeFMUstate: the time or phase in the header "
                          "is not valid");
    }
    fs = (FrameState *)calloc(1, sizeof(FrameState));
    if (fs == NULL) {
        return frame_fail(f, "%s", "fmi2DeSerializeFMUstate: out of memory");
    }
    st = model_deserialize(f, in + SER_HEADER, (size_t)len, phase[0], time, &data);
    if (st > fmi2Warning) {
        free(fs);
        return st;
    }
    fs->data = data;
    fs->time = time;
    fs->phase = phase[0];
    fs->next = f->states;
    f->states = fs;
    *state = fs;
    return st;
}

/* ------------------------------------------------------------------ not provided */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    {
        ENTER(f, comp, "fmi2GetDirectionalDerivative");
        return frame_fail(f, "%s", "fmi2GetDirectionalDerivative is not provided "
                          "(providesDirectionalDerivative = false)");
    }
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    {
        ENTER(f, comp, "fmi2SetRealInputDerivatives");
        return frame_fail(f, "%s", "fmi2SetRealInputDerivatives is not provided "
                          "(canInterpolateInputs = false: inputs are held over each step)");
    }
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr; (void)nvr; (void)order; (void)value;
    {
        ENTER(f, comp, "fmi2GetRealOutputDerivatives");
        return frame_fail(f, "%s", "fmi2GetRealOutputDerivatives is not provided "
                          "(maxOutputDerivativeOrder = 0)");
    }
}

static fmi2Status no_status(Frame *f, const char *function)
{
    frame_log(f, fmi2Discard, "%s: no such status (doStep runs synchronously)", function);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    (void)value;
    {
        ENTER(f, comp, "fmi2GetStatus");
        return no_status(f, "fmi2GetStatus");
    }
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    ENTER(f, comp, "fmi2GetRealStatus");
    if (value == NULL) {
        return frame_fail(f, "%s", "fmi2GetRealStatus: NULL value pointer");
    }
    if (s == fmi2LastSuccessfulTime) {
        *value = f->time;
        return fmi2OK;
    }
    return no_status(f, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    {
        ENTER(f, comp, "fmi2GetIntegerStatus");
        return no_status(f, "fmi2GetIntegerStatus");
    }
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    ENTER(f, comp, "fmi2GetBooleanStatus");
    if (value == NULL) {
        return frame_fail(f, "%s", "fmi2GetBooleanStatus: NULL value pointer");
    }
    if (s == fmi2Terminated) {
        *value = fmi2False; /* the FMU never asks the host to stop */
        return fmi2OK;
    }
    return no_status(f, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    (void)value;
    {
        ENTER(f, comp, "fmi2GetStringStatus");
        return no_status(f, "fmi2GetStringStatus");
    }
}
