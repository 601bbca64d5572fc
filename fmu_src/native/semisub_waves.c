/*
 * The sea state of the native Semisub FMUs: JONSWAP components, their first-order load about
 * the CG and the water kinematics at the drag points (floatdamp/hydrodynamics/waves.py).
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "semisub.h"

/* The sea of floatdamp/hydrodynamics/waves.py: its refusals and its JONSWAP components by the
 * kernels that the package's Sea calls too (the same sea bit for bit), the JONSWAP peak
 * periods the data carry (a table over gamma computed at build from Sea.jonswap_period_range,
 * its PCHIP evaluated here; Python checks them exactly), the excitation interpolated as
 * np.interp between the data's frequencies (real and imaginary parts of the conjugate of the
 * stored Capytaine X, WAMIT convention) and moved to the CG, and the Airy kinematics at the
 * drag points' still-water positions (no stretching). */

static const FdSeaRules SEA_RULES = {WAVE_BAND_LO, WAVE_BAND_HI, WAVE_MAX_STEEPNESS_REGULAR,
                                     WAVE_MAX_STEEPNESS_JONSWAP, WAVE_GAMMA_LO, WAVE_GAMMA_HI,
                                     WAVE_G, WAVE_DEPTH};

/* (shortest, longest) Tp (s) of an accepted JONSWAP sea for gamma (model.h's table). */
static void jonswap_period_range(double gamma, double *t_min, double *t_max)
{
    *t_min = fd_piecewise_cubic(WAVE_TP_GAMMA, WAVE_TP_N, WAVE_TP_MIN, gamma);
    *t_max = fd_piecewise_cubic(WAVE_TP_GAMMA, WAVE_TP_N, WAVE_TP_MAX, gamma);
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
    int j, i, m;
    for (j = 0; j < sea->n; j++) {
        double xr[5], xi[5], gr[3], gi[3], cr = sea->amp[j] * cos(sea->phase[j]);
        double ci = sea->amp[j] * sin(sea->phase[j]);
        for (m = 0; m < 3; m++) {
            xr[m] = interp_excitation(HYD_XRE, m, 1.0, sea->omega[j]);
            xi[m] = interp_excitation(HYD_XIM, m, -1.0, sea->omega[j]);
        }
        xr[3] = xi[3] = HYD_REF[0] - 0.0; /* moved from the data's point to the CG */
        xr[4] = xi[4] = HYD_REF[2] - zG;
        moved_load(xr, gr);
        moved_load(xi, gi);
        for (i = 0; i < 3; i++) {
            sea->Fr[j][i] = cr * gr[i] - ci * gi[i];
            sea->Fi[j][i] = cr * gi[i] + ci * gr[i];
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
int sea_matches(const Sea *sea, const Core *k)
{
    double key[SEA_KEYS];
    sea_key(k, key);
    return sea->built && memcmp(key, sea->key, sizeof key) == 0;
}

/* The sea of the wave parameters of s (its model built: zG and drag known): Sea,
 * WaveExcitation and WaveKinematics as PlatformStepper._make_sea. 0, or -1 with the
 * reason in why (the parameter and its allowed range, as FloatdampInputError). */
int sea_build(Sea *sea, const State *s, char *why, size_t len)
{
    const double *v = s->k.val;
    const int model = (int)v[VR_WAVE_MODEL];
    const double H = v[VR_WAVE_HEIGHT], T = v[VR_WAVE_PERIOD], gamma = v[VR_WAVE_GAMMA];
    const double lo = HYD_OMEGA[0], hi = HYD_OMEGA[HYD_NW - 1];
    double bad;
    char allowed[256];
    const char *field = fd_sea_refusal(&SEA_RULES, model, H, T, gamma, lo, hi, &bad, allowed,
                                       sizeof allowed);
    int j;
    sea->built = 0;
    sea->n = 0;
    sea->n_kin = 0;
    sea->d_omega = 0.0;
    if (field != NULL) {
        snprintf(why, len, "%s = %.17g is not allowed: expected %s", field, bad, allowed);
        return -1;
    }
    if (model == 1 && H > 0.0) {
        sea->n = 1;
        sea->omega[0] = 2.0 * M_PI / T;
        sea->amp[0] = 0.5 * H;
        sea->phase[0] = 0.0;
    } else if (model == 2 && H > 0.0) {
        double t_min, t_max, u[2 * NWC];
        jonswap_period_range(gamma, &t_min, &t_max);
        if (!(T >= t_min * (1.0 - WAVE_TP_TOL) && T <= t_max * (1.0 + WAVE_TP_TOL))) {
            snprintf(why, len, "wave_period = %.17g is not allowed: expected [%.3g, %.3g] s for a "
                     "JONSWAP sea with gamma = %g (at most %.0f%% of its variance outside the "
                     "hydrodynamic data, %g-%g rad/s)", T, t_min, t_max, gamma,
                     100.0 * WAVE_MAX_VARIANCE_OUTSIDE, lo, hi);
            return -1;
        }
        sea->n = NWC;
        sea->d_omega = fd_jonswap_components(&SEA_RULES, H, T, gamma, (uint64_t)v[VR_WAVE_SEED],
                                             lo, hi, NWC, sea->omega, sea->amp, sea->phase, u);
    }
    for (j = 0; j < sea->n; j++) {
        sea->cos_phase[j] = cos(sea->phase[j]);
        sea->sin_phase[j] = sin(sea->phase[j]);
    }
    sea->have_rotation = sea->have_load = sea->have_elevation = 0;
    if (sea->n > 0) {
        if (!HYD_HAS_EXCITATION) {
            snprintf(why, len, "wave_model = %d with wave_height = %g m needs hydrodynamic data "
                     "with the wave excitation; the data this FMU was built with (%s) has none "
                     "(python -m floatdamp.hydrodynamics.bem FILE --excitation, then rebuild)",
                     model, H, HYD_SOURCE);
            sea->n = 0;
            return -1;
        }
        fd_wavenumbers(sea->omega, sea->n, WAVE_G, WAVE_DEPTH, sea->k);
        sea_excitation(sea, s->zG);
        if (s->drag && sea_kinematics(sea) != 0) {
            snprintf(why, len, "%s", "out of memory for the wave kinematics");
            sea->n = 0;
            return -1;
        }
        for (j = 0; j < sea->n; j++) {
            if (!isfinite(sea->k[j]) || !isfinite(sea->amp[j]) || !fd_all_finite(sea->Fr[j], 3) ||
                !fd_all_finite(sea->Fi[j], 3)) {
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

/* (cos, sin) of omega_j t for every component, computed once per time (the last time's
 * kept). */
void sea_rotation(Sea *sea, double t, const double **c, const double **s)
{
    int j;
    if (!(sea->have_rotation && sea->rotation_t == t)) {
        for (j = 0; j < sea->n; j++) {
            sea->rotation_c[j] = cos(sea->omega[j] * t);
            sea->rotation_s[j] = sin(sea->omega[j] * t);
        }
        sea->rotation_t = t;
        sea->have_rotation = 1;
    }
    *c = sea->rotation_c;
    *s = sea->rotation_s;
}

/* Wave load about the CG at time t (N, N, N m): WaveExcitation.load. */
void wave_load(Sea *sea, double t, double *F)
{
    const double *c, *sn;
    int j;
    F[0] = F[1] = F[2] = 0.0;
    if (sea == NULL || sea->n == 0) {
        return;
    }
    if (!(sea->have_load && sea->load_t == t)) {
        double *L = sea->load;
        sea_rotation(sea, t, &c, &sn);
        L[0] = L[1] = L[2] = 0.0;
        for (j = 0; j < sea->n; j++) {
            L[0] += c[j] * sea->Fr[j][0] - sn[j] * sea->Fi[j][0];
            L[1] += c[j] * sea->Fr[j][1] - sn[j] * sea->Fi[j][1];
            L[2] += c[j] * sea->Fr[j][2] - sn[j] * sea->Fi[j][2];
        }
        sea->load_t = t;
        sea->have_load = 1;
    }
    memcpy(F, sea->load, sizeof sea->load);
}

/* Elevation at the origin at time t (m): Sea.elevation, a_j cos(omega_j t + phi_j) summed by
 * the angle sum, on the load's sines and cosines. */
double wave_elevation(Sea *sea, double t)
{
    const double *c, *sn;
    double eta = 0.0;
    int j;
    if (sea == NULL || sea->n == 0) {
        return 0.0;
    }
    if (!(sea->have_elevation && sea->elevation_t == t)) {
        sea_rotation(sea, t, &c, &sn);
        for (j = 0; j < sea->n; j++) {
            eta += (c[j] * sea->cos_phase[j] - sn[j] * sea->sin_phase[j]) * sea->amp[j];
        }
        sea->elevation = eta;
        sea->elevation_t = t;
        sea->have_elevation = 1;
    }
    return sea->elevation;
}

/* The number of equal sub-steps of a communication step dt with waves (PlatformStepper.
 * _substeps): 1 in still water or for dt <= WAVE_SUBSTEP; 0 if more than MAX_SUBSTEPS. */
long wave_substeps(const Sea *sea, double dt)
{
    double r;
    if (sea == NULL || sea->n == 0 || dt <= WAVE_SUBSTEP) {
        return 1;
    }
    r = ceil(dt / WAVE_SUBSTEP - 1e-9);
    return r <= MAX_SUBSTEPS ? (long)r : 0;
}

/* Water velocity (u, w) in m/s of row r of the kinematics at the phases (pc, ps) = (cos,
 * sin) of omega t + phase: WaveKinematics.velocity. Four partial sums, component j in sum
 * j mod 4 (a summation order like a BLAS product's): the hot loop of a drag step in waves.
 * Where the CPU has AVX (and GCC or Clang compiled it; not on Windows, whose 64-bit ABI does
 * not align the stack for it) the four sit in the lanes of one register, lane by lane the
 * same operations (no fused multiply-add): the same numbers as the plain sums. */
static void velocity_sums(const Sea *sea, int r, const double *pc, const double *ps,
                          double *sums, int *done)
{
    const int n = sea->n;
    const double *Ur = sea->kin + (size_t)r * 4 * (size_t)n, *Ui = Ur + n, *Wr = Ur + 2 * n;
    const double *Wi = Ur + 3 * n;
    int j = 0;
    memset(sums, 0, 8 * sizeof(double));
    for (; j + 4 <= n; j += 4) {
        int l;
        for (l = 0; l < 4; l++) {
            sums[l] += Ur[j + l] * pc[j + l] - Ui[j + l] * ps[j + l];
            sums[4 + l] += Wr[j + l] * pc[j + l] - Wi[j + l] * ps[j + l];
        }
    }
    *done = j;
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__)) && !defined(_WIN32) && \
    !defined(FLOATDAMP_NO_AVX) /* (a test builds without it) */
#define VELOCITY_AVX 1
/* velocity_sums with the four lanes in one 32-byte register */
__attribute__((target("avx"))) static void velocity_sums_avx(const Sea *sea, int r,
                                                             const double *pc,
                                                             const double *ps, double *sums,
                                                             int *done)
{
    typedef double Quad __attribute__((vector_size(32)));
    const int n = sea->n;
    const double *Ur = sea->kin + (size_t)r * 4 * (size_t)n, *Ui = Ur + n, *Wr = Ur + 2 * n;
    const double *Wi = Ur + 3 * n;
    Quad u = {0.0, 0.0, 0.0, 0.0}, w = {0.0, 0.0, 0.0, 0.0}, c, s, a, b;
    int j = 0;
    for (; j + 4 <= n; j += 4) {
        memcpy(&c, pc + j, sizeof c);
        memcpy(&s, ps + j, sizeof s);
        memcpy(&a, Ur + j, sizeof a);
        memcpy(&b, Ui + j, sizeof b);
        u += a * c - b * s;
        memcpy(&a, Wr + j, sizeof a);
        memcpy(&b, Wi + j, sizeof b);
        w += a * c - b * s;
    }
    memcpy(sums, &u, sizeof u);
    memcpy(sums + 4, &w, sizeof w);
    *done = j;
}
#endif

void water_velocity(const Sea *sea, int r, const double *pc, const double *ps,
                    double *uw)
{
    const int n = sea->n;
    const double *Ur = sea->kin + (size_t)r * 4 * (size_t)n, *Ui = Ur + n, *Wr = Ur + 2 * n;
    const double *Wi = Ur + 3 * n;
    double m[8];
    int j;
#ifdef VELOCITY_AVX
    if (__builtin_cpu_supports("avx")) { /* libgcc's record of the CPU, read only */
        velocity_sums_avx(sea, r, pc, ps, m, &j);
    } else {
        velocity_sums(sea, r, pc, ps, m, &j);
    }
#else
    velocity_sums(sea, r, pc, ps, m, &j);
#endif
    for (; j < n; j++) {
        m[0] += Ur[j] * pc[j] - Ui[j] * ps[j];
        m[4] += Wr[j] * pc[j] - Wi[j] * ps[j];
    }
    uw[0] = (m[0] + m[1]) + (m[2] + m[3]);
    uw[1] = (m[4] + m[5]) + (m[6] + m[7]);
}

void sea_free(Sea *sea)
{
    if (sea != NULL) {
        free(sea->kin);
        free(sea);
    }
}
