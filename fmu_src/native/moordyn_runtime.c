/*
 * MoorDyn's C library at run time: loading, MoorDyn's console output captured, steps on
 * MoorDyn's own time grid, atomic steps and validated states. See moordyn_runtime.h for
 * what and why.
 *
 * MoorDyn 2.7 C API used (source/MoorDyn2.h of FloatingArrayDesign/MoorDyn v2.7;
 * BSD-3-Clause). Return codes: 0 (MOORDYN_SUCCESS) or a negative error.
 */
#ifndef _WIN32
#define _GNU_SOURCE /* dladdr, mkdtemp */
#endif
#include "moordyn_runtime.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#ifdef _WIN32
/* ------------------------------------------------------------------ win64 */
/* No MoorDyn DLL is built for Windows, and this module's run-time machinery (dlopen,
 * dladdr, mkdtemp, flock, dup2) is POSIX: the win64 binary refuses mooring_model = 2
 * cleanly, at fdmd_open (the FMU's initialisation then fails with this message), and
 * every other entry sees no system. fdmd_validate (plain C) is shared, at the end. */
FdMoorDyn *fdmd_open(const FdMoorDynConfig *cfg, char *why, size_t len)
{
    (void)cfg;
    if (why != NULL && len > 0) {
        snprintf(why, len, "%s", FDMD_UNAVAILABLE);
    }
    return NULL;
}

void fdmd_close(FdMoorDyn *m)
{
    (void)m;
}

const char *fdmd_messages(const FdMoorDyn *m)
{
    (void)m;
    return "";
}

double fdmd_grid_step(FdMoorDyn *m, double dt)
{
    (void)m;
    return dt;
}

int fdmd_ready(const FdMoorDyn *m)
{
    (void)m;
    return 0;
}

unsigned long fdmd_generation(const FdMoorDyn *m)
{
    (void)m;
    return 0;
}

static int no_system(char *why, size_t len)
{
    if (why != NULL && len > 0) {
        snprintf(why, len, "%s", FDMD_UNAVAILABLE);
    }
    return -1;
}

int fdmd_build(FdMoorDyn *m, const double *x, const double *xd, double *f, char *why,
               size_t len)
{
    (void)m, (void)x, (void)xd, (void)f;
    return no_system(why, len);
}

int fdmd_step(FdMoorDyn *m, const double *x, const double *xd, double t, double dt, double *f,
              char *why, size_t len)
{
    (void)m, (void)x, (void)xd, (void)t, (void)dt, (void)f;
    return no_system(why, len);
}

int fdmd_undo(FdMoorDyn *m)
{
    (void)m;
    return -1;
}

int fdmd_save(FdMoorDyn *m, uint64_t *out, char *why, size_t len)
{
    (void)m, (void)out;
    return no_system(why, len);
}

int fdmd_load(FdMoorDyn *m, const uint64_t *in, char *why, size_t len)
{
    (void)m, (void)in;
    return no_system(why, len);
}

#else /* POSIX */
#include <dirent.h>
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdlib.h>
#include <pthread.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

#define MOORDYN_NO_OUTPUT 4096 /* MoorDyn2.h: MOORDYN_NO_OUTPUT verbosity/log level */
#define MOORDYN_WRN_LEVEL 2    /* MoorDyn2.h: warnings and errors */
#define LOG_NAME "moordyn.log"

typedef void *MDSystem;
typedef void *MDLine;

typedef struct {
    double x[FDMD_MAX_DOF], xd[FDMD_MAX_DOF], t, dt;
} LogEntry;

