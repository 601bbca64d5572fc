/*
 * MoorDyn's C library at run time, for the native Semisub FMUs (floatdamp).
 *
 * The FMU links against libc and libm only. When a model uses MoorDyn (mooring_model = 2)
 * this module loads the MoorDyn library shipped next to the FMU binary
 * (binaries/linux64/, found with dladdr on a function of the FMU), reads the MoorDyn input
 * from the FMU's resources (fmuResourceLocation, else the resources folder beside
 * binaries/) and drives one MoorDyn system:
 *
 *   - creation and initialisation in a private temporary directory (TMPDIR or /tmp) that
 *     exists only during those calls: MoorDyn reads its input file in MoorDyn_Create and
 *     opens its header-only .out file next to it in MoorDyn_Init; the directory is removed
 *     right after (the open .out lives on unlinked), so nothing is left on disk even by a
 *     host that exits without fmi2FreeInstance;
 *   - MoorDyn's messages kept off the host's console: MoorDyn prints its banner to C++
 *     cout in MoorDyn_Create, before its verbosity can be set, so for that call alone
 *     (milliseconds: it reads a few kB) file descriptors 1 and 2 go to an anonymous
 *     temporary file, in sections serialised across the whole process (every FMU binary
 *     and the Python core take one flock), so the host's descriptors are always restored;
 *     afterwards MoorDyn's console verbosity is off and Init's warnings go to MoorDyn's
 *     log file in the private directory. The text is kept for the FMU's logger
 *     (fdmd_messages) and goes into error messages;
 *   - steps on MoorDyn's own grid: a step within FDMD_GRID_TOL of k internal steps dtM is
 *     handed to MoorDyn as exactly k of them (fdmd_grid_step), so that a host's 0.01 s one
 *     rounding unit off gives the same answer as 0.01 s;
 *   - atomic steps: fdmd_step either succeeds or leaves the lines as they were, and
 *     fdmd_undo takes back the last successful step (when the platform's own step fails
 *     after the lines moved). MoorDyn can only save its state by serialising it (0.3 ms,
 *     about five MoorDyn steps), so the module keeps a checkpoint every FDMD_LOG steps and a log
 *     of the coupling inputs since; undoing restores the checkpoint and replays the log
 *     (MoorDyn is deterministic: the replay reproduces the states bit for bit);
 *   - after every step the forces and every line node are checked finite and inside
 *     generous bounds: MoorDyn 2.7 serialises a real with pack754(), which loops forever
 *     on an infinite value, so a state is never kept unless it is finite;
 *   - serialised states (uint64 words, MoorDyn's own format) and their validation against
 *     a layout known at build time (which words are counts, which are reals).
 *
 * No global mutable state: everything lives in one FdMoorDyn per FMU instance.
 *
 * Windows (_WIN32, the win64 binary cross-built with mingw-w64): there is no MoorDyn DLL,
 * so fdmd_open fails with FDMD_UNAVAILABLE (the FMU refuses mooring_model = 2 at
 * initialisation with that message) and the other entries see no system; fdmd_validate
 * works everywhere.
 */
#ifndef FLOATDAMP_MOORDYN_RUNTIME_H
#define FLOATDAMP_MOORDYN_RUNTIME_H

#include <stddef.h>
#include <stdint.h>

#if defined(__GNUC__) && !defined(_WIN32) /* a DLL exports only its dllexport symbols */
#define FDMD_HIDDEN __attribute__((visibility("hidden")))
#else
#define FDMD_HIDDEN
#endif

/* Steps between two checkpoints (the undo replays at most this many MoorDyn steps). */
#define FDMD_LOG 128
/* Relative distance of a step from k MoorDyn internal steps within which it is taken as
 * exactly k of them (floatdamp.hydrodynamics.mooring.MOORDYN_GRID_TOL, checked at build). */
