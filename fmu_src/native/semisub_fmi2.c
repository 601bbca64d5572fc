/*
 * Native FMI 2.0 co-simulation implementation of the Semisub FMUs (floatdamp).
 *
 * The model-specific parts (equations of motion generated from the sympy derivation, the
 * variable table, the hydrodynamic coefficient table, the Cummins radiation fit, the
 * Morison drag strips, the MoorDyn coupling layout and the catenary lines' data) are in
 * "model.h", written by `floatdamp build --native` (harness/native.py) from the Python
 * core, so that no number exists twice. This file holds what every configuration shares:
 *
 *   - the FMI 2.0 co-simulation life cycle and its state machine (FMI 2.0.4, section 4.2.4):
 *     instantiated -> initialisation mode -> stepping -> terminated; calls out of order are
 *     refused with fmi2Error and a message, and the instance stays usable (the FMU does not
 *     enter the standard's "error" state: a refused call changes nothing);
 *   - get/set of Real, Integer and Boolean variables; FMU states (get/set/serialise) that
 *     hold only the primary state (values, pose, radiation memory, held load, time, and
 *     MoorDyn's own serialised line state) and are validated field by field before use;
 *     the derived model is rebuilt from the values on restore;
 *   - the hydrodynamic coefficients at hydro_omega: monotone cubic (PCHIP, as scipy's
 *     PchipInterpolator) interpolation, moved to the CG with the rigid-body transformation
 *     and the buoyancy stiffness' geometric term (see floatdamp/hydrodynamics/hydro.py);
 *   - the platform model of floatdamp/dynamics/model.py (SemisubModel) and the step of
 *     floatdamp/engine/cosim.py (PlatformStepper), in the same order of operations:
 *       radiation_model = 0: constant A(omega), B(omega);
 *       radiation_model = 1 (Cummins): added mass A_inf, no B, memory states xr with
 *         xr' = Ar xr + Br q_p', load -Cr xr (the fitted state space, moved to the CG);
 *       viscous_drag: Morison drag on the OC4 strips (hydrodynamics/drag.py), evaluated
 *         once per communication step on the exact pose and rates at the step start and
 *         held over the step;
 *       mooring_model = 1: the OC4 linearised stiffness; mooring_model = 2: three MoorDyn
 *         lines coupled at the fairleads (hydrodynamics/mooring.py), stepped once per
 *         communication step with the pose and rates at its start, their load at the
 *         step's end (less the static load at rest) held over the step; mooring_model = 3:
 *         the three lines as quasi-static elastic catenaries (mooring.CatenaryMooring,
 *         MAP++'s model, solved in C by Newton's method), their load at the pose at the
 *         step start (less the static load at rest) held over the step;
 *     drag, MoorDyn and the catenary take the nonlinear path;
 *   - the linear model (with the radiation memory when Cummins) advanced exactly (matrix
 *     exponential, Pade 13 with scaling and squaring, zero-order-hold inputs), the
 *     nonlinear model integrated with adaptive Dormand-Prince 5(4) (rtol 1e-10, atol 1e-12
 *     on every state, as floatdamp/mechanics/integrate.py; the Python core takes the exact
 *     zero-order-hold step instead where the mechanics are linear, SemisubModel.
 *     linear_mechanics: the bare platform, 1e-13 apart; at most MAX_SUBSTEPS sub-steps
 *     per communication step, so one doStep has bounded work), each stage solving the
 *     mass-matrix system by Gaussian elimination with partial pivoting.
 *
 * MoorDyn (moordyn_runtime.c): its library is shipped in binaries/linux64/ and loaded at
 * run time only by instances that use it; the FMU binary itself needs libc and libm only.
 * The coupling is only asked of MoorDyn inside a physical domain: each fairlead at most
 * MD_MAX_REACH from its anchor at the start and the end of a step, at most MD_MAX_SPEED
 * fast (outside it the step or the initialisation is refused; see check_mooring_domain).
 *
 * Robustness: every value, output and state is finite whenever a call returns fmi2OK. A
 * value, step or state that would make the model singular or any output non-finite is
 * refused and the instance keeps its previous state (MoorDyn's lines included). Every
 * non-OK status comes with a log message, delivered even with loggingOn = false (fmi2Error
 * and fmi2Discard are not debug output). The FMU never calls exit(); its only global mutable
 * state is the list of live instances (so that a freed instance pointer is refused, not
 * used); it prints nothing (MoorDyn's console is silenced while it is created). No
 * communication step is longer than MAX_STEP (refused at once), so one doStep has bounded
 * work.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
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
#ifndef MAX_STEP /* floatdamp.engine.cosim.MAX_STEP, s: harness/native.py writes it to model.h */
#error "model.h must define MAX_STEP"
#endif
#define MD_NDOF (3 * MD_NLINES)

#ifndef M_PI /* not in strict C99's math.h */
#define M_PI 3.14159265358979323846
#endif

#define TYPE_REAL 0
#define TYPE_INTEGER 1
#define TYPE_BOOLEAN 2

/* Phases of the FMI 2.0 co-simulation state machine. */
#define PHASE_INSTANTIATED 0
#define PHASE_INIT 1
#define PHASE_STEPPING 2 /* the standard's slaveInitialized (stepComplete) */
#define PHASE_TERMINATED 3

/* Log categories (the modelDescription's LogCategories), as bits of Component.categories. */
#define CAT_ERROR 1
#define CAT_DISCARD 2
#define CAT_ALL 3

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
    int n_kin;                     /* distinct still-water drag points (x, min(z, 0)) */
    int kin_of[DRAG_NP];           /* drag point -> its row in kin */
    double *kin;                   /* n_kin rows of 4 n: Re U, Im U, Re W, Im W */
    size_t kin_cap;                /* doubles allocated in kin */
} Sea;

/* The primary state: everything an FMU state saves (with MoorDyn's words, see Snapshot).
 * The model is derived from it. */
typedef struct {
    double val[N_VARS];            /* every variable, outputs included */
    double y[NY];                  /* full state (q, q', xr): radiation memory last */
    double held[3];                /* drag + mooring load held over the last step (N, N, N m) */
    double time;                   /* end of the last successful step, or the start time */
    double h;                      /* next trial sub-step of the nonlinear integrator (s) */
    int phase;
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
    const Sea *sea;                /* the instance's sea (NULL: still water) */
    double md_tension[MD_NLINES];  /* MoorDyn: each line's force on its fairlead (N) at the
                                    * state's time, from its last step (or build); restored
                                    * from the saved outputs (MoorDynMooring.tensions) */
} State;

/* An FMU state handed to the host; only pointers in the owner's list are ever dereferenced.
 * md: MoorDyn's serialised lines (MD_STATE_WORDS words) when the state is stepping with
 * mooring_model = 2, else NULL. */
typedef struct Snapshot {
    struct Snapshot *next;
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

typedef struct {
    fmi2CallbackFunctions cb;
    char instance_name[128];
    char *resource_dir; /* fmuResourceLocation as a local path, or NULL */
    int logging_on;
    int categories; /* enabled categories for optional messages */
    Snapshot *snapshots;
    Mooring md;
    Sea *sea; /* the sea of the last initialisation or restore */
    State s;
} Component;

/* ------------------------------------------------------------------ logging */
/* fmi2Error, fmi2Discard and fmi2Fatal messages are always delivered; others only with
 * logging on and their category enabled. */
static void logmsg(Component *c, fmi2Status status, const char *fmt, ...)
{
    char msg[768];
    va_list ap;
    const char *category = status == fmi2Discard ? "logStatusDiscard" : "logStatusError";
    int always = status == fmi2Error || status == fmi2Fatal || status == fmi2Discard;
    if (c == NULL || c->cb.logger == NULL) {
        return;
    }
    if (!always && !(c->logging_on && (c->categories & CAT_ALL))) {
        return;
    }
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->instance_name, status, category, "%s", msg);
}

static fmi2Status fail(Component *c, const char *fmt, ...)
{
    char msg[768];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    logmsg(c, fmi2Error, "%s", msg);
    return fmi2Error;
}

static int all_finite(const double *x, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        if (!isfinite(x[i])) {
            return 0;
        }
    }
    return 1;
}

/* ------------------------------------------------------------------ small linear algebra */
/* Solve A X = B for X (A n x n, B n x m, both row-major, overwritten). 0 on success. */
static int gauss_solve(int n, double *A, int m, double *B)
{
    int i, j, k, piv;
    for (k = 0; k < n; k++) {
        double best = fabs(A[k * n + k]);
        piv = k;
        for (i = k + 1; i < n; i++) {
            if (fabs(A[i * n + k]) > best) {
                best = fabs(A[i * n + k]);
                piv = i;
            }
        }
        if (best == 0.0 || !isfinite(best)) {
            return -1;
        }
        if (piv != k) {
            for (j = 0; j < n; j++) {
                double t = A[k * n + j];
                A[k * n + j] = A[piv * n + j];
                A[piv * n + j] = t;
            }
            for (j = 0; j < m; j++) {
                double t = B[k * m + j];
                B[k * m + j] = B[piv * m + j];
                B[piv * m + j] = t;
            }
        }
        for (i = k + 1; i < n; i++) {
            double f = A[i * n + k] / A[k * n + k];
            if (f == 0.0) {
                continue;
            }
            for (j = k; j < n; j++) {
                A[i * n + j] -= f * A[k * n + j];
            }
            for (j = 0; j < m; j++) {
                B[i * m + j] -= f * B[k * m + j];
            }
        }
    }
    for (k = n - 1; k >= 0; k--) {
        for (j = 0; j < m; j++) {
            double s = B[k * m + j];
            for (i = k + 1; i < n; i++) {
                s -= A[k * n + i] * B[i * m + j];
            }
            B[k * m + j] = s / A[k * n + k];
        }
    }
    return 0;
}

static void matmul(int n, const double *A, const double *B, double *C)
{
    int i, j, k;
    for (i = 0; i < n; i++) {
        for (j = 0; j < n; j++) {
            double s = 0.0;
            for (k = 0; k < n; k++) {
                s += A[i * n + k] * B[k * n + j];
            }
            C[i * n + j] = s;
        }
    }
}

/* Matrix exponential, Pade(13) with scaling and squaring (Higham 2005). */
static int expm(int n, const double *A, double *E)
{
    static const double b[14] = {64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                                 1187353796428800.0, 129060195264000.0, 10559470521600.0,
                                 670442572800.0, 33522128640.0, 1323241920.0, 40840800.0,
                                 960960.0, 16380.0, 182.0, 1.0};
    /* nine n x n work matrices on the heap (n up to NAUG: too large for small stacks) */
    double *work = (double *)calloc(9 * (size_t)(n * n), sizeof(double));
    double *As, *A2, *A4, *A6, *U, *V, *T, *P, *Q;
    double norm = 0.0;
    int i, j, s = 0, nn = n * n, rc = 0;
    if (work == NULL) {
        return -1;
    }
    As = work; A2 = As + nn; A4 = A2 + nn; A6 = A4 + nn; U = A6 + nn;
    V = U + nn; T = V + nn; P = T + nn; Q = P + nn;
    for (j = 0; j < n; j++) {
        double col = 0.0;
        for (i = 0; i < n; i++) {
            col += fabs(A[i * n + j]);
        }
        if (col > norm) {
            norm = col;
        }
    }
    if (!isfinite(norm)) {
        free(work);
        return -1;
    }
    if (norm > 5.371920351148152) {
        s = (int)ceil(log2(norm / 5.371920351148152));
    }
    for (i = 0; i < nn; i++) {
        As[i] = A[i] / ldexp(1.0, s);
    }
    matmul(n, As, As, A2);
    matmul(n, A2, A2, A4);
    matmul(n, A4, A2, A6);
    for (i = 0; i < nn; i++) {
        T[i] = b[13] * A6[i] + b[11] * A4[i] + b[9] * A2[i];
    }
    matmul(n, A6, T, U);
    for (i = 0; i < nn; i++) {
        U[i] += b[7] * A6[i] + b[5] * A4[i] + b[3] * A2[i];
    }
    for (i = 0; i < n; i++) {
        U[i * n + i] += b[1];
    }
    matmul(n, As, U, T); /* U = A (...) */
    memcpy(U, T, sizeof(double) * (size_t)nn);
    for (i = 0; i < nn; i++) {
        T[i] = b[12] * A6[i] + b[10] * A4[i] + b[8] * A2[i];
    }
    matmul(n, A6, T, V);
    for (i = 0; i < nn; i++) {
        V[i] += b[6] * A6[i] + b[4] * A4[i] + b[2] * A2[i];
    }
    for (i = 0; i < n; i++) {
        V[i * n + i] += b[0];
    }
    for (i = 0; i < nn; i++) {
        P[i] = V[i] + U[i];
        Q[i] = V[i] - U[i];
    }
    if (gauss_solve(n, Q, n, P) != 0) { /* P = (V - U)^-1 (V + U) */
        rc = -1;
    } else {
        for (i = 0; i < s; i++) {
            matmul(n, P, P, T);
            memcpy(P, T, sizeof(double) * (size_t)nn);
        }
        memcpy(E, P, sizeof(double) * (size_t)nn);
    }
    free(work);
    return rc;
}

/* ------------------------------------------------------------------ hydrodynamics */
static int sign(double v)
{
    return (v > 0.0) - (v < 0.0);
}

static double pchip_slope(double h0, double h1, double m0, double m1)
{
    /* three-point end slope, shape preserving (scipy's PchipInterpolator._edge_case) */
    double d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
    if (sign(d) != sign(m0)) {
        return 0.0;
    }
    if (sign(m0) != sign(m1) && fabs(d) > 3.0 * fabs(m0)) {
        return 3.0 * m0;
    }
    return d;
}

static double pchip_derivative(const double *x, const double *y, int nw, int k)
{
    double h0, h1, m0, m1, w1, w2;
    if (nw == 2) {
        return (y[1] - y[0]) / (x[1] - x[0]);
    }
    if (k == 0) {
        h0 = x[1] - x[0];
        h1 = x[2] - x[1];
        return pchip_slope(h0, h1, (y[1] - y[0]) / h0, (y[2] - y[1]) / h1);
    }
    if (k == nw - 1) {
        h0 = x[nw - 1] - x[nw - 2];
        h1 = x[nw - 2] - x[nw - 3];
        return pchip_slope(h0, h1, (y[nw - 1] - y[nw - 2]) / h0, (y[nw - 2] - y[nw - 3]) / h1);
    }
    h0 = x[k] - x[k - 1];
    h1 = x[k + 1] - x[k];
    m0 = (y[k] - y[k - 1]) / h0;
    m1 = (y[k + 1] - y[k]) / h1;
    if (sign(m0) != sign(m1) || m0 == 0.0 || m1 == 0.0) {
        return 0.0;
    }
    w1 = 2.0 * h1 + h0;
    w2 = h1 + 2.0 * h0;
    return (w1 + w2) / (w1 / m0 + w2 / m1);
}

/* PCHIP value at w of column e of a table stored [omega][9]. */
static double pchip(const double (*table)[9], int e, double w)
{
    double x[HYD_NW], y[HYD_NW];
    int i, k = 0;
    double h, t, d0, d1, h00, h10, h01, h11;
    for (i = 0; i < HYD_NW; i++) {
        x[i] = HYD_OMEGA[i];
        y[i] = table[i][e];
    }
    while (k < HYD_NW - 2 && w > x[k + 1]) {
        k++;
    }
    h = x[k + 1] - x[k];
    t = (w - x[k]) / h;
    d0 = pchip_derivative(x, y, HYD_NW, k);
    d1 = pchip_derivative(x, y, HYD_NW, k + 1);
    h00 = (1 + 2 * t) * (1 - t) * (1 - t);
    h10 = t * (1 - t) * (1 - t);
    h01 = t * t * (3 - 2 * t);
    h11 = t * t * (t - 1);
    return h00 * y[k] + h10 * h * d0 + h01 * y[k + 1] + h11 * h * d1;
}

static void congruence(const double *T, const double *X, double *out)
{
    /* out = T^T X T (3 x 3) */
    int i, j, k, l;
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            double s = 0.0;
            for (k = 0; k < 3; k++) {
                for (l = 0; l < 3; l++) {
                    s += T[k * 3 + i] * X[k * 3 + l] * T[l * 3 + j];
                }
            }
            out[i * 3 + j] = s;
        }
    }
}

static void transform_matrix(double fx, double fz, double tx, double tz, double *T)
{
    double dx = fx - tx, dz = fz - tz;
    T[0] = 1.0; T[1] = 0.0; T[2] = dz;
    T[3] = 0.0; T[4] = 1.0; T[5] = -dx;
    T[6] = 0.0; T[7] = 0.0; T[8] = 1.0;
}

static void symmetrise(double *X)
{
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = i + 1; j < 3; j++) {
            double m = 0.5 * (X[i * 3 + j] + X[j * 3 + i]);
            X[i * 3 + j] = X[j * 3 + i] = m;
        }
    }
}