struct FdMoorDyn {
    FdMoorDynConfig cfg;
    void *lib;
    MDSystem (*Create)(const char *);
    int (*SetVerbosity)(MDSystem, int);
    int (*SetLogLevel)(MDSystem, int);
    int (*SetLogFile)(MDSystem, const char *);
    int (*GetDt)(MDSystem, double *);
    int (*NCoupledDOF)(MDSystem, unsigned int *);
    int (*Init)(MDSystem, const double *, const double *);
    int (*Step)(MDSystem, const double *, const double *, double *, double *, double *);
    int (*Serialize)(MDSystem, size_t *, uint64_t *);
    int (*Deserialize)(MDSystem, const uint64_t *);
    int (*Close)(MDSystem);
    int (*GetNumberLines)(MDSystem, unsigned int *);
    MDLine (*GetLine)(MDSystem, unsigned int);
    int (*GetLineNumberNodes)(MDLine, unsigned int *);
    int (*GetLineNodePos)(MDLine, unsigned int, double *);
    int (*GetLineNodeVel)(MDLine, unsigned int, double *);
    MDSystem sys;
    char *input_text;       /* the MoorDyn input, read once from the FMU's resources */
    size_t input_size;
    char tmp[PATH_MAX];     /* TMPDIR (or /tmp) */
    uint64_t *ckpt;         /* state at the last checkpoint */
    int have_ckpt;
    LogEntry log[FDMD_LOG]; /* coupling inputs since the checkpoint */
    int nlog;
    int can_undo;
    unsigned long generation;
    double dtm;             /* MoorDyn's internal step of the system (0: unknown) */
    double grid_k, grid_dt; /* the last step put on that grid: k steps, handed as grid_dt */
    char messages[1024];    /* what MoorDyn printed while the last system was built */
};

/* ------------------------------------------------------------------ helpers */
static void say(char *why, size_t len, const char *fmt, const char *a, const char *b)
{
    if (why != NULL && len > 0) {
        snprintf(why, len, fmt, a != NULL ? a : "", b != NULL ? b : "");
    }
}

/* The directory of the FMU's own binary (dladdr on a function of it), with a slash. */
static int own_directory(char *out, size_t len)
{
    Dl_info info;
    const char *slash;
    size_t n;
    if (dladdr((const void *)(uintptr_t)&own_directory, &info) == 0 || info.dli_fname == NULL) {
        return -1;
    }
    slash = strrchr(info.dli_fname, '/');
    if (slash == NULL) {
        return -1;
    }
    n = (size_t)(slash - info.dli_fname) + 1;
    if (n + 1 > len) {
        return -1;
    }
    memcpy(out, info.dli_fname, n);
    out[n] = '\0';
    return 0;
}

static int readable(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* A whole file into memory (the MoorDyn input: a few kB); NULL if unreadable. */
static char *read_file(const char *path, size_t *size)
{
    char *buf = NULL, *grown;
    size_t n = 0, cap = 0, got;
    FILE *f = fopen(path, "rb");
    if (f == NULL) {
        return NULL;
    }
    do {
        if (n == cap) {
            cap = cap ? 2 * cap : 8192;
            if (cap > ((size_t)1 << 24) || (grown = (char *)realloc(buf, cap)) == NULL) {
                free(buf);
                fclose(f);
                return NULL;
            }
            buf = grown;
        }
        got = fread(buf + n, 1, cap - n, f);
        n += got;
    } while (got > 0);
    if (ferror(f)) {
        free(buf);
        buf = NULL;
    }
    fclose(f);
    *size = n;
    return buf;
}

static int write_file(const char *path, const char *data, size_t size)
{
    int ok;
    FILE *f = fopen(path, "wb");
    if (f == NULL) {
        return -1;
    }
    ok = fwrite(data, 1, size, f) == size;
    if (fclose(f) != 0) {
        ok = 0;
    }
    return ok ? 0 : -1;
}

/* Remove a private directory and the files MoorDyn (and this module) put in it. */
static void remove_directory(char *dir)
{
    DIR *d;
    struct dirent *e;
    char path[PATH_MAX];
    if (dir[0] == '\0') {
        return;
    }
    d = opendir(dir);
    if (d != NULL) {
        while ((e = readdir(d)) != NULL) {
            if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0) {
                continue;
            }
            if (snprintf(path, sizeof path, "%s/%s", dir, e->d_name) < (int)sizeof path) {
                unlink(path);
            }
        }
        closedir(d);
    }
    rmdir(dir);
    dir[0] = '\0';
}

