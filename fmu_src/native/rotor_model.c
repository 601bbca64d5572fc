/*
 * The Rotor5MW model of the native co-simulation FMU (floatdamp), behind the frame every
 * floatdamp FMU shares (frame.c with its FMI layer; the contract is frame.h).
 *
 * The same model as the Python Rotor5MW FMU (floatdamp/aero/rotor.py, whose docstring states
 * the physics and conventions once): the quasi-steady NREL 5 MW rotor from ROSCO's Cp/Ct/Cq
 * surfaces (bilinear, clipped), the rigid drivetrain integrated by RK4 between controller
 * samples, and ROSCO called through the Bladed-style DISCON interface as a sampled-data
 * controller. Each step does the operations of RotorStepper in the same order, so the two
 * FMUs give the same numbers.
 *
 * What Python computes once is data here, written into "rotor_model.h" by
 * harness/fmus/native_rotor.py: the variable table, the turbine's constants, the performance
 * tables, the DISCON.IN settings of the steady operating point, and the parts of the pitch-loop
 * tuning (floatdamp.aero.tuning.tune_pitch_loop) that do not depend on the parameters: the
 * schedule's pitch angles, the fitted plant pole a and gain b, and the floating feedback gain.
 * From omega_pc and zeta_pc this file makes only Kp = (2 zeta omega + a) / b, Ki = omega^2 / b.
 *
 * ROSCO keeps its state in Fortran SAVE variables, so each instance loads a private copy of
 * ROSCO's library (resources/rosco/libdiscon.so, or DISCON.dll on Windows, copied to a
 * temporary file). On Linux the copy is unlinked once mapped and the runtime libraries the
 * wheel's build links against are loaded once per process, by path and globally, so the copy
 * finds them by soname; the Windows DLL links its Fortran runtime statically, and its copy is
 * deleted when it is unloaded. ROSCO prints its banner and warnings to standard output: every
 * call runs with file descriptor 1 sent to a private file, and the text is logged through the
 * FMI logger.
 */
#define _POSIX_C_SOURCE 200809L /* mkdtemp, dup, fileno, setenv, ftruncate */

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <direct.h>
#include <io.h>
#include <windows.h>
#else
#include <dirent.h>
#include <dlfcn.h>
#include <fcntl.h>
#include <pthread.h>
#include <sys/file.h>
#include <unistd.h>
#endif

#include "frame.h"
#include "values.h"
#include "rotor_model.h"

#ifndef M_PI /* not in strict C99's math.h */
#define M_PI 3.14159265358979323846
#endif

#define OPERATING 0
#define PARKED 1
#define N_SWAP 2048 /* >= 1018: Ext_Interface = 1 reads platform records 1001-1018 */
#define MSG_SIZE 1024
#define PATH_LEN 4096

typedef void DisconFunction(float *swap, int *fail, const char *infile, const char *outname,
                            char *msg);