static void hydro_coefficients(State *s, double omega, double zG, int mooring)
{
    double A[9], B[9], T[9], Tsw[9], Km[9];
    int e;
    for (e = 0; e < 9; e++) {
        A[e] = pchip(HYD_A, e, omega);
        B[e] = pchip(HYD_B, e, omega);
    }
    transform_matrix(HYD_REF[0], HYD_REF[2], 0.0, zG, T);
    congruence(T, A, s->Ah);
    congruence(T, B, s->Bh);
    congruence(T, HYD_K, s->Kh);
    s->Kh[8] -= HYD_RHO * HYD_G * HYD_VOL * (zG - HYD_REF[2]);
    if (mooring) {
        transform_matrix(0.0, 0.0, 0.0, zG, Tsw);
        congruence(Tsw, MOORING_K, Km);
        for (e = 0; e < 9; e++) {
            s->Kh[e] += Km[e];
        }
    }
    symmetrise(s->Ah);
    symmetrise(s->Bh);
    symmetrise(s->Kh);
}

/* Cummins radiation about the CG (HydroTable.infinite_frequency_added_mass and
 * radiation_state_space -> RadiationStateSpace.transformed): A_inf -> sym(T^T A_inf T),
 * no frequency-dependent damping, Br -> Br T, Cr -> T^T Cr, T the transformation from
 * the CG to the data's reference point. The memory's A is unchanged (RAD_A, sparse). */
static void radiation_memory(State *s, double zG)
{
    double T[9];
    int i, j, k;
    transform_matrix(HYD_REF[0], HYD_REF[2], 0.0, zG, T);
    congruence(T, HYD_AINF, s->Ah);
    symmetrise(s->Ah);
    memset(s->Bh, 0, sizeof s->Bh);
    for (i = 0; i < NR; i++) {
        for (j = 0; j < 3; j++) {
            double acc = 0.0;
            for (k = 0; k < 3; k++) {
                acc += RAD_B[i][k] * T[k * 3 + j];
            }
            s->Br[i * 3 + j] = acc;
        }
    }
    for (i = 0; i < 3; i++) {
        for (j = 0; j < NR; j++) {
            double acc = 0.0;
            for (k = 0; k < 3; k++) {
                acc += T[k * 3 + i] * RAD_C[k][j];
            }
            s->Cr[i * NRX + j] = acc;
        }
    }
}

/* Memory load Cr xr (3) and xr' = Ar xr + Br q_p' (NR) of the full state y. */
static void memory_load(const State *s, const double *y, double *mem)
{
    const double *xr = y + NS;
    int i, j;
    for (i = 0; i < 3; i++) {
        double acc = 0.0;
        for (j = 0; j < NR; j++) {
            acc += s->Cr[i * NRX + j] * xr[j];
        }
        mem[i] = acc;
    }
}

static void memory_rate(const State *s, const double *y, double *dxr)
{
    const double *xr = y + NS, *qd = y + N;
    int i, j;
    for (i = 0; i < NR; i++) {
        double acc = 0.0;
        for (j = RAD_A_ROW[i]; j < RAD_A_ROW[i + 1]; j++) {
            acc += RAD_A_VAL[j] * xr[RAD_A_COL[j]];
        }
        dxr[i] = acc + (s->Br[i * 3] * qd[0] + s->Br[i * 3 + 1] * qd[1] +
                        s->Br[i * 3 + 2] * qd[2]);
    }
}

/* ------------------------------------------------------------------ waves */
/* The sea of floatdamp/hydrodynamics/waves.py, operation by operation (so that the same
 * parameters give the same components to the last bits or so): SplitMix64 draws, the
 * DNV-RP-C205 JONSWAP density, the variance fraction by the same fixed composite Simpson
 * rule (numpy's linspace and pairwise sums), the refusals with the same allowed ranges
 * (the JONSWAP period range by scipy's brentq, ported), the dispersion relation by the
 * same Newton iteration, the excitation interpolated as np.interp between the data's
 * frequencies (real and imaginary parts of the conjugate of the stored Capytaine X, WAMIT
 * convention) and moved to the CG, and the Airy kinematics at the drag points' still-water
 * positions (no stretching). */

/* n uniform numbers in [0, 1) of SplitMix64 seeded with seed: waves.splitmix64_uniform. */
static void splitmix64_uniform(uint64_t seed, int n, double *out)
{
    uint64_t state = seed, z;
    int i;
    for (i = 0; i < n; i++) {
        state += UINT64_C(0x9E3779B97F4A7C15);
        z = state;
        z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
        z ^= z >> 31;
        out[i] = (double)(z >> 11) * 0x1p-53;
    }
}

/* JONSWAP spectral density S(w) in m^2 s/rad (waves.jonswap). */
static double jonswap_density(double w, double hs, double tp, double gamma)
{
    const double wp = 2.0 * M_PI / tp;
    double s_pm, sigma, d, peak;
    if (!(w > 0.0)) {
        return 0.0;
    }
    s_pm = 5.0 / 16.0 * pow(hs, 2.0) * pow(wp, 4.0) * pow(w, -5.0) *
           exp(-1.25 * pow(w / wp, -4.0));
    sigma = w <= wp ? 0.07 : 0.09;
    d = (w - wp) / (sigma * wp);
    peak = pow(gamma, exp(-0.5 * (d * d)));
    return (1.0 - 0.287 * log(gamma)) * s_pm * peak;
}

/* numpy's pairwise summation of n doubles (DOUBLE_pairwise_sum, PW_BLOCKSIZE 128). */
static double pairwise_sum(const double *a, int n)
{
    if (n < 8) {
        double res = 0.0;
        int i;
        for (i = 0; i < n; i++) {
            res += a[i];
        }
        return res;
    }
    if (n <= 128) {
        double r[8], res;
        int i, j;
        for (j = 0; j < 8; j++) {
            r[j] = a[j];
        }
        for (i = 8; i < n - (n % 8); i += 8) {
            for (j = 0; j < 8; j++) {
                r[j] += a[i + j];
            }
        }
        res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++) {
            res += a[i];
        }
        return res;
    } else {
        int n2 = n / 2;
        n2 -= n2 % 8;
        return pairwise_sum(a, n2) + pairwise_sum(a + n2, n - n2);
    }
}

/* Integral of the JONSWAP density (Hs = 1) over [a, b] by waves._simpson's composite rule
 * with WAVE_SIMPSON_N intervals on numpy's linspace. */
static double simpson_jonswap(double a, double b, double tp, double gamma)
{
    const int n = WAVE_SIMPSON_N;
    double y[WAVE_SIMPSON_N + 1], odd[WAVE_SIMPSON_N / 2], even[WAVE_SIMPSON_N / 2];
    const double step = (b - a) / n;
    int i;
    for (i = 0; i < n; i++) {
        y[i] = jonswap_density((double)i * step + a, 1.0, tp, gamma);
    }
    y[n] = jonswap_density(b, 1.0, tp, gamma);
    for (i = 0; i < n / 2; i++) {
        odd[i] = y[2 * i + 1];          /* y[1:-1:2] */
    }
    for (i = 0; i < n / 2 - 1; i++) {
        even[i] = y[2 * i + 2];         /* y[2:-1:2] */
    }
    return (b - a) / (3.0 * n) * (y[0] + y[n] + 4.0 * pairwise_sum(odd, n / 2) +
                                  2.0 * pairwise_sum(even, n / 2 - 1));
}

/* Fraction of the JONSWAP variance between lo and hi (waves.jonswap_variance_fraction:
 * the whole variance over 0.2 to 20 times the peak frequency). */
static double jonswap_variance_fraction(double lo, double hi, double tp, double gamma)
{
    const double wp = 2.0 * M_PI / tp;
    const double a = lo > 0.2 * wp ? lo : 0.2 * wp, b = hi < 20.0 * wp ? hi : 20.0 * wp;
    if (b <= a) {
        return 0.0;
    }
    return simpson_jonswap(a, b, tp, gamma) / simpson_jonswap(0.2 * wp, 20.0 * wp, tp, gamma);
}

/* Variance inside the data with the BAND cut, less the part it must hold (> 0: accepted). */
static double jonswap_excess(double tp, double gamma)
{
    const double lo = HYD_OMEGA[0], hi = HYD_OMEGA[HYD_NW - 1], wp = 2.0 * M_PI / tp;
    const double a = WAVE_BAND_LO * wp > lo ? WAVE_BAND_LO * wp : lo;
    const double b = WAVE_BAND_HI * wp < hi ? WAVE_BAND_HI * wp : hi;
    const double inside = b > a ? jonswap_variance_fraction(a, b, tp, gamma) : 0.0;
    return inside - (1.0 - WAVE_MAX_VARIANCE_OUTSIDE);
}

/* Root of jonswap_excess in [xa, xb]: scipy.optimize.brentq (Zeros/brentq.c) with its
 * defaults xtol 2e-12, rtol 4 eps, 100 iterations. */
static double brentq_excess(double xa, double xb, double gamma)
{
    const double xtol = 2e-12, rtol = 4.0 * 2.220446049250313e-16;
    double xpre = xa, xcur = xb, xblk = 0.0, fpre, fcur, fblk = 0.0, spre = 0.0, scur = 0.0;
    double sbis, delta, stry, dpre, dblk;
    int i;
    fpre = jonswap_excess(xpre, gamma);
    fcur = jonswap_excess(xcur, gamma);
    if (fpre == 0.0) {
        return xpre;
    }
    if (fcur == 0.0) {
        return xcur;
    }
    for (i = 0; i < 100; i++) {
        if (fpre != 0.0 && fcur != 0.0 && (signbit(fpre) != signbit(fcur))) {
            xblk = xpre;
            fblk = fpre;
            spre = scur = xcur - xpre;
        }
        if (fabs(fblk) < fabs(fcur)) {
            xpre = xcur;
            xcur = xblk;
            xblk = xpre;
            fpre = fcur;
            fcur = fblk;
            fblk = fpre;
        }
        delta = (xtol + rtol * fabs(xcur)) / 2;
        sbis = (xblk - xcur) / 2;
        if (fcur == 0.0 || fabs(sbis) < delta) {
            return xcur;
        }
        if (fabs(spre) > delta && fabs(fcur) < fabs(fpre)) {
            if (xpre == xblk) { /* interpolate */
                stry = -fcur * (xcur - xpre) / (fcur - fpre);
            } else { /* extrapolate */
                dpre = (fpre - fcur) / (xpre - xcur);
                dblk = (fblk - fcur) / (xblk - xcur);
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre));
            }
            if (2 * fabs(stry) < (fabs(spre) < 3 * fabs(sbis) - delta ? fabs(spre)
                                                                       : 3 * fabs(sbis) - delta)) {
                spre = scur; /* good short step */
                scur = stry;
            } else {
                spre = sbis;
                scur = sbis;
            }
        } else {
            spre = sbis;
            scur = sbis;
        }
        xpre = xcur;
        fpre = fcur;
        xcur += fabs(scur) > delta ? scur : (sbis > 0 ? delta : -delta);
        fcur = jonswap_excess(xcur, gamma);
    }
    return xcur;
}

/* (shortest, longest) Tp (s) of an accepted JONSWAP sea: Sea.jonswap_period_range. The
 * excess changes sign inside both brackets (no variance inside at either end). */
static void jonswap_period_range(double gamma, double *t_min, double *t_max)
{
    const double lo = HYD_OMEGA[0], hi = HYD_OMEGA[HYD_NW - 1];
    const double t_mid = 2.0 * M_PI / sqrt(lo * hi);
    if (jonswap_excess(t_mid, gamma) > 0) {
        *t_min = brentq_excess(2.0 * M_PI / hi * 0.2, t_mid, gamma);
        *t_max = brentq_excess(t_mid, 2.0 * M_PI / lo * 5.0, gamma);
    } else {
        *t_min = *t_max = t_mid;
    }
}

/* Wavenumbers (rad/m) of omega^2 = g k tanh(k h): waves.wavenumber, the n frequencies
 * iterated together (Newton from the deep-water value, at most 50 steps, until every step
 * is below 1e-14 k). */
static void wavenumbers(const double *w, int n, double *k)
{
    const double g = WAVE_G, depth = WAVE_DEPTH;
    int i, it;
    for (i = 0; i < n; i++) {
        k[i] = w[i] * w[i] / g;
    }
    if (!isfinite(depth)) {
        return;
    }
    for (i = 0; i < n; i++) {
        double shallow = w[i] / sqrt(g * depth);
        k[i] = k[i] >= shallow ? k[i] : shallow;
    }
    for (it = 0; it < 50; it++) {
        int done = 1;
        for (i = 0; i < n; i++) {
            double t = tanh(k[i] * depth);
            double f = g * k[i] * t - w[i] * w[i];
            double df = g * t + g * k[i] * depth * (1.0 - t * t);
            double step = f / df;
            k[i] = k[i] - step;
            if (!(fabs(step) <= 1e-14 * k[i])) {
                done = 0;
            }
        }
        if (done) {
            break;
        }
    }
}