/* MoorDyn_Create prints MoorDyn's banner to C++ cout (and its errors to cerr) before a
 * verbosity can be set; everything after it runs with the console verbosity off and
 * MoorDyn's log file in the private directory. Only that one call has the console sent to
 * an anonymous temporary file (fds 1 and 2; created in TMPDIR and unlinked at once), for
 * the milliseconds of reading the input. Those sections are serialised in the whole
 * process, across every FMU binary and the Python core (which takes the same lock), so
 * that one never saves the descriptors another one has redirected (which lost the host's
 * stdout and stderr for good): an flock on the process's own executable, which every
 * module of the process opens under the same name and no other code locks; a mutex of
 * this binary where /proc is missing. Their text goes to the FMU's messages. */
typedef struct {
    int saved[2];
    int fd;
    int lock_fd;
    int active;
} Quiet;

static pthread_mutex_t quiet_mutex = PTHREAD_MUTEX_INITIALIZER;

static void quiet_begin(const FdMoorDyn *m, Quiet *q)
{
    char path[PATH_MAX];
    int i;
    q->active = 0;
    q->fd = -1;
    pthread_mutex_lock(&quiet_mutex);
    q->lock_fd = open("/proc/self/exe", O_RDONLY | O_CLOEXEC);
    if (q->lock_fd >= 0) {
        while (flock(q->lock_fd, LOCK_EX) != 0 && errno == EINTR) {
        }
    }
    fflush(NULL);
    if (snprintf(path, sizeof path, "%s/floatdamp-moordyn-XXXXXX", m->tmp) >= (int)sizeof path ||
        (q->fd = mkstemp(path)) < 0) {
        q->fd = -1;
        return; /* cannot capture: MoorDyn may print its banner (never fatal) */
    }
    unlink(path);
    for (i = 0; i < 2; i++) {
        q->saved[i] = dup(i + 1); /* -1 if the host closed it: closed again at the end */
        dup2(q->fd, i + 1);
    }
    q->active = 1;
}

static void quiet_end(Quiet *q)
{
    int i;
    if (q->active) {
        fflush(NULL);
        for (i = 0; i < 2; i++) {
            if (q->saved[i] >= 0) {
                dup2(q->saved[i], i + 1);
                close(q->saved[i]);
            } else {
                close(i + 1);
            }
        }
        q->active = 0;
    }
    if (q->lock_fd >= 0) {
        close(q->lock_fd); /* releases the flock */
    }
    pthread_mutex_unlock(&quiet_mutex);
}

/* The last part of a file's text (at most len - 1 bytes) on one line, appended to out. */
static void append_text(int fd, char *out, size_t len)
{
    off_t size;
    ssize_t n;
    size_t i, used = strlen(out), room;
    if (fd < 0 || used + 2 >= len) {
        return;
    }
    room = len - used - 2;
    size = lseek(fd, 0, SEEK_END);
    if (size <= 0) {
        return;
    }
    if (used > 0) {
        out[used++] = ' ';
    }
    lseek(fd, size > (off_t)room ? size - (off_t)room : 0, SEEK_SET);
    n = read(fd, out + used, room);
    out[used + (n > 0 ? (size_t)n : 0)] = '\0';
    for (i = used; out[i] != '\0'; i++) {
        if (out[i] == '\n' || out[i] == '\r' || out[i] == '\t') {
            out[i] = ' ';
        }
    }
}

/* What MoorDyn printed while captured, appended to out; closes the file. */
static void quiet_text(Quiet *q, char *out, size_t len)
{
    append_text(q->fd, out, len);
    if (q->fd >= 0) {
        close(q->fd);
        q->fd = -1;
    }
}

