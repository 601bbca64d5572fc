/*
 * ROSCO's controller for the native Rotor5MW FMU: one private copy of its library per
 * instance (ROSCO keeps its state in Fortran SAVE variables), its DISCON.IN written for the
 * instance's parameters, and its standard output captured and logged through the FMI logger
 * (rotor_model.c says why, the section "ROSCO's standard output" how). The operating system's
 * part (loading, temporary files, the process-wide lock of the redirection) is written for
 * Linux and Windows.
 */
#ifdef __linux__
#define _GNU_SOURCE /* dlinfo, dl_iterate_phdr; with POSIX 2008's mkdtemp, dup, setenv */
#else
#define _POSIX_C_SOURCE 200809L /* mkdtemp, dup, fileno, setenv, ftruncate */
#endif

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
#if defined(__linux__) && defined(__x86_64__)
#include <elf.h>
#include <link.h>
#include <sys/mman.h>
#define HOOK_WRITE 1
#else
#define HOOK_WRITE 0
#endif

#include "frame.h"
#include "values.h"
#include "rotor_model.h"
#include "rosco_controller.h"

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

/* ------------------------------------------------------------------ ROSCO's standard output */
#define TEXT_LIMIT (1 << 20) /* bytes kept per FMI call; the rest is dropped and said */
#if HOOK_WRITE
/* ROSCO prints through its Fortran runtime, which writes unit 6 with write(2) on descriptor
 * 1. Redirecting descriptor 1 around every DISCON call costs seven system calls a step and a
 * process-wide lock; instead the runtime's import of write (its GOT slot) is pointed at
 * runtime_write: descriptor 1's bytes written on a thread inside a DISCON call go to that
 * call's instance, every other write (other descriptors, other threads, other code using the
 * runtime) to libc. The runtime is the libgfortran ROSCO's copy is bound to: this binary's
 * from resources/rosco/runtime, or one loaded before it under the same soname (scipy's wheel
 * ships the same build); it is pinned in the process first, so that it outlives the hook. The
 * slot is set only where it holds libc's write (nobody else's hook) and put back when this
 * binary is unloaded. Where it cannot be set (another binary's hook there, an unexpected
 * layout), each call has descriptor 1 redirected, as on Windows. */
typedef ssize_t WriteFunction(int fd, const void *buf, size_t n);

static __thread Discon *writing_for = NULL; /* the instance in a DISCON call on this thread */

static ssize_t runtime_write(int fd, const void *buf, size_t n)
{
    Discon *c = writing_for;
    if (fd != 1 || c == NULL) {
        return write(fd, buf, n);
    }
    if (n >= TEXT_LIMIT - c->text_len) {
        c->text_dropped = 1;
        return (ssize_t)n;
    }
    if (c->text_len + n + 1 > c->text_cap) {
        size_t cap = c->text_cap ? c->text_cap : 4096;
        char *grown;
        while (cap < c->text_len + n + 1) {
            cap *= 2;
        }
        if ((grown = (char *)realloc(c->text, cap)) == NULL) {
            c->text_dropped = 1;
            return (ssize_t)n;
        }
        c->text = grown;
        c->text_cap = cap;
    }
    memcpy(c->text + c->text_len, buf, n);
    c->text_len += n;
    c->text[c->text_len] = '\0';
    return (ssize_t)n; /* all written, as descriptor 1 would have taken it */
}

/* The bounds of the segment made read-only after relocation (PT_GNU_RELRO) of the object
 * loaded at `base`. */
typedef struct {
    ElfW(Addr) base, start, end;
} Relro;

/* The hooked runtime: its slots pointed at runtime_write (n = 0: none hooked). */
static struct {
    void **slot[4];
    int n;
    Relro relro;
    struct link_map *runtime;
} hook;

static int find_relro(struct dl_phdr_info *info, size_t size, void *data)
{
    Relro *r = (Relro *)data;
    int i;
    (void)size;
    if (info->dlpi_addr != r->base) {
        return 0;
    }
    for (i = 0; i < info->dlpi_phnum; i++) {
        if (info->dlpi_phdr[i].p_type == PT_GNU_RELRO) {
            r->start = info->dlpi_addr + info->dlpi_phdr[i].p_vaddr;
            r->end = r->start + info->dlpi_phdr[i].p_memsz;
        }
    }
    return 1;
}

/* Store `value` in the slot, through mprotect where the slot is in RELRO; 0, or -1. */
static int set_slot(void **slot, void *value, const Relro *relro)
{
    long page = sysconf(_SC_PAGESIZE);
    ElfW(Addr) at = (ElfW(Addr))slot;
    void *first = (void *)(at & ~(ElfW(Addr))(page - 1));
    int ro = at >= relro->start && at < relro->end;
    if (ro && mprotect(first, (size_t)page, PROT_READ | PROT_WRITE) != 0) {
        return -1;
    }
    *slot = value;
    if (ro) {
        mprotect(first, (size_t)page, PROT_READ);
    }
    return 0;
}