#if HYD_HAS_EXCITATION
/* np.interp(x, HYD_OMEGA, sign * table[:, col]). */
static double interp_excitation(const double (*table)[3], int col, double sign, double x)
{
    int lo = 0, hi = HYD_NW - 1, j;
    double slope, r;
    if (x <= HYD_OMEGA[0]) {
        return sign * table[0][col];
    }
    if (x >= HYD_OMEGA[HYD_NW - 1]) {
        return sign * table[HYD_NW - 1][col];
    }
    while (hi - lo > 1) { /* HYD_OMEGA[lo] <= x < HYD_OMEGA[hi] */
        int mid = (lo + hi) / 2;
        if (HYD_OMEGA[mid] <= x) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    j = lo;
    if (HYD_OMEGA[j] == x) {
        return sign * table[j][col];
    }
    slope = (sign * table[j + 1][col] - sign * table[j][col]) / (HYD_OMEGA[j + 1] - HYD_OMEGA[j]);
    r = slope * (x - HYD_OMEGA[j]) + sign * table[j][col];
    if (isnan(r)) {
        r = slope * (x - HYD_OMEGA[j + 1]) + sign * table[j + 1][col];
        if (isnan(r) && table[j][col] == table[j + 1][col]) {
            r = sign * table[j][col];
        }
    }
    return r;
}
#endif

/* The load of every component about the CG of height zG (WaveExcitation with
 * HydroTable.excitation): F_j = a_j e^{i phi_j} (conj(X(omega_j)) @ T). */
static void sea_excitation(Sea *sea, double zG)
{
#if HYD_HAS_EXCITATION
    double T[9];
    int j, i, m;
    transform_matrix(HYD_REF[0], HYD_REF[2], 0.0, zG, T);
    for (j = 0; j < sea->n; j++) {
        double xr[3], xi[3], cr = sea->amp[j] * cos(sea->phase[j]);
        double ci = sea->amp[j] * sin(sea->phase[j]);
        for (m = 0; m < 3; m++) {
            xr[m] = interp_excitation(HYD_XRE, m, 1.0, sea->omega[j]);
            xi[m] = interp_excitation(HYD_XIM, m, -1.0, sea->omega[j]);
        }
        for (i = 0; i < 3; i++) {
            double gr = 0.0, gi = 0.0;
            for (m = 0; m < 3; m++) {
                gr += xr[m] * T[m * 3 + i];
                gi += xi[m] * T[m * 3 + i];
            }
            sea->Fr[j][i] = cr * gr - ci * gi;
            sea->Fi[j][i] = cr * gi + ci * gr;
        }
    }
#else
    (void)sea;
    (void)zG;
#endif
}

/* WaveKinematics at the drag points' still-water positions DRAG_P0, the points with equal
 * (x, min(z, 0)) sharing one row: U = a w cosh(k(z + h))/sinh(kh) e^{-ikx},
 * W = i a w sinh(k(z + h))/sinh(kh) e^{-ikx}; u = Re(U e^{i(wt + phi)}), w likewise. */
static int sea_kinematics(Sea *sea)
{
    const int n = sea->n;
    const double h = WAVE_DEPTH;
    double xs[DRAG_NP], zs[DRAG_NP];
    size_t need;
    int i, r, j;
    sea->n_kin = 0;
    for (i = 0; i < DRAG_NP; i++) {
        double x = DRAG_P0[0][i], z = DRAG_P0[1][i] < 0.0 ? DRAG_P0[1][i] : 0.0;
        for (r = 0; r < sea->n_kin && !(xs[r] == x && zs[r] == z); r++) {
        }
        if (r == sea->n_kin) {
            xs[r] = x;
            zs[r] = z;
            sea->n_kin++;
        }
        sea->kin_of[i] = r;
    }
    need = (size_t)sea->n_kin * 4 * (size_t)n;
    if (need > sea->kin_cap) {
        double *kin = (double *)realloc(sea->kin, need * sizeof(double));
        if (kin == NULL) {
            return -1;
        }
        sea->kin = kin;
        sea->kin_cap = need;
    }
    for (r = 0; r < sea->n_kin; r++) {
        double *Ur = sea->kin + (size_t)r * 4 * (size_t)n, *Ui = Ur + n, *Wr = Ur + 2 * n;
        double *Wi = Ur + 3 * n;
        for (j = 0; j < n; j++) {
            const double k = sea->k[j], amp = sea->amp[j] * sea->omega[j], z = zs[r];
            double ch, sh, pr = cos(xs[r] * k), pi = sin(-(xs[r] * k));
            if (isfinite(h)) { /* without overflow, as waves.WaveKinematics */
                const double e2 = exp(-2.0 * k * h), ez = exp(k * z);
                const double ezh = exp(-k * (z + 2.0 * h));
                ch = (ez + ezh) / (1.0 - e2);
                sh = (ez - ezh) / (1.0 - e2);
            } else {
                ch = sh = exp(k * z);
            }
            Ur[j] = amp * ch * pr;
            Ui[j] = amp * ch * pi;
            Wr[j] = -(amp * sh * pi);
            Wi[j] = amp * sh * pr;
        }
    }
    return 0;
}

static void sea_key(const Core *k, double *key)
{
    key[0] = k->val[VR_WAVE_MODEL];
    key[1] = k->val[VR_WAVE_HEIGHT];
    key[2] = k->val[VR_WAVE_PERIOD];
    key[3] = k->val[VR_WAVE_GAMMA];
    key[4] = k->val[VR_WAVE_SEED];
    key[5] = VR_ZG >= 0 ? k->val[VR_ZG] : DEF_ZG;
    key[6] = k->val[VR_VISCOUS_DRAG] != 0.0;
}

/* 1 if sea holds the sea of the values of k. */
static int sea_matches(const Sea *sea, const Core *k)
{
    double key[SEA_KEYS];
    sea_key(k, key);
    return sea->built && memcmp(key, sea->key, sizeof key) == 0;
}

/* The sea of the wave parameters of s (its model built: zG and drag known): Sea,
 * WaveExcitation and WaveKinematics as PlatformStepper._make_sea. 0, or -1 with the
 * reason in why (the parameter and its allowed range, as FloatdampInputError). */
static int sea_build(Sea *sea, const State *s, char *why, size_t len)
{
    const double *v = s->k.val;
    const int model = (int)v[VR_WAVE_MODEL];
    const double H = v[VR_WAVE_HEIGHT], T = v[VR_WAVE_PERIOD], gamma = v[VR_WAVE_GAMMA];
    const double lo = HYD_OMEGA[0], hi = HYD_OMEGA[HYD_NW - 1];
    int j;
    sea->built = 0;
    sea->n = 0;
    sea->n_kin = 0;
    sea->d_omega = 0.0;
    if (!(gamma >= WAVE_GAMMA_LO && gamma <= WAVE_GAMMA_HI)) {
        snprintf(why, len, "wave_gamma = %.17g is not allowed: expected [%g, %g]", gamma,
                 WAVE_GAMMA_LO, WAVE_GAMMA_HI);
        return -1;
    }
    if (model == 1 && H > 0.0) {
        const double w0 = 2.0 * M_PI / T;
        double k0, lam;
        if (!(lo <= w0 && w0 <= hi)) {
            snprintf(why, len, "wave_period = %.17g is not allowed: expected [%.4g, %.4g] s for "
                     "regular waves (2 pi / T inside the hydrodynamic data, %g-%g rad/s)", T,
                     2 * M_PI / hi, 2 * M_PI / lo, lo, hi);
            return -1;
        }
        wavenumbers(&w0, 1, &k0);
        lam = 2.0 * M_PI / k0;
        if (H / lam >= WAVE_MAX_STEEPNESS_REGULAR) {
            snprintf(why, len, "wave_height = %.17g is not allowed: expected below %.3g m for "
                     "T = %g s (H / wavelength < 1/7: the wave breaks)", H,
                     WAVE_MAX_STEEPNESS_REGULAR * lam, T);
            return -1;
        }
        sea->n = 1;
        sea->omega[0] = w0;
        sea->amp[0] = 0.5 * H;
        sea->phase[0] = 0.0;
    } else if (model == 2 && H > 0.0) {
        const double steep = 2.0 * M_PI * H / (WAVE_G * pow(T, 2.0)), wp = 2.0 * M_PI / T;
        const double w_lo = WAVE_BAND_LO * wp > lo ? WAVE_BAND_LO * wp : lo;
        const double w_hi = WAVE_BAND_HI * wp < hi ? WAVE_BAND_HI * wp : hi;
        double inside, dw, u[2 * NWC];
        if (steep > WAVE_MAX_STEEPNESS_JONSWAP) {
            snprintf(why, len, "wave_height = %.17g is not allowed: expected at most %.3g m for "
                     "Tp = %g s (steepness 2 pi Hs / (g Tp^2) <= 1/15, DNV-RP-C205)", H,
                     WAVE_MAX_STEEPNESS_JONSWAP * WAVE_G * pow(T, 2.0) / (2 * M_PI), T);
            return -1;
        }
        inside = w_hi > w_lo ? jonswap_variance_fraction(w_lo, w_hi, T, gamma) : 0.0;
        if (inside < 1.0 - WAVE_MAX_VARIANCE_OUTSIDE) {
            double t_min, t_max;
            jonswap_period_range(gamma, &t_min, &t_max);
            snprintf(why, len, "wave_period = %.17g is not allowed: expected [%.3g, %.3g] s for a "
                     "JONSWAP sea with gamma = %g (at most %.0f%% of its variance outside the "
                     "hydrodynamic data, %g-%g rad/s)", T, t_min, t_max, gamma,
                     100.0 * WAVE_MAX_VARIANCE_OUTSIDE, lo, hi);
            return -1;
        }
        dw = (w_hi - w_lo) / NWC;
        splitmix64_uniform((uint64_t)v[VR_WAVE_SEED], 2 * NWC, u);
        sea->n = NWC;
        sea->d_omega = dw;
        for (j = 0; j < NWC; j++) {
            sea->omega[j] = w_lo + ((double)j + u[j]) * dw;
            sea->phase[j] = 2.0 * M_PI * u[NWC + j];
            sea->amp[j] = sqrt(2.0 * jonswap_density(sea->omega[j], H, T, gamma) * dw);
        }
    }
    if (sea->n > 0) {
        if (!HYD_HAS_EXCITATION) {
            snprintf(why, len, "wave_model = %d with wave_height = %g m needs hydrodynamic data "
                     "with the wave excitation; the data this FMU was built with (%s) has none "
                     "(python -m floatdamp.hydrodynamics.bem FILE --excitation, then rebuild)",
                     model, H, HYD_SOURCE);
            sea->n = 0;
            return -1;
        }
        wavenumbers(sea->omega, sea->n, sea->k);
        sea_excitation(sea, s->zG);
        if (s->drag && sea_kinematics(sea) != 0) {
            snprintf(why, len, "%s", "out of memory for the wave kinematics");
            sea->n = 0;
            return -1;
        }
        for (j = 0; j < sea->n; j++) {
            if (!isfinite(sea->k[j]) || !isfinite(sea->amp[j]) || !all_finite(sea->Fr[j], 3) ||
                !all_finite(sea->Fi[j], 3)) {
                snprintf(why, len, "%s", "the wave components are not finite for these wave "
                         "parameters");
                sea->n = 0;
                return -1;
            }
        }
    }
    sea_key(&s->k, sea->key);
    sea->built = 1;
    return 0;
}

/* Wave load about the CG at time t (N, N, N m): WaveExcitation.load. */
static void wave_load(const Sea *sea, double t, double *F)
{
    int j;
    F[0] = F[1] = F[2] = 0.0;
    if (sea == NULL) {
        return;
    }
    for (j = 0; j < sea->n; j++) {
        const double c = cos(sea->omega[j] * t), sn = sin(sea->omega[j] * t);
        F[0] += c * sea->Fr[j][0] - sn * sea->Fi[j][0];
        F[1] += c * sea->Fr[j][1] - sn * sea->Fi[j][1];
        F[2] += c * sea->Fr[j][2] - sn * sea->Fi[j][2];
    }
}

/* Elevation at the origin at time t (m): Sea.elevation. */
static double wave_elevation(const Sea *sea, double t)
{
    double eta = 0.0;
    int j;
    if (sea == NULL) {
        return 0.0;
    }
    for (j = 0; j < sea->n; j++) {
        eta += cos(sea->omega[j] * t + sea->phase[j]) * sea->amp[j];
    }
    return eta;
}

/* The number of equal sub-steps of a communication step dt with waves (PlatformStepper.
 * _substeps): 1 in still water or for dt <= WAVE_SUBSTEP; 0 if more than MAX_SUBSTEPS. */
static long wave_substeps(const Sea *sea, double dt)
{
    double r;
    if (sea == NULL || sea->n == 0 || dt <= WAVE_SUBSTEP) {
        return 1;
    }
    r = ceil(dt / WAVE_SUBSTEP - 1e-9);
    return r <= MAX_SUBSTEPS ? (long)r : 0;
}

/* Water velocity (u, w) in m/s of row r of the kinematics at the phases (pc, ps) = (cos,
 * sin) of omega t + phase: WaveKinematics.velocity. */
static void water_velocity(const Sea *sea, int r, const double *pc, const double *ps,
                           double *uw)
{
    const int n = sea->n;
    const double *Ur = sea->kin + (size_t)r * 4 * (size_t)n, *Ui = Ur + n, *Wr = Ur + 2 * n;
    const double *Wi = Ur + 3 * n;
    double u0 = 0.0, u1 = 0.0, u2 = 0.0, u3 = 0.0, w0 = 0.0, w1 = 0.0, w2 = 0.0, w3 = 0.0;
    int j;
    /* four partial sums in registers (a summation order like a BLAS product's): the hot
     * loop of a drag step in waves */
    for (j = 0; j + 4 <= n; j += 4) {
        u0 += Ur[j] * pc[j] - Ui[j] * ps[j];
        u1 += Ur[j + 1] * pc[j + 1] - Ui[j + 1] * ps[j + 1];
        u2 += Ur[j + 2] * pc[j + 2] - Ui[j + 2] * ps[j + 2];
        u3 += Ur[j + 3] * pc[j + 3] - Ui[j + 3] * ps[j + 3];
        w0 += Wr[j] * pc[j] - Wi[j] * ps[j];
        w1 += Wr[j + 1] * pc[j + 1] - Wi[j + 1] * ps[j + 1];
        w2 += Wr[j + 2] * pc[j + 2] - Wi[j + 2] * ps[j + 2];
        w3 += Wr[j + 3] * pc[j + 3] - Wi[j + 3] * ps[j + 3];
    }
    for (; j < n; j++) {
        u0 += Ur[j] * pc[j] - Ui[j] * ps[j];
        w0 += Wr[j] * pc[j] - Wi[j] * ps[j];
    }
    uw[0] = (u0 + u1) + (u2 + u3);
    uw[1] = (w0 + w1) + (w2 + w3);
}

static void sea_free(Sea *sea)
{
    if (sea != NULL) {
        free(sea->kin);
        free(sea);
    }
}

/* ------------------------------------------------------------------ viscous drag */
/* Morison drag about the CG, (F_x N, F_z N, M_y N m), on the exact pose q and rates qd, in
 * the water velocity of the sea at time t at the drag points' still-water positions (zero
 * in still water): floatdamp.hydrodynamics.drag.MorisonDrag.force with the velocity of
 * WaveKinematics (SemisubModel.held_load), term by term over the
 * strip table DRAG_* that harness/native.py generates from MorisonDrag.strip_table()
 * (strips, then end faces with axial drag; (x, z) of the strip start and its extent
 * relative to the CG of a platform with zG = DRAG_ZG, unit axis or face normal, and the
 * coefficients 1/2 rho Cd D ds and 1/2 rho Cd_ax A). Each strip carries the drag of its
 * submerged fraction at the centre of its wet part (the still-water plane z = 0). */
static void drag_load(const State *s, const double *q, const double *qd, double t, double *F)
{
    const double c = cos(q[2]), sn = sin(q[2]), zc = s->zG + q[1];
    const double u1 = qd[0], w1 = qd[1], om = qd[2], dz = s->drag_dz;
    const Sea *sea = s->sea != NULL && s->sea->n > 0 && s->sea->n_kin > 0 ? s->sea : NULL;
    double Fx = 0.0, Fz = 0.0, mzx = 0.0, mxz = 0.0;
    double pc[NWC], ps[NWC], vel[DRAG_NP][2];
    unsigned char have[DRAG_NP];
    int i;
    if (sea != NULL) { /* the phases once; each point's velocity when a wet strip needs it */
        for (i = 0; i < sea->n; i++) {
            double th = sea->omega[i] * t + sea->phase[i];
            pc[i] = cos(th);
            ps[i] = sin(th);
        }
        memset(have, 0, sizeof have);
    }
    for (i = 0; i < DRAG_NP; i++) {
        const double ax = DRAG_A[0][i], az = DRAG_A[1][i] + dz;
        const double dx = DRAG_D[0][i], dzz = DRAG_D[1][i];
        double hs = -sn * ax + c * az, hd = -sn * dx + c * dzz; /* heights, R[1] @ (A, D) */
        double za = zc + hs, zlo = za < za + hd ? za : za + hd;
        double frac = -zlo / (fabs(hd) > 1e-12 ? fabs(hd) : 1e-12);
        double sc, px, pz, X, Z, Ux, Uz, tx, tz, ty, ua, uny, unx, unz, gt, fx, fz;
        frac = frac > 0.0 ? (frac < 1.0 ? frac : 1.0) : 0.0;
        if (frac == 0.0) {
            continue; /* dry: no load (MorisonDrag gives exactly 0 here too) */
        }
        sc = hd >= 0.0 ? 0.5 * frac : 1.0 - 0.5 * frac;
        px = ax + sc * dx;
        pz = az + sc * dzz;
        X = c * px + sn * pz; /* rotated offset of the wet centre from the CG */
        Z = -sn * px + c * pz;
        Ux = -u1 - om * Z; /* relative flow: the water's velocity minus the point's */
        Uz = -w1 + om * X;
        if (sea != NULL) {
            int r = sea->kin_of[i];
            if (!have[r]) {
                water_velocity(sea, r, pc, ps, vel[r]);
                have[r] = 1;
            }
            Ux = Ux + vel[r][0];
            Uz = Uz + vel[r][1];
        }
        tx = c * DRAG_T[0][i] + sn * DRAG_T[1][i];
        tz = -sn * DRAG_T[0][i] + c * DRAG_T[1][i];
        ty = DRAG_TY[i];
        ua = Ux * tx + Uz * tz;
        uny = -ua * ty;
        unx = Ux - ua * tx;
        unz = Uz - ua * tz;
        gt = (DRAG_KT[i] * frac) * sqrt((unx * unx + unz * unz) + uny * uny);
        fx = gt * unx;
        fz = gt * unz;
        if (i >= DRAG_NSTRIPS) { /* end face: axial drag */
            double ga = DRAG_KA[i] * frac * fabs(ua) * ua;
            fx += ga * tx;
            fz += ga * tz;
        }
        Fx += fx;
        Fz += fz;
        mzx += Z * fx;
        mxz += X * fz;
    }
    F[0] = Fx;
    F[1] = Fz;
    F[2] = mzx - mxz;
}

/* ------------------------------------------------------------------ MoorDyn coupling */
/* Fairlead positions x, velocities xd (MD_NDOF, the MoorDyn coupled points in the order of
 * the input) and levers (X', Z') from the CG, on the exact planar pose:
 * floatdamp.hydrodynamics.mooring._pose_points, operation by operation. */
static void fairleads(const State *s, const double *q, const double *qd, double *x,
                      double *xd, double (*lev)[2])
{
    const double c = cos(q[2]), sn = sin(q[2]);
    int i;
    for (i = 0; i < MD_NLINES; i++) {
        const double X = s->md_off[i][0], Y = s->md_off[i][1], Z = s->md_off[i][2];
        const double lx = X * c + Z * sn, lz = -X * sn + Z * c;
        x[3 * i] = q[0] + lx;
        x[3 * i + 1] = Y;
        x[3 * i + 2] = s->zG + q[1] + lz;
        xd[3 * i] = qd[0] + qd[2] * lz; /* v_G + omega x lever, omega = theta' e_y */
        xd[3 * i + 1] = 0.0;
        xd[3 * i + 2] = qd[1] - qd[2] * lx;
        lev[i][0] = lx;
        lev[i][1] = lz;
    }
}

/* Generalised load about the CG of the fairlead forces f: mooring._moment_sum. */
static void moment_sum(double (*lev)[2], const double *f, double *out)
{
    double Fx = 0.0, Fz = 0.0, My = 0.0;
    int i;
    for (i = 0; i < MD_NLINES; i++) {
        double fx = f[3 * i], fz = f[3 * i + 2];
        Fx += fx;
        Fz += fz;
        My += lev[i][1] * fx - lev[i][0] * fz;
    }
    out[0] = Fx;
    out[1] = Fz;
    out[2] = My;
}

/* The mooring domain (native FMU only; the Python core does not check it): MoorDyn is
 * asked to move a fairlead only from and to points at most MD_MAX_REACH from its anchor
 * (twice the unstretched line length: a line stretched by 100 %, far beyond any chain's
 * strength) at speeds up to MD_MAX_SPEED. Inside it MoorDyn's explicit integration stays
 * stable at its own time step (floatdamp.hydrodynamics.mooring.default_moordyn_dt);
 * outside it the lumped-mass model means nothing and its arithmetic can overflow. */
static const char *check_mooring_domain(const double *x, const double *xd, double dt)
{
    int i, j;
    if (!all_finite(x, MD_NDOF) || !all_finite(xd, MD_NDOF)) {
        return "a fairlead position or velocity is not finite";
    }
    for (i = 0; i < MD_NLINES; i++) {
        double d0 = 0.0, d1 = 0.0, v = 0.0;
        for (j = 0; j < 3; j++) {
            double a = x[3 * i + j] - MD_ANCHOR[i][j], b = a + xd[3 * i + j] * dt;
            d0 += a * a;
            d1 += b * b;
            v += xd[3 * i + j] * xd[3 * i + j];
        }
        if (!(sqrt(d0) <= MD_MAX_REACH) || !(sqrt(d1) <= MD_MAX_REACH)) {
            return "a fairlead would be farther from its anchor than twice the line length";
        }
        if (!(sqrt(v) <= MD_MAX_SPEED)) {
            return "a fairlead would move faster than the mooring model allows";
        }
    }
    return NULL;
}

/* ------------------------------------------------------------------ model */
static int linear_state_space(const State *s, double *A, double *B);

static double value_or(const State *s, int vr, double fallback)
{
    return vr >= 0 ? s->k.val[vr] : fallback;
}

/* ------------------------------------------------------------------ quasi-static catenary */
/* mooring_model = 3: floatdamp.hydrodynamics.mooring.CatenaryMooring, operation by
 * operation. Each line an elastic catenary with frictionless seabed contact, solved by
 * Newton's method from its tensions at rest; the load at the pose at the start of a step,
 * less its value at rest, held over the step. */

/* mooring.catenary_residual: r = (x - xF, z - zF, dx/dH, dx/dV, dz/dV) at (H, V). */
static void catenary_residual(double H, double V, double xf, double zf, double *r)
{
    const double L = CAT_L, w = CAT_W, EA = CAT_EA;
    const double a = V / H, sa = sqrt(1.0 + a * a);
    double x, z;
    if (V > w * L) {
        const double b = (V - w * L) / H, sb = sqrt(1.0 + b * b);
        x = H / w * (asinh(a) - asinh(b)) + H * L / EA;
        z = H / w * (sa - sb) + (V * L - 0.5 * w * L * L) / EA;
        r[2] = (asinh(a) - asinh(b) - a / sa + b / sb) / w + L / EA;
        r[3] = (1.0 / sa - 1.0 / sb) / w;
        r[4] = (a / sa - b / sb) / w + L / EA;
    } else {
        x = L - V / w + H / w * asinh(a) + H * L / EA;
        z = H / w * (sa - 1.0) + V * V / (2.0 * EA * w);
        r[2] = (asinh(a) - a / sa) / w + L / EA;
        r[3] = (1.0 / sa - 1.0) / w;
        r[4] = (a / sa) / w + V / (EA * w);
    }
    r[0] = x - xf;
    r[1] = z - zf;
}

/* mooring.catenary_initial_guess (Peyrot and Goulois). */
static void catenary_guess(double xf, double zf, double *H, double *V)
{
    double lam, h;
    if (xf == 0.0) {
        lam = 1e6;
    } else {
        const double arg = 3.0 * ((CAT_L * CAT_L - zf * zf) / (xf * xf) - 1.0);
        lam = arg > 0.0 && sqrt(xf * xf + zf * zf) < CAT_L ? sqrt(arg) : 0.2;
    }
    h = fabs(CAT_W * xf / (2.0 * lam));
    *H = h > 1.0 ? h : 1.0;
    *V = 0.5 * CAT_W * (zf / tanh(lam) + CAT_L);
}

/* mooring.catenary_solve: Newton from (*H, *V), each step halved until H, V > 0 and the
 * residual falls. 0 with the tensions in (*H, *V), or -1. */
static int catenary_solve(double xf, double zf, double *H, double *V)
{
    const double tol = CAT_TOL * CAT_L;
    double r[5], rn[5] = {0.0, 0.0, 0.0, 0.0, 0.0}, h = *H, v = *V, hn = 0.0, vn = 0.0;
    double norm, normn = 0.0;
    int it, k;
    if (!(h > 0.0 && isfinite(h) && isfinite(v))) {
        return -1;
    }
    catenary_residual(h, v, xf, zf, r);
    norm = fabs(r[0]) + fabs(r[1]);
    for (it = 0; it < CAT_MAX_ITER; it++) {
        double det, dH, dV, lam = 1.0;
        if (!isfinite(norm)) {
            return -1;
        }
        if (norm <= tol) {
            *H = h;
            *V = v;
            return 0;
        }
        det = r[2] * r[4] - r[3] * r[3];
        if (!(isfinite(det) && det != 0.0)) {
            return -1;
        }
        dH = -(r[4] * r[0] - r[3] * r[1]) / det;
        dV = -(r[2] * r[1] - r[3] * r[0]) / det;
        for (k = 0; k < 40; k++) {
            hn = h + lam * dH;
            vn = v + lam * dV;
            if (hn > 0.0 && vn > 0.0) {
                catenary_residual(hn, vn, xf, zf, rn);
                normn = fabs(rn[0]) + fabs(rn[1]);
                if (normn < norm) {
                    break;
                }
            }
            lam *= 0.5;
        }
        if (k == 40) {
            return -1;
        }
        h = hn;
        v = vn;
        memcpy(r, rn, sizeof r);
        norm = normn;
    }
    if (norm <= tol) {
        *H = h;
        *V = v;
        return 0;
    }
    return -1;
}

/* CatenaryMooring._lines: the lines' load about the CG at pose q (not less the static
 * load) into out and, unless NULL, each line's fairlead tension sqrt(H^2 + V^2) (N) into
 * tension; 0, or -1 with why. */
static int catenary_total(const State *s, const double *q, double t, double *out,
                          double *tension, char *why, size_t len)
{
    static const double zero[3] = {0.0, 0.0, 0.0};
    double x[MD_NDOF], xd[MD_NDOF], f[MD_NDOF], lev[MD_NLINES][2];
    const char *dom;
    int i;
    fairleads(s, q, zero, x, xd, lev);
    dom = check_mooring_domain(x, xd, 0.0);
    if (dom != NULL) {
        snprintf(why, len, "mooring domain at t = %g s: %s", t, dom);
        return -1;
    }
    for (i = 0; i < MD_NLINES; i++) {
        const double dx = x[3 * i] - MD_ANCHOR[i][0], dy = x[3 * i + 1] - MD_ANCHOR[i][1];
        const double zf = x[3 * i + 2] - MD_ANCHOR[i][2], xf = sqrt(dx * dx + dy * dy);
        double H = CAT_REST[i][0], V = CAT_REST[i][1];
        int ok = -1;
        if (xf > 0.0 && zf > 0.0) {
            ok = catenary_solve(xf, zf, &H, &V);
            if (ok != 0) {
                catenary_guess(xf, zf, &H, &V);
                ok = catenary_solve(xf, zf, &H, &V);
            }
        }
        if (ok != 0) {
            snprintf(why, len, "mooring at t = %g s: no catenary of line %d reaches its "
                     "fairlead", t, i + 1);
            return -1;
        }
        f[3 * i] = -H * dx / xf;
        f[3 * i + 1] = -H * dy / xf;
        f[3 * i + 2] = -V;
        if (tension != NULL) {
            tension[i] = sqrt(H * H + V * V);
        }
    }
    moment_sum(lev, f, out);
    return 0;
}

/* CatenaryMooring.step: the load at the state's pose less the static load into mo. */
static int catenary_load(const State *s, double t, double *mo, char *why, size_t len)
{
    int i;
    if (catenary_total(s, s->k.y, t, mo, NULL, why, len) != 0) {
        return -1;
    }
    for (i = 0; i < 3; i++) {
        mo[i] = mo[i] - s->cat_static[i];
    }
    return 0;
}

/* CatenaryMooring.initialize: the initial pose must be one the lines reach. */
static int catenary_start(const State *s, char *why, size_t len)
{
    double mo[3];
    char inner[320];
    if (catenary_load(s, 0.0, mo, inner, sizeof inner) != 0) {
        snprintf(why, len, "catenary mooring could not be initialised: %s", inner);
        return -1;
    }
    return 0;
}

/* Derive the model from the values; 0 on success, else -1 with the reason in why.
 *
 * Mechanics parameters as SemisubModel._parameter_vector (floatdamp/dynamics/model.py): each
 * damper mass is m_d = mass_ratio m1 / 3. Without ballast compensation the dampers add to
 * the platform (body m1, J1 about the system CG, zP = 0). With it each damper replaces
 * ballast of its own mass at its rest position (z_r = Lz - L_mass0 above the CG, columns at
 * x = Lx, -2 Lx, Lx): the body keeps m1' = m1 - 3 m_d, its CG sits zP = -3 m_d z_r / m1'
 * from the system CG and J1' = J1 - m_d sum(x_i^2 + z_r^2) - 3 J_damper - m1' zP^2. */
static int build_model(State *s, char *why, size_t len)
{
    double m1 = value_or(s, VR_M1, DEF_M1);
    double mu = value_or(s, VR_MASS_RATIO, 0.0);
    double J1 = value_or(s, VR_J1, DEF_J1), Jd = value_or(s, VR_J_DAMPER, DEF_J_DAMPER);
    double Lx = value_or(s, VR_LX, DEF_LX), Lz = value_or(s, VR_LZ, DEF_LZ);
    double Lm = value_or(s, VR_L_MASS0, DEF_L_MASS0);
    double m_d = mu * m1 / 3.0, m_body = m1, J_body = J1, zP = 0.0;
    int i;
    if (value_or(s, VR_BALLAST_COMPENSATION, 0.0) != 0.0 && mu > 0.0) {
        double z_rest = Lz - Lm, r2 = 6.0 * Lx * Lx + 3.0 * z_rest * z_rest;
        m_body = m1 - 3.0 * m_d;
        zP = -3.0 * m_d * z_rest / m_body;
        J_body = J1 - m_d * r2 - 3.0 * Jd - m_body * zP * zP;
        if (!(J_body > 0.0)) {
            snprintf(why, len, "with ballast_compensation, mass_ratio = %g replaces so much "
                     "ballast that the platform body's pitch inertia %g kg.m2 is not positive",
                     mu, J_body);
            return -1;
        }
    }
    memset(s->p, 0, sizeof s->p); /* damper values this network does not have stay 0 */
    s->p[P_M1] = m_body;
    s->p[P_J1] = J_body;
    s->p[P_J_DAMPER] = Jd;
    s->p[P_M_DAMPER] = m_d;
    s->p[P_LX] = Lx;
    s->p[P_LZ] = Lz;
    s->p[P_L_MASS0] = Lm;
    s->p[P_L_INTER0] = value_or(s, VR_L_INTER0, DEF_L_INTER0);
    for (i = 0; i < N_NET_PARAM; i++) { /* the network's own values (model.h) */
        s->p[NET_PARAM_P[i]] = s->k.val[NET_PARAM_VR[i]];
    }
    s->p[P_ZP] = zP;
    s->zG = value_or(s, VR_ZG, DEF_ZG);
    s->memory = s->k.val[VR_RADIATION_MODEL] == 1.0;
    s->drag = s->k.val[VR_VISCOUS_DRAG] != 0.0;
    s->moordyn = s->k.val[VR_MOORING_MODEL] == 2.0;
    s->catenary = s->k.val[VR_MOORING_MODEL] == 3.0;
    s->nonlinear = s->k.val[VR_NONLINEAR] != 0.0 || s->drag || s->moordyn || s->catenary;
    if (s->memory && NR == 0) {
        snprintf(why, len, "%s", "radiation_model = 1 (Cummins) needs hydrodynamic data with "
                 "the infinite-frequency added mass and a radiation fit; the data this FMU "
                 "was built with has none");
        return -1;
    }
    hydro_coefficients(s, s->k.val[VR_HYDRO_OMEGA], s->zG, s->k.val[VR_MOORING_MODEL] == 1.0);
    if (s->memory) {
        radiation_memory(s, s->zG);
    }
    s->drag_dz = DRAG_ZG - s->zG;
    for (i = 0; i < MD_NLINES; i++) { /* mooring._body_offsets: fairleads - (0, 0, zG) */
        s->md_off[i][0] = MD_FAIRLEAD[i][0] - 0.0;
        s->md_off[i][1] = MD_FAIRLEAD[i][1] - 0.0;
        s->md_off[i][2] = MD_FAIRLEAD[i][2] - s->zG;
    }
    if (s->catenary) {
        static const double rest[3] = {0.0, 0.0, 0.0};
        if (catenary_total(s, rest, 0.0, s->cat_static, NULL, why, len) != 0) {
            return -1;
        }
    }
    s->n_act = (mu > 0.0) ? N : 3;
    for (i = 0; i < s->n_act; i++) {
        s->act[i] = i;
    }
    s->nx = 2 * s->n_act + (s->memory ? NR : 0);
    s->n_cache = 0;
    s->next_cache = 0;
    if (!all_finite(s->p, EOM_N_PARAM) || !all_finite(s->Ah, 9) || !all_finite(s->Bh, 9) ||
        !all_finite(s->Kh, 9) || !all_finite(s->Br, NRX * 3) || !all_finite(s->Cr, 3 * NRX)) {
        snprintf(why, len, "%s", "the model parameters overflow (mass_ratio * m1 or the "
                                 "hydrodynamic matrices are not finite)");
        return -1;
    }
    if (linear_state_space(s, s->Alin, s->Blin) != 0) {
        snprintf(why, len, "the mass matrix is singular or the model matrices overflow for "
                 "these parameters (m1 = %g kg, mass_ratio = %g, J1 = %g kg.m2, "
                 "J_damper = %g kg.m2)", m1, mu, J1, Jd);
        return -1;
    }
    return 0;
}

/* Linear state-space matrices over the active coordinates, x = (q_a, q_a', xr): x' = A x + B u
 * (floatdamp.mechanics.linear.LinearSystem.state_space, the memory acting on the platform's
 * three coordinates: M q'' + C q' + K q + P^T Cr xr = F u, xr' = Ar xr + Br P q').
 * 0 if finite. */
static int linear_state_space(const State *s, double *A, double *B)
{
    double M0[N * N], C0[N * N], K0[N * N];
    double M[N * N], R[N * (2 * N + NU + NRX)];
    int na = s->n_act, nr = s->memory ? NR : 0, ns = s->nx, i, j;
    int m = 2 * na + NU + nr;
    eom_linear(s->p, M0, C0, K0);
    for (i = 0; i < 3; i++) {
        for (j = 0; j < 3; j++) {
            M0[i * N + j] += s->Ah[i * 3 + j];
            C0[i * N + j] += s->Bh[i * 3 + j];
            K0[i * N + j] += s->Kh[i * 3 + j];
        }
    }
    for (i = 0; i < na; i++) {
        for (j = 0; j < na; j++) {
            int a = s->act[i], b = s->act[j];
            M[i * na + j] = M0[a * N + b];
            R[i * m + j] = K0[a * N + b];
            R[i * m + na + j] = C0[a * N + b];
        }
        for (j = 0; j < NU; j++) {
            R[i * m + 2 * na + j] = (s->act[i] == j) ? 1.0 : 0.0;
        }
        for (j = 0; j < nr; j++) { /* P^T Cr: the memory load on the platform coordinates */
            R[i * m + 2 * na + NU + j] = s->act[i] < 3 ? s->Cr[s->act[i] * NRX + j] : 0.0;
        }
    }
    if (!all_finite(M, na * na) || !all_finite(R, na * m)) {
        return -1;
    }
    if (gauss_solve(na, M, m, R) != 0) { /* R = M^-1 [K C F P^T Cr] */
        return -1;
    }
    memset(A, 0, sizeof(double) * (size_t)(ns * ns));
    memset(B, 0, sizeof(double) * (size_t)(ns * NU));
    for (i = 0; i < na; i++) {
        A[i * ns + na + i] = 1.0;
        for (j = 0; j < na; j++) {
            A[(na + i) * ns + j] = -R[i * m + j];
            A[(na + i) * ns + na + j] = -R[i * m + na + j];
        }
        for (j = 0; j < NU; j++) {
            B[(na + i) * NU + j] = R[i * m + 2 * na + j];
        }
        for (j = 0; j < nr; j++) {
            A[(na + i) * ns + 2 * na + j] = -R[i * m + 2 * na + NU + j];
        }
    }
    for (i = 0; i < nr; i++) {
        for (j = 0; j < 3; j++) { /* the platform coordinates are always active */
            A[(2 * na + i) * ns + na + j] = s->Br[i * 3 + j];
        }
        for (j = RAD_A_ROW[i]; j < RAD_A_ROW[i + 1]; j++) {
            A[(2 * na + i) * ns + 2 * na + RAD_A_COL[j]] = RAD_A_VAL[j];
        }
    }
    return all_finite(A, ns * ns) && all_finite(B, ns * NU) ? 0 : -1;
}

/* Linear state x (nx) of the full state y, and back (the frozen coordinates stay 0). */
static void linear_from_full(const State *s, const double *y, double *x)
{
    int i, na = s->n_act;
    for (i = 0; i < na; i++) {
        x[i] = y[s->act[i]];
        x[na + i] = y[N + s->act[i]];
    }
    for (i = 0; i < s->nx - 2 * na; i++) {
        x[2 * na + i] = y[NS + i];
    }
}

static void full_from_linear(const State *s, const double *x, double *y)
{
    int i, na = s->n_act;
    for (i = 0; i < na; i++) {
        y[s->act[i]] = x[i];
        y[N + s->act[i]] = x[na + i];
    }
    for (i = 0; i < s->nx - 2 * na; i++) {
        y[NS + i] = x[2 * na + i];
    }
}

/* The zero-order-hold discretisation for step dt (cached); NULL if it overflows. */
static Discretisation *discretisation(State *s, double dt)
{
    const double *A = s->Alin, *B = s->Blin;
    double *aug, *E;
    int i, j, ns = s->nx, na_aug = ns + NU;
    Discretisation *d;
    for (i = 0; i < s->n_cache; i++) {
        if (s->cache[i].dt == dt) {
            return &s->cache[i];
        }
    }
    aug = (double *)calloc(2 * (size_t)(na_aug * na_aug), sizeof(double));
    if (aug == NULL) {
        return NULL;
    }
    E = aug + na_aug * na_aug;
    for (i = 0; i < ns; i++) {
        for (j = 0; j < ns; j++) {
            aug[i * na_aug + j] = A[i * ns + j] * dt;
        }
        for (j = 0; j < NU; j++) {
            aug[i * na_aug + ns + j] = B[i * NU + j] * dt;
        }
    }
    if (expm(na_aug, aug, E) != 0 || !all_finite(E, na_aug * na_aug)) {
        free(aug);
        return NULL;
    }
    d = &s->cache[s->next_cache];
    s->next_cache = (s->next_cache + 1) % N_CACHE;
    if (s->n_cache < N_CACHE) {
        s->n_cache++;
    }
    d->dt = dt;
    for (i = 0; i < ns; i++) {
        for (j = 0; j < ns; j++) {
            d->Ad[i * ns + j] = E[i * na_aug + j];
        }
        for (j = 0; j < NU; j++) {
            d->Bd[i * NU + j] = E[i * na_aug + ns + j];
        }
    }
    free(aug);
    return d;
}

/* Nonlinear accelerations q'' over the full coordinates (frozen ones stay 0) at the full
 * state y with the load u (external + held), as SemisubModel.acceleration: the platform
 * load u - B q' - K q - Cr xr. */
static int accelerations(const State *s, const double *y, const double *u, double *qdd)
{
    double M[N * N], f[N], Ma[N * N], fa[N], mem[3] = {0.0, 0.0, 0.0};
    const double *q = y, *qd = y + N;
    int i, j, na = s->n_act;
    eom_mass_matrix(q, s->p, M);
    eom_forces(q, qd, s->p, f);
    if (s->memory) {
        memory_load(s, y, mem);
    }
    for (i = 0; i < 3; i++) {
        double bq = 0.0, kq = 0.0;
        for (j = 0; j < 3; j++) {
            M[i * N + j] += s->Ah[i * 3 + j];
            bq += s->Bh[i * 3 + j] * qd[j];
            kq += s->Kh[i * 3 + j] * q[j];
        }
        f[i] += u[i] - bq - kq - mem[i];
    }
    for (i = 0; i < na; i++) {
        for (j = 0; j < na; j++) {
            Ma[i * na + j] = M[s->act[i] * N + s->act[j]];
        }
        fa[i] = f[s->act[i]];
    }
    if (!all_finite(Ma, na * na) || !all_finite(fa, na) || gauss_solve(na, Ma, 1, fa) != 0) {
        return -1;
    }
    memset(qdd, 0, sizeof(double) * N);
    for (i = 0; i < na; i++) {
        qdd[s->act[i]] = fa[i];
    }
    return all_finite(qdd, N) ? 0 : -1;
}

/* y' of the full state: (q', q'', xr'), as SemisubModel.state_derivative. */
static int derivative(const State *s, const double *y, const double *u, double *dy)
{
    memcpy(dy, y + N, sizeof(double) * N);
    if (s->memory) {
        memory_rate(s, y, dy + NS);
    }
    return accelerations(s, y, u, dy + N);
}

#define DOPRI_SINGULAR 1
#define DOPRI_NONFINITE 2
#define DOPRI_UNDERFLOW 3
#define DOPRI_TOO_MANY 4

static const char *dopri_reason(int code)
{
    switch (code) {
    case DOPRI_SINGULAR:
        return "the mass matrix became singular or the accelerations non-finite";
    case DOPRI_NONFINITE:
        return "the error estimate became non-finite";
    case DOPRI_UNDERFLOW:
        return "the sub-step size underflowed (below 1e-12 of the communication step)";
    default:
        return "more than 100000 sub-steps were needed (use a shorter communication step)";
    }
}

/* Dormand-Prince 5(4) over dt of the full state (q, q', xr), as
 * floatdamp.mechanics.integrate.advance; 0 or a DOPRI_ code.
 * On failure s->k.y may hold a partial result: the caller restores it. */
static int dopri5(State *s, const double *u, double dt)
{
    static const double c_a[7][6] = {
        {0, 0, 0, 0, 0, 0},
        {1.0 / 5, 0, 0, 0, 0, 0},
        {3.0 / 40, 9.0 / 40, 0, 0, 0, 0},
        {44.0 / 45, -56.0 / 15, 32.0 / 9, 0, 0, 0},
        {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729, 0, 0},
        {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656, 0},
        {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
    static const double b5[7] = {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784,
                                 11.0 / 84, 0.0};
    static const double b4[7] = {5179.0 / 57600, 0.0, 7571.0 / 16695, 393.0 / 640,
                                 -92097.0 / 339200, 187.0 / 2100, 1.0 / 40};
    double k[7][NY], yi[NY], ynew[NY];
    double t = 0.0, h = s->k.h < dt ? s->k.h : dt;
    double *y = s->k.y;
    int step, st, i, j, ny = NS + (s->memory ? NR : 0); /* SemisubModel.n_state */
    if (derivative(s, y, u, k[0]) != 0) {
        return DOPRI_SINGULAR;
    }
    for (step = 0; step < MAX_SUBSTEPS; step++) {
        double h_try, err = 0.0;
        if (t >= dt * (1 - 1e-14)) {
            s->k.h = h;
            return 0;
        }
        h_try = h < dt - t ? h : dt - t;
        for (st = 1; st < 7; st++) {
            for (i = 0; i < ny; i++) {
                double acc = 0.0;
                for (j = 0; j < st; j++) {
                    acc += c_a[st][j] * k[j][i];
                }
                yi[i] = y[i] + h_try * acc;
            }
            if (derivative(s, yi, u, k[st]) != 0) {
                return DOPRI_SINGULAR;
            }
        }
        for (i = 0; i < ny; i++) {
            double acc = 0.0, e = 0.0, sc;
            for (j = 0; j < 6; j++) {
                acc += b5[j] * k[j][i];
            }
            for (j = 0; j < 7; j++) {
                e += (b5[j] - b4[j]) * k[j][i];
            }
            ynew[i] = y[i] + h_try * acc;
            sc = 1e-12 + 1e-10 * (fabs(y[i]) > fabs(ynew[i]) ? fabs(y[i]) : fabs(ynew[i]));
            err += (h_try * e / sc) * (h_try * e / sc);
        }
        err = sqrt(err / ny);
        if (!isfinite(err) || !all_finite(ynew, ny)) {
            return DOPRI_NONFINITE;
        }
        if (err <= 1.0) {
            double factor = err == 0.0 ? 5.0 : 0.9 * pow(err, -0.2);
            if (factor > 5.0) {
                factor = 5.0;
            }
            t += h_try;
            memcpy(y, ynew, sizeof(double) * (size_t)ny);
            memcpy(k[0], k[6], sizeof(double) * (size_t)ny);
            if (h_try == h) {
                h = h_try * factor;
            }
        } else {
            double factor = 0.9 * pow(err, -0.2);
            h = h_try * (factor > 0.2 ? factor : 0.2);
            /* underflow only when a rejected step shrinks below the interval's resolution
             * (an accepted tiny step, e.g. dt <= 1e-13, is legal) */
            if (h < 1e-12 * dt) {
                return DOPRI_UNDERFLOW;
            }
        }
    }
    return DOPRI_TOO_MANY;
}

/* Height of the hub above the CG, hub_height - zG (m): floatdamp.platform.Platform.hub_lever. */
static double hub_lever(const State *s)
{
    return DEF_HUB_HEIGHT - value_or(s, VR_ZG, DEF_ZG);
}

/* The generalised load about the CG (F_x N, F_z N, M_y N m) of the inputs with the platform
 * pitched by theta1 (rad): F_surge, F_heave, M_pitch plus the horizontal hub thrust F_hub
 * at hub_lever above the CG, whose moment is hub_lever cos(theta1) F_hub (Platform.hub_load).
 * The linear model uses theta1 = 0. */
static void load(const State *s, double theta1, double *u)
{
    double f_hub = s->k.val[VR_F_HUB];
    u[0] = s->k.val[VR_F_SURGE] + f_hub;
    u[1] = s->k.val[VR_F_HEAVE];
    u[2] = s->k.val[VR_M_PITCH] + hub_lever(s) * cos(theta1) * f_hub;
}

/* The outputs at the current state and inputs into out[N_OUT]; 0 if all are finite. The
 * nonlinear model's loads use the current pose plus the load held over the last step; its
 * hub motion is exact, the linear one's linearised (x1 + Zh theta1), as
 * PlatformStepper._output_vector / _linear_output_maps. The wave load in the loads: wave,
 * or when NULL the sea's at time (PlatformStepper._update_outputs; its linear hot path
 * gives the one held over the last sub-step, which doStep passes); the elevation output is
 * the sea's at the origin at time. */
static int compute_outputs(const State *s, double time, const double *wave, double *out)
{
    double u[NU], qdd[N], stroke[3], force[3], wl[3], zh = hub_lever(s);
    double zb = TWR_BASE_HEIGHT - value_or(s, VR_ZG, DEF_ZG), lh = DEF_HUB_HEIGHT - TWR_BASE_HEIGHT;
    double f_hub = s->k.val[VR_F_HUB];
    const double *q = s->k.y, *qd = s->k.y + N;
    int i, j;
    load(s, s->nonlinear ? q[2] : 0.0, u);
    if (wave == NULL) {
        wave_load(s->sea, time, wl);
        wave = wl;
    }
    if (s->nonlinear) {
        for (i = 0; i < NU; i++) {
            u[i] = u[i] + s->k.held[i] + wave[i];
        }
        if (accelerations(s, s->k.y, u, qdd) != 0) {
            return -1;
        }
    } else {
        const double *A = s->Alin, *B = s->Blin;
        double x[NY];
        int na = s->n_act, ns = s->nx;
        linear_from_full(s, s->k.y, x);
        memset(qdd, 0, sizeof qdd);
        for (i = 0; i < NU; i++) {
            u[i] = u[i] + wave[i];
        }
        for (i = 0; i < na; i++) {
            double acc = 0.0;
            for (j = 0; j < ns; j++) {
                acc += A[(na + i) * ns + j] * x[j];
            }
            for (j = 0; j < NU; j++) {
                acc += B[(na + i) * NU + j] * u[j];
            }
            qdd[s->act[i]] = acc;
        }
    }
    out[VR_SURGE - VR_OUT0] = q[0];
    out[VR_HEAVE - VR_OUT0] = q[1];
    out[VR_PITCH - VR_OUT0] = q[2];
    out[VR_SURGE_VELOCITY - VR_OUT0] = qd[0];
    out[VR_HEAVE_VELOCITY - VR_OUT0] = qd[1];
    out[VR_PITCH_VELOCITY - VR_OUT0] = qd[2];
    if (VR_STROKE_2 >= 0) {
        eom_strokes(q, stroke);
        eom_top_forces(q, qd, qdd, s->p, force);
        for (i = 0; i < 3; i++) {
            out[VR_STROKE_2 - VR_OUT0 + i] = stroke[i];
            out[VR_DAMPER_FORCE_2 - VR_OUT0 + i] = force[i];
        }
    }
    /* floatdamp.platform.tower_base_moment (exact pose) and tower_base_moment_linear */
    if (s->nonlinear) {
        const double c = cos(q[2]), sn = sin(q[2]);
        out[VR_HUB_SURGE - VR_OUT0] = q[0] + zh * sn;
        out[VR_HUB_VELOCITY - VR_OUT0] = qd[0] + zh * c * qd[2];
        out[VR_TOWER_BASE_MOMENT - VR_OUT0] =
            lh * c * f_hub + (TWR_SX * c + TWR_SZ * sn) * (HYD_G + qdd[1])
            - (TWR_SZ * c - TWR_SX * sn) * qdd[0] - (TWR_JB + zb * TWR_SZ) * qdd[2]
            - zb * TWR_SX * qd[2] * qd[2];
    } else {
        out[VR_HUB_SURGE - VR_OUT0] = q[0] + zh * q[2];
        out[VR_HUB_VELOCITY - VR_OUT0] = qd[0] + zh * qd[2];
        out[VR_TOWER_BASE_MOMENT - VR_OUT0] =
            HYD_G * TWR_SX + lh * f_hub + HYD_G * TWR_SZ * q[2] + TWR_SX * qdd[1]
            - TWR_SZ * qdd[0] - (TWR_JB + zb * TWR_SZ) * qdd[2];
    }
    out[VR_WAVE_ELEVATION - VR_OUT0] = wave_elevation(s->sea, time);
    /* fairlead tensions: MoorDyn's of its last step, the catenary's at this pose, else 0 */
    for (i = 0; i < MD_NLINES; i++) {
        out[VR_FAIRLEAD_TENSION_1 - VR_OUT0 + i] = s->moordyn ? s->md_tension[i] : 0.0;
    }
    if (s->catenary) {
        double mo[3], tension[MD_NLINES];
        char why[320];
        if (catenary_total(s, q, time, mo, tension, why, sizeof why) != 0) {
            out[VR_FAIRLEAD_TENSION_1 - VR_OUT0] = NAN; /* no catenary reaches this pose */
        } else {
            for (i = 0; i < MD_NLINES; i++) {
                out[VR_FAIRLEAD_TENSION_1 - VR_OUT0 + i] = tension[i];
            }
        }
    }
    return all_finite(out, N_OUT) ? 0 : -1;
}

/* Name of the first non-finite output, for messages. */
static const char *bad_output(const double *out)
{
    int i;
    for (i = 0; i < N_OUT; i++) {
        if (!isfinite(out[i])) {
            return VAR_NAME[VR_OUT0 + i];
        }
    }
    return "an acceleration";
}

static void commit_outputs(State *s, const double *out)
{
    memcpy(&s->k.val[VR_OUT0], out, sizeof(double) * N_OUT);
}

/* Build the model of an initialised state and its sea (into sea, unless it holds it
 * already) and check its outputs; 0 or -1 with why. */
static int prepare_stepping(State *s, Sea *sea, char *why, size_t len)
{
    double out[N_OUT];
    if (build_model(s, why, len) != 0) {
        return -1;
    }
    if (!sea_matches(sea, &s->k) && sea_build(sea, s, why, len) != 0) {
        return -1;
    }
    s->sea = sea;
    if (compute_outputs(s, s->k.time, NULL, out) != 0) {
        snprintf(why, len, "%s is not finite at the initial state for these parameters",
                 bad_output(out));
        return -1;
    }
    commit_outputs(s, out);
    return 0;
}

/* Add to the full state y the linear steady-state response to the sea at time t
 * (PlatformStepper._steady_wave_state): per component x_j = (i w_j I - A)^-1 B F_j, solved as
 * the real system [-A, -w I; w I, -A] (Re x_j, Im x_j) = (B Re F_j, B Im F_j), summed as
 * Re(x_j e^{i w_j t}). A is the linear model about rest (Alin: linear mooring only). 0 on
 * success, -1 if a system is singular or memory runs out. */
static int steady_wave_state(const State *s, const Sea *sea, double t, double *y)
{
    const int nx = s->nx, n2 = 2 * nx;
    double *M = (double *)malloc(sizeof(double) * (size_t)(n2 * n2 + n2 + 2 * nx));
    double *rhs, *x;
    int i, j, a, ok = 0;
    if (M == NULL) {
        return -1;
    }
    rhs = M + n2 * n2;
    x = rhs + n2;
    memset(x, 0, sizeof(double) * (size_t)nx);
    for (j = 0; j < sea->n && ok == 0; j++) {
        const double w = sea->omega[j], c = cos(w * t), sn = sin(w * t);
        memset(M, 0, sizeof(double) * (size_t)(n2 * n2));
        for (i = 0; i < nx; i++) {
            for (a = 0; a < nx; a++) {
                M[i * n2 + a] = -s->Alin[i * nx + a];
                M[(nx + i) * n2 + nx + a] = -s->Alin[i * nx + a];
            }
            M[i * n2 + nx + i] = -w;
            M[(nx + i) * n2 + i] = w;
            rhs[i] = rhs[nx + i] = 0.0;
            for (a = 0; a < NU; a++) {
                rhs[i] += s->Blin[i * NU + a] * sea->Fr[j][a];
                rhs[nx + i] += s->Blin[i * NU + a] * sea->Fi[j][a];
            }
        }
        ok = gauss_solve(n2, M, 1, rhs);
        for (i = 0; i < nx && ok == 0; i++) {
            x[i] += rhs[i] * c - rhs[nx + i] * sn;
        }
    }
    if (ok == 0) {
        double yw[NY];
        memset(yw, 0, sizeof yw);
        full_from_linear(s, x, yw);
        for (i = 0; i < NY; i++) {
            y[i] += yw[i];
        }
    }
    free(M);
    return ok;
}

/* ------------------------------------------------------------------ MoorDyn per instance */
/* The library and the private directory, loaded on first use. */
static int md_open(Component *c, char *why, size_t len)
{
    FdMoorDynConfig cfg;
    if (c->md.rt != NULL) {
        return 0;
    }
    if (c->md.state0 == NULL) {
        c->md.state0 = (uint64_t *)malloc(sizeof(uint64_t) * MD_STATE_WORDS);
        if (c->md.state0 == NULL) {
            snprintf(why, len, "%s", "MoorDyn: out of memory");
            return -1;
        }
    }
    cfg.lib_file = MD_LIB_FILE;
    cfg.input_file = MD_INPUT_FILE;
    cfg.resource_dir = c->resource_dir;
    cfg.n_dof = MD_NDOF;
    cfg.state_words = MD_STATE_WORDS;
    cfg.node_max_distance = MD_NODE_MAX_DISTANCE;
    cfg.node_max_speed = MD_NODE_MAX_SPEED;
    c->md.rt = fdmd_open(&cfg, why, len);
    return c->md.rt != NULL ? 0 : -1;
}

/* MoorDyn words of an FMU state: the layout known at build time (MD_COUNT_*), every real
 * finite and at most MD_REAL_MAX in magnitude. */
static int md_validate(const uint64_t *words, char *why, size_t len)
{
    return fdmd_validate(words, MD_STATE_WORDS, MD_COUNT_POS, MD_COUNT_VAL, MD_N_COUNTS,
                         MD_REAL_MAX, why, len);
}

/* Each line's fairlead tension (N): the magnitude of its force f on its coupled point
 * (mooring._point_tensions). */
static void point_tensions(const double *f, double *tension)
{
    int i;
    for (i = 0; i < MD_NLINES; i++) {
        tension[i] = sqrt(f[3 * i] * f[3 * i] + f[3 * i + 1] * f[3 * i + 1] +
                          f[3 * i + 2] * f[3 * i + 2]);
    }
}

/* What MoorDyn printed while building the lines, to the logger as information. */
static void log_md_messages(Component *c)
{
    const char *text = fdmd_messages(c->md.rt);
    if (text != NULL && text[0] != '\0') {
        logmsg(c, fmi2OK, "MoorDyn: %s", text);
    }
}

/* The static load at rest for the CG height of s, as MoorDynMooring's constructor: the
 * lines built at the undisplaced pose, their load about the CG there (levers not moved),
 * and that state (MoorDynMooring._state0). Computed once per CG height; leaves a live
 * system. */
static int md_static(Component *c, const State *s, char *why, size_t len)
{
    const double zero[3] = {0.0, 0.0, 0.0};
    double x[MD_NDOF], xd[MD_NDOF], f[MD_NDOF], lev[MD_NLINES][2];
    char inner[320];
    if (md_open(c, why, len) != 0) {
        return -1;
    }
    if (c->md.have_static && c->md.static_zG == s->zG && fdmd_ready(c->md.rt)) {
        return 0;
    }
    c->md.have_static = 0;
    fairleads(s, zero, zero, x, xd, lev);
    if (fdmd_build(c->md.rt, x, xd, f, why, len) != 0 ||
        fdmd_save(c->md.rt, c->md.state0, why, len) != 0) {
        return -1;
    }
    if (md_validate(c->md.state0, inner, sizeof inner) != 0) { /* self-check of the layout */
        if (snprintf(why, len, "the bundled MoorDyn library's state does not have the layout "
                     "the FMU was built for (%s)", inner) < 0) {
            why[0] = '\0';
        }
        return -1;
    }
    moment_sum(lev, f, c->md.static_load);
    point_tensions(f, c->md.static_tension);
    c->md.static_zG = s->zG;
    c->md.have_static = 1;
    log_md_messages(c);
    return 0;
}

/* The lines at the initial pose, as MoorDynMooring.initialize: at rest the equilibrium as
 * built (no new solve), else new lines in static equilibrium at the pose; their fairlead
 * tensions into tension. */
static int md_start(Component *c, const State *s, double *tension, char *why, size_t len)
{
    const double *q = s->k.y, *qd = s->k.y + N;
    double x[MD_NDOF], xd[MD_NDOF], f[MD_NDOF], lev[MD_NLINES][2];
    const char *dom;
    fairleads(s, q, qd, x, xd, lev);
    dom = check_mooring_domain(x, xd, 0.0);
    if (dom != NULL) {
        snprintf(why, len, "the initial pose is outside the MoorDyn mooring model: %s", dom);
        return -1;
    }
    if (md_static(c, s, why, len) != 0) {
        return -1;
    }
    c->md.broken = 0;
    if (q[0] == 0.0 && q[1] == 0.0 && q[2] == 0.0 && qd[0] == 0.0 && qd[1] == 0.0 &&
        qd[2] == 0.0) {
        memcpy(tension, c->md.static_tension, sizeof c->md.static_tension);
        return fdmd_load(c->md.rt, c->md.state0, why, len);
    }
    if (fdmd_build(c->md.rt, x, xd, f, why, len) != 0) {
        return -1;
    }
    point_tensions(f, tension);
    log_md_messages(c);
    return 0;
}

/* Step the lines over [t, t + dt] from the state's pose and rates; their load at t + dt
 * about the CG less the static load into mo and their fairlead tensions then into tension
 * (MoorDynMooring.step). 0 or -1 with why (the lines unchanged). */
static int md_step(Component *c, const State *s, double t, double dt, double *mo,
                   double *tension, char *why, size_t len)
{
    const double *q = s->k.y, *qd = s->k.y + N;
    double x[MD_NDOF], xd[MD_NDOF], f[MD_NDOF], lev[MD_NLINES][2], w;
    const char *dom;
    int i;
    if (c->md.broken || !fdmd_ready(c->md.rt) || !c->md.have_static) {
        snprintf(why, len, "%s", "the MoorDyn lines were lost after a failed step: restore an "
                 "FMU state or reset");
        return -1;
    }
    if (dt > MD_DT_MAX) {
        snprintf(why, len, "communication step size = %g s is not allowed with mooring_model "
                 "= 2: expected at most %g s", dt, MD_DT_MAX);
        return -1;
    }
    fairleads(s, q, qd, x, xd, lev);
    dom = check_mooring_domain(x, xd, dt);
    if (dom != NULL) {
        snprintf(why, len, "the platform left the MoorDyn mooring model: %s", dom);
        return -1;
    }
    if (fdmd_step(c->md.rt, x, xd, t, dt, f, why, len) != 0) {
        if (!fdmd_ready(c->md.rt)) {
            c->md.broken = 1;
        }
        return -1;
    }
    /* the forces at t + dt act where MoorDyn moved the fairleads (r + v dt); the CG moved by
     * v_G dt, so each lever turned by (omega x lever) dt */
    w = qd[2] * dt;
    for (i = 0; i < MD_NLINES; i++) {
        double lx = lev[i][0], lz = lev[i][1];
        lev[i][0] = lx + w * lz;
        lev[i][1] = lz - w * lx;
    }
    moment_sum(lev, f, mo);
    for (i = 0; i < 3; i++) {
        mo[i] = mo[i] - c->md.static_load[i];
    }
    point_tensions(f, tension);
    return 0;
}

static void md_undo(Component *c)
{
    if (fdmd_undo(c->md.rt) != 0) {
        c->md.broken = 1;
    }
}

/* Take back the MoorDyn steps of a rejected doStep: `moved` steps of its n_sub (the lines
 * were saved in md.undo at its start when n_sub > 1). */
static void undo_mooring(Component *c, int moved, long n_sub)
{
    char why[400];
    if (moved == 0) {
        return;
    }
    if (n_sub == 1) {
        md_undo(c);
    } else if (fdmd_load(c->md.rt, c->md.undo, why, sizeof why) != 0) {
        c->md.broken = 1;
    }
}

/* ------------------------------------------------------------------ variables */
static const char *check_value(int vr, double v, char *buf, size_t len)
{
    double lo = VAR_MIN[vr], hi = VAR_MAX[vr];
    int lo_open = VAR_LO_OPEN[vr];
    const char *allowed = VAR_ALLOWED[vr];
    char omega_allowed[96];
    if (VAR_TYPE[vr] == TYPE_BOOLEAN) {
        if (v != 0.0 && v != 1.0) {
            snprintf(buf, len, "%s = %.17g is not allowed: expected true or false", VAR_NAME[vr], v);
            return buf;
        }
        return NULL;
    }
    if (VAR_TYPE[vr] == TYPE_INTEGER) {
        if (!(v >= lo && v <= hi) || v != floor(v)) {
            snprintf(buf, len, "%s = %.17g is not allowed: expected %s", VAR_NAME[vr], v, allowed);
            return buf;
        }
        return NULL;
    }
    if (vr == VR_HYDRO_OMEGA) {
        lo = HYD_OMEGA[0];
        hi = HYD_OMEGA[HYD_NW - 1];
        lo_open = 0;
        snprintf(omega_allowed, sizeof omega_allowed, "[%g, %g] (the hydrodynamic data)", lo, hi);
        allowed = omega_allowed;
    }
    if (isnan(v) || isinf(v) || v < lo || v > hi || (lo_open && v == lo)) {
        snprintf(buf, len, "%s = %.17g is not allowed: expected %s %s", VAR_NAME[vr], v,
                 allowed, VAR_UNIT[vr]);
        return buf;
    }
    return NULL;
}

static const char *TYPE_NAMES[3] = {"Real", "Integer", "Boolean"};

static fmi2Status set_value(Component *c, fmi2ValueReference vr, double v)
{
    char buf[320], why[400];
    double out[N_OUT];
    const char *msg;
    State *s = &c->s;
    int caus = VAR_CAUSALITY[vr];
    if (caus == CAUSALITY_OUTPUT) {
        return fail(c, "%s is an output: it cannot be set", VAR_NAME[vr]);
    }
    if (s->k.phase == PHASE_TERMINATED) {
        return fail(c, "%s cannot be set after fmi2Terminate (call fmi2Reset first)", VAR_NAME[vr]);
    }
    if (s->k.phase == PHASE_STEPPING && caus == CAUSALITY_FIXED) {
        if (v == s->k.val[vr]) {
            return fmi2OK; /* re-setting the current value changes nothing */
        }
        return fail(c, "%s is a fixed parameter: set it before fmi2ExitInitializationMode "
                    "(the value %.17g is kept)", VAR_NAME[vr], s->k.val[vr]);
    }
    msg = check_value((int)vr, v, buf, sizeof buf);
    if (msg != NULL) {
        s->k.refused[vr] = 1;
        return fail(c, "%s", msg);
    }
    if (s->k.phase == PHASE_STEPPING && caus == CAUSALITY_TUNABLE) {
        State *trial = (State *)malloc(sizeof(State));
        int bad;
        if (trial == NULL) {
            return fail(c, "%s: out of memory", VAR_NAME[vr]);
        }
        *trial = *s;
        trial->k.val[vr] = v;
        bad = build_model(trial, why, sizeof why) != 0;
        if (!bad && compute_outputs(trial, trial->k.time, NULL, out) != 0) {
            snprintf(why, sizeof why, "%s would not be finite", bad_output(out));
            bad = 1;
        }
        if (bad) {
            free(trial);
            s->k.refused[vr] = 1;
            return fail(c, "%s = %.17g is refused: %s; the value %.17g is kept", VAR_NAME[vr], v,
                        why, s->k.val[vr]);
        }
        commit_outputs(trial, out);
        trial->k.refused[vr] = 0;
        *s = *trial; /* keeps the physical state */
        free(trial);
        return fmi2OK;
    }
    if (s->k.phase == PHASE_STEPPING && caus == CAUSALITY_INPUT) {
        double old = s->k.val[vr];
        s->k.val[vr] = v;
        if (compute_outputs(s, s->k.time, NULL, out) != 0) {
            s->k.val[vr] = old;
            s->k.refused[vr] = 1;
            return fail(c, "%s = %.17g is refused: %s would not be finite; the value %.17g is kept",
                        VAR_NAME[vr], v, bad_output(out), old);
        }
        commit_outputs(s, out);
        s->k.refused[vr] = 0;
        return fmi2OK;
    }
    s->k.val[vr] = v;
    s->k.refused[vr] = 0;
    return fmi2OK;
}

static int first_refused(const State *s)
{
    int i;
    for (i = 0; i < N_VARS; i++) {
        if (s->k.refused[i]) {
            return i;
        }
    }
    return -1;
}

static void set_defaults(State *s)
{
    int i;
    memset(s, 0, sizeof *s);
    for (i = 0; i < N_VARS; i++) {
        s->k.val[i] = VAR_START[i];
    }
    s->k.h = 0.01;
    s->k.phase = PHASE_INSTANTIATED;
}

/* ------------------------------------------------------------------ FMU states */
/* Serialised layout (native byte order):
 *   tag[16] "floatdamp-fmus2", guid[sizeof MODEL_GUID], int32 n_vars, int32 ny,
 *   int32 phase, int32 md_words (MD_STATE_WORDS or 0), double time, double h,
 *   double held[3], double val[N_VARS], double y[NY], uint8 refused[N_VARS],
 *   then md_words uint64 words of MoorDyn's own state (only for a stepping state with
 *   mooring_model = 2). */
static const char SER_TAG[16] = "floatdamp-fmus2";
#define SER_OFF_GUID 16
#define SER_OFF_INTS (SER_OFF_GUID + sizeof(MODEL_GUID))
#define SER_OFF_DBL (SER_OFF_INTS + 4 * sizeof(int))
#define SER_N_DBL (5 + N_VARS + NY)
#define SER_OFF_REF (SER_OFF_DBL + SER_N_DBL * sizeof(double))
#define SER_OFF_MD (SER_OFF_REF + N_VARS)
#define SER_SIZE_MD (SER_OFF_MD + MD_STATE_WORDS * sizeof(uint64_t))

/* A state carries MoorDyn's lines exactly when it is stepping with mooring_model = 2. */
static int needs_md(const Core *k)
{
    return k->phase == PHASE_STEPPING && k->val[VR_MOORING_MODEL] == 2.0;
}

static size_t serialized_size(const Core *k)
{
    return needs_md(k) ? SER_SIZE_MD : SER_OFF_MD;
}

static int is_own_snapshot(const Component *c, const void *p)
{
    const Snapshot *it;
    for (it = c->snapshots; it != NULL; it = it->next) {
        if ((const void *)it == p) {
            return 1;
        }
    }
    return 0;
}

/* Every field of a primary state in range; 0 or -1 with why. */
static int validate_core(const Core *k, char *why, size_t len)
{
    char buf[320];
    int i, memory, held_possible;
    if (k->phase < PHASE_INSTANTIATED || k->phase > PHASE_TERMINATED) {
        snprintf(why, len, "phase %d is not a valid FMI phase", k->phase);
        return -1;
    }
    if (!isfinite(k->time) || !(k->h > 0.0) || !isfinite(k->h)) {
        snprintf(why, len, "time %g s or sub-step %g s is not valid", k->time, k->h);
        return -1;
    }
    if (!all_finite(k->y, NY)) {
        snprintf(why, len, "%s", "the mechanical state is not finite");
        return -1;
    }
    if (!all_finite(k->held, 3)) {
        snprintf(why, len, "%s", "the held drag and mooring load is not finite");
        return -1;
    }
    for (i = 0; i < N_VARS; i++) {
        if (k->refused[i] > 1 || (k->refused[i] && VAR_CAUSALITY[i] == CAUSALITY_OUTPUT)) {
            snprintf(why, len, "the refusal flag of %s is not valid", VAR_NAME[i]);
            return -1;
        }
        if (VAR_CAUSALITY[i] == CAUSALITY_OUTPUT) {
            if (!isfinite(k->val[i])) {
                snprintf(why, len, "output %s is not finite", VAR_NAME[i]);
                return -1;
            }
        } else if (check_value(i, k->val[i], buf, sizeof buf) != NULL) {
            snprintf(why, len, "%s", buf);
            return -1;
        }
    }
    /* parts a model does not have are empty */
    memory = k->val[VR_RADIATION_MODEL] == 1.0;
    held_possible = k->val[VR_VISCOUS_DRAG] != 0.0 || k->val[VR_MOORING_MODEL] == 2.0 ||
                    k->val[VR_MOORING_MODEL] == 3.0;
    for (i = NS; i < NY; i++) {
        if (!memory && k->y[i] != 0.0) {
            snprintf(why, len, "%s", "radiation memory states without radiation_model = 1");
            return -1;
        }
    }
    if (!held_possible && (k->held[0] != 0.0 || k->held[1] != 0.0 || k->held[2] != 0.0)) {
        snprintf(why, len, "%s", "a held load without viscous drag or a MoorDyn or catenary "
                 "mooring");
        return -1;
    }
    return 0;
}

/* Make a validated primary state (and MoorDyn words md, NULL without MoorDyn) the
 * instance's state, rebuilding the model. The MoorDyn words go into the lines last, when
 * nothing else can fail. */
static fmi2Status restore_core(Component *c, const Core *k, const uint64_t *md,
                               const char *what)
{
    char why[400];
    State *trial;
    Sea *sea = c->sea;
    if (validate_core(k, why, sizeof why) != 0) {
        return fail(c, "%s: the FMU state is not valid (%s); the instance is unchanged", what, why);
    }
    if ((md != NULL) != needs_md(k) || (md != NULL && md_validate(md, why, sizeof why) != 0)) {
        return fail(c, "%s: the FMU state is not valid (%s); the instance is unchanged", what,
                    md != NULL || !needs_md(k) ? why : "MoorDyn's line state is missing");
    }
    trial = (State *)malloc(sizeof(State));
    if (trial == NULL) {
        return fail(c, "%s: out of memory", what);
    }
    set_defaults(trial);
    trial->k = *k;
    trial->sea = c->sea;
    memcpy(trial->md_tension, &k->val[VR_FAIRLEAD_TENSION_1], sizeof trial->md_tension);
    /* another sea is built aside: the instance keeps its own until the restore succeeds */
    if (k->phase >= PHASE_STEPPING && !sea_matches(c->sea, k) &&
        (sea = (Sea *)calloc(1, sizeof(Sea))) == NULL) {
        free(trial);
        return fail(c, "%s: out of memory", what);
    }
    if (k->phase >= PHASE_STEPPING && prepare_stepping(trial, sea, why, sizeof why) != 0) {
        free(trial);
        if (sea != c->sea) {
            sea_free(sea);
        }
        return fail(c, "%s: the FMU state cannot be simulated (%s); the instance is unchanged",
                    what, why);
    }
    if (md != NULL) {
        unsigned long gen = fdmd_generation(c->md.rt);
        int had = c->md.rt != NULL;
        if (md_static(c, trial, why, sizeof why) != 0 ||
            fdmd_load(c->md.rt, md, why, sizeof why) != 0) {
            free(trial);
            if (sea != c->sea) {
                sea_free(sea);
            }
            if (needs_md(&c->s.k) && (!had || fdmd_generation(c->md.rt) != gen)) {
                c->md.broken = 1; /* the instance's own lines were replaced on the way */
                return fail(c, "%s: MoorDyn's lines cannot be restored (%s); the instance "
                            "keeps its state but must be restored or reset before it steps",
                            what, why);
            }
            return fail(c, "%s: MoorDyn's lines cannot be restored (%s); the instance is "
                        "unchanged", what, why);
        }
    }
    if (md != NULL) {
        c->md.broken = 0;
    }
    if (sea != c->sea) {
        sea_free(c->sea);
        c->sea = sea;
    }
    c->s = *trial;
    c->s.sea = c->sea;
    free(trial);
    return fmi2OK;
}

/* The instance's state into a snapshot (MoorDyn's lines serialised when needed). */
static int take_snapshot(Component *c, Snapshot *snap, char *why, size_t len)
{
    uint64_t *md = snap->md;
    if (needs_md(&c->s.k)) {
        if (c->md.broken || !fdmd_ready(c->md.rt)) {
            snprintf(why, len, "%s", "the MoorDyn lines were lost after a failed step");
            return -1;
        }
        if (md == NULL && (md = (uint64_t *)malloc(sizeof(uint64_t) * MD_STATE_WORDS)) == NULL) {
            snprintf(why, len, "%s", "out of memory");
            return -1;
        }
        if (fdmd_save(c->md.rt, md, why, len) != 0) {
            if (md != snap->md) {
                free(md);
            }
            return -1;
        }
    } else {
        free(md);
        md = NULL;
    }
    snap->md = md;
    snap->k = c->s.k;
    return 0;
}

static void free_snapshot(Snapshot *snap)
{
    free(snap->md);
    free(snap);
}

/* ------------------------------------------------------------------ live instances */
/* Every instance handed out by fmi2Instantiate and not yet freed: a call with any other
 * pointer (freed, made up, NULL) returns fmi2Error without touching it, and a second
 * fmi2FreeInstance does nothing. Such a call cannot be logged: the logger was the freed
 * instance's. A freed address that malloc hands out again for a new instance is that new
 * instance (it cannot be told apart). Hosts may instantiate and free from several threads:
 * a spin lock (GCC's atomic builtins; C99 has no threads) guards the list. */
static void **live = NULL;
static size_t n_live = 0, cap_live = 0;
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

/* 0 on success, -1 out of memory. */
static int live_add(void *c)
{
    int rc = 0;
    live_lock();
    if (n_live == cap_live) {
        size_t cap = cap_live ? 2 * cap_live : 16;
        void **grown = (void **)realloc(live, cap * sizeof *grown);
        if (grown == NULL) {
            rc = -1;
        } else {
            live = grown;
            cap_live = cap;
        }
    }
    if (rc == 0) {
        live[n_live++] = c;
    }
    live_unlock();
    return rc;
}

/* 1 if c is a live instance; with remove, it is no longer one afterwards. */
static int live_find(const void *c, int remove)
{
    size_t i;
    int found = 0;
    if (c == NULL) {
        return 0;
    }
    live_lock();
    for (i = n_live; i-- > 0;) {
        if (live[i] == c) {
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

/* ------------------------------------------------------------------ FMI functions */
#define CHECK_COMPONENT(c)                                                                     \
    do {                                                                                       \
        if (!live_find((c), 0)) {                                                              \
            return fmi2Error;                                                                  \
        }                                                                                      \
    } while (0)

static const char *PHASE_NAMES[4] = {"instantiated", "initialisation mode", "stepping",
                                     "terminated"};

static fmi2Status wrong_phase(Component *c, const char *function, const char *expected)
{
    return fail(c, "%s is not allowed now: the instance is %s (%s)", function,
                PHASE_NAMES[c->s.k.phase], expected);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

static int category_bit(const char *name)
{
    if (name == NULL) {
        return 0;
    }
    if (strcmp(name, "logStatusError") == 0) {
        return CAT_ERROR;
    }
    if (strcmp(name, "logStatusDiscard") == 0) {
        return CAT_DISCARD;
    }
    if (strcmp(name, "logAll") == 0) {
        return CAT_ALL;
    }
    return 0;
}

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Component *c = (Component *)comp;
    int mask = 0;
    size_t i;
    CHECK_COMPONENT(c);
    if (nCategories > 0 && categories == NULL) {
        return fail(c, "fmi2SetDebugLogging: %u categories but no array", (unsigned)nCategories);
    }
    for (i = 0; i < nCategories; i++) {
        int bit = category_bit(categories[i]);
        if (bit == 0) {
            return fail(c, "fmi2SetDebugLogging: unknown log category \"%s\" (expected "
                        "logStatusError, logStatusDiscard or logAll)",
                        categories[i] != NULL ? categories[i] : "(null)");
        }
        mask |= bit;
    }
    c->logging_on = loggingOn ? 1 : 0;
    c->categories = nCategories > 0 ? mask : CAT_ALL;
    return fmi2OK;
}

static int hex_digit(char ch)
{
    return ch >= '0' && ch <= '9' ? ch - '0' : ch >= 'a' && ch <= 'f' ? ch - 'a' + 10
         : ch >= 'A' && ch <= 'F' ? ch - 'A' + 10 : -1;
}

/* fmuResourceLocation (a file URI, RFC 8089: file:///path, file://localhost/path or
 * file:/path, percent-encoded) as a local path; NULL if it is not one (the MoorDyn input is
 * then looked for next to the binary). */
static char *resource_path(const char *uri)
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
        if (*p != '/') {
            return NULL; /* another host */
        }
    }
    if (*p != '/') {
        return NULL;
    }
    out = o = (char *)malloc(strlen(p) + 1);
    if (out == NULL) {
        return NULL;
    }
    for (; *p != '\0'; p++) {
        if (*p == '%' && hex_digit(p[1]) >= 0 && hex_digit(p[2]) >= 0) {
            *o++ = (char)(16 * hex_digit(p[1]) + hex_digit(p[2]));
            p += 2;
        } else {
            *o++ = *p;
        }
    }
    *o = '\0';
    while (o > out + 1 && o[-1] == '/') { /* no trailing slash */
        *--o = '\0';
    }
    return out;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    Component *c;
    const char *name = instanceName != NULL ? instanceName : MODEL_IDENTIFIER;
    (void)visible;
    if (functions == NULL) {
        return NULL;
    }
    if (fmuType != fmi2CoSimulation || fmuGUID == NULL || strcmp(fmuGUID, MODEL_GUID) != 0) {
        if (functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "%s", fmuType != fmi2CoSimulation
                                        ? MODEL_IDENTIFIER " is a co-simulation FMU only: "
                                                           "model exchange is not provided"
                                        : "wrong GUID for " MODEL_IDENTIFIER ": expected "
                                          MODEL_GUID);
        }
        return NULL;
    }
    c = (Component *)calloc(1, sizeof(Component));
    if (c == NULL) {
        if (functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "%s", "fmi2Instantiate: out of memory");
        }
        return NULL;
    }
    c->sea = (Sea *)calloc(1, sizeof(Sea));
    if (c->sea == NULL) {
        free(c);
        if (functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "%s", "fmi2Instantiate: out of memory");
        }
        return NULL;
    }
    c->cb = *functions;
    c->resource_dir = resource_path(fmuResourceLocation);
    snprintf(c->instance_name, sizeof c->instance_name, "%s", name);
    c->logging_on = loggingOn ? 1 : 0;
    c->categories = CAT_ALL;
    set_defaults(&c->s);
    if (live_add(c) != 0) {
        sea_free(c->sea);
        free(c->resource_dir);
        free(c);
        if (functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "%s", "fmi2Instantiate: out of memory");
        }
        return NULL;
    }
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    Component *c = (Component *)comp;
    Snapshot *it, *next;
    if (!live_find(c, 1)) { /* NULL, made up or already freed: nothing to free */
        return;
    }
    for (it = c->snapshots; it != NULL; it = next) { /* states the host did not free */
        next = it->next;
        free_snapshot(it);
    }
    fdmd_close(c->md.rt); /* MoorDyn's system, library and private directory */
    free(c->md.state0);
    free(c->md.undo);
    sea_free(c->sea);
    free(c->resource_dir);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Component *c = (Component *)comp;
    CHECK_COMPONENT(c);
    (void)toleranceDefined;
    (void)tolerance; /* the integrator's tolerance is fixed (rtol 1e-10) */
    if (c->s.k.phase != PHASE_INSTANTIATED) {
        return wrong_phase(c, "fmi2SetupExperiment", "it must come right after fmi2Instantiate "
                           "or fmi2Reset");
    }
    if (!isfinite(startTime)) {
        return fail(c, "fmi2SetupExperiment: startTime = %g s is not finite", startTime);
    }
    if (stopTimeDefined && !(stopTime >= startTime)) {
        return fail(c, "fmi2SetupExperiment: stopTime = %g s is before startTime = %g s",
                    stopTime, startTime);
    }
    c->s.k.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    Component *c = (Component *)comp;
    CHECK_COMPONENT(c);
    if (c->s.k.phase != PHASE_INSTANTIATED) {
        return wrong_phase(c, "fmi2EnterInitializationMode", "expected once after "
                           "fmi2Instantiate or fmi2Reset");
    }
    c->s.k.phase = PHASE_INIT;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Component *c = (Component *)comp;
    State *s;
    char why[400];
    int bad;
    CHECK_COMPONENT(c);
    s = &c->s;
    if (s->k.phase != PHASE_INIT) {
        return wrong_phase(c, "fmi2ExitInitializationMode",
                           "expected after fmi2EnterInitializationMode");
    }
    bad = first_refused(s);
    if (bad >= 0) {
        return fail(c, "initialisation failed: %s holds a refused value: set a valid one",
                    VAR_NAME[bad]);
    }
    memset(s->k.y, 0, sizeof s->k.y);
    memset(s->k.held, 0, sizeof s->k.held);
    s->k.y[0] = s->k.val[VR_X1_0];
    s->k.y[1] = s->k.val[VR_Z1_0];
    s->k.y[2] = s->k.val[VR_THETA1_0];
    s->k.h = 0.01;
    memset(s->md_tension, 0, sizeof s->md_tension);
    if (prepare_stepping(s, c->sea, why, sizeof why) != 0) {
        return fail(c, "initialisation failed: %s; the instance stays in initialisation mode",
                    why);
    }
    if (s->k.val[VR_WAVE_STEADY_START] != 0.0 && s->sea != NULL && s->sea->n > 0) {
        double out[N_OUT];
        if (steady_wave_state(s, s->sea, s->k.time, s->k.y) != 0) {
            return fail(c, "initialisation failed: wave_steady_start: the linear model's "
                        "response to the sea could not be solved; the instance stays in "
                        "initialisation mode");
        }
        if (compute_outputs(s, s->k.time, NULL, out) != 0) {
            return fail(c, "initialisation failed: %s is not finite at the initial state; the "
                        "instance stays in initialisation mode", bad_output(out));
        }
        commit_outputs(s, out);
    }
    if (
        (s->moordyn && md_start(c, s, s->md_tension, why, sizeof why) != 0) ||
        (s->catenary && catenary_start(s, why, sizeof why) != 0)) {
        return fail(c, "initialisation failed: %s; the instance stays in initialisation mode",
                    why);
    }
    if (s->moordyn) { /* the outputs again, with the lines' tensions */
        double out[N_OUT];
        if (compute_outputs(s, s->k.time, NULL, out) != 0) {
            return fail(c, "initialisation failed: %s is not finite at the initial state; the "
                        "instance stays in initialisation mode", bad_output(out));
        }
        commit_outputs(s, out);
    }
    s->k.phase = PHASE_STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    Component *c = (Component *)comp;
    CHECK_COMPONENT(c);
    if (c->s.k.phase != PHASE_STEPPING) {
        return wrong_phase(c, "fmi2Terminate", c->s.k.phase == PHASE_TERMINATED
                                                    ? "it was already terminated"
                                                    : "expected after fmi2ExitInitializationMode");
    }
    c->s.k.phase = PHASE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    Component *c = (Component *)comp;
    CHECK_COMPONENT(c);
    set_defaults(&c->s); /* FMU states of this instance stay valid */
    return fmi2OK;
}