#define FDMD_GRID_TOL 1e-9
/* Largest number of coupled degrees of freedom supported (three coupled points = 9). */
#define FDMD_MAX_DOF 18

/* Why the win64 binary refuses mooring_model = 2 (the whole message). */
#define FDMD_UNAVAILABLE                                                                       \
    "MoorDyn (mooring_model = 2) is not available in the win64 binary: no MoorDyn library "    \
    "is built for Windows; use mooring_model = 1 (linear) or 3 (quasi-static catenary), or "   \
    "the linux64 binary"

typedef struct FdMoorDyn FdMoorDyn;

typedef struct {
    const char *lib_file;      /* file name of the MoorDyn library next to the FMU binary */
    const char *input_file;    /* file name of the MoorDyn input in the FMU's resources */
    const char *resource_dir;  /* the FMU's resources directory, or NULL (then the one next
                                * to binaries/, found from the binary's own path) */
    unsigned int n_dof;        /* coupled DOFs the input must have (3 per coupled point) */
    size_t state_words;        /* uint64 words of one serialised MoorDyn state */
    double node_max_distance;  /* a line node farther than this from the origin (m) ... */
    double node_max_speed;     /* ... or faster than this (m/s) makes a step fail */
} FdMoorDynConfig;

/* Load the library and prepare the private directory; NULL with the reason in why. */
FDMD_HIDDEN FdMoorDyn *fdmd_open(const FdMoorDynConfig *cfg, char *why, size_t len);
/* Close the system, unload the library, remove the private directory (NULL is fine). */
FDMD_HIDDEN void fdmd_close(FdMoorDyn *m);
/* A new system, initialised with the coupled points at x (velocities xd); the previous
 * one is closed only once the new one works. f receives the forces at the points (n_dof).
 * 0, or -1 with why (the previous system, if any, is kept). */
FDMD_HIDDEN int fdmd_build(FdMoorDyn *m, const double *x, const double *xd, double *f,
                           char *why, size_t len);
/* What MoorDyn printed while the current system was built (its banner, Init's warnings),
 * on one line, for the FMU's logger ("" before the first build). */
FDMD_HIDDEN const char *fdmd_messages(const FdMoorDyn *m);
/* The step fdmd_step hands MoorDyn for a step dt (see FDMD_GRID_TOL). */
FDMD_HIDDEN double fdmd_grid_step(FdMoorDyn *m, double dt);
/* 1 if a system exists. */
FDMD_HIDDEN int fdmd_ready(const FdMoorDyn *m);
/* Changes whenever the system is replaced or closed (its state then is not the old one). */
FDMD_HIDDEN unsigned long fdmd_generation(const FdMoorDyn *m);
/* Advance over [t, t + dt], the coupled points moving from x with velocity xd; forces at
 * t + dt into f. 0, or -1 with why and the lines unchanged. */
FDMD_HIDDEN int fdmd_step(FdMoorDyn *m, const double *x, const double *xd, double t,
                          double dt, double *f, char *why, size_t len);
/* Take back the last successful fdmd_step (once). 0, or -1 if it could not be restored
 * (then fdmd_ready is 0 until the next fdmd_build). */
FDMD_HIDDEN int fdmd_undo(FdMoorDyn *m);
/* The current state as state_words words. 0 or -1 with why. */
FDMD_HIDDEN int fdmd_save(FdMoorDyn *m, uint64_t *out, char *why, size_t len);
/* Make a state validated by fdmd_validate the current one. 0 or -1 with why. */
FDMD_HIDDEN int fdmd_load(FdMoorDyn *m, const uint64_t *in, char *why, size_t len);
/* Check serialised words against the layout: the count words at count_pos must hold
 * count_val, every other word must be a finite real of magnitude <= real_max. */
FDMD_HIDDEN int fdmd_validate(const uint64_t *words, size_t n_words,
                              const unsigned int *count_pos, const uint64_t *count_val,
                              size_t n_counts, double real_max, char *why, size_t len);

#endif
