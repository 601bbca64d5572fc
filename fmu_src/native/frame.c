/*
 * The FMI co-simulation frame shared by every FMU floatdamp compiles (frame.h says what it
 * owns and what a model provides); the FMI layers (fmi2_frame.c, fmi3_frame.c) call it. Only
 * the FMI functions and the run entry (floatdamp_run, floatdamp_state_length) are exported (the FMUs are compiled with
 * -fvisibility=hidden; the FMI headers and FRAME_EXPORT mark those default).
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame.h"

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
const char *frame_category(fmi2Status status)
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

void frame_deliver(Frame *f, fmi2Status status, const char *category, const char *message)
{
    if (f != NULL && f->logger != NULL) {
        f->logger(&f->host, f->name, status, category, message);
    }
}

static void deliver(Frame *f, fmi2Status status, const char *msg)
{
    if (f == NULL || (!always_delivered(status) && !(f->logging_on && f->categories != 0))) {
        return;
    }
    frame_deliver(f, status, frame_category(status), msg);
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

/* "<a><name i><b><name j>" in the standard's function names (j < 0: none). */
static const char *after(Frame *f, const char *a, int i, const char *b, int j)
{
    snprintf(f->scratch, sizeof f->scratch, "%s%s%s%s", a, f->names->names[i], b,
             j >= 0 ? f->names->names[j] : "");
    return f->scratch;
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

fmi2Status frame_enter(Frame *f, const char *function)
{
    if (!live_find(f, 0)) {
        return fmi2Error;
    }
    return FRAME_MODEL.hooks.begin_call != NULL ? FRAME_MODEL.hooks.begin_call(f, function)
                                                : fmi2OK;
}

/* ------------------------------------------------------------------ life cycle */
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

fmi2Status frame_set_debug_logging(Frame *f, fmi2Boolean loggingOn, size_t nCategories,
                                   const char *const *categories, const char *function)
{
    unsigned mask = 0;
    size_t i;
    if (nCategories > 0 && categories == NULL) {
        return frame_fail(f, "%s: %u categories but no array", function,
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
            return frame_fail(f, "%s: unknown log category \"%s\" (expected one of %s)",
                              function, categories[i] != NULL ? categories[i] : "(null)", known);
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
char *frame_resource_folder(const char *uri)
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
#ifdef _WIN32
    /* file:///C:/dir (RFC 8089, appendix E.2): the drive letter follows the slash */
    if (((out[1] >= 'A' && out[1] <= 'Z') || (out[1] >= 'a' && out[1] <= 'z')) &&
        out[2] == ':') {
        memmove(out, out + 1, (size_t)(o - out)); /* with the NUL */
        o--;
    }
#endif
    while (o > out + 1 && o[-1] == '/') {
        *--o = '\0';
    }
    return out;
}

static void tell_host(FrameLogger *logger, const FrameHost *host, const char *name,
                      const char *msg)
{
    if (logger != NULL) {
        logger(host, name, fmi2Error, "logStatusError", msg);
    }
}

Frame *frame_instantiate(const char *name, int cosimulation, const char *token,
                         const char *resource_dir, const char *uri, FrameLogger *logger,
                         const FrameHost *host, const FrameNames *names, fmi2Boolean visible,
                         fmi2Boolean logging_on)
{
    char msg[512];
    Frame *f;
    if (name == NULL) {
        name = FRAME_MODEL.identifier;
    }
    if (!cosimulation) {
        snprintf(msg, sizeof msg, "%s is a co-simulation FMU only: model exchange is not "
                 "provided", FRAME_MODEL.identifier);
        tell_host(logger, host, name, msg);
        return NULL;
    }
    if (token == NULL || strcmp(token, FRAME_MODEL.guid) != 0) {
        snprintf(msg, sizeof msg, "wrong GUID for %s: expected %s", FRAME_MODEL.identifier,
                 FRAME_MODEL.guid);
        tell_host(logger, host, name, msg);
        return NULL;
    }
    f = (Frame *)calloc(1, sizeof(Frame));
    if (f == NULL || (resource_dir != NULL &&
                      (f->resource_dir = (char *)malloc(strlen(resource_dir) + 1)) == NULL)) {
        free(f);
        tell_host(logger, host, name, "instantiate: out of memory");
        return NULL;
    }
    if (resource_dir != NULL) {
        strcpy(f->resource_dir, resource_dir);
    }
    f->logger = logger;
    f->host = *host;
    f->names = names;
    snprintf(f->name, sizeof f->name, "%s", name);
    f->logging_on = logging_on ? 1 : 0;
    f->categories = ~0u;
    f->phase = PHASE_INSTANTIATED;
    f->model = model_instantiate(f, uri, visible, logging_on);
    if (f->model == NULL) {
        free(f->resource_dir);
        free(f);
        return NULL;
    }
    if (live_add(f) != 0) {
        model_free(f);
        free(f->resource_dir);
        free(f);
        tell_host(logger, host, name, "instantiate: out of memory");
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

void frame_free(Frame *f)
{
    if (!live_find(f, 1)) { /* NULL, made up or already freed: nothing to free */
        return;
    }
    free_states(f);
    model_free(f);
    free(f->resource_dir);
    quarantine_add(f);
}

fmi2Status frame_setup_experiment(Frame *f, fmi2Boolean toleranceDefined, double tolerance,
                                  double startTime, fmi2Boolean stopTimeDefined,
                                  double stopTime, const char *function)
{
    fmi2Status st;
    if (f->phase != PHASE_INSTANTIATED) {
        return wrong_phase(f, function, after(f, "it must come right after ", N_INSTANTIATE,
                                              " or ", N_RESET));
    }
    if (!isfinite(startTime)) {
        return frame_fail(f, "%s: startTime = %g s is not finite", function, startTime);
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        return frame_fail(f, "%s: stopTime = %g s is before startTime = %g s", function,
                          stopTime, startTime);
    }
    st = FRAME_MODEL.hooks.setup_experiment == NULL ? fmi2OK
         : FRAME_MODEL.hooks.setup_experiment(f, toleranceDefined, tolerance, startTime,
                                              stopTimeDefined, stopTime);
    if (st <= fmi2Warning) {
        f->time = startTime;
    }
    return st;
}

fmi2Status frame_enter_initialization(Frame *f, const char *function)
{
    fmi2Status st;
    if (f->phase != PHASE_INSTANTIATED) {
        return wrong_phase(f, function, after(f, "expected once after ", N_INSTANTIATE, " or ",
                                              N_RESET));
    }
    st = FRAME_MODEL.hooks.enter_initialization == NULL ? fmi2OK
         : FRAME_MODEL.hooks.enter_initialization(f);
    if (st <= fmi2Warning) {
        f->phase = PHASE_INIT;
    }
    return st;
}

fmi2Status frame_exit_initialization(Frame *f, const char *function)
{
    fmi2Status st;
    if (f->phase != PHASE_INIT) {
        return wrong_phase(f, function, after(f, "expected after ", N_ENTER_INIT, "", -1));
    }
    st = model_exit_initialization(f);
    if (st <= fmi2Warning) {
        f->phase = PHASE_STEPPING;
    }
    return st;
}

fmi2Status frame_terminate(Frame *f, const char *function)
{
    fmi2Status st;
    if (f->phase != PHASE_STEPPING) {
        return wrong_phase(f, function, f->phase == PHASE_TERMINATED
                                            ? "it was already terminated"
                                            : after(f, "expected after ", N_EXIT_INIT, "", -1));
    }
    st = model_terminate(f);
    if (st <= fmi2Warning) {
        f->phase = PHASE_TERMINATED;
    }
    return st;
}

fmi2Status frame_reset(Frame *f)
{
    fmi2Status st = model_reset(f); /* FMU states of this instance stay valid */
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

fmi2Status frame_get(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     void *value, const char *function)
{
    if (!valid_refs(f, vr, nvr, value, type, function)) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : model_get(f, type, vr, nvr, value);
}

fmi2Status frame_set(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     const void *value, const char *function)
{
    if (!valid_refs(f, vr, nvr, value, type, function) || !settable(f, vr, nvr, function)) {
        return fmi2Error;
    }
    return nvr == 0 ? fmi2OK : model_set(f, type, vr, nvr, value);
}

/* ------------------------------------------------------------------ stepping */
fmi2Status frame_do_step(Frame *f, double t, double dt, fmi2Boolean no_prior_state)
{
    fmi2Status st;
    if (f->phase != PHASE_STEPPING) {
        return wrong_phase(f, f->names->names[N_DO_STEP], f->phase == PHASE_TERMINATED
                           ? after(f, "no step after ", N_TERMINATE, "", -1)
                           : after(f, "expected after ", N_EXIT_INIT, "", -1));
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
    st = model_do_step(f, t, dt, no_prior_state);
    if (st <= fmi2Warning) {
        f->time = t + dt;
    }
    return st;
}

/* ------------------------------------------------------------------ the run entry */
long floatdamp_run(void *instance, double t, double dt, long n, const fmi2ValueReference *vr,
                   size_t nvr, double *outputs, double *states, size_t n_state)
{
    Frame *f = (Frame *)instance;
    long i;
    if (frame_enter(f, "floatdamp_run") != fmi2OK) {
        return -1;
    }
    if (n < 0 || (nvr > 0 && (vr == NULL || outputs == NULL))) {
        frame_fail(f, "floatdamp_run: %ld steps, %lu outputs: expected n >= 0 and the output "
                   "arrays", n, (unsigned long)nvr);
        return -1;
    }
    if (states != NULL && (FRAME_MODEL.hooks.state_vector == NULL ||
                           FRAME_MODEL.hooks.state_vector(f, NULL) != n_state)) {
        frame_fail(f, "floatdamp_run: a state of %lu values is not what %s has",
                   (unsigned long)n_state, FRAME_MODEL.identifier);
        return -1;
    }
    for (i = 0; i < n; i++) {
        if (frame_do_step(f, t + (double)i * dt, dt, fmi2True) > fmi2Warning ||
            (nvr > 0 && frame_get(f, TYPE_REAL, vr, nvr, outputs + (size_t)i * nvr,
                                  "floatdamp_run") > fmi2Warning)) {
            return i;
        }
        if (states != NULL) {
            FRAME_MODEL.hooks.state_vector(f, states + (size_t)i * n_state);
        }
    }
    return n;
}

size_t floatdamp_state_length(void *instance)
{
    if (frame_enter((Frame *)instance, "floatdamp_state_length") != fmi2OK ||
        FRAME_MODEL.hooks.state_vector == NULL) {
        return 0;
    }
    return FRAME_MODEL.hooks.state_vector((Frame *)instance, NULL);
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

fmi2Status frame_get_state(Frame *f, void **state, const char *function)
{
    FrameState *fs;
    void *data;
    fmi2Status st;
    if (!states_supported(f, function)) {
        return fmi2Error;
    }
    if (state == NULL) {
        return frame_fail(f, "%s: NULL state pointer", function);
    }
    if (*state != NULL) { /* reuse a state this instance handed out */
        fs = own_state(f, *state);
        if (fs == NULL) {
            return frame_fail(f, "%s: *state is neither NULL nor an FMU state of this "
                              "instance", function);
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
        return frame_fail(f, "%s: out of memory", function);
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

fmi2Status frame_set_state(Frame *f, void *state, const char *function)
{
    FrameState *fs;
    fmi2Status st;
    if (!states_supported(f, function)) {
        return fmi2Error;
    }
    if (state == NULL) {
        return frame_fail(f, "%s: NULL state", function);
    }
    fs = own_state(f, state);
    if (fs == NULL) {
        return frame_fail(f, "%s: not an FMU state of this instance (or already freed)",
                          function);
    }
    st = model_set_state(f, fs->data, fs->phase, fs->time);
    if (st <= fmi2Warning) {
        f->phase = fs->phase;
        f->time = fs->time;
    }
    return st;
}

fmi2Status frame_free_state(Frame *f, void **state, const char *function)
{
    FrameState **link;
    if (state == NULL) {
        return frame_fail(f, "%s: NULL state pointer", function);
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
    return frame_fail(f, "%s: not an FMU state of this instance (or already freed)", function);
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

fmi2Status frame_state_size(Frame *f, void *state, size_t *size, const char *function)
{
    FrameState *fs;
    size_t n = 0;
    fmi2Status st;
    if (!states_supported(f, function)) {
        return fmi2Error;
    }
    fs = own_state(f, state);
    if (size == NULL || fs == NULL) {
        return frame_fail(f, "%s: NULL size or not an FMU state of this instance", function);
    }
    st = payload_size(f, fs, &n, function);
    if (st <= fmi2Warning) {
        *size = SER_OVERHEAD + n;
    }
    return st;
}

fmi2Status frame_serialize(Frame *f, void *state, unsigned char *bytes, size_t size,
                           const char *function)
{
    FrameState *fs;
    unsigned char *out = bytes;
    size_t n = 0;
    uint64_t len, hash;
    int32_t phase[2];
    fmi2Status st;
    if (!states_supported(f, function)) {
        return fmi2Error;
    }
    fs = own_state(f, state);
    if (fs == NULL || bytes == NULL) {
        return frame_fail(f, "%s: NULL buffer or not an FMU state of this instance", function);
    }
    st = payload_size(f, fs, &n, function);
    if (st > fmi2Warning) {
        return st;
    }
    if (size != SER_OVERHEAD + n) {
        return frame_fail(f, "%s: the buffer must hold exactly %lu bytes (got %lu)", function,
                          (unsigned long)(SER_OVERHEAD + n), (unsigned long)size);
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

fmi2Status frame_deserialize(Frame *f, const unsigned char *bytes, size_t size, void **state,
                             const char *function)
{
    const unsigned char *in = bytes;
    char tag[16];
    FrameState *fs;
    void *data = NULL;
    uint64_t len, hash;
    double time;
    int32_t phase[2];
    fmi2Status st;
    if (!states_supported(f, function)) {
        return fmi2Error;
    }
    if (bytes == NULL || state == NULL) {
        return frame_fail(f, "%s: NULL bytes or state pointer", function);
    }
    memset(tag, 0, sizeof tag);
    memcpy(tag, FRAME_MODEL.state_tag, strlen(FRAME_MODEL.state_tag));
    if (size < SER_OVERHEAD || memcmp(in, tag, sizeof tag) != 0 ||
        memcmp(in + SER_OFF_GUID, FRAME_MODEL.guid, strlen(FRAME_MODEL.guid) + 1) != 0) {
        return frame_fail(f, "%s: the %lu bytes are not a serialised state of this FMU (tag "
                          "or GUID differ; expected %s)", function, (unsigned long)size,
                          FRAME_MODEL.guid);
    }
    memcpy(&len, in + SER_OFF_LEN, 8);
    memcpy(&time, in + SER_OFF_TIME, 8);
    memcpy(phase, in + SER_OFF_PHASE, 8);
    if (len != (uint64_t)(size - SER_OVERHEAD)) {
        return frame_fail(f, "%s: %lu bytes where the state's header announces %lu "
                          "(truncated or extended)", function, (unsigned long)size,
                          (unsigned long)(len + SER_OVERHEAD));
    }
    memcpy(&hash, in + size - 8, 8);
    if (hash != fnv1a(in, size - 8)) {
        return frame_fail(f, "%s: checksum mismatch (corrupted bytes)", function);
    }
    if (!isfinite(time) || phase[0] < PHASE_INSTANTIATED || phase[0] > PHASE_TERMINATED ||
        phase[1] != 0) {
        return frame_fail(f, "%s: the time or phase in the header is not valid", function);
    }
    fs = (FrameState *)calloc(1, sizeof(FrameState));
    if (fs == NULL) {
        return frame_fail(f, "%s: out of memory", function);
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
