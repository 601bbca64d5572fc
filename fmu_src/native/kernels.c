/*
 * Numerical kernels of the native FMUs (floatdamp): see kernels.h.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kernels.h"
#include "catenary_forms.h"

#ifndef M_PI /* not in strict C99's math.h */
#define M_PI 3.14159265358979323846
#endif

int fd_all_finite(const double *x, int n)
{
    int i;
    for (i = 0; i < n; i++) {
        if (!isfinite(x[i])) {
            return 0;
        }
    }
    return 1;
}

/* Solve A X = B for X (A n x n, B n x m, both row-major, overwritten). 0 on success. */
int fd_gauss_solve(int n, double *A, int m, double *B)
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

void fd_matmul(int n, const double *A, const double *B, double *C)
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
int fd_expm(int n, const double *A, double *E)
{
    static const double b[14] = {64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                                 1187353796428800.0, 129060195264000.0, 10559470521600.0,
                                 670442572800.0, 33522128640.0, 1323241920.0, 40840800.0,
                                 960960.0, 16380.0, 182.0, 1.0};
    /* nine n x n work matrices on the heap (too large for small stacks) */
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
    fd_matmul(n, As, As, A2);
    fd_matmul(n, A2, A2, A4);
    fd_matmul(n, A4, A2, A6);
    for (i = 0; i < nn; i++) {
        T[i] = b[13] * A6[i] + b[11] * A4[i] + b[9] * A2[i];
    }
    fd_matmul(n, A6, T, U);
    for (i = 0; i < nn; i++) {
        U[i] += b[7] * A6[i] + b[5] * A4[i] + b[3] * A2[i];
    }
    for (i = 0; i < n; i++) {
        U[i * n + i] += b[1];
    }
    fd_matmul(n, As, U, T); /* U = A (...) */
    memcpy(U, T, sizeof(double) * (size_t)nn);
    for (i = 0; i < nn; i++) {
        T[i] = b[12] * A6[i] + b[10] * A4[i] + b[8] * A2[i];
    }
    fd_matmul(n, A6, T, V);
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
    if (fd_gauss_solve(n, Q, n, P) != 0) { /* P = (V - U)^-1 (V + U) */
        rc = -1;
    } else {
        for (i = 0; i < s; i++) {
            fd_matmul(n, P, P, T);
            memcpy(P, T, sizeof(double) * (size_t)nn);
        }
        memcpy(E, P, sizeof(double) * (size_t)nn);
    }
    free(work);
    return rc;
}

double fd_piecewise_cubic(const double *x, int n, const double (*c)[4], double w)
{
    /* scipy's PPoly: the interval with x[k] <= w < x[k+1] (the end ones extended), the
     * local power series summed from its constant term up */
    int lo = 0, hi = n - 1;
    double s, z, r;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (x[mid] <= w) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    s = w - x[lo];
    r = c[lo][3];
    z = s;
    r += c[lo][2] * z;
    z *= s;
    r += c[lo][1] * z;
    z *= s;
    return r + c[lo][0] * z;
}

void fd_symmetrise3(double *X)
{
    int i, j;
    for (i = 0; i < 3; i++) {
        for (j = i + 1; j < 3; j++) {
            double m = 0.5 * (X[i * 3 + j] + X[j * 3 + i]);
            X[i * 3 + j] = X[j * 3 + i] = m;
        }
    }
}

/* n uniform numbers in [0, 1) of SplitMix64 seeded with seed: waves.fd_splitmix64_uniform. */
void fd_splitmix64_uniform(uint64_t seed, int n, double *out)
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

void fd_jonswap(const double *w, int n, double hs, double tp, double gamma, double *s)
{
    const double wp = 2.0 * M_PI / tp, scale = 1.0 - 0.287 * log(gamma);
    int i;
    for (i = 0; i < n; i++) {
        double s_pm, sigma, d;
        if (!(w[i] > 0.0)) {
            s[i] = 0.0;
            continue;
        }
        s_pm = 5.0 / 16.0 * pow(hs, 2.0) * pow(wp, 4.0) * pow(w[i], -5.0) *
               exp(-1.25 * pow(w[i] / wp, -4.0));
        sigma = w[i] <= wp ? 0.07 : 0.09;
        d = (w[i] - wp) / (sigma * wp);
        s[i] = scale * s_pm * pow(gamma, exp(-0.5 * (d * d)));
    }
}

/* numpy's pairwise summation of n doubles (DOUBLE_pairwise_sum, PW_BLOCKSIZE 128). */
double fd_pairwise_sum(const double *a, int n)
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
        return fd_pairwise_sum(a, n2) + fd_pairwise_sum(a + n2, n - n2);
    }
}