/* 1 if the arrays are usable and every vr names a variable of the wanted type; logs if not. */
static int valid_refs(Component *c, const fmi2ValueReference vr[], size_t nvr, const void *value,
                      int type, const char *function)
{
    size_t i;
    if (nvr > 0 && (vr == NULL || value == NULL)) {
        fail(c, "%s: NULL value-reference or value array", function);
        return 0;
    }
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= N_VARS || VAR_TYPE[vr[i]] != type) {
            fail(c, "%s: no %s variable with value reference %u", function, TYPE_NAMES[type],
                 (unsigned)vr[i]);
            return 0;
        }
    }
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    Component *c = (Component *)comp;
    size_t i;
    CHECK_COMPONENT(c);
    if (!valid_refs(c, vr, nvr, value, TYPE_REAL, "fmi2GetReal")) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        value[i] = c->s.k.val[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    Component *c = (Component *)comp;
    size_t i;
    CHECK_COMPONENT(c);
    if (!valid_refs(c, vr, nvr, value, TYPE_INTEGER, "fmi2GetInteger")) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        value[i] = (fmi2Integer)c->s.k.val[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    Component *c = (Component *)comp;
    size_t i;
    CHECK_COMPONENT(c);
    if (!valid_refs(c, vr, nvr, value, TYPE_BOOLEAN, "fmi2GetBoolean")) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        value[i] = c->s.k.val[vr[i]] != 0.0 ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    Component *c = (Component *)comp;
    fmi2Status status = fmi2OK;
    size_t i;
    CHECK_COMPONENT(c);
    if (!valid_refs(c, vr, nvr, value, TYPE_REAL, "fmi2SetReal")) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        if (set_value(c, vr[i], value[i]) != fmi2OK) {
            status = fmi2Error;
        }
    }
    return status;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    Component *c = (Component *)comp;
    fmi2Status status = fmi2OK;
    size_t i;
    CHECK_COMPONENT(c);
    if (!valid_refs(c, vr, nvr, value, TYPE_INTEGER, "fmi2SetInteger")) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        if (set_value(c, vr[i], (double)value[i]) != fmi2OK) {
            status = fmi2Error;
        }
    }
    return status;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    Component *c = (Component *)comp;
    fmi2Status status = fmi2OK;
    size_t i;
    CHECK_COMPONENT(c);
    if (!valid_refs(c, vr, nvr, value, TYPE_BOOLEAN, "fmi2SetBoolean")) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        if (set_value(c, vr[i], value[i] ? 1.0 : 0.0) != fmi2OK) {
            status = fmi2Error;
        }
    }
    return status;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    Component *c = (Component *)comp;
    CHECK_COMPONENT(c);
    (void)vr;
    (void)value;
    if (nvr == 0) {
        return fmi2OK;
    }
    return fail(c, "fmi2GetString: %s has no String variables", MODEL_IDENTIFIER);
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    Component *c = (Component *)comp;
    CHECK_COMPONENT(c);
    (void)vr;
    (void)value;
    if (nvr == 0) {
        return fmi2OK;
    }
    return fail(c, "fmi2SetString: %s has no String variables", MODEL_IDENTIFIER);
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Component *c = (Component *)comp;
    State *s;
    double u[NU], x[NY], xn[NY], saved[NY], saved_held[3], out[N_OUT], saved_h, h_sub;
    double saved_tension[MD_NLINES];
    double t = currentCommunicationPoint, dt = communicationStepSize;
    int i, j, bad, moved = 0;
    long n_sub, sub;
    (void)noSetFMUStatePriorToCurrentPoint;
    CHECK_COMPONENT(c);
    s = &c->s;
    if (s->k.phase != PHASE_STEPPING) {
        return wrong_phase(c, "fmi2DoStep", s->k.phase == PHASE_TERMINATED
                                                 ? "no step after fmi2Terminate"
                                                 : "expected after fmi2ExitInitializationMode");
    }
    bad = first_refused(s);
    if (bad >= 0) {
        return fail(c, "doStep refused: %s holds a refused value: set a valid one", VAR_NAME[bad]);
    }
    if (!isfinite(t)) {
        return fail(c, "doStep: currentCommunicationPoint = %g s is not finite", t);
    }
    if (!(fabs(t - s->k.time) <= 1e-9 * (fabs(s->k.time) > 1.0 ? fabs(s->k.time) : 1.0))) {
        return fail(c, "doStep: currentCommunicationPoint = %.17g s does not continue the last "
                    "communication point %.17g s (restore an FMU state to go back)", t,
                    s->k.time);
    }
    if (!(dt > 0.0) || !isfinite(dt) || !isfinite(t + dt)) {
        return fail(c, "doStep: communication step size = %g s is not allowed: expected a "
                    "finite value > 0 s", dt);
    }
    if (dt > MAX_STEP) {
        return fail(c, "doStep: communication step size = %g s is not allowed: expected at most "
                    "%g s", dt, MAX_STEP);
    }
    n_sub = wave_substeps(s->sea, dt);
    if (n_sub == 0) {
        return fail(c, "doStep: communication step size = %g s is not allowed with waves: "
                    "expected at most %g s (%d sub-steps of %g s)", dt,
                    MAX_SUBSTEPS * WAVE_SUBSTEP, MAX_SUBSTEPS, WAVE_SUBSTEP);
    }
    h_sub = dt / (double)n_sub;
    memcpy(saved, s->k.y, sizeof saved);
    memcpy(saved_held, s->k.held, sizeof saved_held);
    memcpy(saved_tension, s->md_tension, sizeof saved_tension);
    saved_h = s->k.h;
    if (s->nonlinear) {
        /* PlatformStepper._step / _nonlinear_substep: per (sub-)step the inputs on the pose
         * at its start plus the wave load at its middle, and the loads coupled once, from
         * the state at its start: the drag (in the waves' water velocity then), then
         * MoorDyn's lines over it; all held over the integration */
        char why[400];
        if (s->moordyn && n_sub > 1) { /* several MoorDyn steps: keep the lines to go back */
            if (c->md.undo == NULL &&
                (c->md.undo = (uint64_t *)malloc(sizeof(uint64_t) * MD_STATE_WORDS)) == NULL) {
                return fail(c, "%s", "doStep: out of memory");
            }
            if (c->md.broken || !fdmd_ready(c->md.rt) ||
                fdmd_save(c->md.rt, c->md.undo, why, sizeof why) != 0) {
                return fail(c, "mooring step failed at t = %g s with step %g s: %s; step "
                            "rejected", t, dt, c->md.broken || !fdmd_ready(c->md.rt)
                            ? "the MoorDyn lines were lost after a failed step: restore an FMU "
                              "state or reset" : why);
            }
        }
        for (sub = 0; sub < n_sub; sub++) {
            double ti = t + (double)sub * h_sub, held[3] = {0.0, 0.0, 0.0}, ua[NU], wl[3];
            const char *failure = NULL;
            int code = 0;
            load(s, s->k.y[2], u);
            wave_load(s->sea, ti + 0.5 * h_sub, wl);
            for (i = 0; i < NU; i++) {
                u[i] = u[i] + wl[i];
            }
            if (s->drag) {
                drag_load(s, s->k.y, s->k.y + N, ti, held);
            }
            if (s->catenary) {
                double mo[3];
                if (catenary_load(s, ti, mo, why, sizeof why) != 0) {
                    failure = why;
                } else {
                    for (i = 0; i < 3; i++) {
                        held[i] = held[i] + mo[i];
                    }
                }
            }
            if (s->moordyn) {
                double mo[3];
                if (md_step(c, s, ti, h_sub, mo, s->md_tension, why, sizeof why) != 0) {
                    failure = why;
                } else {
                    moved++;
                    for (i = 0; i < 3; i++) {
                        held[i] = held[i] + mo[i];
                    }
                }
            }
            if (failure == NULL) {
                for (i = 0; i < NU; i++) {
                    ua[i] = u[i] + held[i];
                }
                code = dopri5(s, ua, h_sub);
            }
            if (failure != NULL || code != 0) {
                memcpy(s->k.y, saved, sizeof saved);
                memcpy(s->k.held, saved_held, sizeof saved_held);
                memcpy(s->md_tension, saved_tension, sizeof saved_tension);
                s->k.h = saved_h;
                undo_mooring(c, moved, n_sub);
                if (failure != NULL) {
                    return fail(c, "mooring step failed at t = %g s with step %g s: %s; step "
                                "rejected", ti, h_sub, failure);
                }
                return fail(c, "the nonlinear integration failed at t = %g s with step %g s: "
                            "%s; step rejected", ti, h_sub, dopri_reason(code));
            }
            memcpy(s->k.held, held, sizeof held);
        }
        bad = !all_finite(s->k.y, NY) ? 1
            : compute_outputs(s, t + dt, NULL, out) != 0 ? 2 : 0;
    } else {
        /* PlatformStepper.step's linear hot path: equal zero-order-hold sub-steps, each
         * with the inputs plus the wave load at its middle; the outputs with the load of
         * the last one */
        int ns = s->nx;
        double uw[NU], wl[3] = {0.0, 0.0, 0.0};
        Discretisation *d = discretisation(s, h_sub);
        if (d == NULL) {
            return fail(c, "the zero-order-hold discretisation overflows for step %g s at "
                        "t = %g s; step rejected", h_sub, t);
        }
        load(s, 0.0, u);
        linear_from_full(s, s->k.y, x);
        for (sub = 0; sub < n_sub; sub++) {
            wave_load(s->sea, t + ((double)sub + 0.5) * h_sub, wl);
            for (i = 0; i < NU; i++) {
                uw[i] = u[i] + wl[i];
            }
            for (i = 0; i < ns; i++) {
                double acc = 0.0;
                for (j = 0; j < ns; j++) {
                    acc += d->Ad[i * ns + j] * x[j];
                }
                for (j = 0; j < NU; j++) {
                    acc += d->Bd[i * NU + j] * uw[j];
                }
                xn[i] = acc;
            }
            memcpy(x, xn, sizeof(double) * (size_t)ns);
        }
        full_from_linear(s, xn, s->k.y);
        bad = !all_finite(s->k.y, NY) ? 1 : compute_outputs(s, t + dt, wl, out) != 0 ? 2 : 0;
    }
    if (bad) {
        memcpy(s->k.y, saved, sizeof saved);
        memcpy(s->k.held, saved_held, sizeof saved_held);
        memcpy(s->md_tension, saved_tension, sizeof saved_tension);
        s->k.h = saved_h;
        undo_mooring(c, moved, n_sub);
        return fail(c, "%s became non-finite at t = %g s with step %g s; step rejected",
                    bad == 1 ? "the state" : bad_output(out), t, dt);
    }
    s->k.time = t + dt;
    commit_outputs(s, out);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp)
{
    Component *c = (Component *)comp;
    CHECK_COMPONENT(c);
    return fail(c, "%s", "fmi2CancelStep: doStep runs synchronously, there is no step to cancel");
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Component *c = (Component *)comp;
    Snapshot *snap;
    char why[400];
    CHECK_COMPONENT(c);
    if (state == NULL) {
        return fail(c, "%s", "fmi2GetFMUstate: NULL state pointer");
    }
    if (*state != NULL) { /* reuse a state this instance handed out */
        if (!is_own_snapshot(c, *state)) {
            return fail(c, "%s", "fmi2GetFMUstate: *state is neither NULL nor an FMU state of "
                                 "this instance");
        }
        if (take_snapshot(c, (Snapshot *)*state, why, sizeof why) != 0) {
            return fail(c, "fmi2GetFMUstate: %s", why);
        }
        return fmi2OK;
    }
    snap = (Snapshot *)calloc(1, sizeof(Snapshot));
    if (snap == NULL) {
        return fail(c, "%s", "fmi2GetFMUstate: out of memory");
    }
    if (take_snapshot(c, snap, why, sizeof why) != 0) {
        free_snapshot(snap);
        return fail(c, "fmi2GetFMUstate: %s", why);
    }
    snap->next = c->snapshots;
    c->snapshots = snap;
    *state = snap;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    Component *c = (Component *)comp;
    const Snapshot *snap;
    CHECK_COMPONENT(c);
    if (state == NULL) {
        return fail(c, "%s", "fmi2SetFMUstate: NULL state");
    }
    if (!is_own_snapshot(c, state)) {
        return fail(c, "%s", "fmi2SetFMUstate: not an FMU state of this instance (or already "
                             "freed)");
    }
    snap = (const Snapshot *)state;
    return restore_core(c, &snap->k, snap->md, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Component *c = (Component *)comp;
    Snapshot **link;
    CHECK_COMPONENT(c);
    if (state == NULL) {
        return fail(c, "%s", "fmi2FreeFMUstate: NULL state pointer");
    }
    if (*state == NULL) {
        return fmi2OK;
    }
    for (link = &c->snapshots; *link != NULL; link = &(*link)->next) {
        if ((void *)*link == *state) {
            Snapshot *dead = *link;
            *link = dead->next;
            free_snapshot(dead);
            *state = NULL;
            return fmi2OK;
        }
    }
    return fail(c, "%s", "fmi2FreeFMUstate: not an FMU state of this instance (or already freed)");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size)
{
    Component *c = (Component *)comp;
    CHECK_COMPONENT(c);
    if (size == NULL || !is_own_snapshot(c, state)) {
        return fail(c, "%s", "fmi2SerializedFMUstateSize: NULL size or not an FMU state of this "
                             "instance");
    }
    *size = serialized_size(&((const Snapshot *)state)->k);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[],
                                 size_t size)
{
    Component *c = (Component *)comp;
    const Snapshot *snap;
    const Core *k;
    int ints[4];
    double dbl[SER_N_DBL];
    size_t want;
    CHECK_COMPONENT(c);
    if (!is_own_snapshot(c, state)) {
        return fail(c, "%s", "fmi2SerializeFMUstate: not an FMU state of this instance");
    }
    snap = (const Snapshot *)state;
    k = &snap->k;
    want = serialized_size(k);
    if (bytes == NULL || size != want) {
        return fail(c, "fmi2SerializeFMUstate: the buffer must hold exactly %u bytes (got %u)",
                    (unsigned)want, (unsigned)size);
    }
    ints[0] = N_VARS;
    ints[1] = NY;
    ints[2] = k->phase;
    ints[3] = needs_md(k) ? MD_STATE_WORDS : 0;
    dbl[0] = k->time;
    dbl[1] = k->h;
    memcpy(dbl + 2, k->held, sizeof k->held);
    memcpy(dbl + 5, k->val, sizeof k->val);
    memcpy(dbl + 5 + N_VARS, k->y, sizeof k->y);
    memcpy(bytes, SER_TAG, sizeof SER_TAG);
    memcpy(bytes + SER_OFF_GUID, MODEL_GUID, sizeof(MODEL_GUID));
    memcpy(bytes + SER_OFF_INTS, ints, sizeof ints);
    memcpy(bytes + SER_OFF_DBL, dbl, sizeof dbl);
    memcpy(bytes + SER_OFF_REF, k->refused, N_VARS);
    if (needs_md(k)) {
        memcpy(bytes + SER_OFF_MD, snap->md, MD_STATE_WORDS * sizeof(uint64_t));
    }
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state)
{
    Component *c = (Component *)comp;
    Snapshot *snap;
    Core k;
    int ints[4];
    double dbl[SER_N_DBL];
    char why[400];
    uint64_t *md = NULL;
    CHECK_COMPONENT(c);
    if (bytes == NULL || state == NULL) {
        return fail(c, "%s", "fmi2DeSerializeFMUstate: NULL bytes or state pointer");
    }
    if (size != SER_OFF_MD && size != SER_SIZE_MD) {
        return fail(c, "fmi2DeSerializeFMUstate: %u bytes is not a serialised state of %s "
                    "(expected %u bytes, or %u with MoorDyn's lines)", (unsigned)size,
                    MODEL_IDENTIFIER, (unsigned)SER_OFF_MD, (unsigned)SER_SIZE_MD);
    }
    if (memcmp(bytes, SER_TAG, sizeof SER_TAG) != 0 ||
        memcmp(bytes + SER_OFF_GUID, MODEL_GUID, sizeof(MODEL_GUID)) != 0) {
        return fail(c, "fmi2DeSerializeFMUstate: the bytes are not a state of this FMU (tag or "
                    "GUID differ; expected %s)", MODEL_GUID);
    }
    memcpy(ints, bytes + SER_OFF_INTS, sizeof ints);
    if (ints[0] != N_VARS || ints[1] != NY ||
        ints[3] != (size == SER_SIZE_MD ? MD_STATE_WORDS : 0)) {
        return fail(c, "fmi2DeSerializeFMUstate: layout %d variables, %d states, %d MoorDyn "
                    "words does not match %s (%d, %d, %d)", ints[0], ints[1], ints[3],
                    MODEL_IDENTIFIER, N_VARS, NY, size == SER_SIZE_MD ? MD_STATE_WORDS : 0);
    }
    memset(&k, 0, sizeof k);
    memcpy(dbl, bytes + SER_OFF_DBL, sizeof dbl);
    k.phase = ints[2];
    k.time = dbl[0];
    k.h = dbl[1];
    memcpy(k.held, dbl + 2, sizeof k.held);
    memcpy(k.val, dbl + 5, sizeof k.val);
    memcpy(k.y, dbl + 5 + N_VARS, sizeof k.y);
    memcpy(k.refused, bytes + SER_OFF_REF, N_VARS);
    if (validate_core(&k, why, sizeof why) != 0) {
        return fail(c, "fmi2DeSerializeFMUstate: the state is not valid: %s", why);
    }
    if ((size == SER_SIZE_MD) != needs_md(&k)) {
        return fail(c, "fmi2DeSerializeFMUstate: the state is not valid: %s",
                    needs_md(&k) ? "MoorDyn's line state is missing"
                                 : "it carries MoorDyn words its model does not have");
    }
    if (size == SER_SIZE_MD) {
        md = (uint64_t *)malloc(MD_STATE_WORDS * sizeof(uint64_t));
        if (md == NULL) {
            return fail(c, "%s", "fmi2DeSerializeFMUstate: out of memory");
        }
        memcpy(md, bytes + SER_OFF_MD, MD_STATE_WORDS * sizeof(uint64_t));
        if (md_validate(md, why, sizeof why) != 0) {
            free(md);
            return fail(c, "fmi2DeSerializeFMUstate: the state is not valid: %s", why);
        }
    }
    snap = (Snapshot *)calloc(1, sizeof(Snapshot));
    if (snap == NULL) {
        free(md);
        return fail(c, "%s", "fmi2DeSerializeFMUstate: out of memory");
    }
    snap->k = k;
    snap->md = md;
    snap->next = c->snapshots;
    c->snapshots = snap;
    *state = snap;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown[],
                                        size_t nUnknown, const fmi2ValueReference vKnown[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    Component *c = (Component *)comp;
    (void)vUnknown; (void)nUnknown; (void)vKnown; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    CHECK_COMPONENT(c);
    return fail(c, "%s", "fmi2GetDirectionalDerivative is not provided "
                         "(providesDirectionalDerivative = false)");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    Component *c = (Component *)comp;
    (void)vr; (void)nvr; (void)order; (void)value;
    CHECK_COMPONENT(c);
    return fail(c, "%s", "fmi2SetRealInputDerivatives is not provided (canInterpolateInputs = "
                         "false: inputs are held over each step)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    Component *c = (Component *)comp;
    (void)vr; (void)nvr; (void)order; (void)value;
    CHECK_COMPONENT(c);
    return fail(c, "%s", "fmi2GetRealOutputDerivatives is not provided "
                         "(maxOutputDerivativeOrder = 0)");
}

static fmi2Status no_status(Component *c, const char *function)
{
    logmsg(c, fmi2Discard, "%s: no such status (doStep runs synchronously)", function);
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    Component *c = (Component *)comp;
    (void)s;
    (void)value;
    CHECK_COMPONENT(c);
    return no_status(c, "fmi2GetStatus");
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    Component *c = (Component *)comp;
    CHECK_COMPONENT(c);
    if (value == NULL) {
        return fail(c, "%s", "fmi2GetRealStatus: NULL value pointer");
    }
    if (s == fmi2LastSuccessfulTime) {
        *value = c->s.k.time;
        return fmi2OK;
    }
    return no_status(c, "fmi2GetRealStatus");
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    Component *c = (Component *)comp;
    (void)s;
    (void)value;
    CHECK_COMPONENT(c);
    return no_status(c, "fmi2GetIntegerStatus");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    Component *c = (Component *)comp;
    CHECK_COMPONENT(c);
    if (value == NULL) {
        return fail(c, "%s", "fmi2GetBooleanStatus: NULL value pointer");
    }
    if (s == fmi2Terminated) {
        *value = fmi2False; /* the FMU never asks the host to stop */
        return fmi2OK;
    }
    return no_status(c, "fmi2GetBooleanStatus");
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    Component *c = (Component *)comp;
    (void)s;
    (void)value;
    CHECK_COMPONENT(c);
    return no_status(c, "fmi2GetStringStatus");
}