/* The console verbosity is off since creation: closing prints nothing. */
static void close_system(FdMoorDyn *m, MDSystem sys)
{
    if (sys != NULL) {
        m->Close(sys);
    }
}

static int all_finite(const double *x, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        if (!isfinite(x[i])) {
            return 0;
        }
    }
    return 1;
}

/* Every line node finite and inside the bounds (the state can be serialised). */
static int nodes_sane(const FdMoorDyn *m)
{
    unsigned int nl = 0, l, nn, i;
    double p[3], v[3];
    if (m->GetNumberLines(m->sys, &nl) != 0) {
        return 0;
    }
    for (l = 1; l <= nl; l++) {
        MDLine line = m->GetLine(m->sys, l);
        if (line == NULL || m->GetLineNumberNodes(line, &nn) != 0) {
            return 0;
        }
        for (i = 0; i < nn; i++) {
            if (m->GetLineNodePos(line, i, p) != 0 || m->GetLineNodeVel(line, i, v) != 0) {
                return 0;
            }
            if (!all_finite(p, 3) || !all_finite(v, 3) ||
                !(sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) <= m->cfg.node_max_distance) ||
                !(sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) <= m->cfg.node_max_speed)) {
                return 0;
            }
        }
    }
    return 1;
}

/* ------------------------------------------------------------------ life cycle */
#define LOAD(field, name)                                                                      \
    do {                                                                                       \
        *(void **)(&m->field) = dlsym(m->lib, name);                                           \
        if (m->field == NULL) {                                                                \
            say(why, len, "the MoorDyn library has no %s%s", name, "");                        \
            fdmd_close(m);                                                                     \
            return NULL;                                                                       \
        }                                                                                      \
    } while (0)

FdMoorDyn *fdmd_open(const FdMoorDynConfig *cfg, char *why, size_t len)
{
    char here[PATH_MAX], path[PATH_MAX], source[PATH_MAX];
    const char *tmp = getenv("TMPDIR");
    FdMoorDyn *m;
    if (cfg->n_dof == 0 || cfg->n_dof > FDMD_MAX_DOF || cfg->state_words == 0) {
        say(why, len, "%s%s", "MoorDyn coupling: invalid configuration", "");
        return NULL;
    }
    if (own_directory(here, sizeof here) != 0) {
        say(why, len, "%s%s", "the FMU binary cannot find its own directory (dladdr)", "");
        return NULL;
    }
    m = (FdMoorDyn *)calloc(1, sizeof(FdMoorDyn));
    if (m == NULL) {
        say(why, len, "%s%s", "MoorDyn coupling: out of memory", "");
        return NULL;
    }
    m->cfg = *cfg;
    m->ckpt = (uint64_t *)malloc(cfg->state_words * sizeof(uint64_t));
    if (m->ckpt == NULL) {
        free(m);
        say(why, len, "%s%s", "MoorDyn coupling: out of memory", "");
        return NULL;
    }
    if (snprintf(path, sizeof path, "%s%s", here, cfg->lib_file) >= (int)sizeof path) {
        say(why, len, "%s%s", "the FMU's path is too long", "");
        fdmd_close(m);
        return NULL;
    }
    m->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (m->lib == NULL) {
        say(why, len, "the MoorDyn library %s could not be loaded: %s", path, dlerror());
        fdmd_close(m);
        return NULL;
    }
    LOAD(Create, "MoorDyn_Create");
    LOAD(SetVerbosity, "MoorDyn_SetVerbosity");
    LOAD(SetLogLevel, "MoorDyn_SetLogLevel");
    LOAD(SetLogFile, "MoorDyn_SetLogFile");
    LOAD(GetDt, "MoorDyn_GetDt");
    LOAD(NCoupledDOF, "MoorDyn_NCoupledDOF");
    LOAD(Init, "MoorDyn_Init");
    LOAD(Step, "MoorDyn_Step");
    LOAD(Serialize, "MoorDyn_Serialize");
    LOAD(Deserialize, "MoorDyn_Deserialize");
    LOAD(Close, "MoorDyn_Close");
    LOAD(GetNumberLines, "MoorDyn_GetNumberLines");
    LOAD(GetLine, "MoorDyn_GetLine");
    LOAD(GetLineNumberNodes, "MoorDyn_GetLineNumberNodes");
    LOAD(GetLineNodePos, "MoorDyn_GetLineNodePos");
    LOAD(GetLineNodeVel, "MoorDyn_GetLineNodeVel");
    /* the input: the resources the host named, else the FMU's own resources folder */
    source[0] = '\0';
    if (cfg->resource_dir != NULL &&
        snprintf(source, sizeof source, "%s/%s", cfg->resource_dir, cfg->input_file) <
            (int)sizeof source && !readable(source)) {
        source[0] = '\0';
    }
    if (source[0] == '\0' &&
        (snprintf(source, sizeof source, "%s../../resources/%s", here, cfg->input_file) >=
             (int)sizeof source || !readable(source))) {
        say(why, len, "the MoorDyn input %s was found neither in the FMU's resources nor "
                      "next to %s", cfg->input_file, here);
        fdmd_close(m);
        return NULL;
    }
    m->input_text = read_file(source, &m->input_size);
    if (m->input_text == NULL) {
        say(why, len, "the MoorDyn input %s could not be read%s", source, "");
        fdmd_close(m);
        return NULL;
    }
    if (snprintf(m->tmp, sizeof m->tmp, "%s", tmp != NULL && tmp[0] != '\0' ? tmp : "/tmp") >=
        (int)sizeof m->tmp) {
        say(why, len, "%s%s", "TMPDIR is too long", "");
        fdmd_close(m);
        return NULL;
    }
    return m;
}

