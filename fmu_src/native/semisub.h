/*
 * What the native Semisub FMU's modules share: the sizes of its state, the sea, the
 * instance's state and its model, and the functions one module gives another (one module
 * per physics: semisub_hydro.c, semisub_waves.c, semisub_drag.c, semisub_mooring.c; the
 * time integration in semisub_dynamics.c; the model's build, outputs and the contract with
 * the frame in semisub_model.c).
 */
#ifndef FLOATDAMP_SEMISUB_H
#define FLOATDAMP_SEMISUB_H

#include <stddef.h>
#include <stdint.h>

#include "frame.h"
#include "kernels.h"
#include "model.h"
#include "moordyn_runtime.h"

#define N EOM_N_DOF
#define NS (2 * EOM_N_DOF)
#define NR HYD_NR                /* radiation memory order (0: the data has no Cummins fit) */
#define NRX (NR > 0 ? NR : 1)    /* array size for the memory */
#define NY (NS + NR)             /* full state (q, q', xr) */
#define NU 3
#define NAUG (NY + NU)
#define N_CACHE 4
#define MAX_SUBSTEPS 100000
#ifndef MAX_STEP /* floatdamp.engine.schedule.MAX_STEP, s: harness/fmus/native.py writes it to model.h */
#error "model.h must define MAX_STEP"
#endif
#define MD_NDOF (3 * MD_NLINES)

#ifndef M_PI /* not in strict C99's math.h */
#define M_PI 3.14159265358979323846
#endif


typedef struct {
    double dt;
    double Ad[NY * NY];
    double Bd[NY * NU];
} Discretisation;

/* The sea state of the wave parameters (floatdamp.hydrodynamics.waves.Sea with its
 * WaveExcitation and WaveKinematics), derived from the values and owned by the instance:
 * nothing of it is saved in an FMU state, it is rebuilt (or kept, when its parameters are
 * unchanged) on restore. */
#define NWC WAVE_N_COMPONENTS
#define SEA_KEYS 7 /* wave_model, wave_height, wave_period, wave_gamma, wave_seed, zG, drag */

typedef struct {
    int built;                     /* key holds the parameters of the arrays below */
    double key[SEA_KEYS];
    int n;                         /* components; 0 in still water */
    double d_omega;                /* JONSWAP bin width (rad/s), 0 otherwise */
    double omega[NWC], amp[NWC], phase[NWC], k[NWC];
    double Fr[NWC][3], Fi[NWC][3]; /* complex load per component about the CG (N, N, N m) */
    double cos_phase[NWC], sin_phase[NWC];
    /* e^{i omega_j t} at the last time asked for (sea_rotation): the wave load, the elevation
     * and the drag's water velocity at one time share its sines and cosines. A cache, not
     * saved in an FMU state; sea_build empties it. */
    int have_rotation;
    double rotation_t, rotation_c[NWC], rotation_s[NWC];
    /* the wave load and the elevation at the last time each was asked for: a step's outputs
     * and the inputs a host sets before the next step ask for the same time (a cache like
     * the rotation's) */
    int have_load, have_elevation;
    double load_t, load[3], elevation_t, elevation;
    int n_kin;                     /* distinct still-water drag points (x, min(z, 0)) */
    int kin_of[DRAG_NP];           /* drag point -> its row in kin */
    double *kin;                   /* n_kin rows of 4 n: Re U, Im U, Re W, Im W */
    size_t kin_cap;                /* doubles allocated in kin */
} Sea;

/* The primary state: everything an FMU state saves (with MoorDyn's words, see Snapshot, and
 * the frame's phase and time). The model is derived from it. */
typedef struct {
    double val[N_VARS];            /* every variable, outputs included */
    double y[NY];                  /* full state (q, q', xr): radiation memory last */
    double held[3];                /* drag + mooring load held over the last step (N, N, N m) */
    double h;                      /* next trial sub-step of the nonlinear integrator (s) */
    unsigned char refused[N_VARS]; /* 1: the last value set for this variable was refused */
} Core;