/* Wavenumbers (rad/m) of omega^2 = g k tanh(k h): waves.wavenumber, the n frequencies
 * iterated together (Newton from the deep-water value, at most 50 steps, until every step
 * is below 1e-14 k). */
void fd_wavenumbers(const double *w, int n, double g, double depth, double *k)
{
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

const char *fd_sea_refusal(const FdSeaRules *rules, int model, double H, double T, double gamma,
                           double lo, double hi, double *value, char *allowed, size_t len)
{
    if (!(gamma >= rules->gamma_lo && gamma <= rules->gamma_hi)) {
        *value = gamma;
        snprintf(allowed, len, "[%g, %g]", rules->gamma_lo, rules->gamma_hi);
        return "wave_gamma";
    }
    if (model == 1 && H > 0.0) {
        const double w0 = 2.0 * M_PI / T;
        double k0, lam;
        if (!(lo <= w0 && w0 <= hi)) {
            *value = T;
            snprintf(allowed, len, "[%.4g, %.4g] s for regular waves (2 pi / T inside the "
                     "hydrodynamic data, %g-%g rad/s)", 2 * M_PI / hi, 2 * M_PI / lo, lo, hi);
            return "wave_period";
        }
        fd_wavenumbers(&w0, 1, rules->g, rules->depth, &k0);
        lam = 2.0 * M_PI / k0;
        if (H / lam >= rules->max_steepness_regular) {
            *value = H;
            snprintf(allowed, len, "below %.3g m for T = %g s (H / wavelength < 1/7: the wave "
                     "breaks)", rules->max_steepness_regular * lam, T);
            return "wave_height";
        }
    } else if (model == 2 && H > 0.0) {
        const double steep = 2.0 * M_PI * H / (rules->g * pow(T, 2.0));
        if (steep > rules->max_steepness_jonswap) {
            *value = H;
            snprintf(allowed, len, "at most %.3g m for Tp = %g s (steepness 2 pi Hs / (g Tp^2) "
                     "<= 1/15, DNV-RP-C205)",
                     rules->max_steepness_jonswap * rules->g * pow(T, 2.0) / (2 * M_PI), T);
            return "wave_height";
        }
    }
    return NULL;
}

double fd_jonswap_components(const FdSeaRules *rules, double hs, double tp, double gamma,
                             uint64_t seed, double lo, double hi, int n, double *omega,
                             double *amp, double *phase, double *work)
{
    const double wp = 2.0 * M_PI / tp;
    const double w_lo = rules->band_lo * wp > lo ? rules->band_lo * wp : lo;
    const double w_hi = rules->band_hi * wp < hi ? rules->band_hi * wp : hi;
    const double dw = (w_hi - w_lo) / n;
    int j;
    fd_splitmix64_uniform(seed, 2 * n, work);
    for (j = 0; j < n; j++) {
        omega[j] = w_lo + ((double)j + work[j]) * dw;
        phase[j] = 2.0 * M_PI * work[n + j];
    }
    fd_jonswap(omega, n, hs, tp, gamma, amp);
    for (j = 0; j < n; j++) {
        amp[j] = sqrt(2.0 * amp[j] * dw);
    }
    return dw;
}

/* r = (x - xF, z - zF, dx/dH, dx/dV, dz/dV) at (H, V): the generated closed forms of
 * floatdamp.mechanics.catenary (catenary_forms.h). */
void fd_catenary_residual(const FdCatenaryLine *line, double H, double V, double xf, double zf,
                          double *r)
{
    const double a[5] = {H, V, line->L, line->w, line->EA};
    if (V > line->w * line->L) {
        catenary_suspended(a, r);
    } else {
        catenary_grounded(a, r);
    }
    r[0] -= xf;
    r[1] -= zf;
}

/* mooring.catenary_initial_guess (Peyrot and Goulois). */
void fd_catenary_guess(const FdCatenaryLine *line, double xf, double zf, double *H, double *V)
{
    double lam, h;
    if (xf == 0.0) {
        lam = 1e6;
    } else {
        const double arg = 3.0 * ((line->L * line->L - zf * zf) / (xf * xf) - 1.0);
        lam = arg > 0.0 && sqrt(xf * xf + zf * zf) < line->L ? sqrt(arg) : 0.2;
    }
    h = fabs(line->w * xf / (2.0 * lam));
    *H = h > 1.0 ? h : 1.0;
    *V = 0.5 * line->w * (zf / tanh(lam) + line->L);
}

/* mooring.fd_catenary_solve: Newton from (*H, *V), each step halved until H, V > 0 and the
 * residual falls. 0 with the tensions in (*H, *V), or -1. */
int fd_catenary_solve(const FdCatenaryLine *line, double xf, double zf, double *H, double *V)
{
    const double tol = line->tol * line->L;
    double r[5], rn[5] = {0.0, 0.0, 0.0, 0.0, 0.0}, h = *H, v = *V, hn = 0.0, vn = 0.0;
    double norm, normn = 0.0;
    int it, k;
    if (!(h > 0.0 && isfinite(h) && isfinite(v))) {
        return -1;
    }
    fd_catenary_residual(line, h, v, xf, zf, r);
    norm = fabs(r[0]) + fabs(r[1]);
    for (it = 0; it < line->max_iter; it++) {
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
                fd_catenary_residual(line, hn, vn, xf, zf, rn);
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

int fd_catenary_spread(const FdCatenaryLine *line, int n, const double (*anchor)[3],
                       const double *x, double (*start)[2], double *f, double *tension)
{
    int i;
    for (i = 0; i < n; i++) {
        const double dx = x[3 * i] - anchor[i][0], dy = x[3 * i + 1] - anchor[i][1];
        const double zf = x[3 * i + 2] - anchor[i][2], xf = sqrt(dx * dx + dy * dy);
        double H = start[i][0], V = start[i][1];
        if (!(xf > 0.0 && zf > 0.0)) {
            return i + 1;
        }
        if (fd_catenary_solve(line, xf, zf, &H, &V) != 0) {
            fd_catenary_guess(line, xf, zf, &H, &V);
            if (fd_catenary_solve(line, xf, zf, &H, &V) != 0) {
                return i + 1;
            }
        }
        start[i][0] = H;
        start[i][1] = V;
        f[3 * i] = -H * dx / xf;
        f[3 * i + 1] = -H * dy / xf;
        f[3 * i + 2] = -V;
        tension[i] = sqrt(H * H + V * V);
    }
    return 0;
}

void fd_pose_points(int n, const double (*offset)[3], double zG, const double *q,
                    const double *qd, double *x, double *xd, double *lev)
{
    const double c = cos(q[2]), sn = sin(q[2]);
    int i;
    for (i = 0; i < n; i++) {
        const double X = offset[i][0], Y = offset[i][1], Z = offset[i][2];
        const double lx = X * c + Z * sn, lz = -X * sn + Z * c;
        x[3 * i] = q[0] + lx;
        x[3 * i + 1] = Y;
        x[3 * i + 2] = zG + q[1] + lz;
        xd[3 * i] = qd[0] + qd[2] * lz;
        xd[3 * i + 1] = 0.0;
        xd[3 * i + 2] = qd[1] - qd[2] * lx;
        lev[2 * i] = lx;
        lev[2 * i + 1] = lz;
    }
}

void fd_moment_sum(int n, const double *lev, const double *f, double *out)
{
    double Fx = 0.0, Fz = 0.0, My = 0.0;
    int i;
    for (i = 0; i < n; i++) {
        const double fx = f[3 * i], fz = f[3 * i + 2];
        Fx += fx;
        Fz += fz;
        My += lev[2 * i + 1] * fx - lev[2 * i] * fz;
    }
    out[0] = Fx;
    out[1] = Fz;
    out[2] = My;
}

int fd_dopri5(int n, FdDerivative *f, void *ctx, double *y, double dt, double *h_trial,
              long max_steps, double *work)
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
    double *k[7], *yi = work + 7 * n, *ynew = work + 8 * n;
    double t = 0.0, h = *h_trial < dt ? *h_trial : dt;
    long step;
    int st, i, j, ny = n;
    for (st = 0; st < 7; st++) {
        k[st] = work + st * n;
    }
    if (f(ctx, y, k[0]) != 0) {
        return FD_DOPRI_SINGULAR;
    }
    for (step = 0; step < max_steps; step++) {
        double h_try, err = 0.0;
        if (t >= dt * (1 - 1e-14)) {
            *h_trial = h;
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
            if (f(ctx, yi, k[st]) != 0) {
                return FD_DOPRI_SINGULAR;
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
        if (!isfinite(err) || !fd_all_finite(ynew, ny)) {
            return FD_DOPRI_NONFINITE;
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
                return FD_DOPRI_UNDERFLOW;
            }
        }
    }
    return FD_DOPRI_TOO_MANY;
}


void fd_mt19937_uniform(uint32_t seed, long n, double *out)
{
    uint32_t mt[624];
    long i;
    int k, idx = 624;
    mt[0] = seed;
    for (k = 1; k < 624; k++) {
        mt[k] = 1812433253U * (mt[k - 1] ^ (mt[k - 1] >> 30)) + (uint32_t)k;
    }
    for (i = 0; i < n; i++) {
        uint32_t w[2];
        int d;
        for (d = 0; d < 2; d++) {
            uint32_t y;
            if (idx >= 624) { /* regenerate the state */
                for (k = 0; k < 624; k++) {
                    y = (mt[k] & 0x80000000U) | (mt[(k + 1) % 624] & 0x7fffffffU);
                    mt[k] = mt[(k + 397) % 624] ^ (y >> 1) ^ ((y & 1U) ? 0x9908b0dfU : 0U);
                }
                idx = 0;
            }
            y = mt[idx++];
            y ^= y >> 11;
            y ^= (y << 7) & 0x9d2c5680U;
            y ^= (y << 15) & 0xefc60000U;
            y ^= y >> 18;
            w[d] = y;
        }
        out[i] = ((double)(w[0] >> 5) * 67108864.0 + (double)(w[1] >> 6)) / 9007199254740992.0;
    }
}

/* In-place radix-2 FFT of m (a power of two) complex values, exp(sign 2 pi i j k / m);
 * tw has room for m doubles (the stage's twiddles). */
static void fft_radix2(long m, double *z, int sign, double *tw)
{
    long i, j, len;
    for (i = 1, j = 0; i < m; i++) { /* bit reversal */
        long bit = m >> 1;
        for (; j & bit; bit >>= 1) {
            j ^= bit;
        }
        j ^= bit;
        if (i < j) {
            double tr = z[2 * i], ti = z[2 * i + 1];
            z[2 * i] = z[2 * j];
            z[2 * i + 1] = z[2 * j + 1];
            z[2 * j] = tr;
            z[2 * j + 1] = ti;
        }
    }
    for (len = 2; len <= m; len <<= 1) {
        long half = len / 2, start, q;
        for (q = 0; q < half; q++) { /* each twiddle from its own angle: no recurrence */
            double ang = sign * 2.0 * M_PI * (double)q / (double)len;
            tw[2 * q] = cos(ang);
            tw[2 * q + 1] = sin(ang);
        }
        for (start = 0; start < m; start += len) { /* block by block: memory in order */
            for (q = 0; q < half; q++) {
                const double wr = tw[2 * q], wi = tw[2 * q + 1];
                double *a = z + 2 * (start + q), *b = z + 2 * (start + q + half);
                double tr = b[0] * wr - b[1] * wi, ti = b[0] * wi + b[1] * wr;
                b[0] = a[0] - tr;
                b[1] = a[1] - ti;
                a[0] += tr;
                a[1] += ti;
            }
        }
    }
}

int fd_inverse_dft(long n, const double *X, double *y)
{
    long m = 1, j;
    double *a, *b, *chirp, *tw;
    while (m < 2 * n - 1) {
        m <<= 1;
    }
    a = (double *)calloc(2 * (size_t)m, sizeof(double));
    b = (double *)calloc(2 * (size_t)m, sizeof(double));
    chirp = (double *)malloc(2 * (size_t)n * sizeof(double));
    tw = (double *)malloc((size_t)m * sizeof(double));
    if (a == NULL || b == NULL || chirp == NULL || tw == NULL) {
        free(a);
        free(b);
        free(chirp);
        free(tw);
        return -1;
    }
    for (j = 0; j < n; j++) { /* c_j = exp(i pi j^2 / n), the angle from j^2 mod 2n exactly */
        long long r = ((long long)j * (long long)j) % (2LL * n);
        double ang = M_PI * (double)r / (double)n;
        chirp[2 * j] = cos(ang);
        chirp[2 * j + 1] = sin(ang);
    }
    for (j = 0; j < n; j++) { /* a_j = X_j c_j; b_m = conj(c_m) for m = -(n-1)..(n-1) */
        a[2 * j] = X[2 * j] * chirp[2 * j] - X[2 * j + 1] * chirp[2 * j + 1];
        a[2 * j + 1] = X[2 * j] * chirp[2 * j + 1] + X[2 * j + 1] * chirp[2 * j];
        b[2 * j] = chirp[2 * j];
        b[2 * j + 1] = -chirp[2 * j + 1];
        if (j > 0) {
            b[2 * (m - j)] = chirp[2 * j];
            b[2 * (m - j) + 1] = -chirp[2 * j + 1];
        }
    }
    fft_radix2(m, a, -1, tw);
    fft_radix2(m, b, -1, tw);
    for (j = 0; j < m; j++) {
        double re = a[2 * j] * b[2 * j] - a[2 * j + 1] * b[2 * j + 1];
        double im = a[2 * j] * b[2 * j + 1] + a[2 * j + 1] * b[2 * j];
        a[2 * j] = re;
        a[2 * j + 1] = im;
    }
    fft_radix2(m, a, 1, tw);
    for (j = 0; j < n; j++) { /* y_k = c_k conv_k / m */
        double re = a[2 * j] / (double)m, im = a[2 * j + 1] / (double)m;
        y[2 * j] = re * chirp[2 * j] - im * chirp[2 * j + 1];
        y[2 * j + 1] = re * chirp[2 * j + 1] + im * chirp[2 * j];
    }
    free(a);
    free(b);
    free(chirp);
    free(tw);
    return 0;
}