void fdmd_close(FdMoorDyn *m)
{
    if (m == NULL) {
        return;
    }
    if (m->sys != NULL) {
        close_system(m, m->sys);
        m->sys = NULL;
    }
    if (m->lib != NULL) {
        dlclose(m->lib);
    }
    free(m->input_text);
    free(m->ckpt);
    free(m);
}

const char *fdmd_messages(const FdMoorDyn *m)
{
    return m != NULL ? m->messages : "";
}

int fdmd_ready(const FdMoorDyn *m)
{
    return m != NULL && m->sys != NULL;
}

unsigned long fdmd_generation(const FdMoorDyn *m)
{
    return m != NULL ? m->generation : 0;
}

int fdmd_build(FdMoorDyn *m, const double *x, const double *xd, double *f, char *why,
               size_t len)
{
    char text[sizeof m->messages], dir[PATH_MAX], input[PATH_MAX], logfile[PATH_MAX];
    Quiet q;
    MDSystem sys = NULL;
    unsigned int ndof = 0;
    size_t size = 0;
    int rc = 0;
    double t = 0.0, dt = 0.0, dtm = 0.0;
    /* MoorDyn reads its input in MoorDyn_Create and opens its .out file next to it in
     * MoorDyn_Init (header only: disableOutput): a private directory for those calls only,
     * removed right after (the open .out lives on unlinked), so nothing is left behind even
     * by a host that never calls fmi2FreeInstance */
    if (snprintf(dir, sizeof dir, "%s/floatdamp-moordyn-XXXXXX", m->tmp) >= (int)sizeof dir ||
        mkdtemp(dir) == NULL) {
        snprintf(why, len, "no private temporary directory for MoorDyn in %s", m->tmp);
        return -1;
    }
    if (snprintf(input, sizeof input, "%s/%s", dir, m->cfg.input_file) >= (int)sizeof input ||
        write_file(input, m->input_text, m->input_size) != 0) {
        remove_directory(dir);
        snprintf(why, len, "the MoorDyn input could not be written to %s", m->tmp);
        return -1;
    }
    text[0] = '\0';
    quiet_begin(m, &q);
    sys = m->Create(input); /* the banner, or why it failed */
    if (sys != NULL) {
        m->SetVerbosity(sys, MOORDYN_NO_OUTPUT);
        m->SetLogLevel(sys, MOORDYN_NO_OUTPUT);
    }
    quiet_end(&q);
    quiet_text(&q, text, sizeof text);
    if (sys != NULL) {
        /* Init's warnings and errors go to MoorDyn's log file in the private directory */
        int logged = snprintf(logfile, sizeof logfile, "%s/%s", dir, LOG_NAME) <
                         (int)sizeof logfile &&
                     m->SetLogFile(sys, logfile) == 0 &&
                     m->SetLogLevel(sys, MOORDYN_WRN_LEVEL) == 0;
        if (m->NCoupledDOF(sys, &ndof) != 0 || ndof != m->cfg.n_dof) {
            rc = -100;
        } else {
            rc = m->Init(sys, x, xd);
        }
        if (logged) {
            int fd = open(logfile, O_RDONLY | O_CLOEXEC);
            m->SetLogLevel(sys, MOORDYN_NO_OUTPUT);
            if (fd >= 0) {
                append_text(fd, text, sizeof text);
                close(fd);
            }
        }
    }
    remove_directory(dir);
    if (sys == NULL || rc != 0) {
        if (sys != NULL) {
            close_system(m, sys);
        }
        if (rc == -100) {
            snprintf(why, len, "the MoorDyn input couples %u DOFs, the FMU needs %u", ndof,
                     m->cfg.n_dof);
        } else {
            snprintf(why, len, "MoorDyn could not build the mooring (%s %d): %s",
                     sys == NULL ? "MoorDyn_Create failed" : "MoorDyn_Init returned", rc, text);
        }
        return -1;
    }
    /* forces at the initial pose (dt = 0: MoorDyn only reports them) and the state size */
    rc = m->Step(sys, x, xd, f, &t, &dt);
    if (rc == 0) {
        rc = m->Serialize(sys, &size, NULL);
    }
    if (rc == 0 && size == m->cfg.state_words * sizeof(uint64_t) && all_finite(f, m->cfg.n_dof)) {
        MDSystem live = m->sys;
        m->sys = sys; /* the initial lines must be serialisable too */
        if (!nodes_sane(m)) {
            rc = -1;
        }
        m->sys = live;
    }
    if (rc != 0 || !all_finite(f, m->cfg.n_dof) || size != m->cfg.state_words * sizeof(uint64_t)) {
        close_system(m, sys);
        if (rc == 0 && size != m->cfg.state_words * sizeof(uint64_t)) {
            snprintf(why, len, "the bundled MoorDyn library serialises %lu bytes, the FMU was "
                     "built for %lu", (unsigned long)size,
                     (unsigned long)(m->cfg.state_words * sizeof(uint64_t)));
        } else {
            snprintf(why, len, "MoorDyn gave no finite forces or line nodes out of bounds at the "
                     "initial pose (%d)", rc);
        }
        return -1;
    }
    if (m->GetDt(sys, &dtm) != 0 || !(dtm > 0.0) || !isfinite(dtm)) {
        dtm = 0.0; /* unknown: steps are handed to MoorDyn as they come */
    }
    if (m->sys != NULL) {
        close_system(m, m->sys);
    }
    m->sys = sys;
    m->dtm = dtm;
    m->grid_k = 0.0;
    memcpy(m->messages, text, sizeof m->messages);
    m->generation++;
    m->have_ckpt = 0;
    m->nlog = 0;
    m->can_undo = 0;
    return 0;
}

