/*
 * The time integration of the native Semisub model (the mechanics of semisub_model.c's
 * build): the linear state space over the active coordinates and its zero-order-hold
 * discretisation, the nonlinear accelerations and their Dormand-Prince integration, the
 * steady response to the sea, and one communication step of each path with the coupling
 * schedule of floatdamp/engine/schedule.py: wave sub-steps, loads on the pose
 * at each sub-step's start held over it.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "semisub.h"

/* Height of the hub above the CG, hub_height - zG (m): floatdamp.platform.Platform.hub_lever. */
double hub_lever(const State *s)
{
    return DEF_HUB_HEIGHT - s->zG;
}

/* The generalised load about the CG (F_x N, F_z N, M_y N m) of the inputs with the platform
 * pitched by theta1 (rad): F_surge, F_heave, M_pitch plus the horizontal hub thrust F_hub
 * at hub_lever above the CG, whose moment is hub_lever cos(theta1) F_hub (Platform.hub_load).
 * The linear model uses theta1 = 0. */
void platform_load(const State *s, double theta1, double *u)
{
    double f_hub = s->k.val[VR_F_HUB];
    u[0] = s->k.val[VR_F_SURGE] + f_hub;
    u[1] = s->k.val[VR_F_HEAVE];
    u[2] = s->k.val[VR_M_PITCH] + hub_lever(s) * cos(theta1) * f_hub;
}

/* Linear state-space matrices over the active coordinates, x = (q_a, q_a', xr): x' = A x + B u
 * (floatdamp.mechanics.linear.LinearSystem.state_space, the memory acting on the platform's
 * three coordinates: M q'' + C q' + K q + P^T Cr xr = F u, xr' = Ar xr + Br P q').
 * 0 if finite. */
int linear_state_space(const State *s, double *A, double *B)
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
void linear_from_full(const State *s, const double *y, double *x)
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

void full_from_linear(const State *s, const double *x, double *y)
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
 * state y with the load u (external + held), as python_reference.simulate.acceleration: the
 * platform load u - B q' - K q - Cr xr. */
int accelerations(const State *s, const double *y, const double *u, double *qdd)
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

/* y' of the full state: (q', q'', xr'), as python_reference.simulate.state_derivative. */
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
 * python_reference.integrate.advance; 0 or an FD_DOPRI_ code. On failure s->k.y may hold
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

/* Add to the full state y the linear steady-state response to the sea at time t
 * (PlatformStepper._steady_wave_state): per component x_j = (i w_j I - A)^-1 B F_j, solved as
 * the real system [-A, -w I; w I, -A] (Re x_j, Im x_j) = (B Re F_j, B Im F_j), summed as
 * Re(x_j e^{i w_j t}). A is the linear model about rest (Alin: linear mooring only). 0 on
 * success, -1 if a system is singular or memory runs out. */
int steady_wave_state(const State *s, const Sea *sea, double t, double *y)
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

/* One communication step [t, t + dt] of the linear model in n_sub equal zero-order-hold
 * sub-steps, each with the inputs plus the wave load at its middle (PlatformStepper.step's
 * linear hot path); wl gets the last one's wave load (the outputs use it). 0, or -1 if the
 * discretisation overflows. */
int linear_advance(State *s, double t, double dt, long n_sub, double *wl)
{
    const int ns = s->nx;
    const double h_sub = dt / (double)n_sub;
    double u[NU], uw[NU], x[NY], xn[NY];
    Discretisation *d = discretisation(s, h_sub);
    long sub;
    int i, j;
    if (d == NULL) {
        return -1;
    }
    platform_load(s, 0.0, u);
    linear_from_full(s, s->k.y, x);
    wl[0] = wl[1] = wl[2] = 0.0;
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
    full_from_linear(s, x, s->k.y);
    return 0;
}

/* One communication step [t, t + dt] of the nonlinear model in n_sub equal sub-steps
 * (PlatformStepper._step / _nonlinear_substep): per sub-step the inputs on the pose at its
 * start plus the wave load at its middle, and the loads coupled once, from the state at
 * its start: the drag (in the waves' water velocity then), the catenary lines, MoorDyn's
 * lines over the sub-step; all held over the integration. 0, or -1 with the reason in why
 * (the caller restores the state; *moved counts the MoorDyn steps taken). */
int nonlinear_advance(Component *c, double t, double dt, long n_sub, int *moved, char *why,
                      size_t len)
{
    State *s = &c->s;
    const double h_sub = dt / (double)n_sub;
    char reason[400];
    long sub;
    int i;
    for (sub = 0; sub < n_sub; sub++) {
        double ti = t + (double)sub * h_sub, held[3] = {0.0, 0.0, 0.0}, u[NU], wl[3], mo[3];
        int code;
        platform_load(s, s->k.y[2], u);
        wave_load(s->sea, ti + 0.5 * h_sub, wl);
        if (s->drag) {
            drag_load(s, s->k.y, s->k.y + N, ti, held);
        }
        if (s->catenary) {
            if (catenary_load(s, ti, mo, reason, sizeof reason) != 0) {
                snprintf(why, len, "mooring step failed at t = %g s with step %g s: %s; step "
                         "rejected", ti, h_sub, reason);
                return -1;
            }
            for (i = 0; i < 3; i++) {
                held[i] = held[i] + mo[i];
            }
        }
        if (s->moordyn) {
            if (md_step(c, s, ti, h_sub, mo, s->md_tension, reason, sizeof reason) != 0) {
                snprintf(why, len, "mooring step failed at t = %g s with step %g s: %s; step "
                         "rejected", ti, h_sub, reason);
                return -1;
            }
            (*moved)++;
            for (i = 0; i < 3; i++) {
                held[i] = held[i] + mo[i];
            }
        }
        for (i = 0; i < NU; i++) {
            u[i] = (u[i] + wl[i]) + held[i];
        }
        code = dopri5(s, u, h_sub);
        if (code != 0) {
            snprintf(why, len, "the nonlinear integration failed at t = %g s with step %g s: "
                     "%s; step rejected", ti, h_sub, dopri_reason(code));
            return -1;
        }
        memcpy(s->k.held, held, sizeof held);
    }
    return 0;
}
