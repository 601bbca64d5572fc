/*
 * The Semisub model of the native co-simulation FMUs (floatdamp), behind the frame every
 * floatdamp FMU shares (frame.c with its FMI 2.0 or 3.0 layer: life cycle, phases, logging,
 * value-reference and causality checks, FMU-state lists and framing; the contract is
 * frame.h).
 *
 * The model-specific parts (equations of motion generated from the sympy derivation, the
 * variable table, the hydrodynamic coefficient table, the Cummins radiation fit, the
 * Morison drag strips, the MoorDyn coupling layout and the catenary lines' data) are in
 * "model.h", written by `floatdamp build --native` (harness/fmus/native.py) from the Python
 * core, so that no number exists twice. What every configuration shares is here and in one
 * module per physics beside it (semisub.h declares what they give each other):
 * semisub_hydro.c (coefficients, radiation memory), semisub_waves.c (the sea),
 * semisub_drag.c (Morison drag) and semisub_mooring.c (catenaries, MoorDyn):
 *
 *   - the values: their ranges (VAR_MIN/VAR_MAX of model.h), fixed parameters kept after
 *     initialisation, tunable parameters and inputs checked against the model they make
 *     (a value that would make it singular or an output non-finite is refused);
 *   - FMU states that hold only the primary state (values, pose, radiation memory, held
 *     load, and MoorDyn's own serialised line state), validated field by field before use;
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
 * state is the frame's list of live instances; it prints nothing (MoorDyn's console is
 * silenced while it is created). No
 * communication step is longer than MAX_STEP (refused at once), so one doStep has bounded
 * work.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "semisub.h"

/* ------------------------------------------------------------------ model */
static int linear_state_space(const State *s, double *A, double *B);