/* ------------------------------------------------------------------ stepping */
/* MoorDyn's internal steps for a step dt: steps of min(dtM, what is left) until nothing is
 * left (MoorDyn::Step, source/MoorDyn2.cpp of v2.7); counted up to most + 1. */
static unsigned long internal_steps(double dt, double dtm, unsigned long most)
{
    unsigned long n = 0;
    while (dt > 0.0 && n <= most) {
        dt -= dtm < dt ? dtm : dt;
        n++;
    }
    return n;
}

/* The step handed to MoorDyn. A dt one rounding unit above k dtM makes MoorDyn take k steps
 * and one more of about 1e-18 s, which moves the lines differently (measured: heave 1e-4 m
 * apart within 50 s between 0.01 s and the next double above it): a dt within FDMD_GRID_TOL
 * (relative) of k dtM is handed over as the largest double <= k dtM that MoorDyn splits
 * into exactly k steps, so every host's way of computing 0.01 s gives the same lines. Other
 * steps are handed over as they are. */
static double grid_step(FdMoorDyn *m, double dt)
{
    double k, lo, hi, mid;
    unsigned long n;
    if (!(m->dtm > 0.0)) {
        return dt;
    }
    k = floor(dt / m->dtm + 0.5);
    if (!(k >= 1.0) || k > 1e7 || !(fabs(dt - k * m->dtm) <= FDMD_GRID_TOL * dt)) {
        return dt;
    }
    if (k == m->grid_k) {
        return m->grid_dt;
    }
    /* the rounding of k - 1 subtractions can leave a little more than dtM for the last one:
     * bisection between k dtM (1 - 1e-12) (k steps, the last about dtM) and k dtM (MoorDyn's
     * count grows with the step) for the largest double split into k steps */
    n = (unsigned long)k;
    hi = k * m->dtm;
    if (internal_steps(hi, m->dtm, n) > n) {
        lo = hi * (1.0 - 1e-12);
        while (nextafter(lo, hi) < hi) {
            mid = lo + 0.5 * (hi - lo);
            if (!(mid > lo && mid < hi)) {
                mid = nextafter(lo, hi);
            }
            if (internal_steps(mid, m->dtm, n) <= n) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi = lo;
    }
    m->grid_k = k;
    m->grid_dt = hi;
    return hi;
}

double fdmd_grid_step(FdMoorDyn *m, double dt)
{
    return m != NULL ? grid_step(m, dt) : dt;
}

static int raw_step(FdMoorDyn *m, const LogEntry *e, double *f)
{
    double t = e->t, dt = e->dt;
    int rc = m->Step(m->sys, e->x, e->xd, f, &t, &dt);
    if (rc != 0 || !all_finite(f, m->cfg.n_dof) || !nodes_sane(m)) {
        return rc != 0 ? rc : -1;
    }
    return 0;
}

/* Back to the checkpoint plus the first `keep` logged steps. */
static int restore(FdMoorDyn *m, int keep)
{
    double f[FDMD_MAX_DOF];
    int i, rc;
    if (!m->have_ckpt || m->sys == NULL) {
        return -1;
    }
    rc = m->Deserialize(m->sys, m->ckpt); /* silent: console verbosity off */
    for (i = 0; rc == 0 && i < keep; i++) {
        rc = raw_step(m, &m->log[i], f);
    }
    if (rc != 0) { /* cannot happen for a deterministic library; never keep a doubtful state */
        close_system(m, m->sys);
        m->sys = NULL;
        m->generation++;
        m->have_ckpt = 0;
        m->nlog = 0;
        return -1;
    }
    m->nlog = keep;
    return 0;
}

int fdmd_step(FdMoorDyn *m, const double *x, const double *xd, double t, double dt, double *f,
              char *why, size_t len)
{
    LogEntry *e;
    int rc;
    m->can_undo = 0;
    if (m->sys == NULL) {
        snprintf(why, len, "%s", "the MoorDyn system is not initialised");
        return -1;
    }
    if (!m->have_ckpt || m->nlog == FDMD_LOG) {
        if (fdmd_save(m, m->ckpt, why, len) != 0) {
            return -1;
        }
        m->have_ckpt = 1;
        m->nlog = 0;
    }
    e = &m->log[m->nlog];
    memcpy(e->x, x, sizeof(double) * m->cfg.n_dof);
    memcpy(e->xd, xd, sizeof(double) * m->cfg.n_dof);
    e->t = t;
    e->dt = grid_step(m, dt);
    m->nlog++;
    rc = raw_step(m, e, f);
    if (rc != 0) {
        snprintf(why, len, "MoorDyn_Step failed (%d: %s)", rc,
                 rc == -1 ? "non-finite forces or a line node out of bounds"
                          : "MoorDyn reported an error, e.g. NaN in the line nodes");
        if (restore(m, m->nlog - 1) != 0) {
            snprintf(why + strlen(why), len - strlen(why),
                     "; the lines could not be restored");
        }
        return -1;
    }
    m->can_undo = 1;
    return 0;
}

int fdmd_undo(FdMoorDyn *m)
{
    if (m == NULL || !m->can_undo) {
        return -1;
    }
    m->can_undo = 0;
    return restore(m, m->nlog - 1);
}

/* ------------------------------------------------------------------ states */
int fdmd_save(FdMoorDyn *m, uint64_t *out, char *why, size_t len)
{
    size_t size = 0;
    if (m->sys == NULL) {
        snprintf(why, len, "%s", "the MoorDyn system is not initialised");
        return -1;
    }
    /* the size first: a library that grew its state would overrun out */
    if (m->Serialize(m->sys, &size, NULL) != 0 ||
        size != m->cfg.state_words * sizeof(uint64_t) || m->Serialize(m->sys, &size, out) != 0) {
        snprintf(why, len, "MoorDyn_Serialize failed (%lu bytes)", (unsigned long)size);
        return -1;
    }
    return 0;
}

int fdmd_load(FdMoorDyn *m, const uint64_t *in, char *why, size_t len)
{
    int rc;
    if (m->sys == NULL) {
        snprintf(why, len, "%s", "the MoorDyn system is not initialised");
        return -1;
    }
    rc = m->Deserialize(m->sys, in); /* silent: console verbosity off */
    if (rc != 0) {
        snprintf(why, len, "MoorDyn_Deserialize failed (%d)", rc);
        close_system(m, m->sys); /* its state is unknown now */
        m->sys = NULL;
        m->generation++;
        return -1;
    }
    memcpy(m->ckpt, in, m->cfg.state_words * sizeof(uint64_t));
    m->have_ckpt = 1;
    m->nlog = 0;
    m->can_undo = 0;
    return 0;
}

#endif /* POSIX */

/* ------------------------------------------------------------------ state layout */
/* MoorDyn 2.7 packs a real x != 0 as sign | (e + 1023) << 52 | mantissa (IO.cpp pack754,
 * IEEE layout) and unpacks any word w != 0 as (1 + mantissa 2^-52) 2^(e - 1023): an
 * exponent field of 2047 would unpack to inf or beyond. */
int fdmd_validate(const uint64_t *words, size_t n_words, const unsigned int *count_pos,
                  const uint64_t *count_val, size_t n_counts, double real_max, char *why,
                  size_t len)
{
    size_t i, next = 0;
    for (i = 0; i < n_words; i++) {
        uint64_t w = words[i];
        if (next < n_counts && count_pos[next] == i) {
            if (w != count_val[next]) {
                snprintf(why, len, "MoorDyn state word %lu is a count of %lu, not %lu",
                         (unsigned long)i, (unsigned long)count_val[next], (unsigned long)w);
                return -1;
            }
            next++;
        } else if (w != 0) {
            int e = (int)((w >> 52) & 0x7FF);
            double mag = ldexp(1.0 + (double)(w & 0xFFFFFFFFFFFFFull) * 0x1p-52, e - 1023);
            if (e == 0x7FF || !(mag <= real_max)) {
                snprintf(why, len, "MoorDyn state word %lu is not a finite real of magnitude "
                         "<= %g", (unsigned long)i, real_max);
                return -1;
            }
        }
    }
    if (next != n_counts) {
        snprintf(why, len, "%s", "the MoorDyn state layout is inconsistent");
        return -1;
    }
    return 0;
}