/* The GOT slots of the library's imports of `name` (its jump slots and data references),
 * at most max into slots; their number. */
static int import_slots(const struct link_map *map, const char *name, void ***slots, int max)
{
    const ElfW(Dyn) *d;
    const ElfW(Sym) *symtab = NULL;
    const char *strtab = NULL;
    const ElfW(Rela) *tables[2] = {NULL, NULL};
    size_t sizes[2] = {0, 0}, i;
    int n = 0, t;
    for (d = map->l_ld; d->d_tag != DT_NULL; d++) { /* glibc relocates these to addresses */
        switch (d->d_tag) {
        case DT_SYMTAB: symtab = (const ElfW(Sym) *)d->d_un.d_ptr; break;
        case DT_STRTAB: strtab = (const char *)d->d_un.d_ptr; break;
        case DT_JMPREL: tables[0] = (const ElfW(Rela) *)d->d_un.d_ptr; break;
        case DT_PLTRELSZ: sizes[0] = d->d_un.d_val; break;
        case DT_RELA: tables[1] = (const ElfW(Rela) *)d->d_un.d_ptr; break;
        case DT_RELASZ: sizes[1] = d->d_un.d_val; break;
        default: break;
        }
    }
    if (symtab == NULL || strtab == NULL) {
        return 0;
    }
    for (t = 0; t < 2; t++) {
        for (i = 0; tables[t] != NULL && i < sizes[t] / sizeof(ElfW(Rela)); i++) {
            const ElfW(Rela) *r = tables[t] + i;
            unsigned type = (unsigned)ELF64_R_TYPE(r->r_info);
            size_t k = ELF64_R_SYM(r->r_info);
            if ((type == R_X86_64_JUMP_SLOT || type == R_X86_64_GLOB_DAT) && k != 0 &&
                strcmp(strtab + symtab[k].st_name, name) == 0 && n < max) {
                slots[n++] = (void **)(map->l_addr + r->r_offset);
            }
        }
    }
    return n;
}

/* Point the library's imports of write at runtime_write; the number of slots set (0 when it
 * imports no write, or any slot holds something other than libc's write). */
static int hook_write(struct link_map *map)
{
    void **found[4];
    int n = import_slots(map, "write", found, 4), i;
    Relro relro;
    void *ours, *libc_write = (void *)write; /* in this binary's GOT: libc's own address */
    WriteFunction *f = runtime_write;
    memcpy(&ours, &f, sizeof ours); /* function to object pointer */
    for (i = 0; i < n; i++) {
        if (*found[i] != libc_write) {
            return 0; /* someone else's hook: leave it */
        }
    }
    relro.base = map->l_addr;
    relro.start = relro.end = 0;
    dl_iterate_phdr(find_relro, &relro);
    for (i = 0; i < n; i++) {
        if (set_slot(found[i], ours, &relro) != 0) {
            while (--i >= 0) {
                set_slot(found[i], libc_write, &relro);
            }
            return 0;
        }
    }
    memcpy(hook.slot, found, sizeof found);
    hook.relro = relro;
    hook.runtime = map;
    hook.n = n;
    return n;
}

/* This binary unloaded, the runtime (kept loaded) writes through libc again. */
__attribute__((destructor)) static void unhook_write(void)
{
    int i;
    for (i = 0; i < hook.n; i++) {
        set_slot(hook.slot[i], (void *)write, &hook.relro);
    }
    hook.n = 0;
}

/* 1 if the loaded copy of ROSCO writes through runtime_write: the runtime its calls are
 * bound to (read from its own GOT: this binary's from resources/rosco/runtime, or one of the
 * same soname already in the process's global scope) hooked if none is yet, after pinning it
 * in the process (RTLD_NODELETE) so that it outlives the hook. */
static int hook_runtime_of(Library copy)
{
    struct link_map *own = NULL, *map = NULL;
    void **slot[1];
    Dl_info info;
    int hooked;
    if (dlinfo(copy, RTLD_DI_LINKMAP, &own) != 0 || own == NULL ||
        import_slots(own, "_gfortran_st_write", slot, 1) != 1 ||
        dladdr1(*slot[0], &info, (void **)&map, RTLD_DL_LINKMAP) == 0 || map == NULL) {
        return 0;
    }
    pthread_mutex_lock(&output_mutex);
    if (hook.n == 0 && map->l_name != NULL && map->l_name[0] != '\0' &&
        dlopen(map->l_name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE) != NULL) {
        hook_write(map);
    }
    hooked = hook.n > 0 && map == hook.runtime;
    pthread_mutex_unlock(&output_mutex);
    return hooked;
}
#endif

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