static double value_or(const State *s, int vr, double fallback)
{
    return vr >= 0 ? s->k.val[vr] : fallback;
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
    if (!fd_all_finite(s->p, EOM_N_PARAM) || !fd_all_finite(s->Ah, 9) ||
        !fd_all_finite(s->Bh, 9) || !fd_all_finite(s->Kh, 9) || !fd_all_finite(s->Br, NRX * 3) ||
        !fd_all_finite(s->Cr, 3 * NRX)) {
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
    if (!fd_all_finite(M, na * na) || !fd_all_finite(R, na * m)) {
        return -1;
    }
    if (fd_gauss_solve(na, M, m, R) != 0) { /* R = M^-1 [K C F P^T Cr] */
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
    return fd_all_finite(A, ns * ns) && fd_all_finite(B, ns * NU) ? 0 : -1;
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
    if (fd_expm(na_aug, aug, E) != 0 || !fd_all_finite(E, na_aug * na_aug)) {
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
    if (!fd_all_finite(Ma, na * na) || !fd_all_finite(fa, na) ||
        fd_gauss_solve(na, Ma, 1, fa) != 0) {
        return -1;
    }
    memset(qdd, 0, sizeof(double) * N);
    for (i = 0; i < na; i++) {
        qdd[s->act[i]] = fa[i];
    }
    return fd_all_finite(qdd, N) ? 0 : -1;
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

static const char *dopri_reason(int code)
{
    switch (code) {
    case FD_DOPRI_SINGULAR:
        return "the mass matrix became singular or the accelerations non-finite";
    case FD_DOPRI_NONFINITE:
        return "the error estimate became non-finite";
    case FD_DOPRI_UNDERFLOW:
        return "the sub-step size underflowed (below 1e-12 of the communication step)";
    default:
        return "more than 100000 sub-steps were needed (use a shorter communication step)";
    }
}

/* Dormand-Prince 5(4) over dt of the full state (q, q', xr) with the load u, as
 * floatdamp.mechanics.integrate.advance; 0 or an FD_DOPRI_ code. On failure s->k.y may hold
 * a partial result: the caller restores it. */
typedef struct {
    const State *s;
    const double *u;
} DerivativeArgs;

static int state_derivative(void *ctx, const double *y, double *dy)
{
    const DerivativeArgs *args = (const DerivativeArgs *)ctx;
    return derivative(args->s, y, args->u, dy);
}

static int dopri5(State *s, const double *u, double dt)
{
    double work[9 * NY];
    DerivativeArgs args;
    args.s = s;
    args.u = u;
    return fd_dopri5(NS + (s->memory ? NR : 0) /* SemisubModel.n_state */, state_derivative,
                     &args, s->k.y, dt, &s->k.h, MAX_SUBSTEPS, work);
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
    return fd_all_finite(out, N_OUT) ? 0 : -1;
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

/* Build the model of an initialised state at `time` and its sea (into sea, unless it holds
 * it already) and check its outputs; 0 or -1 with why. */
static int prepare_stepping(State *s, Sea *sea, double time, char *why, size_t len)
{
    double out[N_OUT];
    if (build_model(s, why, len) != 0) {
        return -1;
    }
    if (!sea_matches(sea, &s->k) && sea_build(sea, s, why, len) != 0) {
        return -1;
    }
    s->sea = sea;
    if (compute_outputs(s, time, NULL, out) != 0) {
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
        ok = fd_gauss_solve(n2, M, 1, rhs);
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


/* ------------------------------------------------------------------ variables */
/* ------------------------------------------------------------------ variables */
static const char *check_value(int vr, double v, char *buf, size_t len)
{
    double lo = VAR_MIN[vr], hi = VAR_MAX[vr];
    int lo_open = VAR_LO_OPEN[vr];
    const char *allowed = VAR_ALLOWED[vr];
    char omega_allowed[96];
    if (VAR_TYPE[vr] == TYPE_BOOLEAN) {
        if (v != 0.0 && v != 1.0) {
            snprintf(buf, len, "%s = %.17g is not allowed: expected true or false", VAR_NAME[vr],
                     v);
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

/* One value of a settable variable (the frame has checked its type, causality and phase). */
static fmi2Status set_value(Frame *f, fmi2ValueReference vr, double v)
{
    Component *c = (Component *)f->model;
    char buf[320], why[400];
    double out[N_OUT];
    const char *msg;
    State *s = &c->s;
    int caus = VAR_CAUSALITY[vr];
    if (f->phase == PHASE_STEPPING && caus == CAUSALITY_FIXED) {
        if (v == s->k.val[vr]) {
            return fmi2OK; /* re-setting the current value changes nothing */
        }
        return frame_fail(f, "%s is a fixed parameter: set it before fmi2ExitInitializationMode "
                          "(the value %.17g is kept)", VAR_NAME[vr], s->k.val[vr]);
    }
    msg = check_value((int)vr, v, buf, sizeof buf);
    if (msg != NULL) {
        s->k.refused[vr] = 1;
        return frame_fail(f, "%s", msg);
    }
    if (f->phase == PHASE_STEPPING && caus == CAUSALITY_TUNABLE) {
        State *trial = (State *)malloc(sizeof(State));
        int bad;
        if (trial == NULL) {
            return frame_fail(f, "%s: out of memory", VAR_NAME[vr]);
        }
        *trial = *s;
        trial->k.val[vr] = v;
        bad = build_model(trial, why, sizeof why) != 0;
        if (!bad && compute_outputs(trial, f->time, NULL, out) != 0) {
            snprintf(why, sizeof why, "%s would not be finite", bad_output(out));
            bad = 1;
        }
        if (bad) {
            free(trial);
            s->k.refused[vr] = 1;
            return frame_fail(f, "%s = %.17g is refused: %s; the value %.17g is kept",
                              VAR_NAME[vr], v, why, s->k.val[vr]);
        }
        commit_outputs(trial, out);
        trial->k.refused[vr] = 0;
        *s = *trial; /* keeps the physical state */
        free(trial);
        return fmi2OK;
    }
    if (f->phase == PHASE_STEPPING && caus == CAUSALITY_INPUT) {
        double old = s->k.val[vr];
        s->k.val[vr] = v;
        if (compute_outputs(s, f->time, NULL, out) != 0) {
            s->k.val[vr] = old;
            s->k.refused[vr] = 1;
            return frame_fail(f, "%s = %.17g is refused: %s would not be finite; the value "
                              "%.17g is kept", VAR_NAME[vr], v, bad_output(out), old);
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
}

/* ------------------------------------------------------------------ FMU states */
/* The payload of a serialised state (native byte order; frame.c frames it with the
 * phase and time): int32 n_vars, int32 ny, int32 md_words (MD_STATE_WORDS or 0), int32 0,
 * double h, double held[3], double val[N_VARS], double y[NY], uint8 refused[N_VARS], then
 * md_words uint64 words of MoorDyn's own state (only for a stepping state with
 * mooring_model = 2). */
#define SER_OFF_DBL (4 * sizeof(int32_t))
#define SER_N_DBL (4 + N_VARS + NY)
#define SER_OFF_REF (SER_OFF_DBL + SER_N_DBL * sizeof(double))
#define SER_OFF_MD (SER_OFF_REF + N_VARS)
#define SER_SIZE_MD (SER_OFF_MD + MD_STATE_WORDS * sizeof(uint64_t))

/* A state carries MoorDyn's lines exactly when it is stepping with mooring_model = 2. */
static int needs_md(const Core *k, int phase)
{
    return phase == PHASE_STEPPING && k->val[VR_MOORING_MODEL] == 2.0;
}

/* Every field of a primary state in range; 0 or -1 with why. */
static int validate_core(const Core *k, char *why, size_t len)
{
    char buf[320];
    int i, memory, held_possible;
    if (!(k->h > 0.0) || !isfinite(k->h)) {
        snprintf(why, len, "sub-step %g s is not valid", k->h);
        return -1;
    }
    if (!fd_all_finite(k->y, NY)) {
        snprintf(why, len, "%s", "the mechanical state is not finite");
        return -1;
    }
    if (!fd_all_finite(k->held, 3)) {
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

/* Make a validated primary state of `phase` at `time` (and MoorDyn words md, NULL without
 * MoorDyn) the instance's state, rebuilding the model. The MoorDyn words go into the lines
 * last, when nothing else can fail. */
static fmi2Status restore_core(Frame *f, const Core *k, int phase, double time,
                               const uint64_t *md)
{
    const char *what = "fmi2SetFMUstate";
    Component *c = (Component *)f->model;
    char why[400];
    State *trial;
    Sea *sea = c->sea;
    if (validate_core(k, why, sizeof why) != 0) {
        return frame_fail(f, "%s: the FMU state is not valid (%s); the instance is unchanged",
                          what, why);
    }
    if ((md != NULL) != needs_md(k, phase) ||
        (md != NULL && md_validate(md, why, sizeof why) != 0)) {
        return frame_fail(f, "%s: the FMU state is not valid (%s); the instance is unchanged",
                          what, md != NULL || !needs_md(k, phase)
                                    ? why : "MoorDyn's line state is missing");
    }
    trial = (State *)malloc(sizeof(State));
    if (trial == NULL) {
        return frame_fail(f, "%s: out of memory", what);
    }
    set_defaults(trial);
    trial->k = *k;
    trial->sea = c->sea;
    memcpy(trial->md_tension, &k->val[VR_FAIRLEAD_TENSION_1], sizeof trial->md_tension);
    /* another sea is built aside: the instance keeps its own until the restore succeeds */
    if (phase >= PHASE_STEPPING && !sea_matches(c->sea, k) &&
        (sea = (Sea *)calloc(1, sizeof(Sea))) == NULL) {
        free(trial);
        return frame_fail(f, "%s: out of memory", what);
    }
    if (phase >= PHASE_STEPPING && prepare_stepping(trial, sea, time, why, sizeof why) != 0) {
        free(trial);
        if (sea != c->sea) {
            sea_free(sea);
        }
        return frame_fail(f, "%s: the FMU state cannot be simulated (%s); the instance is "
                          "unchanged", what, why);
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
            if (needs_md(&c->s.k, f->phase) && (!had || fdmd_generation(c->md.rt) != gen)) {
                c->md.broken = 1; /* the instance's own lines were replaced on the way */
                return frame_fail(f, "%s: MoorDyn's lines cannot be restored (%s); the "
                                  "instance keeps its state but must be restored or reset "
                                  "before it steps", what, why);
            }
            return frame_fail(f, "%s: MoorDyn's lines cannot be restored (%s); the instance "
                              "is unchanged", what, why);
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

static Snapshot *new_snapshot(Frame *f)
{
    Snapshot *snap = (Snapshot *)calloc(1, sizeof(Snapshot));
    if (snap == NULL) {
        frame_fail(f, "%s", "FMU state: out of memory");
    }
    return snap;
}

static void free_snapshot(Snapshot *snap)
{
    if (snap != NULL) {
        free(snap->md);
        free(snap);
    }
}

/* ------------------------------------------------------------------ the model contract */
const FrameModel FRAME_MODEL = {
    MODEL_IDENTIFIER, MODEL_GUID, "floatdamp-fmus3", N_VARS, VAR_TYPE, VAR_CAUSALITY, VAR_NAME,
    1, N_LOG_CATEGORIES, LOG_CATEGORIES};

void *model_instantiate(Frame *f, const char *uri, fmi2Boolean visible, fmi2Boolean logging_on)
{
    Component *c;
    (void)uri; /* without a local resources folder, MoorDyn's input is looked for next to
                * the binary */
    (void)visible;
    (void)logging_on;
    c = (Component *)calloc(1, sizeof(Component));
    if (c == NULL || (c->sea = (Sea *)calloc(1, sizeof(Sea))) == NULL) {
        free(c);
        frame_fail(f, "%s", "fmi2Instantiate: out of memory");
        return NULL;
    }
    c->frame = f;
    set_defaults(&c->s);
    return c;
}

void model_free(Frame *f)
{
    Component *c = (Component *)f->model;
    fdmd_close(c->md.rt); /* MoorDyn's system, library and private directory */
    free(c->md.state0);
    free(c->md.undo);
    sea_free(c->sea);
    free(c);
}

fmi2Status model_begin_call(Frame *f, const char *function)
{
    (void)f;
    (void)function;
    return fmi2OK;
}

fmi2Status model_setup_experiment(Frame *f, fmi2Boolean tolerance_defined, double tolerance,
                                  double start, fmi2Boolean stop_defined, double stop)
{
    (void)f; (void)tolerance_defined; (void)start; (void)stop_defined; (void)stop;
    (void)tolerance; /* the integrator's tolerance is fixed (rtol 1e-10) */
    return fmi2OK;
}

fmi2Status model_enter_initialization(Frame *f)
{
    (void)f;
    return fmi2OK;
}

fmi2Status model_exit_initialization(Frame *f)
{
    Component *c = (Component *)f->model;
    State *s = &c->s;
    char why[400];
    int bad = first_refused(s);
    if (bad >= 0) {
        return frame_fail(f, "initialisation failed: %s holds a refused value: set a valid one",
                          VAR_NAME[bad]);
    }
    memset(s->k.y, 0, sizeof s->k.y);
    memset(s->k.held, 0, sizeof s->k.held);
    s->k.y[0] = s->k.val[VR_X1_0];
    s->k.y[1] = s->k.val[VR_Z1_0];
    s->k.y[2] = s->k.val[VR_THETA1_0];
    s->k.h = 0.01;
    memset(s->md_tension, 0, sizeof s->md_tension);
    if (prepare_stepping(s, c->sea, f->time, why, sizeof why) != 0) {
        return frame_fail(f, "initialisation failed: %s; the instance stays in initialisation "
                          "mode", why);
    }
    if (s->k.val[VR_WAVE_STEADY_START] != 0.0 && s->sea != NULL && s->sea->n > 0) {
        double out[N_OUT];
        if (steady_wave_state(s, s->sea, f->time, s->k.y) != 0) {
            return frame_fail(f, "initialisation failed: wave_steady_start: the linear model's "
                              "response to the sea could not be solved; the instance stays in "
                              "initialisation mode");
        }
        if (compute_outputs(s, f->time, NULL, out) != 0) {
            return frame_fail(f, "initialisation failed: %s is not finite at the initial "
                              "state; the instance stays in initialisation mode",
                              bad_output(out));
        }
        commit_outputs(s, out);
    }
    if ((s->moordyn && md_start(c, s, s->md_tension, why, sizeof why) != 0) ||
        (s->catenary && catenary_start(s, why, sizeof why) != 0)) {
        return frame_fail(f, "initialisation failed: %s; the instance stays in initialisation "
                          "mode", why);
    }
    if (s->moordyn) { /* the outputs again, with the lines' tensions */
        double out[N_OUT];
        if (compute_outputs(s, f->time, NULL, out) != 0) {
            return frame_fail(f, "initialisation failed: %s is not finite at the initial "
                              "state; the instance stays in initialisation mode",
                              bad_output(out));
        }
        commit_outputs(s, out);
    }
    return fmi2OK;
}

fmi2Status model_terminate(Frame *f)
{
    (void)f;
    return fmi2OK;
}

fmi2Status model_reset(Frame *f)
{
    set_defaults(&((Component *)f->model)->s);
    return fmi2OK;
}

fmi2Status model_get(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr, void *value)
{
    const double *val = ((Component *)f->model)->s.k.val;
    size_t i;
    for (i = 0; i < nvr; i++) {
        double v = val[vr[i]];
        if (type == TYPE_REAL) {
            ((fmi2Real *)value)[i] = v;
        } else if (type == TYPE_INTEGER) {
            ((fmi2Integer *)value)[i] = (fmi2Integer)v;
        } else {
            ((fmi2Boolean *)value)[i] = v != 0.0 ? fmi2True : fmi2False;
        }
    }
    return fmi2OK;
}

fmi2Status model_set(Frame *f, int type, const fmi2ValueReference vr[], size_t nvr,
                     const void *value)
{
    fmi2Status status = fmi2OK;
    size_t i;
    for (i = 0; i < nvr; i++) {
        double v = type == TYPE_REAL ? ((const fmi2Real *)value)[i]
                 : type == TYPE_INTEGER ? (double)((const fmi2Integer *)value)[i]
                 : ((const fmi2Boolean *)value)[i] ? 1.0 : 0.0;
        if (set_value(f, vr[i], v) != fmi2OK) {
            status = fmi2Error;
        }
    }
    return status;
}

fmi2Status model_do_step(Frame *f, double t, double dt, fmi2Boolean no_prior_state)
{
    Component *c = (Component *)f->model;
    State *s = &c->s;
    double u[NU], x[NY], xn[NY], saved[NY], saved_held[3], out[N_OUT], saved_h, h_sub;
    double saved_tension[MD_NLINES];
    int i, j, bad, moved = 0;
    long n_sub, sub;
    (void)no_prior_state;
    bad = first_refused(s);
    if (bad >= 0) {
        return frame_fail(f, "doStep refused: %s holds a refused value: set a valid one",
                          VAR_NAME[bad]);
    }
    if (dt > MAX_STEP) {
        return frame_fail(f, "doStep: communication step size = %g s is not allowed: expected at "
                          "most %g s", dt, MAX_STEP);
    }
    n_sub = wave_substeps(s->sea, dt);
    if (n_sub == 0) {
        return frame_fail(f, "doStep: communication step size = %g s is not allowed with "
                          "waves: expected at most %g s (%d sub-steps of %g s)", dt,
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
                return frame_fail(f, "%s", "doStep: out of memory");
            }
            if (c->md.broken || !fdmd_ready(c->md.rt) ||
                fdmd_save(c->md.rt, c->md.undo, why, sizeof why) != 0) {
                return frame_fail(f, "mooring step failed at t = %g s with step %g s: %s; step "
                                  "rejected", t, dt, c->md.broken || !fdmd_ready(c->md.rt)
                                  ? "the MoorDyn lines were lost after a failed step: restore "
                                    "an FMU state or reset" : why);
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
                    return frame_fail(f, "mooring step failed at t = %g s with step %g s: %s; "
                                      "step rejected", ti, h_sub, failure);
                }
                return frame_fail(f, "the nonlinear integration failed at t = %g s with step "
                                  "%g s: %s; step rejected", ti, h_sub, dopri_reason(code));
            }
            memcpy(s->k.held, held, sizeof held);
        }
        bad = !fd_all_finite(s->k.y, NY) ? 1
            : compute_outputs(s, t + dt, NULL, out) != 0 ? 2 : 0;
    } else {
        /* PlatformStepper.step's linear hot path: equal zero-order-hold sub-steps, each
         * with the inputs plus the wave load at its middle; the outputs with the load of
         * the last one */
        int ns = s->nx;
        double uw[NU], wl[3] = {0.0, 0.0, 0.0};
        Discretisation *d = discretisation(s, h_sub);
        if (d == NULL) {
            return frame_fail(f, "the zero-order-hold discretisation overflows for step %g s at "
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
        bad = !fd_all_finite(s->k.y, NY) ? 1 : compute_outputs(s, t + dt, wl, out) != 0 ? 2 : 0;
    }
    if (bad) {
        memcpy(s->k.y, saved, sizeof saved);
        memcpy(s->k.held, saved_held, sizeof saved_held);
        memcpy(s->md_tension, saved_tension, sizeof saved_tension);
        s->k.h = saved_h;
        undo_mooring(c, moved, n_sub);
        return frame_fail(f, "%s became non-finite at t = %g s with step %g s; step rejected",
                          bad == 1 ? "the state" : bad_output(out), t, dt);
    }
    commit_outputs(s, out);
    return fmi2OK;
}

/* The instance's state into a snapshot (MoorDyn's lines serialised when needed). */
fmi2Status model_get_state(Frame *f, void **data)
{
    Component *c = (Component *)f->model;
    Snapshot *snap = (Snapshot *)*data;
    uint64_t *md;
    char why[400] = "";
    if (snap == NULL && (snap = new_snapshot(f)) == NULL) {
        return fmi2Error;
    }
    md = snap->md;
    if (needs_md(&c->s.k, f->phase)) {
        if (c->md.broken || !fdmd_ready(c->md.rt)) {
            snprintf(why, sizeof why, "%s", "the MoorDyn lines were lost after a failed step");
        } else if (md == NULL &&
                   (md = (uint64_t *)malloc(sizeof(uint64_t) * MD_STATE_WORDS)) == NULL) {
            snprintf(why, sizeof why, "%s", "out of memory");
        } else if (fdmd_save(c->md.rt, md, why, sizeof why) == 0) {
            why[0] = '\0';
        } else if (why[0] == '\0') {
            snprintf(why, sizeof why, "%s", "MoorDyn's lines could not be saved");
        }
        if (why[0] != '\0') {
            if (md != snap->md) {
                free(md);
            }
            if (snap != *data) {
                free_snapshot(snap);
            }
            return frame_fail(f, "fmi2GetFMUstate: %s", why);
        }
    } else {
        free(md);
        md = NULL;
    }
    snap->md = md;
    snap->k = c->s.k;
    *data = snap;
    return fmi2OK;
}

fmi2Status model_set_state(Frame *f, void *data, int phase, double time)
{
    const Snapshot *snap = (const Snapshot *)data;
    return restore_core(f, &snap->k, phase, time, snap->md);
}

void model_free_state(Frame *f, void *data)
{
    (void)f;
    free_snapshot((Snapshot *)data);
}

fmi2Status model_state_size(Frame *f, void *data, int phase, size_t *size)
{
    (void)f;
    *size = needs_md(&((const Snapshot *)data)->k, phase) ? SER_SIZE_MD : SER_OFF_MD;
    return fmi2OK;
}

fmi2Status model_serialize(Frame *f, void *data, int phase, unsigned char *out, size_t size)
{
    const Snapshot *snap = (const Snapshot *)data;
    const Core *k = &snap->k;
    int32_t ints[4];
    double dbl[SER_N_DBL];
    (void)f;
    (void)size; /* model_state_size's */
    ints[0] = N_VARS;
    ints[1] = NY;
    ints[2] = needs_md(k, phase) ? MD_STATE_WORDS : 0;
    ints[3] = 0;
    dbl[0] = k->h;
    memcpy(dbl + 1, k->held, sizeof k->held);
    memcpy(dbl + 4, k->val, sizeof k->val);
    memcpy(dbl + 4 + N_VARS, k->y, sizeof k->y);
    memcpy(out, ints, sizeof ints);
    memcpy(out + SER_OFF_DBL, dbl, sizeof dbl);
    memcpy(out + SER_OFF_REF, k->refused, N_VARS);
    if (ints[2] != 0) {
        memcpy(out + SER_OFF_MD, snap->md, MD_STATE_WORDS * sizeof(uint64_t));
    }
    return fmi2OK;
}

fmi2Status model_deserialize(Frame *f, const unsigned char *in, size_t size, int phase,
                             double time, void **data)
{
    Snapshot *snap;
    Core k;
    int32_t ints[4];
    double dbl[SER_N_DBL];
    char why[400];
    uint64_t *md = NULL;
    (void)time;
    if (size != SER_OFF_MD && size != SER_SIZE_MD) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: a payload of %u bytes is not a state of "
                          "%s (expected %u bytes, or %u with MoorDyn's lines)", (unsigned)size,
                          MODEL_IDENTIFIER, (unsigned)SER_OFF_MD, (unsigned)SER_SIZE_MD);
    }
    memcpy(ints, in, sizeof ints);
    if (ints[0] != N_VARS || ints[1] != NY || ints[3] != 0 ||
        ints[2] != (size == SER_SIZE_MD ? MD_STATE_WORDS : 0)) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: layout %d variables, %d states, %d "
                          "MoorDyn words does not match %s (%d, %d, %d)", (int)ints[0],
                          (int)ints[1], (int)ints[2], MODEL_IDENTIFIER, N_VARS, NY,
                          size == SER_SIZE_MD ? MD_STATE_WORDS : 0);
    }
    memset(&k, 0, sizeof k);
    memcpy(dbl, in + SER_OFF_DBL, sizeof dbl);
    k.h = dbl[0];
    memcpy(k.held, dbl + 1, sizeof k.held);
    memcpy(k.val, dbl + 4, sizeof k.val);
    memcpy(k.y, dbl + 4 + N_VARS, sizeof k.y);
    memcpy(k.refused, in + SER_OFF_REF, N_VARS);
    if (validate_core(&k, why, sizeof why) != 0) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: the state is not valid: %s", why);
    }
    if ((size == SER_SIZE_MD) != needs_md(&k, phase)) {
        return frame_fail(f, "fmi2DeSerializeFMUstate: the state is not valid: %s",
                          needs_md(&k, phase) ? "MoorDyn's line state is missing"
                                              : "it carries MoorDyn words its model does not "
                                                "have");
    }
    if (size == SER_SIZE_MD) {
        md = (uint64_t *)malloc(MD_STATE_WORDS * sizeof(uint64_t));
        if (md == NULL) {
            return frame_fail(f, "%s", "fmi2DeSerializeFMUstate: out of memory");
        }
        memcpy(md, in + SER_OFF_MD, MD_STATE_WORDS * sizeof(uint64_t));
        if (md_validate(md, why, sizeof why) != 0) {
            free(md);
            return frame_fail(f, "fmi2DeSerializeFMUstate: the state is not valid: %s", why);
        }
    }
    if ((snap = new_snapshot(f)) == NULL) {
        free(md);
        return fmi2Error;
    }
    snap->k = k;
    snap->md = md;
    *data = snap;
    return fmi2OK;
}