/* ------------------------------------------------------------------ the operating system */
#ifdef _WIN32
typedef HMODULE Library;
#define ROSCO_LIBRARY ROSCO_WINDOWS_LIBRARY
#define fd_dup _dup
#define fd_dup2 _dup2
#define fd_close _close
#define fd_seek _lseek
#define fd_read _read
#define fd_fileno _fileno
#define fd_truncate(fd) _chsize(fd, 0)
static Library library_open(const char *path)
{
    char native[4096];
    size_t i;
    for (i = 0; path[i] != '\0' && i < sizeof native - 1; i++) { /* LoadLibrary wants '\\' */
        native[i] = path[i] == '/' ? '\\' : path[i];
    }
    native[i] = '\0';
    _putenv("GFORTRAN_UNBUFFERED_PRECONNECTED=y"); /* read by each copy's own runtime */
    return LoadLibraryA(native);
}
static void *library_symbol(Library lib, const char *name)
{
    FARPROC f = GetProcAddress(lib, name);
    void *p;
    memcpy(&p, &f, sizeof p); /* function to object pointer */
    return p;
}
static void library_close(Library lib)
{
    FreeLibrary(lib);
}
static const char *library_error(void)
{
    static char text[64];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
/* A new folder in the user's temporary folder; 0, or -1. */
static int make_temp_folder(char *dir, size_t size)
{
    static unsigned counter = 0;
    char base[MAX_PATH + 1];
    DWORD n = GetTempPathA(sizeof base, base);
    int i;
    if (n == 0 || n > sizeof base) {
        return -1;
    }
    for (i = 0; i < 100; i++) {
        snprintf(dir, size, "%sfloatdamp_rosco_%lu_%lu_%u", base,
                 (unsigned long)GetCurrentProcessId(), (unsigned long)GetTickCount(), counter++);
        if (_mkdir(dir) == 0) {
            return 0;
        }
    }
    return -1;
}
#define remove_folder _rmdir
/* The section with standard output redirected, one at a time in this binary's instances. */
static volatile LONG output_section = 0;
static int output_lock_open(void)
{
    return -1;
}
static void output_lock(int lock_fd)
{
    (void)lock_fd;
    while (InterlockedExchange(&output_section, 1) != 0) {
        Sleep(0);
    }
}
static void output_unlock(int lock_fd)
{
    (void)lock_fd;
    InterlockedExchange(&output_section, 0);
}
#else
typedef void *Library;
#define ROSCO_LIBRARY ROSCO_LINUX_LIBRARY
#define fd_dup dup
#define fd_dup2 dup2
#define fd_close close
#define fd_seek lseek
#define fd_read read
#define fd_fileno fileno
#define fd_truncate(fd) ftruncate(fd, 0)
static Library library_open(const char *path)
{
    return dlopen(path, RTLD_NOW | RTLD_LOCAL);
}
static void *library_symbol(Library lib, const char *name)
{
    return dlsym(lib, name);
}
static void library_close(Library lib)
{
    dlclose(lib);
}
static const char *library_error(void)
{
    const char *e = dlerror();
    return e != NULL ? e : "unknown error";
}
#define remove_folder rmdir
/* The section with standard output redirected, one at a time in the whole process: a mutex
 * of this binary, and the flock on the process's own executable that the MoorDyn runtime and
 * the Python core take around theirs (moordyn_runtime.c says why), on a descriptor each
 * instance keeps open. */
static pthread_mutex_t output_mutex = PTHREAD_MUTEX_INITIALIZER;
static int output_lock_open(void)
{
    return open("/proc/self/exe", O_RDONLY | O_CLOEXEC);
}
static void output_lock(int lock_fd)
{
    pthread_mutex_lock(&output_mutex);
    if (lock_fd >= 0) {
        while (flock(lock_fd, LOCK_EX) != 0 && errno == EINTR) {
        }
    }
}
static void output_unlock(int lock_fd)
{
    if (lock_fd >= 0) {
        flock(lock_fd, LOCK_UN);
    }
    pthread_mutex_unlock(&output_mutex);
}
#endif

/* One private instance of ROSCO's DISCON (DisconController in rotor.py). */
typedef struct {
    Library handle;
    DisconFunction *discon;
    float swap[N_SWAP];
    int fail;
    char msg[MSG_SIZE];
    char dir[PATH_LEN]; /* the temporary folder of the inputs, "" once removed */
    char infile[PATH_LEN];
    char outname[PATH_LEN];
    char copy[PATH_LEN]; /* the library's private copy while it must stay on disk, or "" */
    char capture[PATH_LEN]; /* the file of `out` (Windows), or "" */
    FILE *out;          /* ROSCO's standard output lands here */
    int captured;       /* 1 while standard output goes to `out` */
    int saved_stdout;   /* the host's standard output meanwhile, or -1 */
    int lock_fd;        /* the process-wide lock of the redirection (Linux), or -1 */
    long calls;
    int finished;
} Discon;

typedef struct {
    double val[N_VARS];
    unsigned char refused[N_VARS]; /* 1: the last value set for this variable was refused */
    int ready, state;
    double omega, pitch, q_gen, azimuth, t0, dt, v_prev, acc;
    long k;
    Discon *ctl;
} Rotor;

/* out = a "/" b; -1 (out empty) if it does not fit in PATH_LEN */
static int join(char *out, const char *a, const char *b)
{
    size_t na = strlen(a), nb = strlen(b);
    out[0] = '\0';
    if (na + nb + 2 > PATH_LEN) {
        return -1;
    }
    memcpy(out, a, na);
    out[na] = '/';
    memcpy(out + na + 1, b, nb + 1);
    return 0;
}

/* ------------------------------------------------------------------ Python's arithmetic */
static double py_mod(double a, double b) /* float % float, b > 0 */
{
    double m = fmod(a, b);
    if (m != 0.0) {
        if ((b < 0.0) != (m < 0.0)) {
            m += b;
        }
    } else {
        m = copysign(0.0, b);
    }
    return m;
}

/* PerformanceTables._locate: index and weight of x on the grid, clipped to its ends */
static void locate(const double *grid, int n, double x, int *i, double *w)
{
    int lo = 0, hi = n;
    if (x <= grid[0]) {
        *i = 0;
        *w = 0.0;
        return;
    }
    if (x >= grid[n - 1]) {
        *i = n - 2;
        *w = 1.0;
        return;
    }
    while (lo < hi) { /* bisect_right */
        int mid = (lo + hi) / 2;
        if (x < grid[mid]) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    *i = lo - 1 < n - 2 ? lo - 1 : n - 2; /* NaN lands past the end: keep the index valid */
    *w = (x - grid[*i]) / (grid[*i + 1] - grid[*i]);
}

/* PerformanceTables.coefficients, component k (0 Cp, 1 Ct, 2 Cq) */
static double coefficient(double tsr, double pitch, int k)
{
    int i, j;
    double u, w;
    locate(PERF_TSR, N_TSR, tsr, &i, &u);
    locate(PERF_PITCH, N_PITCH, pitch, &j, &w);
    return (1 - u) * ((1 - w) * PERF_TABLE[i][j][k] + w * PERF_TABLE[i][j + 1][k]) +
           u * ((1 - w) * PERF_TABLE[i + 1][j][k] + w * PERF_TABLE[i + 1][j + 1][k]);
}

/* Rotor.torque: aerodynamic torque (N m) */
static double torque(double omega, double pitch, double v)
{
    v = V_MIN > v ? V_MIN : v;
    return 0.5 * RHO_AIR * ROTOR_AREA * ROTOR_RADIUS *
           coefficient(omega * ROTOR_RADIUS / v, pitch, 2) * v * v;
}

/* np.interp(x, xp, fp) of one value (numpy's arr_interp) */
static double interp(double x, const double *xp, const double *fp, int n)
{
    int j = 0;
    if (x < xp[0]) {
        return fp[0];
    }
    if (x > xp[n - 1]) {
        return fp[n - 1];
    }
    while (j < n - 1 && xp[j + 1] <= x) {
        j++;
    }
    if (j == n - 1 || xp[j] == x) {
        return fp[j];
    }
    return (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j]) * (x - xp[j]) + fp[j];
}

/* rotor.operating_point: steady (omega rad/s, pitch rad, generator torque N m) at wind v */
static void operating_point(double v, int peak_shaving, double *omega_out, double *pitch_out,
                            double *q_out)
{
    const double n = GEARBOX_RATIO;
    double beta_min = FINE_PITCH, om_min, om_rated, omega, q_gen, target, lo, hi;
    int it;
    v = V_MIN > v ? V_MIN : v;
    if (peak_shaving) {
        double ps = interp(v, PS_WIND, PS_PITCH, N_PS);
        beta_min = ps > beta_min ? ps : beta_min;
    }
    om_min = GEN_SPEED_MIN / n;
    om_rated = GEN_SPEED_RATED / n;
    omega = TSR_OPT * v / ROTOR_RADIUS;
    omega = om_min > omega ? om_min : omega;
    omega = om_rated < omega ? om_rated : omega;
    q_gen = torque(omega, beta_min, v) / n;
    *omega_out = omega;
    if (omega < om_rated || q_gen <= RATED_TORQUE) {
        *pitch_out = beta_min;
        *q_out = 0.0 > q_gen ? 0.0 : q_gen;
        return;
    }
    target = RATED_TORQUE * n;
    lo = beta_min;
    hi = PERF_PITCH[N_PITCH - 1];
    *q_out = RATED_TORQUE;
    if (torque(omega, hi, v) > target) {
        *pitch_out = hi;
        return;
    }
    for (it = 0; it < 60; it++) {
        double mid = 0.5 * (lo + hi);
        if (torque(omega, mid, v) > target) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    *pitch_out = 0.5 * (lo + hi);
}

/* ------------------------------------------------------------------ DISCON.IN */
/* The lines of a DISCON.IN and the entry each names (DisconFile in rotor.py). */
typedef struct {
    char **line;
    int n;
} DisconText;

static void discon_free(DisconText *d)
{
    int i;
    for (i = 0; i < d->n; i++) {
        free(d->line[i]);
    }
    free(d->line);
    d->line = NULL;
    d->n = 0;
}

static int discon_read(DisconText *d, const char *path)
{
    FILE *fp = fopen(path, "rb");
    char buf[4096];
    int cap = 0;
    d->line = NULL;
    d->n = 0;
    if (fp == NULL) {
        return -1;
    }
    while (fgets(buf, sizeof buf, fp) != NULL) {
        size_t len = strcspn(buf, "\r\n");
        buf[len] = '\0';
        if (d->n == cap) {
            char **grown = (char **)realloc(d->line, sizeof(char *) * (size_t)(cap = 2 * cap + 64));
            if (grown == NULL) {
                fclose(fp);
                discon_free(d);
                return -1;
            }
            d->line = grown;
        }
        if ((d->line[d->n] = (char *)malloc(len + 1)) == NULL) {
            fclose(fp);
            discon_free(d);
            return -1;
        }
        memcpy(d->line[d->n++], buf, len + 1);
    }
    fclose(fp);
    return 0;
}

/* The line naming `name` (the first word after "!", the value before it not blank); the
 * last one as DisconFile.index keeps it; -1 if none. */
static int discon_index(const DisconText *d, const char *name)
{
    int i, found = -1;
    size_t n = strlen(name);
    for (i = 0; i < d->n; i++) {
        const char *bang = strchr(d->line[i], '!'), *p = d->line[i], *w;
        int value = 0;
        if (bang == NULL) {
            continue;
        }
        for (; p < bang; p++) {
            value |= !(*p == ' ' || *p == '\t');
        }
        for (w = bang + 1; *w == ' ' || *w == '\t'; w++) {
        }
        if (value && strncmp(w, name, n) == 0 && (w[n] == '\0' || w[n] == ' ' || w[n] == '\t')) {
            found = i;
        }
    }
    return found;
}

/* DisconFile.set: `text` (already formatted) as the value field of `name` */
static int discon_set(DisconText *d, const char *name, const char *text)
{
    int i = discon_index(d, name);
    char *line;
    size_t len;
    if (i < 0) {
        return -1;
    }
    len = strlen(text) + strlen(strchr(d->line[i], '!')) + 24;
    if ((line = (char *)malloc(len)) == NULL) {
        return -1;
    }
    /* ROSCO's parser needs a blank between the values and the "!" of a long array line */
    snprintf(line, len, "%-19s !%s", text, strchr(d->line[i], '!') + 1);
    free(d->line[i]);
    d->line[i] = line;
    return 0;
}

static int discon_set_numbers(DisconText *d, const char *name, const double *v, int n)
{
    char text[2048];
    size_t used = 0;
    int i;
    text[0] = '\0';
    for (i = 0; i < n && used < sizeof text - 32; i++) { /* Python's "  ".join(f"{v:.10g}") */
        used += (size_t)snprintf(text + used, sizeof text - used, "%s%.10g", i ? "  " : "",
                                 v[i]);
    }
    return discon_set(d, name, text);
}

static int discon_set_number(DisconText *d, const char *name, double v)
{
    return discon_set_numbers(d, name, &v, 1);
}

/* tuning.controller_discon of the parameters, plus the edits of DisconController (the
 * performance file's path, no logging, no echo) */
static int discon_edit(DisconText *d, const double *val, const char *perf_path)
{
    int rc = 0;
    char quoted[PATH_LEN + 2];
    if (val[VR_PITCH_LOOP_FREQUENCY] > 0.0) { /* PitchTuning.apply, Fl_* kept as in the file */
        double kp[N_SCHEDULE], ki[N_SCHEDULE], zeros[N_SCHEDULE];
        const double om = val[VR_PITCH_LOOP_FREQUENCY], zeta = val[VR_PITCH_LOOP_DAMPING];
        int i;
        for (i = 0; i < N_SCHEDULE; i++) {
            kp[i] = (2 * zeta * om + TUNE_A[i]) / TUNE_B[i];
            ki[i] = pow(om, 2.0) / TUNE_B[i];
            zeros[i] = 0.0;
        }
        rc |= discon_set_number(d, "PC_GS_n", (double)N_SCHEDULE);
        rc |= discon_set_numbers(d, "PC_GS_angles", TUNE_ANGLES, N_SCHEDULE);
        rc |= discon_set_numbers(d, "PC_GS_KP", kp, N_SCHEDULE);
        rc |= discon_set_numbers(d, "PC_GS_KI", ki, N_SCHEDULE);
        rc |= discon_set_numbers(d, "PC_GS_KD", zeros, N_SCHEDULE);
        rc |= discon_set_numbers(d, "PC_GS_TF", zeros, N_SCHEDULE);
    }
    rc |= discon_set_number(d, "PS_Mode", val[VR_PEAK_SHAVING] != 0.0 ? 1.0 : 0.0);
    if (val[VR_FLOATING_FEEDBACK_GAIN] != 0.0) {
        double corner[2];
        corner[0] = val[VR_FLOATING_FILTER_FREQUENCY];
        corner[1] = 1.0;
        rc |= discon_set_number(d, "Fl_Mode", 1.0);
        rc |= discon_set_number(d, "Fl_Kp", val[VR_FLOATING_FEEDBACK_GAIN]);
        rc |= discon_set_numbers(d, "F_FlCornerFreq", corner, 2);
    }
    quoted[0] = '"';
    memcpy(quoted + 1, perf_path, strlen(perf_path));
    memcpy(quoted + 1 + strlen(perf_path), "\"", 2);
    rc |= discon_set(d, "PerfFileName", quoted);
    rc |= discon_set_number(d, "LoggingLevel", 0.0); /* no .RO.dbg / .dbg2 / .dbg3 files */
    rc |= discon_set_number(d, "Echo", 0.0);         /* no .echo file */
    return rc;
}

static int discon_write(const DisconText *d, const char *path)
{
    FILE *fp = fopen(path, "wb");
    int i, ok;
    if (fp == NULL) {
        return -1;
    }
    for (i = 0; i < d->n; i++) {
        fputs(d->line[i], fp);
        fputc('\n', fp);
    }
    ok = ferror(fp) == 0;
    return fclose(fp) == 0 && ok ? 0 : -1;
}

/* ------------------------------------------------------------------ ROSCO's library */
static int copy_file(const char *from, const char *to)
{
    FILE *in = fopen(from, "rb"), *out;
    char buf[65536];
    size_t n;
    int ok = 1;
    if (in == NULL) {
        return -1;
    }
    if ((out = fopen(to, "wb")) == NULL) {
        fclose(in);
        return -1;
    }
    while ((n = fread(buf, 1, sizeof buf, in)) > 0) {
        ok &= fwrite(buf, 1, n, out) == n;
    }
    ok &= !ferror(in);
    fclose(in);
    return fclose(out) == 0 && ok ? 0 : -1;
}

/* The runtime libraries of resources/rosco/runtime (libgfortran, libquadmath, libmvec as the
 * wheel ships them), loaded once per process and kept: by path and globally, in passes, since
 * they depend on each other. 0, or -1 with why. */
#ifndef _WIN32
static int runtime_loaded = 0;

static int load_runtime(const char *folder, char *why, size_t len)
{
    char paths[8][PATH_LEN];
    int n = 0, pending, i;
    DIR *dir;
    struct dirent *e;
    if (runtime_loaded) {
        return 0;
    }
    if ((dir = opendir(folder)) == NULL) {
        snprintf(why, len, "%s", "ROSCO's runtime folder (resources/rosco/runtime) cannot be "
                 "read");
        return -1;
    }
    while ((e = readdir(dir)) != NULL && n < 8) {
        if (strstr(e->d_name, ".so") != NULL && join(paths[n], folder, e->d_name) == 0) {
            n++;
        }
    }
    closedir(dir);
    /* read by libgfortran as it loads: write unit 6 at once, unbuffered, into the capture */
    setenv("GFORTRAN_UNBUFFERED_PRECONNECTED", "y", 1);
    pending = n;
    while (pending > 0) {
        int before = pending;
        for (i = 0; i < n; i++) {
            if (paths[i][0] != '\0' && dlopen(paths[i], RTLD_NOW | RTLD_GLOBAL) != NULL) {
                paths[i][0] = '\0';
                pending--;
            }
        }
        if (pending == before) {
            snprintf(why, len, "ROSCO's runtime libraries do not load: %s", dlerror());
            return -1;
        }
    }
    runtime_loaded = 1;
    return 0;
}
#endif

/* Remove ROSCO's inputs once read and, at the end (`last`), the folder with what must stay
 * on disk while the library is loaded (Windows: the library's copy and the capture file). */
static void remove_inputs(Discon *c, int last)
{
    char path[PATH_LEN];
    if (c->dir[0] == '\0') {
        return;
    }
    if (join(path, c->dir, DISCON_NAME) == 0) {
        remove(path);
    }
    if (join(path, c->dir, PERF_NAME) == 0) {
        remove(path);
    }
    if (last && c->copy[0] != '\0') {
        remove(c->copy);
    }
    if (last && c->capture[0] != '\0') {
        remove(c->capture);
    }
    if (remove_folder(c->dir) == 0 || last) {
        c->dir[0] = '\0';
    }
}

/* ROSCO's printed lines as messages (rosco.rosco_notices): a line saying "warning" or
 * "error" is a warning, except the size notes of the arrays the file declares empty; the
 * rest (its banner) one informational message. */
static int is_empty_array_note(const char *line)
{
    static const char note[] = "Did not find correct size ";
    const char *p = strstr(line, note);
    int i;
    if (p == NULL) {
        return 0;
    }
    p += sizeof note - 1;
    for (i = 0; i < N_EMPTY_ARRAYS; i++) {
        size_t n = strlen(EMPTY_ARRAYS[i]);
        if (strncmp(p, EMPTY_ARRAYS[i], n) == 0 && p[n] == ' ') {
            return 1;
        }
    }
    return 0;
}

static int says_warning(const char *line)
{
    char low[1024];
    size_t i;
    for (i = 0; line[i] != '\0' && i < sizeof low - 1; i++) {
        low[i] = (char)(line[i] >= 'A' && line[i] <= 'Z' ? line[i] - 'A' + 'a' : line[i]);
    }
    low[i] = '\0';
    return (strstr(low, "warning") != NULL || strstr(low, "error") != NULL) &&
           !is_empty_array_note(line);
}

static void log_line(Frame *f, char *line, char *info, size_t size, size_t *used)
{
    char *end;
    const char *p;
    int content = 0;
    while (*line == ' ' || *line == '\t' || *line == '\r') {
        line++;
    }
    end = line + strlen(line);
    while (end > line && (end[-1] == ' ' || end[-1] == '\t' || end[-1] == '\r')) {
        *--end = '\0';
    }
    for (p = line; *p; p++) {
        content |= !(*p == '-' || *p == '*' || *p == ' ');
    }
    if (!content) {
        return;
    }
    if (says_warning(line)) {
        frame_log(f, fmi2Warning, "ROSCO: %s", line);
    } else if (*used < size - 2) {
        *used += (size_t)snprintf(info + *used, size - *used, "%s%s", *used ? "\n" : "", line);
    }
}

/* What ROSCO wrote into the capture since the last call, logged; the capture emptied. */
static void log_output(Frame *f, Discon *c)
{
    int fd = fd_fileno(c->out);
    long size = (long)fd_seek(fd, 0, SEEK_END);
    char *text, *line, info[4096];
    size_t used = 0;
    if (size <= 0) {
        return;
    }
    text = (char *)calloc((size_t)size + 1, 1);
    if (text != NULL && fd_seek(fd, 0, SEEK_SET) == 0 &&
        (long)fd_read(fd, text, (unsigned)size) == size) {
        info[0] = '\0';
        for (line = text; line != NULL && *line != '\0';) {
            char *next = strchr(line, '\n');
            if (next != NULL) {
                *next++ = '\0';
            }
            log_line(f, line, info, sizeof info, &used);
            line = next;
        }
        if (used) {
            frame_log(f, fmi2OK, "ROSCO: %s", info);
        }
    }
    free(text);
    fd_seek(fd, 0, SEEK_SET);
    if (fd_truncate(fd) != 0) {
        frame_log(f, fmi2Warning, "%s", "ROSCO's output capture could not be emptied");
    }
}

/* Standard output sent to the capture, for the DISCON calls of one FMI call (a doStep makes
 * one per controller sample): nothing may be logged before capture_end, which puts the
 * host's output back and logs what ROSCO wrote. Without a capture (no descriptor left),
 * ROSCO writes where the host does. */
static void capture_begin(Discon *c)
{
    if (c->captured) {
        return;
    }
    output_lock(c->lock_fd);
    fflush(stdout);
    c->saved_stdout = fd_dup(1);
    if (c->saved_stdout >= 0 && fd_dup2(fd_fileno(c->out), 1) < 0) {
        fd_close(c->saved_stdout);
        c->saved_stdout = -1;
    }
    c->captured = 1;
}

static void capture_end(Frame *f, Discon *c)
{
    if (c == NULL || !c->captured) {
        return;
    }
    if (c->saved_stdout >= 0) {
        fflush(stdout);
        fd_dup2(c->saved_stdout, 1);
        fd_close(c->saved_stdout);
    }
    c->captured = 0;
    output_unlock(c->lock_fd);
    log_output(f, c);
}

/* One DISCON call, inside a capture. */
static void discon_call(Discon *c)
{
    capture_begin(c);
    c->discon(c->swap, &c->fail, c->infile, c->outname, c->msg);
}

static void discon_close(Frame *f, Discon *c)
{
    if (c == NULL) {
        return;
    }
    if (c->handle != NULL && c->calls && !c->finished) {
        c->swap[0] = -1.0f; /* the last call */
        c->fail = 0;
        discon_call(c);
    }
    capture_end(f, c);
    c->finished = 1;
    if (c->handle != NULL) {
        library_close(c->handle);
    }
    if (c->out != NULL) {
        fclose(c->out);
    }
    if (c->lock_fd >= 0) {
        fd_close(c->lock_fd);
    }
    remove_inputs(c, 1);
    free(c);
}

/* A private controller for the parameters in val; NULL with why. */
static Discon *discon_open(const Frame *f, const double *val, char *why, size_t len)
{
    const char *tmp = getenv("TMPDIR");
    char rosco[PATH_LEN], path[PATH_LEN], lib[PATH_LEN], name[64];
    DisconText text;
    Discon *c;
    if (f->resource_dir == NULL) {
        snprintf(why, len, "%s", "the FMU's resources folder is not known (fmuResourceLocation "
                 "is not a local file: URI)");
        return NULL;
    }
    if (join(rosco, f->resource_dir, ROSCO_FOLDER) != 0 || join(path, rosco, "runtime") != 0) {
        snprintf(why, len, "%s", "the resources folder's path is too long");
        return NULL;
    }
#ifndef _WIN32
    if (load_runtime(path, why, len) != 0) {
        return NULL;
    }
#endif
    if ((c = (Discon *)calloc(1, sizeof(Discon))) == NULL) {
        snprintf(why, len, "%s", "out of memory");
        return NULL;
    }
    c->lock_fd = output_lock_open();
#ifdef _WIN32
    (void)tmp;
    if (make_temp_folder(c->dir, sizeof c->dir) != 0 ||
        join(c->capture, c->dir, "rosco_output.txt") != 0 ||
        (c->out = fopen(c->capture, "w+b")) == NULL) {
#else
    if (join(c->dir, tmp != NULL && tmp[0] != '\0' ? tmp : "/tmp",
             "floatdamp_rosco_XXXXXX") != 0 || mkdtemp(c->dir) == NULL ||
        (c->out = tmpfile()) == NULL) {
#endif
        if (c->out == NULL) {
            c->capture[0] = '\0';
        }
        snprintf(why, len, "%s", "no temporary folder or file for ROSCO's inputs");
        discon_close(NULL, c);
        return NULL;
    }
    /* the private copy: ROSCO's SAVE variables are this instance's alone */
    snprintf(name, sizeof name, "discon_%lx_%s", (unsigned long)(size_t)c, ROSCO_LIBRARY);
    if (join(lib, c->dir, name) != 0 || join(path, rosco, ROSCO_LIBRARY) != 0 ||
        copy_file(path, lib) != 0) {
        snprintf(why, len, "%s", "ROSCO's library (resources/rosco/" ROSCO_LIBRARY ") cannot be "
                 "copied to a temporary file");
        discon_close(NULL, c);
        return NULL;
    }
    c->handle = library_open(lib);
#ifdef _WIN32
    memcpy(c->copy, lib, sizeof lib); /* in use while loaded: removed at the end */
#else
    remove(lib); /* the mapping stays; nothing is left on disk */
#endif
    if (c->handle != NULL) {
        void *symbol = library_symbol(c->handle, "DISCON");
        memcpy(&c->discon, &symbol, sizeof symbol); /* object to function pointer */
    }
    if (c->handle == NULL || c->discon == NULL) {
        snprintf(why, len, "ROSCO's library does not load: %s", library_error());
        discon_close(NULL, c);
        return NULL;
    }
    if (join(path, rosco, PERF_NAME) != 0 || join(lib, c->dir, PERF_NAME) != 0 ||
        copy_file(path, lib) != 0) {
        snprintf(why, len, "%s", "the performance file (resources/rosco/" PERF_NAME ") cannot "
                 "be copied");
        discon_close(NULL, c);
        return NULL;
    }
    if (join(path, rosco, DISCON_NAME) != 0 || discon_read(&text, path) != 0) {
        snprintf(why, len, "%s", "resources/rosco/" DISCON_NAME " cannot be read");
        discon_close(NULL, c);
        return NULL;
    }
    if (join(c->infile, c->dir, DISCON_NAME) != 0 || join(c->outname, c->dir, "rosco") != 0 ||
        discon_edit(&text, val, lib) != 0 || discon_write(&text, c->infile) != 0) {
        discon_free(&text);
        snprintf(why, len, "%s", "the DISCON.IN for the parameters cannot be written");
        discon_close(NULL, c);
        return NULL;
    }
    discon_free(&text);
    return c;
}

/* ------------------------------------------------------------------ the model */
/* RotorStepper._control: one controller call at t0 + k dt; 0, or -1 with why */
static int control(Frame *f, Rotor *r, int status, char *why, size_t len)
{
    Discon *c = r->ctl;
    const double v_rel = r->val[VR_WIND_SPEED] - r->val[VR_HUB_VELOCITY];
    const double n = GEARBOX_RATIO, p_mech = r->q_gen * n * r->omega;
    float *s = c->swap;
    double pitch, q_gen;
    if (c->finished) {
        snprintf(why, len, "%s", "the ROSCO instance was already finished");
        return -1;
    }
    s[0] = (float)status;
    s[1] = (float)(r->t0 + (double)r->k * r->dt);
    s[2] = (float)r->dt;
    s[3] = s[32] = s[33] = (float)r->pitch; /* records 4, 33, 34: blade pitch angles */
    s[9] = 0.0f;                            /* record 10: pitch position actuator */
    s[13] = (float)p_mech;                  /* record 14: shaft power */
    s[14] = (float)(GENERATOR_EFFICIENCY * p_mech); /* record 15: electrical power */
    s[19] = (float)(n * r->omega);          /* record 20: generator speed */
    s[20] = (float)r->omega;                /* record 21: rotor speed */
    s[22] = (float)r->q_gen;                /* record 23: generator torque */
    s[23] = 0.0f;                           /* record 24: nacelle yaw error */
    s[26] = (float)v_rel;                   /* record 27: hub wind speed */
    s[27] = 0.0f;                           /* record 28: collective pitch control */
    s[36] = 0.0f;                           /* record 37: nacelle heading */
    s[48] = (float)MSG_SIZE;                /* record 49: message buffer size */
    s[49] = (float)(strlen(c->infile) + 1); /* record 50 */
    s[50] = (float)(strlen(c->outname) + 1); /* record 51 */
    s[52] = (float)r->acc;                  /* record 53: tower-top fore-aft acceleration */
    s[53] = 0.0f;                           /* record 54: side-side acceleration */
    s[59] = (float)r->azimuth;              /* record 60 */
    s[60] = 3.0f;                           /* record 61: number of blades */
    s[82] = 0.0f;                           /* record 83: nacelle rotational acceleration */
    c->fail = 0;
    discon_call(c);
    c->calls++;
    if (status == 0) {
        remove_inputs(c, 0); /* read; nothing else is written */
    }
    if (c->fail < 0) {
        c->msg[MSG_SIZE - 1] = '\0';
        snprintf(why, len, "ROSCO: %s", c->msg);
        return -1;
    }
    pitch = (double)s[44];
    q_gen = (double)s[46];
    if (!(isfinite(pitch) && isfinite(q_gen))) {
        snprintf(why, len, "ROSCO returned a non-finite command at t = %g s", f->time);
        return -1;
    }
    r->pitch = pitch;
    r->q_gen = q_gen;
    r->k++;
    return 0;
}

/* RotorStepper._integrate: RK4 of J dOmega/dt = Q(Omega) - N Q_gen with the inputs held */
static void integrate(Rotor *r, double h, double v_rel)
{
    const double beta = r->pitch, load = GEARBOX_RATIO * r->q_gen, j = J_DRIVETRAIN;
    const double om = r->omega;
    double k1, k2, k3, k4;
    k1 = (torque(om, beta, v_rel) - load) / j;
    k2 = (torque(om + 0.5 * h * k1, beta, v_rel) - load) / j;
    k3 = (torque(om + 0.5 * h * k2, beta, v_rel) - load) / j;
    k4 = (torque(om + h * k3, beta, v_rel) - load) / j;
    r->omega = om + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    r->azimuth = py_mod(r->azimuth + h * 0.5 * (om + r->omega), 2.0 * M_PI);
}

static void outputs(Rotor *r)
{
    double *val = r->val;
    double thrust = 0.0, p_aero = 0.0; /* feathered: beyond the tables, loads not modelled */
    if (r->state == OPERATING) {       /* Rotor.loads */
        double v = val[VR_WIND_SPEED] - val[VR_HUB_VELOCITY], tsr, q;
        v = V_MIN > v ? V_MIN : v;
        tsr = r->omega * ROTOR_RADIUS / v;
        q = 0.5 * RHO_AIR * ROTOR_AREA * v * v;
        thrust = q * coefficient(tsr, r->pitch, 1);
        p_aero = q * ROTOR_RADIUS * coefficient(tsr, r->pitch, 2) * r->omega;
    }
    val[VR_THRUST] = thrust;
    val[VR_ROTOR_SPEED] = r->omega * RPM;
    val[VR_BLADE_PITCH] = r->pitch * (180.0 / M_PI);
    val[VR_GENERATOR_TORQUE] = r->q_gen;
    val[VR_GENERATOR_POWER] = GENERATOR_EFFICIENCY * r->q_gen * GEARBOX_RATIO * r->omega;
    val[VR_AERO_POWER] = p_aero;
}

static void close_controller(Frame *f, Rotor *r)
{
    r->ready = 0;
    discon_close(f, r->ctl);
    r->ctl = NULL;
}

/* ------------------------------------------------------------------ the model contract */
const FrameModel FRAME_MODEL = {
    MODEL_IDENTIFIER, MODEL_GUID, "floatdamp-rotor", N_VARS, VAR_TYPE, VAR_CAUSALITY, VAR_NAME,
    0, N_LOG_CATEGORIES, LOG_CATEGORIES};

void *model_instantiate(Frame *f, const char *uri, fmi2Boolean visible, fmi2Boolean logging_on)
{
    Rotor *r = (Rotor *)calloc(1, sizeof(Rotor));
    (void)uri; (void)visible; (void)logging_on;
    if (r == NULL) {
        frame_fail(f, "%s", "fmi2Instantiate: out of memory");
        return NULL;
    }
    values_reset(&VALUE_TABLE, r->val, r->refused);
    return r;
}

void model_free(Frame *f)
{
    Rotor *r = (Rotor *)f->model;
    close_controller(f, r);
    free(r);
}

fmi2Status model_begin_call(Frame *f, const char *function)
{
    (void)f; (void)function;
    return fmi2OK;
}

fmi2Status model_setup_experiment(Frame *f, fmi2Boolean tolerance_defined, double tolerance,
                                  double start, fmi2Boolean stop_defined, double stop)
{
    (void)f; (void)tolerance_defined; (void)tolerance; (void)start; (void)stop_defined;
    (void)stop;
    return fmi2OK;
}

fmi2Status model_enter_initialization(Frame *f)
{
    (void)f;
    return fmi2OK;
}

/* RotorStepper.initialize: ROSCO loaded, the rotor at its operating point, the first call */
fmi2Status model_exit_initialization(Frame *f)
{
    Rotor *r = (Rotor *)f->model;
    double *val = r->val, v_rel;
    char why[1400];
    int bad = values_first_refused(&VALUE_TABLE, r->refused);
    if (bad >= 0) {
        return frame_fail(f, "initialisation failed: %s holds a refused value: set a valid one",
                          VAR_NAME[bad]);
    }
    close_controller(f, r);
    r->state = (int)val[VR_ROTOR_STATE];
    r->dt = val[VR_CONTROLLER_DT];
    if (r->state == OPERATING && (r->ctl = discon_open(f, val, why, sizeof why)) == NULL) {
        return frame_fail(f, "Rotor5MW could not load ROSCO: %s", why);
    }
    r->t0 = f->time;
    v_rel = val[VR_WIND_SPEED] - val[VR_HUB_VELOCITY];
    r->azimuth = 0.0;
    r->k = 0;
    r->v_prev = val[VR_HUB_VELOCITY];
    r->acc = 0.0;
    if (r->state != OPERATING) { /* feathered, no generator torque, ROSCO not called */
        r->omega = r->state == PARKED ? 0.0 : val[VR_INITIAL_ROTOR_SPEED] / RPM;
        r->pitch = FEATHERED;
        r->q_gen = 0.0;
    } else {
        operating_point(v_rel, val[VR_PEAK_SHAVING] != 0.0, &r->omega, &r->pitch, &r->q_gen);
        if (val[VR_INITIAL_ROTOR_SPEED] > 0.0) {
            double q;
            r->omega = val[VR_INITIAL_ROTOR_SPEED] / RPM;
            q = torque(r->omega, r->pitch, v_rel) / GEARBOX_RATIO;
            q = 0.0 > q ? 0.0 : q;
            r->q_gen = RATED_TORQUE < q ? RATED_TORQUE : q;
        }
        bad = control(f, r, 0, why, sizeof why);
        capture_end(f, r->ctl);
        if (bad != 0) {
            close_controller(f, r);
            return frame_fail(f, "%s", why);
        }
    }
    r->ready = 1;
    outputs(r);
    return fmi2OK;
}

fmi2Status model_terminate(Frame *f)
{
    close_controller(f, (Rotor *)f->model);
    return fmi2OK;
}

fmi2Status model_reset(Frame *f)
{
    Rotor *r = (Rotor *)f->model;
    close_controller(f, r);
    memset(r, 0, sizeof *r);
    values_reset(&VALUE_TABLE, r->val, r->refused);
    return fmi2OK;
}

fmi2Status model_get(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr, void *value)
{
    values_get(((const Rotor *)f->model)->val, type, vr, nvr, value);
    return fmi2OK;
}

fmi2Status model_set(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     const void *value)
{
    Rotor *r = (Rotor *)f->model;
    return values_set(f, &VALUE_TABLE, r->val, r->refused, type, vr, nvr, value);
}

/* RotorStepper.step: advance by dt with the inputs held, ROSCO at its samples */
fmi2Status model_do_step(Frame *f, double t, double dt, fmi2Boolean no_prior_state)
{
    Rotor *r = (Rotor *)f->model;
    const double *val = r->val;
    double v_rel, t_end, eps, saved[4];
    long saved_k;
    char why[1400];
    int bad = values_first_refused(&VALUE_TABLE, r->refused);
    (void)no_prior_state;
    if (!r->ready) {
        return frame_fail(f, "%s", "doStep: Rotor5MW is not initialised (or failed to "
                          "initialise)");
    }
    if (bad >= 0) {
        return frame_fail(f, "doStep: %s holds a refused value: set a valid one",
                          VAR_NAME[bad]);
    }
    if (dt > ROTOR_MAX_STEP) {
        return frame_fail(f, "doStep: communication step size = %g s is not allowed: expected "
                          "> 0 and at most %g s", dt, ROTOR_MAX_STEP);
    }
    v_rel = val[VR_WIND_SPEED] - val[VR_HUB_VELOCITY];
    r->acc = (val[VR_HUB_VELOCITY] - r->v_prev) / dt;
    r->v_prev = val[VR_HUB_VELOCITY];
    if (r->state != OPERATING) { /* no load on the feathered rotor: constant speed */
        r->azimuth = py_mod(r->azimuth + dt * r->omega, 2.0 * M_PI);
        outputs(r);
        return fmi2OK;
    }
    saved[0] = r->omega;
    saved[1] = r->pitch;
    saved[2] = r->q_gen;
    saved[3] = r->azimuth;
    saved_k = r->k;
    t_end = t + dt;
    eps = 1e-9 * (1.0 > fabs(t_end) ? 1.0 : fabs(t_end));
    while (t < t_end - eps) {
        double t_sample = r->t0 + (double)r->k * r->dt, t_next;
        if (t >= t_sample - eps) {
            if (control(f, r, 1, why, sizeof why) != 0) {
                capture_end(f, r->ctl);
                r->omega = saved[0];
                r->pitch = saved[1];
                r->q_gen = saved[2];
                r->azimuth = saved[3];
                r->k = saved_k;
                return frame_fail(f, "doStep: %s (t = %g s); step rejected", why, t);
            }
            t_sample = r->t0 + (double)r->k * r->dt;
        }
        t_next = t_sample < t_end ? t_sample : t_end;
        integrate(r, t_next - t, v_rel);
        t = t_next;
    }
    capture_end(f, r->ctl); /* the host's output back, ROSCO's text logged */
    if (!isfinite(r->omega)) {
        r->omega = saved[0];
        r->pitch = saved[1];
        r->q_gen = saved[2];
        r->azimuth = saved[3];
        r->k = saved_k;
        return frame_fail(f, "doStep: the rotor speed became non-finite at t = %g s; step "
                          "rejected", t_end - dt);
    }
    outputs(r);
    return fmi2OK;
}

/* ------------------------------------------------------------------ FMU states */
/* ROSCO's state is in its library's SAVE variables, out of reach: no FMU states (the frame
 * refuses them, canGetAndSetFMUstate = false). */
fmi2Status model_get_state(Frame *f, void **data)
{
    (void)data;
    return frame_fail(f, "%s", "fmi2GetFMUstate: ROSCO's controller state cannot be saved");
}

fmi2Status model_set_state(Frame *f, void *data, int phase, double time)
{
    (void)data; (void)phase; (void)time;
    return frame_fail(f, "%s", "fmi2SetFMUstate: ROSCO's controller state cannot be restored");
}

void model_free_state(Frame *f, void *data)
{
    (void)f;
    free(data);
}

fmi2Status model_state_size(Frame *f, void *data, int phase, size_t *size)
{
    (void)data; (void)phase; (void)size;
    return frame_fail(f, "%s", "fmi2SerializedFMUstateSize: no FMU states");
}

fmi2Status model_serialize(Frame *f, void *data, int phase, unsigned char *out, size_t size)
{
    (void)data; (void)phase; (void)out; (void)size;
    return frame_fail(f, "%s", "fmi2SerializeFMUstate: no FMU states");
}

fmi2Status model_deserialize(Frame *f, const unsigned char *in, size_t size, int phase,
                             double time, void **data)
{
    (void)in; (void)size; (void)phase; (void)time; (void)data;
    return frame_fail(f, "%s", "fmi2DeSerializeFMUstate: no FMU states");
}