int discon_inputs_present(const Discon *c)
{
    char path[PATH_LEN];
    FILE *in;
    int present = c->dir[0] != '\0' && (in = fopen(c->infile, "rb")) != NULL;
    if (present) {
        fclose(in);
        present = join(path, c->dir, PERF_NAME) == 0 && (in = fopen(path, "rb")) != NULL;
        if (present) {
            fclose(in);
        }
    }
    return present;
}

/* Remove ROSCO's inputs once read and, at the end (`last`), the folder with what must stay
 * on disk while the library is loaded (Windows: the library's copy and the capture file). */
void remove_inputs(Discon *c, int last)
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

/* ROSCO's text (NUL-ended, taken apart in place) as messages. */
static void log_text(Frame *f, char *text)
{
    char *line, info[4096];
    size_t used = 0;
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

/* What ROSCO wrote into the capture since the last call, logged; the capture emptied. */
static void log_output(Frame *f, Discon *c)
{
    int fd = fd_fileno(c->out);
    long size;
    char *text;
    if (c->text_len > 0 || c->text_dropped) { /* from runtime_write */
        if (c->text_len > 0) {
            log_text(f, c->text);
        }
        if (c->text_dropped) {
            frame_log(f, fmi2Warning, "ROSCO wrote more than %d bytes in one call: the rest "
                      "was dropped", TEXT_LIMIT);
        }
        c->text_len = 0;
        c->text_dropped = 0;
        return;
    }
    if (!c->redirected) {
        return;
    }
    if ((size = (long)fd_seek(fd, 0, SEEK_END)) <= 0) {
        return;
    }
    text = (char *)calloc((size_t)size + 1, 1);
    if (text != NULL && fd_seek(fd, 0, SEEK_SET) == 0 &&
        (long)fd_read(fd, text, (unsigned)size) == size) {
        log_text(f, text);
    }
    free(text);
    fd_seek(fd, 0, SEEK_SET);
    if (fd_truncate(fd) != 0) {
        frame_log(f, fmi2Warning, "%s", "ROSCO's output capture could not be emptied");
    }
}

/* ROSCO's standard output captured for the DISCON calls of one FMI call (a doStep makes one
 * per controller sample): from the hooked runtime's writes, or with descriptor 1 sent to the
 * capture file, when nothing may be logged before capture_end, which puts the host's output
 * back. Either way one DISCON call at a time in this binary: ROSCO picks its free Fortran
 * unit numbers from the shared runtime. Without a capture file (no descriptor left), ROSCO
 * writes where the host does. */
static void capture_begin(Discon *c)
{
    if (c->captured) {
        return;
    }
    c->captured = 1;
#if HOOK_WRITE
    if (c->hooked) {
        pthread_mutex_lock(&output_mutex);
        writing_for = c;
        return;
    }
#endif
    c->redirected = 1;
    output_lock(c->lock_fd);
    fflush(stdout);
    c->saved_stdout = fd_dup(1);
    if (c->saved_stdout >= 0 && fd_dup2(fd_fileno(c->out), 1) < 0) {
        fd_close(c->saved_stdout);
        c->saved_stdout = -1;
    }
}

void capture_end(Frame *f, Discon *c)
{
    if (c == NULL || !c->captured) {
        return;
    }
    c->captured = 0;
    if (c->redirected) {
        if (c->saved_stdout >= 0) {
            fflush(stdout);
            fd_dup2(c->saved_stdout, 1);
            fd_close(c->saved_stdout);
        }
        output_unlock(c->lock_fd);
    }
#if HOOK_WRITE
    else {
        writing_for = NULL;
        pthread_mutex_unlock(&output_mutex);
    }
#endif
    log_output(f, c);
    c->redirected = 0;
}

/* One DISCON call, inside a capture. */
void discon_call(Discon *c)
{
    capture_begin(c);
    c->discon(c->swap, &c->fail, c->infile, c->outname, c->msg);
}

void discon_close(Frame *f, Discon *c)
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
    free(c->text);
    if (c->lock_fd >= 0) {
        fd_close(c->lock_fd);
    }
    remove_inputs(c, 1);
    free(c);
}

/* A private controller for the parameters in val; NULL with why. */
Discon *discon_open(const Frame *f, const double *val, char *why, size_t len)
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
#if HOOK_WRITE
        c->hooked = hook_runtime_of(c->handle);
#endif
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