typedef struct {
    Core k;
    /* derived by build_model from k.val */
    int nonlinear;                 /* asked for, or needed by drag / MoorDyn */
    int memory;                    /* Cummins radiation: the memory states are live */
    int drag;                      /* Morison drag held per step */
    int moordyn;                   /* mooring_model = 2 */
    int catenary;                  /* mooring_model = 3 */
    double cat_static[3];          /* the catenary's load about the CG at rest */
    /* the catenary at the last pose it was solved for (catenary_total; cleared by
     * build_model): a step's start, its outputs and the inputs set before the next step all
     * ask for the same pose */
    int cat_have;
    double cat_q[3], cat_load[3], cat_tension[MD_NLINES];
    double zG;                     /* CG height (m) */
    double p[EOM_N_PARAM];
    double Ah[9], Bh[9], Kh[9];
    double Br[NRX * 3];            /* memory input about the CG: Br T */
    double Cr[3 * NRX];            /* memory output about the CG: T^T Cr */
    double drag_dz;                /* strip table built for DRAG_ZG: shift by DRAG_ZG - zG */
    double md_off[MD_NLINES][3];   /* fairlead offsets from the CG in the body frame (m) */
    int n_act;
    int act[N];
    int nx;                        /* linear state size: 2 n_act (+ NR with the memory) */
    double Alin[NY * NY];          /* linear state space over the active coordinates */
    double Blin[NY * NU];
    int n_cache;
    int next_cache;
    Discretisation cache[N_CACHE];
    Sea *sea;                      /* the instance's sea (NULL: still water) */
    double md_tension[MD_NLINES];  /* MoorDyn: each line's force on its fairlead (N) at the
                                    * state's time, from its last step (or build); restored
                                    * from the saved outputs (MoorDynMooring.tensions) */
} State;

/* The model's part of an FMU state (the frame keeps its phase and time). md: MoorDyn's
 * serialised lines (MD_STATE_WORDS words) when the state is stepping with mooring_model = 2,
 * else NULL. */
typedef struct {
    Core k;
    uint64_t *md;
} Snapshot;

/* MoorDyn of one instance: the library and system, and the static load at rest of the
 * CG height it was computed for (with the state at rest, MoorDynMooring._state0). */
typedef struct {
    FdMoorDyn *rt;
    int have_static;
    double static_zG;
    double static_load[3];
    uint64_t *state0;
    double static_tension[MD_NLINES]; /* the fairlead tensions of state0 (N) */
    uint64_t *undo; /* the lines at the start of a doStep of several wave sub-steps */
    int broken; /* a failed step could not be undone: refuse steps until restored */
} Mooring;

/* The model's data of one instance (Frame.model). */
typedef struct {
    Frame *frame;
    Mooring md;
    Sea *sea; /* the sea of the last initialisation or restore */
    State s;
} Component;






/* semisub_hydro.c */
void hydro_coefficients(State *s, double omega, double zG, int mooring);
void radiation_memory(State *s, double zG);
void memory_load(const State *s, const double *y, double *mem);
void memory_rate(const State *s, const double *y, double *dxr);

/* semisub_waves.c */
int sea_matches(const Sea *sea, const Core *k);
int sea_build(Sea *sea, const State *s, char *why, size_t len);
void sea_rotation(Sea *sea, double t, const double **c, const double **s);
void wave_load(Sea *sea, double t, double *F);
double wave_elevation(Sea *sea, double t);
long wave_substeps(const Sea *sea, double dt);
void water_velocity(const Sea *sea, int r, const double *pc, const double *ps,
                    double *uw);
void sea_free(Sea *sea);

/* semisub_drag.c */
void drag_load(const State *s, const double *q, const double *qd, double t, double *F);

/* semisub_mooring.c */
int catenary_total(State *s, const double *q, double t, double *out,
                   double *tension, char *why, size_t len);
int catenary_load(State *s, double t, double *mo, char *why, size_t len);
int catenary_start(State *s, char *why, size_t len);
int md_validate(const uint64_t *words, char *why, size_t len);
int md_static(Component *c, const State *s, char *why, size_t len);
int md_start(Component *c, const State *s, double *tension, char *why, size_t len);
int md_step(Component *c, const State *s, double t, double dt, double *mo,
            double *tension, char *why, size_t len);
void undo_mooring(Component *c, int moved, long n_sub);

/* semisub_dynamics.c */
double hub_lever(const State *s);
void platform_load(const State *s, double theta1, double *u);
int linear_state_space(const State *s, double *A, double *B);
void linear_from_full(const State *s, const double *y, double *x);
void full_from_linear(const State *s, const double *x, double *y);
int accelerations(const State *s, const double *y, const double *u, double *qdd);
int steady_wave_state(const State *s, const Sea *sea, double t, double *y);
int linear_advance(State *s, double t, double dt, long n_sub, double *wl);
int nonlinear_advance(Component *c, double t, double dt, long n_sub, int *moved, char *why,
                      size_t len);

/* semisub_model.c */
int build_model(State *s, char *why, size_t len);
int compute_outputs(State *s, double time, const double *wave, double *out);
const char *bad_output(const double *out);
void commit_outputs(State *s, const double *out);
int prepare_stepping(State *s, Sea *sea, double time, char *why, size_t len);

/* semisub_values.c */
const char *check_value(int vr, double v, char *buf, size_t len);
fmi2Status set_value(Frame *f, fmi2ValueReference vr, double v);
int first_refused(const State *s);
void set_defaults(State *s);
#endif
